"""The ``skier-pin`` command line.

    skier-pin info       [--model DIR]
    skier-pin simulate   [--style S] [--elbow E] [--muscle-model M] [--criterion C]
                         [--power P] [--trial FILE] [--poles FILE] [--model DIR] [--out DIR]
    skier-pin compare-styles [--out DIR] [--both-models] ...
    skier-pin scale      --height H --mass M --out DIR [--model DIR]
    skier-pin build      [--out DIR] [--reference DIR]
    skier-pin bench      [--quick] [--json FILE]
    skier-pin static-opt --model M.osim --coordinates Q.mot [--power 2] [--physiology] ...
    skier-pin import-osim MODEL.osim --out DIR
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from .errors import SkierPinError

STYLES = ("straight_leg", "heel_lift", "knee_bend")
ELBOWS = ("narrow", "medium", "wide")


def _load_model(path: str | None):
    from .model import load_skier

    return load_skier(path) if path else load_skier()


def _trial(args, model):
    from . import motion

    if args.trial:
        return motion.load_angles(args.trial, model, pole_forces=args.poles)
    return motion.load_shipped(args.style, args.elbow, model)


def _criterion(args):
    from .simulate import criterion_from_name

    return criterion_from_name(args.criterion, power=args.power, aux=args.aux)


def _add_run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--muscle-model", choices=("constant", "hill", "rigid"), default="hill")
    p.add_argument("--criterion", choices=("minmax", "minmax-aux", "polynomial"),
                   default="minmax")
    p.add_argument("--power", type=float, default=3.0, help="polynomial power p (>= 1)")
    p.add_argument("--aux", type=float, default=1e-2, help="min/max auxiliary weight")
    p.add_argument("--weighting", choices=("decomposition", "element"), default="decomposition")
    p.add_argument("--solver", default=None, help="recruitment backend (default automatic)")
    p.add_argument("--model", default=None, help="folder or .urdf of another athlete")
    p.add_argument("--strength", type=float, default=None,
                   help="athlete strength factor on F_max (default: the study's, "
                        "skier_pin.STUDY_STRENGTH)")
    p.add_argument("--no-residuals", action="store_true",
                   help="no fallback reserve actuators (frames the muscles cannot carry fail)")
    p.add_argument("--no-report", action="store_true", help="skip report.html")


def _study_options(args, model) -> dict[str, Any]:
    from .simulate import STUDY_STRENGTH, study_reserves

    return {"strength": STUDY_STRENGTH if args.strength is None else args.strength,
            "reserves": None if args.no_residuals else study_reserves(model)}


def cmd_info(args) -> int:
    model = _load_model(args.model)
    print(json.dumps(model.summary(), indent=1))
    return 0


def cmd_simulate(args) -> int:
    from .report import write_report
    from .simulate import simulate

    model = _load_model(args.model)
    trial = _trial(args, model)
    result = simulate(model, trial, muscle_model=args.muscle_model, criterion=_criterion(args),
                      weighting=args.weighting, solver=args.solver, progress=True,
                      **_study_options(args, model))
    out = Path(args.out)
    result.save(out)
    if not args.no_report:
        write_report(result, out, model)
    _print_metrics(trial.name, result)
    return 0 if not result.failed else 3


def _print_metrics(label: str, result) -> None:
    m = result.metrics
    keys = ("skiing_work_J", "metabolic_work_J", "metabolic_work_upper_J",
            "metabolic_work_lower_J", "efficiency", "impulse_Ns")
    print(f"{label}: " + ", ".join(f"{k}={m.get(k, float('nan')):.4g}" for k in keys)
          + f", failed_frames={len(result.failed)}, worst_residual={result.worst_residual:.2e}")


def cmd_compare_styles(args) -> int:
    from . import motion
    from .report import write_comparison, write_report
    from .simulate import FrameSolver, simulate

    model = _load_model(args.model)
    out = Path(args.out)
    models = ("constant", "hill") if args.both_models else (args.muscle_model,)
    rows: list[dict[str, Any]] = []
    results = {}
    for mm in models:
        opts = _study_options(args, model)
        state = FrameSolver(model, mm, _criterion(args), weighting=args.weighting,
                            solver=args.solver, reserves=opts["reserves"],
                            strength=opts["strength"])
        for style in STYLES:
            trial = motion.load_shipped(style, args.elbow, model)
            r = simulate(model, trial, muscle_model=mm, progress=True, solver_state=state)
            key = f"{style}_{mm}"
            results[key] = r
            r.save(out / key)
            if not args.no_report:
                write_report(r, out / key, model)
            _print_metrics(key, r)
            rows.append({"style": style, "muscle_model": mm, "elbow": args.elbow,
                         **{k: v for k, v in r.metrics.items() if k != "load_sharing"},
                         "worst_residual": r.worst_residual})
    write_comparison(rows, results, out)
    print(f"wrote {out / 'comparison.csv'} and {out / 'comparison.html'}")
    return 0 if all(not r.failed for r in results.values()) else 3


def cmd_scale(args) -> int:
    from .scale import scale_skier

    base = _load_model(args.model)
    model = scale_skier(args.height, args.mass, base, out_dir=args.out)
    print(json.dumps(model.summary(), indent=1))
    return 0


def cmd_build(args) -> int:
    from .build import build

    for k, p in build(args.out, args.reference).items():
        print(f"{k}: {p}")
    return 0


def cmd_bench(args) -> int:
    from benchmarks.harness import run

    return run(quick=args.quick, json_path=args.json, out_dir=args.out)


def cmd_static_opt(argv: list[str]) -> int:
    from .osim.cli import main_static_opt

    return int(main_static_opt(argv) or 0)


def cmd_import_osim(argv: list[str]) -> int:
    from .osim.cli import main_import_osim

    return int(main_import_osim(argv) or 0)


#: Subcommands whose own argument parsers live in :mod:`skier_pin.osim.cli`.
PASSTHROUGH = {"static-opt": cmd_static_opt, "import-osim": cmd_import_osim}


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="skier-pin", description=__doc__.split("\n")[0])
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("info", help="print the model summary")
    s.add_argument("--model", default=None)
    s.set_defaults(func=cmd_info)
    s = sub.add_parser("simulate", help="simulate one double-poling trial")
    s.add_argument("--style", choices=STYLES, default="heel_lift")
    s.add_argument("--elbow", choices=ELBOWS, default="medium")
    s.add_argument("--trial", default=None, help="angles CSV or OpenSim .mot/.sto")
    s.add_argument("--poles", default=None, help="pole force CSV (with --trial)")
    s.add_argument("--out", default="out/simulate")
    _add_run_options(s)
    s.set_defaults(func=cmd_simulate)
    s = sub.add_parser("compare-styles", help="simulate the three leg styles and compare")
    s.add_argument("--elbow", choices=ELBOWS, default="medium")
    s.add_argument("--both-models", action="store_true", help="constant and Hill muscles")
    s.add_argument("--out", default="out/compare")
    _add_run_options(s)
    s.set_defaults(func=cmd_compare_styles)
    s = sub.add_parser("scale", help="write a model scaled to another athlete")
    s.add_argument("--height", type=float, required=True, help="standing height [m]")
    s.add_argument("--mass", type=float, required=True, help="body mass [kg]")
    s.add_argument("--out", required=True)
    s.add_argument("--model", default=None)
    s.set_defaults(func=cmd_scale)
    s = sub.add_parser("build", help="rebuild the skier from the MyoSuite reference models")
    s.add_argument("--out", default="urdf")
    s.add_argument("--reference", default=None)
    s.set_defaults(func=cmd_build)
    for name in PASSTHROUGH:
        sub.add_parser(name, help=f"OpenSim interoperability ({name} --help for options)")
    s = sub.add_parser("bench", help="benchmark every stage against the budget")
    s.add_argument("--quick", action="store_true")
    s.add_argument("--json", default=None)
    s.add_argument("--out", default="out/bench")
    s.set_defaults(func=cmd_bench)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        if argv and argv[0] in PASSTHROUGH:
            return PASSTHROUGH[argv[0]](argv[1:])
        args = parser().parse_args(argv)
        return int(args.func(args) or 0)
    except SkierPinError as exc:
        print(f"skier-pin: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
