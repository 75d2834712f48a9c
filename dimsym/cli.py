"""The command line: argument parsing and exit codes over the Python API.

Exit status: 0 done, 1 a batch had failures or a check found the set incorrect,
2 bad input (the message names the file, the key and what was expected).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from .errors import InputError, MechanismError
from .mechanism import load, read_document
from .pipeline import ENGINES, analyze, numeric_stage

CASE_SUFFIXES = (".yaml", ".yml", ".json", ".toml")
MARKERS = ('"generator": "dimsym', "<!-- written by dimsym -->", "% written by dimsym")


def _count(text: str) -> int:
    """A whole number >= 0, for --samples, --seed, --redraws, --alpha-factors."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {value}")
    return value


def _analysis_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", choices=ENGINES, default="indexed", help="symbolic search engine (default: indexed)")
    p.add_argument("--redraws", type=_count, default=3, help="re-drawn geometries each weight is checked at (default 3)")
    p.add_argument("--samples", type=_count, default=None, help="random states stacked in W (default: rows >= 4x columns)")
    p.add_argument("--seed", type=_count, default=0, help="seed of every random draw (default 0)")
    p.add_argument("--alpha-factors", type=_count, default=4, help="sin/cos factors a monomial may have (default 4)")
    p.add_argument("--no-sums", action="store_true", help="do not fit non-monomial weights as sums")


def _options(args) -> dict:
    return {"engine": args.engine, "redraws": args.redraws, "samples": args.samples, "seed": args.seed,
            "alpha_factors": args.alpha_factors, "sums": not args.no_sums}


def write_output(path: Path, text: str, protected: tuple[Path, ...] = ()) -> None:
    """Write a report; an existing file is replaced only if dimsym wrote it."""
    if any(path.resolve() == p.resolve() for p in protected):
        raise InputError(str(path), None, "refusing to write a report over an input file")
    if path.exists():
        head = path.read_text(errors="replace")[:400]
        if not any(m in head for m in MARKERS):
            raise InputError(str(path), None, "exists and was not written by dimsym; not overwriting it "
                                              "(remove it or choose another name)")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def cmd_run(args) -> int:
    from .report import to_text
    case = Path(args.case)
    targets = [Path(t).resolve() for t in (args.json, args.markdown, args.latex) if t]
    if len(set(targets)) < len(targets):
        raise InputError(None, "--json/--markdown/--latex", "expected a different file for each report")
    result = analyze(load(case), **_options(args))
    outputs = [(args.json, lambda: json.dumps(result.to_json(), indent=1) + "\n"),
               (args.markdown, result.to_markdown), (args.latex, result.to_latex)]
    for target, render in outputs:  # before printing: a closed pipe must not lose them
        if target:
            write_output(Path(target), render(), protected=(case,))
    print(to_text(result))
    return 0


def _cases(folder: Path) -> list[Path]:
    return sorted(p for p in folder.iterdir()
                  if p.suffix.lower() in CASE_SUFFIXES and not p.name.endswith(".result.json"))


def _output_stems(cases: list[Path]) -> dict[Path, str]:
    """One output name per case: the stem, or the whole file name where stems collide."""
    stems = [c.stem for c in cases]
    return {c: c.stem if stems.count(c.stem) == 1 else c.name.replace(".", "_") for c in cases}


