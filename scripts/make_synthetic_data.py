"""Write cases/data/<robot>_synthetic.csv: measured torques of a known robot for `dimsym identify`.

The robot's standard parameters are chosen here (plausible, not published values: masses,
centres of mass at mid-link, inertias of slender links about their centre of mass); the
trajectory is a Fourier series per joint (Swevers' excitation: 5 harmonics of 0.1 Hz,
10 s at 100 Hz); torques are pinocchio's RNEA with those parameters (not dimsym's regressor)
plus Gaussian noise of a different sigma per joint; the seed is fixed.

    python scripts/make_synthetic_data.py [planar3r|puma560 ...] [--out cases/data]
"""
from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np
import pinocchio as pin

import dimsym
from dimsym.numeric.model import build_model

ROOT = Path(__file__).resolve().parents[1]
SEED = 20240611
RATE, DURATION, BASE_HZ, HARMONICS = 100.0, 10.0, 0.1, 5
NOISE = {"planar3r": (0.05, 0.03, 0.01), "puma560": (0.5, 0.4, 0.2, 0.02, 0.02, 0.01)}  # N m, per joint

# body: mass, centre of mass (body frame), principal inertias about it (kg m^2, body axes)
CHOSEN = {
    "planar3r": {"1": (2.0, (0.25, 0.01, 0.0), (0.002, 0.045, 0.045)),
                 "2": (1.5, (0.20, -0.01, 0.0), (0.0015, 0.022, 0.022)),
                 "3": (1.0, (0.15, 0.02, 0.0), (0.001, 0.008, 0.0085))},
    "puma560": {"1": (10.0, (0.0, 0.0, -0.1), (0.35, 0.35, 0.35)),
                "2": (17.4, (0.068, 0.006, -0.016), (0.13, 0.524, 0.539)),
                "3": (4.8, (0.0, -0.07, 0.014), (0.066, 0.0125, 0.086)),
                "4": (0.82, (0.0, 0.0, -0.019), (1.8e-3, 1.8e-3, 1.3e-3)),
                "5": (0.34, (0.0, 0.0, 0.0), (0.3e-3, 0.3e-3, 0.4e-3)),
                "6": (0.09, (0.0, 0.0, 0.032), (0.15e-3, 0.15e-3, 0.04e-3))},
}


def body_parameters(mass: float, com, principal) -> list[float]:
    """[XX XY XZ YY YZ ZZ MX MY MZ M] about the body frame origin (parallel axes)."""
    c = np.array(com, dtype=float)
    J = np.diag(principal) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return [J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2], *(mass * c), mass]


def chosen_parameters(robot: str, mech) -> np.ndarray:
    """The standard parameters phi of the synthetic robot, in `mechanism.parameter_names` order."""
    table = CHOSEN[robot]
    return np.concatenate([body_parameters(*table[b.name]) for b in mech.bodies if not b.massless])


def fourier_trajectory(n_joints: int, rng: np.random.Generator):
    """q, qd, qdd (N x n) of a finite Fourier series around q = 0, and the times."""
    t = np.arange(int(DURATION * RATE)) / RATE
    w = 2 * np.pi * BASE_HZ * np.arange(1, HARMONICS + 1)
    a, b = rng.uniform(-0.5, 0.5, (2, n_joints, HARMONICS)) * 2 * np.pi * BASE_HZ
    q = np.zeros((len(t), n_joints))
    qd, qdd = np.zeros_like(q), np.zeros_like(q)
    for j in range(n_joints):
        for h in range(HARMONICS):
            s, c = np.sin(w[h] * t), np.cos(w[h] * t)
            q[:, j] += a[j, h] / w[h] * s - b[j, h] / w[h] * c + b[j, h] / w[h]
            qd[:, j] += a[j, h] * c + b[j, h] * s
            qdd[:, j] += -a[j, h] * w[h] * s + b[j, h] * w[h] * c
    return t, q, qd, qdd


def rnea_torques(model, phi: np.ndarray, q, qd, qdd) -> np.ndarray:
    """Pinocchio's RNEA with the inertias of phi, coordinates in `mechanism.actuated` order."""
    pm = model.pin_model.copy()
    pin_phi = model.parameter_map @ phi
    for j in range(1, pm.njoints):
        pm.inertias[j] = pin.Inertia.FromDynamicParameters(pin_phi[10 * (j - 1):10 * j])
    data = pm.createData()
    rows = [model.q_index(b) for b in model.mechanism.actuated]
    out = np.zeros_like(q)
    for k in range(len(q)):
        full = [np.zeros(pm.nv) for _ in range(3)]
        for x, given in zip(full, (q[k], qd[k], qdd[k])):
            x[rows] = given
        out[k] = pin.rnea(pm, data, *full)[rows]
    return out


def synthetic(robot: str):
    """(mechanism, phi, header, rows) of the synthetic data set of `robot`."""
    mech = dimsym.load(ROOT / "cases" / f"{robot}.yaml")
    if mech.closures or mech.options.friction or mech.options.armature:
        raise SystemExit(f"{robot}: the synthetic data cover open chains without joint parameters")
    rng = np.random.default_rng(SEED)
    phi = chosen_parameters(robot, mech)
    t, q, qd, qdd = fourier_trajectory(len(mech.actuated), rng)
    tau = rnea_torques(build_model(mech), phi, q, qd, qdd)
    tau += rng.standard_normal(tau.shape) * np.array(NOISE[robot])
    header = ["t"] + [f"{s}_{b}" for b in mech.actuated for s in ("q", "qd", "qdd", "tau")]
    columns = [t] + [x[:, j] for j in range(len(mech.actuated)) for x in (q, qd, qdd, tau)]
    return mech, phi, header, np.column_stack(columns)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("robots", nargs="*", help=f"default: {' '.join(sorted(CHOSEN))}")
    p.add_argument("--out", default=str(ROOT / "cases" / "data"))
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for robot in args.robots or sorted(CHOSEN):
        if robot not in CHOSEN:
            raise SystemExit(f"unknown robot {robot!r}; expected one of {', '.join(sorted(CHOSEN))}")
        _, _, header, values = synthetic(robot)
        path = out / f"{robot}_synthetic.csv"
        with path.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(header)
            writer.writerows([[f"{x:.12g}" for x in row] for row in values])
        print(f"wrote {path}: {len(values)} samples, {len(header)} columns")


if __name__ == "__main__":
    main()
