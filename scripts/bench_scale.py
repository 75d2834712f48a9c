"""How dimsym scales: generated serial chains and trees of 6 to 96 joints (MDH rows and origin
rows) and a Talos-like humanoid as origin rows with grippers; seconds per stage, one run each.

    python scripts/bench_scale.py [--sizes 6 12 24 48 96] [--limit SECONDS] [--save]

Every mechanism is written as a file (a temporary folder) and analysed as a user would
(`dimsym.analyze(path)`), each in a fresh process on one BLAS thread; `load` is the loader's
time, `numeric` and `symbolic` the stages' and `total` their sum (result.timings; imports
excluded); `peak MiB` the process's peak resident memory and `work MiB` that peak less the one
after the imports. A family stops at the first size whose total passed --limit (default 300
s), so that the run ends; the growth exponents are the least-squares slopes of log(total) and
of log(peak MiB) and log(work MiB) against log(joints) over the sizes that ran. Lengths are named (every row its
own), values drawn once from a fixed seed: the counts do not depend on them.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

import benchlib
from benchlib import ROOT

OUT = Path(__file__).with_name("bench_scale.txt")
SIZES = (6, 12, 24, 48, 96)
TWISTS = ("pi/2", "-pi/2", "pi/2", "0")


class Writer:
    """Rows of one mechanism file, each length named and given a value from a seeded draw."""

    def __init__(self, name: str, convention: str, seed: int = 0):
        self.name, self.convention = name, convention
        self.rng = np.random.default_rng(seed)
        self.lengths: dict[str, float] = {}
        self.rows: list[str] = []

    def length(self, name: str) -> str:
        self.lengths[name] = round(float(self.rng.uniform(0.05, 0.4)), 4)
        return name

    def mdh(self, body: str, parent: str, alpha: str, a: str, d: str, gamma: str = "0") -> None:
        extra = f", gamma: {gamma}" if gamma != "0" else ""
        self.rows.append(f'  - {{name: "{body}", parent: "{parent}", joint: revolute, alpha: {alpha}, '
                         f"a: {a}, theta: q, d: {d}{extra}}}")

    def origin(self, body: str, parent: str, xyz: tuple[str, str, str], rpy: tuple[str, str, str]) -> None:
        self.rows.append(f'  - {{name: "{body}", parent: "{parent}", joint: revolute, '
                         f"origin: {{xyz: [{', '.join(xyz)}], rpy: [{', '.join(rpy)}]}}}}")

    def text(self) -> str:
        lines = [f"name: {self.name}", f"convention: {self.convention}", "gravity: [0, 0, -9.81]", "lengths:"]
        lines += [f"  {k}: {v}" for k, v in self.lengths.items()]
        return "\n".join(lines + ["bodies:"] + [r.replace('"base"', "base") for r in self.rows]) + "\n"


def parents(n: int, tree: bool) -> list[str]:
    """The parent of each joint 1..n: the previous one (chain), or a binary tree (j -> j // 2)."""
    return ["base" if j == 1 else str(j // 2 if tree else j - 1) for j in range(1, n + 1)]


def mdh_mechanism(n: int, tree: bool) -> str:
    w = Writer(f"{'tree' if tree else 'chain'} of {n} joints, MDH rows", "mdh")
    for j, parent in enumerate(parents(n, tree), start=1):
        second_child = tree and j > 1 and j % 2 == 1
        w.mdh(str(j), parent, TWISTS[j % 4], w.length(f"A{j}") if j > 1 else "0", w.length(f"D{j}"),
              gamma="pi/2" if second_child else "0")
    return w.text()


def origin_mechanism(n: int, tree: bool) -> str:
    w = Writer(f"{'tree' if tree else 'chain'} of {n} joints, origin rows", "mdh")
    for j, parent in enumerate(parents(n, tree), start=1):
        side = "-" if tree and j % 2 == 1 else ""
        w.origin(str(j), parent, (w.length(f"X{j}"), "0", side + w.length(f"Z{j}")),
                 (TWISTS[j % 4], "0", "pi/2" if side else "0"))
    return w.text()


def humanoid() -> str:
    """A Talos-like humanoid as origin rows: 2-dof torso, 2-dof head, two 7-dof arms each with a
    2-finger gripper, two 6-dof legs; 34 joints, each link with its own named lengths."""
    w = Writer("Talos-like humanoid, origin rows, grippers", "mdh")

    def chain(prefix: str, parent: str, n: int, first_xyz: tuple[str, str, str], side: str = "") -> str:
        last = parent
        for k in range(1, n + 1):
            body = f"{prefix}{k}"
            xyz = first_xyz if k == 1 else (w.length(f"X{body}"), "0", side + w.length(f"Z{body}"))
            w.origin(body, last, xyz, (TWISTS[k % 4], "0", "0"))
            last = body
        return last

    torso = chain("torso", "base", 2, ("0", "0", w.length("Ztorso")))
    chain("head", torso, 2, ("0", "0", w.length("Zneck")))
    for side, sign in (("l", ""), ("r", "-")):
        wrist = chain(f"{side}arm", torso, 7, ("0", sign + w.length(f"Y{side}shoulder"), w.length(f"Z{side}shoulder")),
                      sign)
        for finger, fsign in (("a", ""), ("b", "-")):
            w.origin(f"{side}finger{finger}", wrist, (w.length(f"X{side}finger{finger}"),
                                                      fsign + w.length(f"Y{side}finger{finger}"), "0"),
                     ("0", "pi/2", "0"))
        chain(f"{side}leg", "base", 6, ("0", sign + w.length(f"Y{side}hip"), "-" + w.length(f"Z{side}hip")), sign)
    return w.text()


CHILD = benchlib.PEAK_MIB + """
import json, sys, time
import dimsym
import dimsym.pipeline  # what analyze imports: sympy, numpy, pinocchio, the stages

imports = peak_mib()
start = time.perf_counter()
mech = dimsym.load(sys.argv[1])
load = time.perf_counter() - start
result = dimsym.analyze(mech)
t, counts = result.timings, result.status_counts()
print(json.dumps({"joints": sum(b.joint != "fixed" for b in mech.bodies), "n_standard": result.n_standard,
                  "n_base": result.n_base, "load": load, "numeric": t["numeric"], "symbolic": t["symbolic"],
                  "total": load + t["numeric"] + t["symbolic"], "numeric_weights": counts["numeric"],
                  "verified": counts["verified"], "imports_mib": imports, "peak_mib": peak_mib()}))
"""


def run(path: Path) -> dict:
    """One mechanism analysed in a fresh process of the dimsym of this checkout, one BLAS thread;
    its timings (imports excluded) and its peak memory, after the imports and at the end."""
    r = benchlib.run_child(CHILD, [path], env=benchlib.child_env(1, pythonpath=ROOT))
    if "error" in r:
        sys.exit(f"{path.name}: {r['error']}")
    r["work_mib"] = r["peak_mib"] - r["imports_mib"]
    return r


def slope(rows: list[dict], key: str = "total") -> float | None:
    """The least-squares slope of log(key) against log(joints): the growth exponent."""
    if len(rows) < 2:
        return None
    x, y = np.log([r["joints"] for r in rows]), np.log([max(r[key], 1e-9) for r in rows])
    return float(np.polyfit(x, y, 1)[0])


def row(label: str, r: dict) -> str:
    return (f"{label:<34} {r['joints']:>6} {r['n_standard']:>6} {r['n_base']:>6} {r['load']:>7.2f} "
            f"{r['numeric']:>8.2f} {r['symbolic']:>9.2f} {r['total']:>8.2f} {r['verified']:>8} "
            f"{r['numeric_weights']:>9} {r['peak_mib']:>8.0f} {r['work_mib']:>8.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--limit", type=float, default=300.0, help="stop a family after a size above this (s)")
    ap.add_argument("--save", action="store_true", help=f"also write the table to {OUT.name}")
    args = ap.parse_args()
    table = benchlib.Table("bench_scale: seconds of one run each, a fresh process each (imports excluded), one "
                           "BLAS thread; peak MiB = the process's peak resident memory, work MiB = that peak less "
                           "the one after the imports", child_blas=1)
    emit = table.emit
    header = (f"{'mechanism':<34} {'joints':>6} {'n_std':>6} {'n_base':>6} {'load':>7} {'numeric':>8} "
              f"{'symbolic':>9} {'total':>8} {'verified':>8} {'numeric w':>9} {'peak MiB':>8} {'work MiB':>8}")
    families = [(f"{'tree' if tree else 'chain'}, {rows} rows", build, tree)
                for rows, build in (("MDH", mdh_mechanism), ("origin", origin_mechanism)) for tree in (False, True)]
    with tempfile.TemporaryDirectory() as tmp:
        emit(header)
        for label, build, tree in families:
            done = []
            for n in args.sizes:
                path = Path(tmp, f"{label.replace(', ', '_').replace(' ', '_')}_{n}.yaml")
                path.write_text(build(n, tree))
                r = run(path)
                done.append(r)
                emit(row(label + f" {n}", r))
                if r["total"] > args.limit:
                    emit(f"{label}: stopped after {n} joints ({r['total']:.0f} s > --limit {args.limit:g} s)")
                    break
            exponents = [slope(done, key) for key in ("total", "peak_mib", "work_mib")]
            emit(f"{label}: growth exponents (log-log slopes over joints) of the time, the peak memory and the work "
                 "memory: " + ", ".join("n/a" if e is None else f"{e:.2f}" for e in exponents))
        path = Path(tmp, "talos_like.yaml")
        path.write_text(humanoid())
        emit(row("Talos-like humanoid + grippers", run(path)))
    table.save(OUT if args.save else None)


if __name__ == "__main__":
    main()