def cmd_batch(args) -> int:
    from .report import summary_line
    folder, out = Path(args.folder), Path(args.out)
    if not folder.is_dir():
        raise InputError(str(folder), None, "expected a folder of mechanism files")
    cases = _cases(folder)
    if not cases:
        raise InputError(str(folder), None, f"no mechanism files ({', '.join(CASE_SUFFIXES)}) in the folder")
    failed = []
    for case, stem in _output_stems(cases).items():
        start = time.perf_counter()
        try:
            result = analyze(load(case), **_options(args))
            write_output(out / f"{stem}.result.json", json.dumps(result.to_json(), indent=1) + "\n", (case,))
            write_output(out / f"{stem}.md", result.to_markdown(), (case,))
            print(f"ok     {case.name}: {summary_line(result)}", flush=True)
        except (InputError, MechanismError) as exc:
            failed.append(case.name)
            print(f"FAILED {case.name}: {exc} ({time.perf_counter() - start:.2f} s)", flush=True)
        except Exception as exc:  # a bug must not stop the batch; it is reported as one
            failed.append(case.name)
            print(f"FAILED {case.name}: internal error {type(exc).__name__}: {exc} (please report it)", flush=True)
    print(f"{len(cases) - len(failed)} of {len(cases)} cases done" + (f"; failed: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0


def cmd_rank(args) -> int:
    mech = load(args.case)
    nb, _ = numeric_stage(mech, args.samples, args.seed)
    print(f"{mech.name}: n_standard={len(nb.names)} n_base={nb.rank}")
    print("no effect: " + (", ".join(nb.names[k] for k in nb.no_effect) or "none"))
    return 0


def cmd_check(args) -> int:
    from .verify import check_result
    mech = load(args.case)
    data, _ = read_document(args.result)
    if not isinstance(data, dict):
        raise InputError(args.result, None, "expected a result file (a mapping with base_parameters)")
    report = check_result(mech, data, args.result, redraws=args.redraws, seed=args.seed, samples=args.samples)
    print("\n".join(report.lines()))
    return 0 if report.ok else 1


def cmd_codegen(args) -> int:
    from .codegen import generate
    case, folder = Path(args.case), Path(args.out)
    result = analyze(load(case), **_options(args))
    files = generate(result, args.lang, args.constants)
    existing = [name for name in files if (folder / name).exists()]
    if existing and not args.force:
        raise InputError(str(folder / existing[0]), None, "exists; not overwriting generated code (use --force)")
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (folder / name).write_text(text)
    print(f"{result.mechanism.name}: wrote {', '.join(str(folder / n) for n in files)}")
    return 0


def cmd_identify(args) -> int:
    from . import identify as ident
    case, data = Path(args.case), Path(args.data)
    targets = [Path(t).resolve() for t in (args.json, args.markdown, args.plot) if t]
    if len(set(targets)) < len(targets):
        raise InputError(None, "--json/--markdown/--plot", "expected a different file for each output")
    result = analyze(load(case), **_options(args))
    estimate = ident.identify(result, data, weighted=args.weighted)
    name = result.mechanism.name
    if args.json:
        write_output(Path(args.json), json.dumps(ident.to_dict(estimate, name), indent=1) + "\n", (case, data))
    if args.markdown:
        write_output(Path(args.markdown), ident.to_markdown(estimate, name), (case, data))
    if args.plot:
        if Path(args.plot).resolve() in (case.resolve(), data.resolve()):
            raise InputError(args.plot, None, "refusing to write a plot over an input file")
        ident.plot(estimate, args.plot)
    print(ident.to_text(estimate, name))
    return 0


def parser() -> argparse.ArgumentParser:
    from . import __version__
    top = argparse.ArgumentParser(prog="dimsym", description="Symbolic base inertial parameters of mechanisms.")
    top.add_argument("--version", action="version", version=f"dimsym {__version__}")
    sub = top.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="base parameters of one mechanism file")
    run.add_argument("case")
    run.add_argument("--json", help="write the result file (the contract's JSON) here")
    run.add_argument("--markdown", help="write a Markdown table here")
    run.add_argument("--latex", help="write a LaTeX align* block here")
    _analysis_options(run)
    batch = sub.add_parser("batch", help="every mechanism file of a folder")
    batch.add_argument("folder")
    batch.add_argument("--out", required=True, help="folder for one .result.json and one .md per case")
    _analysis_options(batch)
    gen = sub.add_parser("codegen", help="code mapping standard to base parameters (and back)")
    gen.add_argument("case")
    gen.add_argument("--lang", choices=("python", "c", "matlab", "julia"), required=True)
    gen.add_argument("-o", "--out", required=True, help="folder for the generated files")
    gen.add_argument("--constants", choices=("args", "baked"), default="args",
                     help="named lengths/angles as an argument vector c (default) or baked in as numbers")
    gen.add_argument("--force", action="store_true", help="overwrite existing generated files")
    _analysis_options(gen)
    idf = sub.add_parser("identify", help="least-squares base parameters from measured torques (CSV)")
    idf.add_argument("case")
    idf.add_argument("data", help="CSV: t, q_<body>, qd_<body>, qdd_<body>, tau_<body> per actuated body")
    idf.add_argument("--json", help="write the estimate (base_parameters with value, std, relative_std_percent)")
    idf.add_argument("--markdown", help="write a Markdown table here")
    idf.add_argument("--weighted", action="store_true", help="weighted least squares (per-joint noise, Gautier)")
    idf.add_argument("--plot", help="PNG of measured vs predicted torques (needs matplotlib: extra 'plot')")
    _analysis_options(idf)
    rank = sub.add_parser("rank", help="n_standard, n_base and the parameters with no effect")
    rank.add_argument("case")
    rank.add_argument("--samples", type=_count, default=None)
    rank.add_argument("--seed", type=_count, default=0)
    check = sub.add_parser("check", help="check a result file's expressions at re-drawn geometries")
    check.add_argument("case")
    check.add_argument("result")
    check.add_argument("--redraws", type=_count, default=3)
    check.add_argument("--seed", type=_count, default=0)
    check.add_argument("--samples", type=_count, default=None)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    commands = {"run": cmd_run, "batch": cmd_batch, "rank": cmd_rank, "check": cmd_check,
                "codegen": cmd_codegen, "identify": cmd_identify}
    try:
        return commands[args.command](args)
    except InputError as exc:  # names its file itself
        print(f"dimsym: {exc}", file=sys.stderr)
        return 2
    except MechanismError as exc:
        print(f"dimsym: {getattr(args, 'case', '')}: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0


if __name__ == "__main__":
    sys.exit(main())
