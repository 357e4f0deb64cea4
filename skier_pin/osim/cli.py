"""Command-line entries for the lead's ``skier-pin`` dispatcher.

    skier-pin import-osim MODEL.osim --out DIR        -> main_import_osim(argv)
    skier-pin static-opt --model M.osim --coordinates Q.mot [--external-loads X.xml]
                         [--power 2] [--physiology] [--filter HZ] [--reserves N] [--out DIR]
                                                       -> main_static_opt(argv)
"""

from __future__ import annotations

import argparse
import json
import sys

from ..errors import SkierPinError
from .so import main_static_opt

__all__ = ["main_import_osim", "main_static_opt"]


def main_import_osim(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="skier-pin import-osim",
                                description="convert an OpenSim model to URDF + muscle file")
    p.add_argument("model", help="OpenSim 4.x model (.osim)")
    p.add_argument("--out", required=True, help="output folder")
    args = p.parse_args(argv)
    from .model import import_osim, load_osim

    try:
        files = import_osim(args.model, args.out)
        summary = load_osim(files["muscles"]).summary()
    except (SkierPinError, OSError) as exc:
        print(f"skier-pin import-osim: error: {exc}", file=sys.stderr)
        return 2
    for k, f in files.items():
        print(f"{k}: {f}")
    print(json.dumps(summary, indent=1))
    return 0
