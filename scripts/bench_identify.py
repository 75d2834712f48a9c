"""Seconds of identification on a 7-joint arm (the KUKA LBR iiwa of cases/kuka_iiwa_friction.yaml,
with armature and viscous and Coulomb friction): ordinary least squares and the physically
consistent fit (`identify --feasible`), on simulated data.

The data: chosen physical inertias set on pinocchio's joints directly (MDH: the body frame is
the joint frame), a 5-harmonic Fourier excitation of 0.1 Hz at 100 Hz, torques from
pinocchio's RNEA plus armature, viscous and Coulomb friction and Gaussian noise (seed fixed).
Each row is one run; the seconds exclude the analysis of the case (the base parameters),
which is timed on its own line. Target (issue 21): the feasible fit under 10 s.

    PYTHONPATH=. python scripts/bench_identify.py [--samples 2000 20000] [--out scripts/bench_identify.txt]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import dimsym
from dimsym.identification import feasible
from dimsym.identification.identify import identify, read_trajectory
from dimsym.numeric.model import build_model

import benchlib

CASE = Path(__file__).resolve().parents[1] / "cases" / "kuka_iiwa_friction.yaml"
SEED, RATE, BASE_HZ, HARMONICS = 20261224, 100.0, 0.1, 5


def simulate(mech, samples: int, rng: np.random.Generator) -> tuple[list[str], np.ndarray]:
    """The CSV header and rows of a simulated trajectory of the arm."""
    model = build_model(mech).pin_model.copy()
    for j in range(1, model.njoints):
        m = rng.uniform(1.0, 4.0)
        model.inertias[j] = pin.Inertia(m, rng.uniform(-0.05, 0.05, 3), np.diag(rng.uniform(0.01, 0.05, 3)))
    t = np.arange(samples) / RATE
    w = 2 * np.pi * BASE_HZ * np.arange(1, HARMONICS + 1)
    a, b = rng.uniform(-0.5, 0.5, (2, model.nq, HARMONICS)) / np.arange(1, HARMONICS + 1)
    arg = t[:, None, None] * w
    q = (a * np.sin(arg) + b * np.cos(arg)).sum(-1)
    qd = (a * w * np.cos(arg) - b * w * np.sin(arg)).sum(-1)
    qdd = -(a * w**2 * np.sin(arg) + b * w**2 * np.cos(arg)).sum(-1)
    data = model.createData()
    tau = np.array([pin.rnea(model, data, q[k], qd[k], qdd[k]) for k in range(samples)])
    ia, fv, fc = rng.uniform(0.1, 0.5, (3, model.nv))
    tau += ia * qdd + fv * qd + fc * np.sign(qd) + 0.05 * rng.standard_normal(tau.shape)
    names = list(mech.actuated)
    header = ["t"] + [f"{s}_{n}" for n in names for s in ("q", "qd", "qdd", "tau")]
    rows = np.column_stack([t] + [x[:, j] for j in range(len(names)) for x in (q, qd, qdd, tau)])
    return header, rows


def timed(table: benchlib.Table, label: str, work, *args) -> object:
    start = time.perf_counter()
    out = work(*args)
    table.emit(f"{label:<44} {time.perf_counter() - start:8.2f} s")
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--samples", type=int, nargs="+", default=[2000, 20000])
    parser.add_argument("--out", help="write the table here too")
    args = parser.parse_args()
    table = benchlib.Table(f"bench_identify: seconds of OLS and of the feasible fit, {CASE.name}, in this process")
    result = timed(table, "analysis (base parameters)", dimsym.analyze, CASE)
    mech = result.mechanism
    table.emit(f"# {result.n_standard} standard parameters, {result.n_base} base parameters")
    timed(table, "cvxpy and clarabel import", feasible._cvxpy)
    for n in args.samples:
        header, rows = simulate(mech, n, np.random.default_rng(SEED))
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "iiwa.csv"
            path.write_text(",".join(header) + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows))
            ident = timed(table, f"OLS + WLS, {n} samples (read, W_b, solve)", identify, result, path)
            data = read_trajectory(path, tuple(mech.actuated))
        W, y = timed(table, f"feasible: stacked W_b, {n} samples", feasible.stacked, result, data)
        fit = timed(table, f"feasible: the cone programme, {n} samples", feasible.fit, result, W, y)
        table.emit(
            f"#   relative torque error: feasible {fit.relative_error:.5g}, OLS {fit.unconstrained_error:.5g}; "
            f"OLS consistent: {fit.unconstrained_consistent}; condition {ident.condition_number:.4g}"
        )
    table.save(args.out)


if __name__ == "__main__":
    main()
