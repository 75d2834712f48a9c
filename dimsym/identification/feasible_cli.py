"""The `--feasible` and `--export` steps of `dimsym identify`: options, checks made before
any work, and the run over an unconstrained identification (identify.py).

Why a module of its own: the command line keeps one call a step, and the feasible fit
(feasible.py) and the writers (export.py) know nothing of argparse.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError


def _fraction(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value >= 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of the feasible fit and of the export."""
    g = p.add_argument_group("physically consistent parameters")
    g.add_argument(
        "--feasible",
        action="store_true",
        help="standard parameters with positive masses and PSD pseudo-inertias fitting the torques "
        "(needs cvxpy and clarabel: extra 'feasible')",
    )
    g.add_argument(
        "--regularisation",
        type=_fraction,
        default=None,
        metavar="W",
        help="weight of the distance to the prior, relative to the data's curvature along its least "
        "excited direction (default 1e-3)",
    )
    g.add_argument(
        "--prior",
        choices=("file", "none"),
        default="file",
        help="file: the URDF/MJCF's own inertials (default; a mechanism file has none); none: small norm",
    )
    g.add_argument(
        "--prior-distance",
        type=_fraction,
        default=None,
        metavar="D",
        help="bound the scaled distance to the prior by D times the prior's norm",
    )
    g.add_argument(
        "--export",
        metavar="OUT.urdf|OUT.xml",
        help="write the robot with the identified inertials and friction (URDF/MJCF; a consistent "
        "estimate only: add --feasible otherwise)",
    )


def check_before(args, case: Path, data: Path) -> None:
    """Refuse what cannot be done before the analysis runs: a target dimsym may not write,
    an export of the wrong kind, options without --feasible."""
    from ..io.files import check_output
    from .export import check_suffix

    if (args.regularisation is not None or args.prior_distance is not None) and not args.feasible:
        raise InputError(None, "--regularisation/--prior-distance", "expected --feasible with them")
    if args.export:
        target = Path(args.export)
        if target.resolve() in [Path(t).resolve() for t in (args.json, args.markdown, args.plot) if t]:
            raise InputError(None, "--export", "expected a file of its own")
        check_suffix(case, target)
        check_output(target, protected=_inputs(args, case, data))
        _check_assets(case, target)


def _check_assets(case: Path, target: Path) -> None:
    """An MJCF naming files (meshes) is exported beside its source: they are named relative to it."""
    if case.suffix.lower() != ".xml" or target.resolve().parent == case.resolve().parent:
        return
    if b"file=" in case.read_bytes():
        raise InputError(
            str(target), "--export", f"the model names files relative to its folder: export it into {case.parent}"
        )


def _inputs(args, case: Path, data: Path) -> tuple[Path, ...]:
    """The files the command reads: never written over."""
    return (case, data) + ((Path(args.validate),) if getattr(args, "validate", None) else ())


@dataclass
class Outcome:
    """What the steps add: JSON keys and printed lines."""

    json: dict
    text: str


def feasible_options(args, case: Path, mech):
    """The regularisation, the prior (the file's inertials unless --prior none) and its bound."""
    from .feasible import REGULARISATION, FeasibleOptions
    from .inertials import file_prior

    prior = None if args.prior == "none" else file_prior(case, mech, **_import(args))
    source = "none (small norm)" if prior is None else f"the inertials of {case.name}"
    weight = REGULARISATION if args.regularisation is None else args.regularisation
    return FeasibleOptions(weight, prior, args.prior_distance, source)


def _import(args) -> dict:
    return {k: getattr(args, k, False) for k in ("keep_fixed", "floating_base")}


def _rows(result, log, options):
    """W_b of a log processed as identify processes it (N, n_eq, n_base)."""
    from ..numeric.regressor import base_regressor
    from .preprocess import prepare, stacked_rows

    trajectory = prepare(log, None if options is None else options.processing)
    return stacked_rows(base_regressor(result), trajectory, log.source)[0]


def _logs(result, data: Path, options):
    """identify's fit log and validation log (None without one): the same split, the same files."""
    from .logs import read_mechanism_log
    from .preprocess import holdout

    mech = result.mechanism
    log = read_mechanism_log(data, mech)
    fit_log, val_log = (
        holdout(log, options.holdout) if options is not None and options.holdout is not None else (log, None)
    )
    if options is not None and options.validate is not None:
        val_log = read_mechanism_log(options.validate, mech)
    return fit_log, val_log


