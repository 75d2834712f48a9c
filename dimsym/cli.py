"""The command line: argument parsing and exit codes over the Python API.

Exit status: 0 done, 1 a batch had failures, a check found the set incorrect or
`equiv` found two sets not equivalent,
2 bad input (the message names the file, the key and what was expected).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from .choices import ENGINES, METHODS, OBSERVATIONS, PARTS
from .errors import InputError, MechanismError
from .io.files import atomic_write, check_folder, check_output, write_output

# Only the standard library and the light modules are imported here: `--help`, `--version`
# and a file that does not parse are answered before sympy, pinocchio and numba are
# imported (each import is in the function that needs it).
CASE_SUFFIXES = (".yaml", ".yml", ".json", ".toml")

# the flags of `dimsym excite` with a value (excite.ExciteOptions checks them)
EXCITE_OPTIONS = (("--harmonics", int, 5, "harmonics of the Fourier series (default 5)"),
                  ("--base-frequency", float, 0.1, "Hz (default 0.1)"),
                  ("--duration", float, None, "s (default: one period, 1 / base frequency)"),
                  ("--sample-rate", float, 100.0, "rows of the CSV a second (default 100)"),
                  ("--iterations", int, 100, "of the optimiser at most (default 100)"),
                  ("--grid", int, 100, "times whose W_b rows the criterion stacks (default 100)"),
                  ("--seed", int, 0, "of the random start (default 0)"),
                  ("--position-limit", float, None, "q0 +- this, for joints whose file gives none (default: pi "
                                                    "rad, 0.5 m)"),
                  ("--velocity-limit", float, None, "for joints whose file gives none (default: 2 rad/s, 0.5 m/s)"),
                  ("--acceleration-limit", float, None, "for joints whose file gives none (default: 5 rad/s^2, "
                                                        "2 m/s^2)"))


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
    p.add_argument(
        "--redraws", type=_count, default=3, help="re-drawn geometries each weight is checked at (default 3)"
    )
    p.add_argument(
        "--samples", type=_count, default=None, help="random states stacked in W (default: rows >= 4x columns)"
    )
    p.add_argument("--seed", type=_count, default=0, help="seed of every random draw (default 0)")
    p.add_argument("--alpha-factors", type=_count, default=4, help="sin/cos factors a monomial may have (default 4)")
    p.add_argument("--no-sums", action="store_true", help="do not fit non-monomial weights as sums")
    p.add_argument("--no-merge-equal", action="store_true",
                   help="refuse a file whose nominal geometry is special because equal named constants are one "
                        "quantity (default: tie them, and say so)")
    p.add_argument("--method", choices=METHODS, default="iriarte",
                   help="iriarte (default: numeric base and dimensional search) or mlc1994 (Theorem 5's closed "
                        "form for serial chains)")


def _import_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("URDF and MJCF files")
    g.add_argument("--merge-equal", action="store_true", help="one symbol for equal lengths (and equal angles)")
    g.add_argument("--keep-fixed", action="store_true",
                   help="links below fixed joints keep their own parameters (default: lumped into the parent)")
    g.add_argument("--floating-base", action="store_true", help="the root link moves on a free-flyer joint")
    g.add_argument("--name-angles", action="store_true",
                   help="rotations of the file that are no multiple of pi/12 become named angles A_<joint>_<roll|"
                        "pitch|yaw>, re-drawn and written in the weights (default: numbers of the file)")
    g.add_argument("--friction", type=_friction_kinds, default=(), metavar="KINDS",
                   help="friction parameters of each actuated joint: a comma list of viscous (FV), coulomb (FC) "
                        "and offset (FO), as a mechanism file's options.friction")
    g.add_argument("--armature", action="store_true",
                   help="a rotor inertia parameter IA of each actuated joint, as a mechanism file's options.armature")


def _friction_kinds(text: str) -> tuple[str, ...]:
    from .io.mechanism import FRICTION_KINDS
    kinds = tuple(k.strip() for k in text.split(","))
    if not kinds or any(k not in FRICTION_KINDS for k in kinds) or len(set(kinds)) < len(kinds):
        raise argparse.ArgumentTypeError(f"expected a comma list of {', '.join(FRICTION_KINDS)}, got {text!r}")
    return kinds


def _robot_options(args) -> dict:
    return {"merge_equal": args.merge_equal, "keep_fixed": args.keep_fixed, "floating_base": args.floating_base,
            "name_angles": args.name_angles, "friction": args.friction, "armature": args.armature}


def _observation_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--observation", choices=OBSERVATIONS, default=None,
                   help="dynamic: inverse dynamics at random states (default); hg: inertia matrix and gravity load "
                        "at random configurations (same base set)")
    p.add_argument("--part", choices=PARTS, default="full",
                   help="full (default), inertia (H alone) or gravity (tau_g alone: what static poses reveal); "
                        "a part uses the hg observation")


class TerminalProgress:
    """The stage of a long run and how far it is, redrawn in place on a terminal's stderr from
    `delay` seconds on (a short run shows nothing). Called by the pipeline as
    progress(stage, done, total, detail); `close()` wipes the line."""

    def __init__(self, label: str, stream=None, delay: float = 2.0, tick: float = 0.25):
        self.label, self.stream, self.delay = label, stream or sys.stderr, delay
        self.start, self.state, self.shown = time.perf_counter(), "starting", False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(tick,), daemon=True)
        self._thread.start()

    def __call__(self, stage: str, done: int, total: int, detail: str = "") -> None:
        self.state = f"{stage} {done}/{total}" + (f", {detail}" if detail else "")

    def _run(self, tick: float) -> None:
        while not self._stop.wait(tick):
            elapsed = time.perf_counter() - self.start
            if elapsed >= self.delay:
                self.stream.write(f"\r\033[K{self.label}: {self.state} ({elapsed:.0f} s)")
                self.stream.flush()
                self.shown = True

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        if self.shown:
            self.stream.write("\r\033[K")
            self.stream.flush()


@contextmanager
def _progress(args, label: str):
    """A TerminalProgress while the block runs, or None: not on a terminal, or --quiet."""
    if args.quiet or not sys.stderr.isatty():
        yield None
        return
    shown = TerminalProgress(label, sys.stderr)
    try:
        yield shown
    finally:
        shown.close()


def _note(args, result) -> None:
    """A nominal configuration dimsym chose, on stderr (the table's warnings have it too)."""
    if result.nominal_configuration is not None and not args.quiet:
        values = ", ".join(f"{b}: {v:.10g}" for b, v in result.nominal_configuration.items())
        print(f"dimsym: note: {args.case}: the loops do not close at the rows' q0; nominal configuration "
              f"taken: {values}", file=sys.stderr)


def _options(args, **more):
    """The analysis options of the command line (observation and part where the command has
    them); one that AnalysisOptions refuses is an input error."""
    from .types import AnalysisOptions, OptionError
    if hasattr(args, "part"):
        more.update(observation=args.observation, part=args.part)
    try:
        return AnalysisOptions(engine=args.engine, redraws=args.redraws, samples=args.samples, seed=args.seed,
                               alpha_factors=args.alpha_factors, sums=not args.no_sums, method=args.method,
                               tie_equal=not args.no_merge_equal, **more)
    except OptionError as exc:
        raise InputError(None, "--" + exc.option.replace("_", "-"), str(exc)) from None


def _observation(args) -> str:
    """The observation of rank and check (a part with --observation dynamic: exit 2)."""
    from .choices import resolve_observation
    try:
        return resolve_observation(args.observation, args.part)
    except ValueError as exc:
        raise InputError(None, "--observation", str(exc)) from None


def load_case(path: str | Path, args=None):
    """The mechanism of a file. A mechanism file is read (and refused if it does not parse)
    before sympy is imported; other kinds (URDF, MJCF) go through io.parse.load, with the
    command's import options."""
    if Path(path).suffix.lower() in CASE_SUFFIXES:
        if getattr(args, "friction", ()) or getattr(args, "armature", False):
            raise InputError(str(path), "--friction/--armature", "a mechanism file gives its joint parameters "
                                                                  "itself: options.friction, options.armature")
        from .io.reading import read_document
        data, lines = read_document(path)
        from .io.parse import parse_mechanism
        return parse_mechanism(data, str(path), lines)
    from .io.parse import load
    return load(path, **(_robot_options(args) if hasattr(args, "merge_equal") else {}))


def cmd_run(args) -> int:
    case = Path(args.case)
    targets = [Path(t).resolve() for t in (args.json, args.markdown, args.latex) if t]
    if len(set(targets)) < len(targets):
        raise InputError(None, "--json/--markdown/--latex", "expected a different file for each report")
    if args.plot_spectrum and not args.identifiability:
        raise InputError(None, "--plot-spectrum", "expected --identifiability with it")
    if args.plot_spectrum and Path(args.plot_spectrum).resolve() in targets:
        raise InputError(None, "--plot-spectrum", "expected a file of its own")
    if args.nominal and not args.identifiability:
        raise InputError(None, "--nominal", "expected --identifiability with it")
    mech = load_case(case, args)
    for target in (args.json, args.markdown, args.latex, args.plot_spectrum):
        if target:
            check_output(Path(target), protected=(case,))
    nominal = _nominal_values(args.nominal, mech.parameter_names) if args.nominal else None
    from .pipeline import analyze
    with _progress(args, case.name) as progress:
        result = analyze(mech, _options(args, identifiability=args.identifiability, nominal=nominal),
                         progress=progress)
    _note(args, result)
    if args.plot_spectrum:
        from .io.files import save_figure
        from .report.plot import plot_spectrum
        plot_spectrum(result, Path(args.plot_spectrum), save_figure)
    if args.file_numbers == "trig":
        from .symbolic.file_angles import with_file_angles
        result = with_file_angles(result)
    printed = result
    if args.factor:
        from .report.latex import factored_result
        printed = factored_result(result)
    outputs = [(args.json, result.to_json), (args.markdown, printed.to_markdown), (args.latex, printed.to_latex)]
    for target, render in outputs:  # before printing: a closed pipe must not lose them
        if target:
            write_output(Path(target), render(), protected=(case,))
    print(printed)
    return 0


def _nominal_values(path: str, names: list[str]) -> dict[str, float]:
    """A mapping of standard parameter names to numbers (YAML/JSON/TOML), for relative std."""
    from .io.reading import read_document
    data, _ = read_document(path)
    if not isinstance(data, dict):
        raise InputError(path, None, "expected a mapping of standard parameter names to values (M2: 4.8)")
    out = {}
    for key, value in data.items():
        if key not in names:
            raise InputError(path, str(key)[:40], "expected a standard parameter name of the mechanism (XX1, M2, ...)")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(value) < 1e12:
            raise InputError(path, key, f"expected a finite number, got {str(value)[:40]!r}")
        out[key] = float(value)
    return out


def cmd_batch(args) -> int:
    from .batch import BatchRun, run_batch
    if args.jobs is not None and args.jobs < 1:
        raise InputError(None, "--jobs", f"expected a number of processes >= 1, got {args.jobs}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(str(out), "--out", "is a file; expected a folder for the reports")
    check_folder(out, str(out))  # before any case is analysed
    how = BatchRun(args.jobs, args.scheduler, args.resume, args.jsonl)
    return run_batch(Path(args.folder), Path(args.out), _options(args), how)


def cmd_import(args) -> int:
    from .io.convert import document_text
    from .io.parse import ROBOT_SUFFIXES, parse_mechanism, robot_document
    source, target = Path(args.robot), Path(args.output)
    if source.suffix.lower() not in ROBOT_SUFFIXES:
        raise InputError(str(source), None, "expected a URDF (.urdf) or MJCF (.xml) file")
    if target.suffix.lower() not in (".yaml", ".yml"):
        raise InputError(str(target), None, "expected a .yaml or .yml file to write")
    if target.resolve() == source.resolve():
        raise InputError(str(target), None, "is the input file")
    if target.is_dir():
        raise InputError(str(target), None, "is a folder; expected a .yaml file name to write")
    if target.exists() and not args.force:
        raise InputError(str(target), None, "exists; not overwriting it (give --force to replace it)")
    check_folder(target.parent, str(target))
    doc = robot_document(source, **_robot_options(args))
    notes = doc.pop("notes", [])  # written as comments of the file, and said
    mech = parse_mechanism(doc, str(source))  # refuse before writing anything the loader would refuse
    doc["notes"] = notes
    try:
        atomic_write(target, document_text(doc, source.name))
    except OSError as exc:
        raise InputError(str(target), None, f"cannot be written ({exc.strerror or exc})") from None
    print(f"{target}: {len(mech.bodies)} bodies, {len(mech.moving_joints)} moving joints, "
          f"{len(mech.lengths)} named lengths, {len(mech.angles)} named angles")
    for note in notes:
        print(f"warning: {note}", file=sys.stderr)
    return 0


def cmd_rank(args) -> int:
    mech = load_case(args.case, args)
    observation = _observation(args)
    from .pipeline import numeric_stage
    nb, _ = numeric_stage(mech, args.samples, args.seed, observation, args.part)
    part = "" if args.part == "full" else f" [{args.part}]"
    print(f"{mech.name}{part}: n_standard={len(nb.names)} n_base={nb.rank}")
    print("no effect: " + (", ".join(nb.names[k] for k in nb.no_effect) or "none"))
    return 0


def cmd_check(args) -> int:
    if args.physics and Path(args.case).suffix.lower() not in (".urdf", ".xml"):
        raise InputError(args.case, "--physics", "expected a URDF (.urdf) or MJCF (.xml) robot file: a mechanism "
                                                 "file has no engine of its own")
    if args.physics and args.part != "full":
        raise InputError(None, "--physics", "expected --part full: the engine's torques are those of the full model")
    from .io.reading import read_document
    data, _ = read_document(args.result, result=True)
    if not isinstance(data, dict):
        raise InputError(args.result, None, "expected a result file (a mapping with base_parameters)")
    mech = load_case(args.case, args)
    from .checks.verify import check_result
    from .types import ObservationSpec
    spec = ObservationSpec(args.samples, args.seed, _observation(args), args.part)
    report = check_result(mech, data, args.result, redraws=args.redraws, spec=spec)
    print("\n".join(report.lines()))
    if not args.physics:
        return 0 if report.ok else 1
    from .checks.physics import check_physics
    physical = check_physics(args.case, mech, data, args.result, seed=args.seed)
    print("\n".join(physical.lines()))
    return 0 if report.ok and physical.ok else 1


def _analyze(case: Path, args):
    """The analysis of a case with the command line's options (and import options, where the command has them)."""
    mech = load_case(case, args)
    from .pipeline import analyze
    return analyze(mech, _options(args))


def cmd_codegen(args) -> int:
    from .codegen import generate
    case, folder = Path(args.case), Path(args.out)
    if folder.exists() and not folder.is_dir():
        raise InputError(str(folder), "--out", "is a file; expected a folder for the generated code")
    check_folder(folder, str(folder))
    result = _analyze(case, args)
    files = generate(result, args.lang, args.constants)
    existing = [name for name in files if (folder / name).exists()]
    if existing and not args.force:
        raise InputError(str(folder / existing[0]), None, "exists; not overwriting generated code (use --force)")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for name, text in files.items():
            (folder / name).write_text(text)
    except OSError as exc:
        raise InputError(str(folder), None, f"cannot write the generated code ({exc.strerror or exc})") from None
    print(f"{result.mechanism.name}: wrote {', '.join(str(folder / n) for n in files)}")
    return 0


def cmd_identify(args) -> int:
    from .identification import identify as ident
    case, data = Path(args.case), Path(args.data)
    targets = [Path(t).resolve() for t in (args.json, args.markdown, args.plot) if t]
    if len(set(targets)) < len(targets):
        raise InputError(None, "--json/--markdown/--plot", "expected a different file for each output")
    inputs = (case, data) + ((Path(args.validate),) if args.validate else ())
    for target in (args.json, args.markdown, args.plot):
        if target:
            check_output(Path(target), protected=inputs)
    options = _identify_options(args)
    from .identification import feasible_cli
    feasible_cli.check_before(args, case, data)
    result = _analyze(case, args)
    from .identification.export import joint_terms_note
    if note := joint_terms_note(case, result.mechanism):
        print(f"dimsym: note: {note}", file=sys.stderr)
    estimate = ident.identify(result, data, options=options)
    name = result.mechanism.name
    extra = feasible_cli.run(args, result, case, data, estimate, options)  # --feasible, --export
    if args.json:
        doc = {**ident.to_dict(estimate, name), **(extra.json if extra else {})}
        write_output(Path(args.json), json.dumps(doc, indent=1) + "\n", inputs)
    if args.markdown:
        write_output(Path(args.markdown), ident.to_markdown(estimate, name), inputs)
    if args.plot:
        ident.plot(estimate, args.plot)
    print(ident.to_text(estimate, name) + (f"\n\n{extra.text.strip()}" if extra else ""))
    return 0


def _gain(text: str) -> tuple[str, float]:
    """BODY=K of --gain."""
    body, sep, value = text.rpartition("=")
    try:
        k = float(value)
    except ValueError:
        k = None
    if not sep or not body or k is None:
        raise argparse.ArgumentTypeError(f"expected BODY=K (a body's name, a number), got {text!r}")
    return body, k


def _identify_options(args):
    """The frozen options of `dimsym identify`, checked (OptionError: exit 2)."""
    from .identification.identify import Drives, IdentifyOptions
    from .identification.signals import Processing
    from .types import OptionError
    try:
        processing = Processing(args.filter, args.cutoff, args.order, args.decimate, args.rest_speed)
        return IdentifyOptions(args.weighted, processing, Drives(tuple(args.gain or ())), args.holdout, args.validate)
    except OptionError as exc:
        raise InputError(None, f"--{exc.option.replace(' ', '-')}", str(exc)) from None


def cmd_excite(args) -> int:
    from .identification.excite import command
    return command(args, lambda: load_case(args.case, args), _progress)


def cmd_equiv(args) -> int:
    mech = load_case(args.case, args)
    if args.json and args.json != "-":
        check_output(Path(args.json), protected=(Path(args.case), Path(args.a), Path(args.b)))
    from .theory.equiv import equivalence
    result = equivalence(args.a, args.b, mech, redraws=args.redraws, seed=args.seed, samples=args.samples)
    if args.json == "-":
        print(result.to_json(), end="")
        return 0 if result.equivalent else 1
    if args.json:
        write_output(Path(args.json), result.to_json(), protected=(Path(args.case), Path(args.a), Path(args.b)))
    print("\n".join(result.lines()))
    return 0 if result.equivalent else 1


def parser() -> argparse.ArgumentParser:
    from .version import __version__
    top = argparse.ArgumentParser(prog="dimsym", description="Symbolic base inertial parameters of mechanisms.")
    top.add_argument("--version", action="version", version=f"dimsym {__version__}")
    sub = top.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="base parameters of one mechanism file")
    run.add_argument("case")
    run.add_argument("--json", help="write the result file (the contract's JSON) here")
    run.add_argument("--markdown", help="write a Markdown table here")
    run.add_argument("--latex", help="write a LaTeX table (booktabs, grouped by body) here")
    run.add_argument("--factor", action="store_true",
                     help="print the weights factored (sympy.factor) in the table, Markdown and LaTeX")
    run.add_argument("--file-numbers", choices=("decimal", "trig"), default="decimal",
                     help="coefficients that are numbers of the file: decimals of 12 digits (default), or trig: "
                          "sin/cos of the file's angles where a monomial of them equals one (sin(0.1745)**2)")
    run.add_argument("--identifiability", action="store_true",
                     help="singular values, condition number and standard deviations of the base regressor")
    run.add_argument("--plot-spectrum", metavar="FILE.png",
                     help="with --identifiability: plot the singular values (needs matplotlib: extra 'plot')")
    run.add_argument("--nominal", metavar="FILE",
                     help="with --identifiability: values of standard parameters (M2: 4.8, ...) for relative std")
    _analysis_options(run)
    _observation_options(run)
    run.add_argument("--quiet", action="store_true", help="no progress or notes on stderr")
    _import_options(run)
    batch = sub.add_parser("batch", help="every mechanism file of a folder")
    batch.add_argument("folder")
    batch.add_argument("--out", required=True, help="folder for one .result.json and one .md per case")
    batch.add_argument("--jobs", type=_count, default=None, help="parallel processes (default: the CPU count)")
    batch.add_argument("--scheduler", help="address of a Dask distributed scheduler to run the cases on")
    batch.add_argument("--resume", action="store_true", help="skip cases whose outputs are already written")
    batch.add_argument("--jsonl", action="store_true",
                       help="one JSON line per finished case on stdout (summary, path, status); the human "
                            "lines go to stderr")
    _analysis_options(batch)
    _observation_options(batch)
    gen = sub.add_parser("codegen", help="code mapping standard to base parameters (and back)")
    gen.add_argument("case")
    gen.add_argument("--lang", choices=("python", "c", "matlab", "julia"), required=True)
    gen.add_argument("-o", "--out", required=True, help="folder for the generated files")
    gen.add_argument("--constants", choices=("args", "baked"), default="args",
                     help="named lengths/angles as an argument vector c (default) or baked in as numbers")
    gen.add_argument("--force", action="store_true", help="overwrite existing generated files")
    _analysis_options(gen)
    _import_options(gen)
    idf = sub.add_parser("identify", help="least-squares base parameters from measured torques (CSV)")
    idf.add_argument("case")
    idf.add_argument("data", help="CSV: t, q_<body>, qd_<body>, qdd_<body>, tau_<body> per actuated body")
    idf.add_argument("--json", help="write the estimate (base_parameters with value, std, relative_std_percent)")
    idf.add_argument("--markdown", help="write a Markdown table here")
    idf.add_argument("--weighted", action="store_true", help="weighted least squares (per-joint noise, Gautier); "
                     "--feasible fits with the same weights")
    idf.add_argument("--plot", help="PNG of measured vs predicted torques, on the validation data if any "
                                    "(needs matplotlib: extra 'plot')")
    held = idf.add_mutually_exclusive_group()
    held.add_argument("--holdout", type=float, metavar="F", help="validate on the last fraction F of the log in time")
    held.add_argument("--validate", metavar="VAL.csv", help="validate on a second trajectory")
    idf.add_argument("--filter", choices=("auto", "on", "off"), default="auto",
                     help="zero-phase Butterworth low-pass and decimation: auto (default: when qd/qdd are "
                          "derived), on, off")
    idf.add_argument("--cutoff", type=float, metavar="HZ", help="the low-pass cut-off (default: 20 Hz, at most "
                                                                "a quarter of the sample rate)")
    idf.add_argument("--order", type=int, default=4, help="of the Butterworth filters (default 4)")
    idf.add_argument("--decimate", type=int, metavar="K", help="keep every K-th row after the parallel low-pass "
                                                               "(default: from the cut-off; 1: none)")
    idf.add_argument(
        "--rest-speed",
        type=float,
        metavar="V",
        help="drop the samples where a joint moves slower than V rad/s (or m/s): Coulomb's sign is noise there",
    )
    idf.add_argument("--gain", action="append", type=_gain, metavar="BODY=K",
                     help="drive gain of a joint logged as current i_BODY (tau = K i); without it, identified")
    _analysis_options(idf)
    _import_options(idf)
    from .identification.feasible_cli import add_arguments
    add_arguments(idf)
    exc = sub.add_parser("excite", help="an optimised excitation trajectory (CSV: t, q_, qd_, qdd_) to record "
                                        "identification data with (docs/excitation.md)")
    exc.add_argument("case")
    exc.add_argument("-o", "--output", required=True, help="the CSV to write")
    exc.add_argument("--json", help="write the coefficients, condition numbers and limits used here")
    for flag, kind, default, text in EXCITE_OPTIONS:
        exc.add_argument(flag, type=kind, default=default, help=text)
    exc.add_argument("--criterion", choices=("cond", "logdet"), default="cond",
                     help="cond: condition number of W_b (default); logdet: D-optimality")
    exc.add_argument("--optimizer", choices=("slsqp", "trust-constr"), default="slsqp", help="(default slsqp)")
    exc.add_argument("--force", action="store_true", help="replace the CSV if it exists")
    exc.add_argument("--quiet", action="store_true", help="no progress on stderr")
    _import_options(exc)
    imp = sub.add_parser("import", help="write the editable mechanism file of a URDF or MJCF robot")
    imp.add_argument("robot")
    imp.add_argument("-o", "--output", required=True, help="the .yaml file to write")
    imp.add_argument("--force", action="store_true", help="replace the output file if it exists")
    _import_options(imp)
    rank = sub.add_parser("rank", help="n_standard, n_base and the parameters with no effect")
    rank.add_argument("case")
    rank.add_argument("--samples", type=_count, default=None)
    rank.add_argument("--seed", type=_count, default=0)
    _observation_options(rank)
    _import_options(rank)
    check = sub.add_parser("check", help="check a result file's expressions at re-drawn geometries")
    check.add_argument("case")
    check.add_argument("result")
    check.add_argument("--redraws", type=_count, default=3)
    check.add_argument("--seed", type=_count, default=0)
    check.add_argument("--samples", type=_count, default=None)
    check.add_argument("--physics", action="store_true",
                       help="also compare the torques W_b phi_b with the robot file's own engine (MJCF: MuJoCo's "
                            "mj_inverse; URDF: pinocchio's model of the file) and the rank of its regressor")
    _observation_options(check)
    _import_options(check)
    equiv = sub.add_parser("equiv", help="are two result files the same base set (b = M a, M constant)?")
    equiv.add_argument("case")
    equiv.add_argument("a", help="result file of the set a")
    equiv.add_argument("b", help="result file of the set b")
    equiv.add_argument("--json", help="write the verdict and M as JSON here ('-': print it instead of the table)")
    equiv.add_argument("--redraws", type=_count, default=3)
    equiv.add_argument("--seed", type=_count, default=0)
    equiv.add_argument("--samples", type=_count, default=None)
    _import_options(equiv)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    commands = {"run": cmd_run, "batch": cmd_batch, "import": cmd_import, "rank": cmd_rank, "check": cmd_check,
                "codegen": cmd_codegen, "identify": cmd_identify, "equiv": cmd_equiv, "excite": cmd_excite}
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
    except RuntimeError as exc:  # pathlib's resolve() of a path that is a symbolic link loop
        if not str(exc).startswith("Symlink loop"):
            raise
        where = str(exc).removeprefix("Symlink loop from ")
        print(f"dimsym: {where}: a symbolic link loop; expected a file", file=sys.stderr)
        return 2


def entry() -> None:
    """The console script: main(), its output flushed, then out of the process at once;
    tearing down sympy's objects one by one costs a noticeable share of a short run
    (docs/speed.md). Every file main writes is closed before it returns."""
    code = main()
    for stream in (sys.stdout, sys.stderr):  # None when the shell closed it (`>&-`)
        try:
            if stream is not None:
                stream.flush()
        except (BrokenPipeError, ValueError):  # a reader that went away; a stream main closed
            pass
    os._exit(code)


if __name__ == "__main__":
    entry()
