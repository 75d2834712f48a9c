"""What dimsym finds, case by case, to show that a change (a speed-up) changes no result: every
shipped case of cases/ (and with --robots the robots of bench_robots.py, the whole installed
example-robot-data collection among them) analysed in a fresh process, its result file
(`Result.to_dict()`) kept without its timings.

    python scripts/snapshot_results.py --save before.json [--robots] [--cases puma560 ...]
    python scripts/snapshot_results.py --compare before.json [--robots] [--cases ...]

--compare runs the same cases again and lists every difference: expressions, terms and their
status, counts, unresolved and no-effect parameters, warnings ("results"); apart from them
weights' values that differ by more than 1e-12 relatively ("values"), and the candidates a
term's search rejected on its way ("rejects": which searches run before a weight is found
changes them, not the weight). It exits 1 on a difference of results. A case that fails is
kept as its error (and compared as such).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import bench_robots

import benchlib
from benchlib import ROOT

CHILD = """
import json, sys
import dimsym
from dimsym.errors import InputError
try:
    out = dimsym.analyze(dimsym.load(sys.argv[1])).to_dict()
    out.pop("timings", None)
except InputError as exc:
    out = {"error": str(exc)}
print(json.dumps({"result": out}))
"""
RELATIVE = 1e-12


def targets(names: list[str] | None, robots: bool) -> dict[str, Path]:
    """Name -> file: the cases (all, or those named), and with `robots` bench_robots' robots."""
    cases = {p.stem: p for p in sorted((ROOT / "cases").glob("*.yaml"))}
    chosen = {n: p for n, p in cases.items() if not names or n in names}
    if robots:
        files = bench_robots.VENDORED + bench_robots.installed_defaults() + bench_robots.collection()
        chosen.update({f"robot:{bench_robots.robot_name(p)}": p for p in dict.fromkeys(files)})
    return chosen


def snapshot(files: dict[str, Path], timeout: float) -> dict[str, dict]:
    results = {}
    for name, path in files.items():
        report = benchlib.run_child(CHILD, [path], env=benchlib.child_env(1, pythonpath=ROOT), timeout=timeout)
        results[name] = report.get("result", {"error": report.get("error", f"over {timeout:.0f} s")})
        print(f"{name}: {'error' if 'error' in results[name] else results[name]['n_base']} "
              f"({report['process']:.1f} s)", flush=True)
    return results


def without(doc, keys: tuple[str, ...] = ("value", "rejected")):
    """The result without the weights' values (compared apart, to a tolerance) and their
    searches' rejects (compared apart)."""
    if isinstance(doc, dict):
        return {k: without(v, keys) for k, v in doc.items() if k not in keys}
    if isinstance(doc, list):
        return [without(v, keys) for v in doc]
    return doc


def values(doc, where: str = "") -> dict[str, float]:
    """Every weight's value, by its place in the result."""
    if isinstance(doc, dict):
        out = {f"{where}/value": doc["value"]} if isinstance(doc.get("value"), float) else {}
        for k, v in doc.items():
            out.update(values(v, f"{where}/{k}"))
        return out
    if isinstance(doc, list):
        return {k: v for i, item in enumerate(doc) for k, v in values(item, f"{where}[{i}]").items()}
    return {}


def differences(before: dict, after: dict) -> tuple[list[str], list[str], list[str]]:
    """(results, values, rejects): the cases whose results differ, the values beyond RELATIVE,
    and the cases whose rejects differ (how many terms, and the counts of their lines)."""
    results, moved, rejects = [], [], []
    for name in sorted(set(before) | set(after)):
        a, b = before.get(name), after.get(name)
        if a is None or b is None:
            results.append(f"{name}: only {'after' if a is None else 'before'}")
            continue
        if without(a) != without(b):
            results.append(f"{name}: {first_difference(without(a), without(b))}")
        va, vb = values(a), values(b)
        moved += [f"{name}{k}: {va[k]!r} -> {vb.get(k)!r}" for k in va
                  if k in vb and abs(va[k] - vb[k]) > RELATIVE * max(abs(va[k]), abs(vb[k]), 1e-300)]
        ra, rb = rejected(a), rejected(b)
        changed = [k for k in ra if ra[k] != rb.get(k)]
        if changed:
            first, was, now = changed[0], ra[changed[0]], rb.get(changed[0], [])
            rejects.append(f"{name}: {len(changed)} terms, e.g. {first}: {len(was)} lines -> {len(now)}, "
                           f"the last {was[-1:]} -> {now[-1:]}")
    return results, moved, rejects


def rejected(doc) -> dict[str, list[str]]:
    """The rejects of every term that lists some, by base parameter and term."""
    return {f"{p['name']}/{t['parameter']}": t["rejected"] for p in doc.get("base_parameters", [])
            for t in p.get("terms", []) if t.get("rejected")}


def first_difference(a, b, where: str = "") -> str:
    """The first place where two results differ, with both sides."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if a.get(k) != b.get(k):
                return first_difference(a.get(k), b.get(k), f"{where}/{k}")
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            if x != y:
                return first_difference(x, y, f"{where}[{i}]")
    return f"{where}: {json.dumps(a)[:300]} -> {json.dumps(b)[:300]}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", help="write the snapshot to this file")
    group.add_argument("--compare", help="compare this run with a saved snapshot")
    parser.add_argument("--cases", nargs="*", help="case names in cases/ (default: all)")
    parser.add_argument("--robots", action="store_true", help="bench_robots' robots too (example-robot-data)")
    parser.add_argument("--timeout", type=float, default=300, help="seconds per case")
    args = parser.parse_args()
    results = snapshot(targets(args.cases, args.robots), args.timeout)
    if args.save:
        Path(args.save).write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
        return
    before = json.loads(Path(args.compare).read_text())
    before = {k: v for k, v in before.items() if k in results}
    changed, moved, rejects = differences(before, results)
    print(f"{len(results)} cases compared: {len(changed)} with other results, {len(moved)} values beyond "
          f"{RELATIVE:g} relative, {len(rejects)} with other rejects")
    for line in changed + moved[:50] + rejects:
        print("  " + line)
    sys.exit(1 if changed else 0)


if __name__ == "__main__":
    main()
