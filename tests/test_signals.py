"""dimsym.identification.signals against analytic signals: resampling of jittered stamps, the zero-phase
Butterworth low-pass (no delay, the stop band attenuated), the parallel decimation (the linear
equation tau = W phi still holds row by row), the defaults and the option checks."""
import numpy as np
import pytest

from dimsym.identification import signals
from dimsym.identification.signals import Processing
from dimsym.types import OptionError


def test_jittered_stamps_are_resampled_onto_a_uniform_grid():
    rng = np.random.default_rng(0)
    h = 0.005
    t = np.arange(2000) * h + rng.uniform(-0.3, 0.3, 2000) * h
    assert not signals.is_uniform(t) and signals.is_uniform(np.arange(2000) * h)
    grid = signals.uniform_grid(t)
    assert len(grid) == len(t) and signals.is_uniform(grid) and grid[0] == t[0] and grid[-1] == t[-1]
    x = np.column_stack([np.sin(2 * np.pi * 0.7 * t), np.cos(2 * np.pi * 1.3 * t)])
    got = signals.resample(t, x, grid)
    exact = np.column_stack([np.sin(2 * np.pi * 0.7 * grid), np.cos(2 * np.pi * 1.3 * grid)])
    assert np.max(np.abs(got - exact)) < 1e-6


def test_the_low_pass_has_no_delay_and_stops_what_is_above_the_cutoff():
    rate = 100.0
    t = np.arange(3000) / rate
    slow, fast = np.sin(2 * np.pi * 1.0 * t), 0.5 * np.sin(2 * np.pi * 40.0 * t)
    out = signals.lowpass((slow + fast)[:, None], rate, 10.0)[:, 0]
    inner = slice(200, -200)
    assert np.max(np.abs(out[inner] - slow[inner])) < 1e-3  # a delay of one sample would be 0.06
    from scipy.signal import butter, sosfreqz
    _, response = sosfreqz(butter(4, 10.0, fs=rate, output="sos"), worN=[40.0], fs=rate)
    assert abs(response[0]) ** 2 < 1e-4  # forward and backward: the magnitude squared


def test_parallel_decimation_keeps_the_equation_and_every_kth_row():
    rng = np.random.default_rng(1)
    rate, k = 200.0, 4
    t = np.arange(1000) / rate
    W = np.stack([np.column_stack([np.sin(w * t), np.cos(w * t), t]) for w in (1.0, 2.0)], axis=1)  # (N, 2, 3)
    phi = rng.standard_normal(3)
    tau = W @ phi
    Wd, taud = signals.decimate(rate, k, W, tau)
    assert Wd.shape == (250, 2, 3) and taud.shape == (250, 2)
    np.testing.assert_allclose(Wd @ phi, taud, atol=1e-12)
    inner = slice(20, -20)  # the slow signals pass unchanged away from the ends
    np.testing.assert_allclose(taud[inner], tau[::k][inner], atol=1e-4)


def test_defaults():
    assert signals.default_cutoff(1000.0) == 20.0 and signals.default_cutoff(40.0) == 10.0
    assert signals.default_decimation(1000.0, 20.0) == 20 and signals.default_decimation(100.0, 20.0) == 2
    assert signals.default_decimation(10.0, 4.0) == 1
    assert signals.edge_samples(100.0, 20.0) == 20


@pytest.mark.parametrize("kwargs, option", [({"filter": "maybe"}, "filter"), ({"cutoff": -1.0}, "cutoff"),
                                            ({"cutoff": float("nan")}, "cutoff"), ({"order": 0}, "order"),
                                            ({"decimate": 0}, "decimate"), ({"decimate": 2.5}, "decimate")])
def test_bad_options_are_refused_when_built(kwargs, option):
    with pytest.raises(OptionError) as info:
        Processing(**kwargs)
    assert info.value.option == option


def test_samples_at_rest_are_those_with_a_slow_joint():
    qd = np.array([[0.5, -0.2], [0.01, 0.3], [-0.3, -0.04], [0.0, 0.0], [1.0, -1.0]])
    np.testing.assert_array_equal(signals.moving(qd, 0.05), [True, False, False, False, True])
    with pytest.raises(OptionError):
        Processing(rest_speed=-0.1)
