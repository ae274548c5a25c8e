"""The ``fdd-harness`` command line: parse, call the library, print. Nothing else here.

Exit codes: 0 success, 1 a run that failed in simulation, 2 bad input or no trim.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence


def _cmd_trim(args: argparse.Namespace) -> int:
    from fdd_harness.plant import Plant, PlantError, TrimError

    try:
        plant = Plant(args.aircraft)
        trim = plant.trim(args.airspeed_mps, args.altitude_m)
    except TrimError as exc:
        print(f"fdd-harness trim: {exc}", file=sys.stderr)
        return 2
    except PlantError as exc:
        print(f"fdd-harness trim: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(trim.as_dict()))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fdd-harness", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("trim", help="trim level flight and print it as JSON")
    p.add_argument("--aircraft", default="arcaa_uas")
    p.add_argument("--airspeed-mps", type=float, required=True)
    p.add_argument("--altitude-m", type=float, required=True)
    p.set_defaults(func=_cmd_trim)
    return parser


def _version() -> str:
    from fdd_harness import __version__

    return f"fdd-harness {__version__}"


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    raise SystemExit(main())