def fit_rows(result, data: Path, ident, options=None):
    """The stacked W_b and torques of the fit data as identify fitted them: the same log,
    hold-out part, processing (filter, decimation, samples at rest) and drive gains (the
    torques are ident.measured: currents times their given or identified gains)."""
    import numpy as np

    blocks = _rows(result, _logs(result, data, options)[0], options)
    N, n_eq, n_base = blocks.shape
    return blocks.reshape(N * n_eq, n_base), np.asarray(ident.measured, dtype=float).reshape(N * n_eq)


def row_weights(ident, rows: int):
    """The weights of fit_rows' rows where identify chose WLS (--weighted): 1 / each joint's
    noise (ident.noise_std), a sample's equations in turn; None for OLS."""
    import numpy as np

    if ident.chosen != "WLS":
        return None
    noise = np.array([ident.noise_std[e] for e in ident.coordinates])
    return np.tile(1.0 / noise, rows // len(noise))


def validation_errors(result, data: Path, ident, options, phi_b) -> dict | None:
    """The relative torque error |tau - W_b phi_b| / |tau| of the feasible phi_b on identify's
    validation data (its measured torques), beside the unconstrained estimate's there."""
    import numpy as np

    if ident.validation is None:
        return None
    blocks = _rows(result, _logs(result, data, options)[1], options)
    measured = np.asarray(ident.validation.measured, dtype=float)
    norm = max(float(np.linalg.norm(measured)), 1e-300)
    return {
        "source": ident.validation.source,
        "relative_error": float(np.linalg.norm(measured - blocks @ phi_b) / norm),
        "unconstrained_relative_error": float(np.linalg.norm(measured - ident.validation.predicted) / norm),
    }


def run(args, result, case: Path, data: Path, ident, options=None) -> Outcome | None:
    """The feasible fit and the export asked for (None when neither is); `options` are
    identify's (IdentifyOptions), so that the fit sees identify's fit data."""
    if not (args.feasible or args.export):
        return None
    from . import feasible

    mech = result.mechanism
    if args.export:
        from .export import check_mechanism

        check_mechanism(case, Path(args.export), mech)
    W, y = fit_rows(result, data, ident, options)
    fit_options = feasible_options(args, case, mech)
    out = Outcome({}, "")
    if args.feasible:
        fit = feasible.fit(result, W, y, fit_options, row_weights(ident, len(W)))
        out.json.update(feasible.to_dict(fit))
        out.json["physical_consistency"] = (
            "feasible: standard parameters with positive masses and PSD "
            "pseudo-inertias (feasible.standard_vector); base_parameters stay "
            "the unconstrained estimate"
        )
        out.text, phi = feasible.to_text(fit), fit.standard
        checked = validation_errors(result, data, ident, options, fit.base)
        if checked is not None:
            out.json["feasible"]["validation"] = checked
            out.text += (
                f"\nvalidation: relative torque error {checked['relative_error']:.4g} (unconstrained "
                f"{checked['unconstrained_relative_error']:.4g})"
            )
    else:
        phi = feasible.realise(feasible.problem(result, W, y), ident.estimate.values, fit_options)
        if phi is None:
            raise InputError(
                args.export,
                "--export",
                f"the {ident.chosen} estimate is not physically consistent "
                "(no positive masses and PSD pseudo-inertias realise it): "
                "add --feasible",
            )
    if args.export:
        out.text += "\n" + export(args, result, case, phi)
    return out


def export(args, result, case: Path, phi) -> str:
    """Write the identified robot; the line saying where and what."""
    from ..io.files import write_output
    from . import export as writer

    target = Path(args.export)
    text, zeroed = writer.export_text(case, result.mechanism, phi, **_import(args))
    write_output(target, text, _inputs(args, Path(args.case), Path(args.data)))
    kinds = set(result.mechanism.joint_parameter_kinds)
    what = "the identified inertials" + (" and friction" if kinds & {"FV", "FC"} else "")
    notes = (
        []
        if case.suffix.lower() not in writer.SUFFIXES
        else ["a link lumped into its parent's row (fixed joint) has its inertial in that row's link"]
    )
    if "IA" in kinds and target.suffix.lower() == ".urdf":
        notes.append("armature has no place in URDF: not written")
    if "FO" in kinds:
        notes.append("a friction offset (FO) has no place in URDF or MJCF: not written (the robot written lacks "
                     "its constant torques)")
    if zeroed:
        notes.append(f"the file's joint terms the fit did not identify set to 0, so that the robot written "
                     f"has the identified torques (--friction, --armature identify them): {writer.listed(zeroed)}")
    return f"wrote {target}: {what}" + "".join(f"; {n}" for n in notes)
