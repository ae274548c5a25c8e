"""The ``fdd-harness`` command line: parse, call the library, print. Nothing else here.

Exit codes: 0 success, 1 a run that failed in simulation, 2 bad input or no trim.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence


def _print_errors(exc) -> None:
    """Every line of a ScenarioError on stderr."""
    for line in exc.errors:
        print(line, file=sys.stderr)


def _cmd_trim(args: argparse.Namespace) -> int:
    from fdd_harness.plant import Plant, PlantError

    try:
        trim = Plant(args.aircraft).trim(args.airspeed_mps, args.altitude_m)
    except PlantError as exc:  # TrimError included: no trim there
        print(f"fdd-harness trim: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(trim.as_dict()))
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from fdd_harness.scenario import ScenarioError, load_scenario

    bad = 0
    for path in args.files:
        try:
            load_scenario(path)
        except ScenarioError as exc:
            bad += 1
            _print_errors(exc)
    if bad:
        return 2
    print("ok")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from fdd_harness.record import write_csv, write_json
    from fdd_harness.scenario import ScenarioError, load_scenario

    try:
        scn = load_scenario(args.file)
    except ScenarioError as exc:
        _print_errors(exc)
        return 2
    from fdd_harness.simulate import run_scenario

    out = Path(args.out)
    outcome = run_scenario(scn, seed=args.seed, scenario_file=str(args.file))
    out.mkdir(parents=True, exist_ok=True)
    if outcome.frame is not None:
        write_csv(out / "timeseries.csv", outcome.frame)
    else:  # nothing was flown: leave no older run's series beside this summary
        (out / "timeseries.csv").unlink(missing_ok=True)
    write_json(out / "summary.json", outcome.summary)
    if outcome.frame is not None and not args.no_plots:
        from fdd_harness.report import run_plots

        run_plots(out)
    s = outcome.summary
    print(f"{s['scenario']} (preset {s['preset']}, seed {s['seed']}): {s['status']}"
          + (f" ({s['reason']})" if "reason" in s else ""))
    for f in s.get("faults", []):
        print(f"  {f['surface']} {f['kind']} [{f['start_s']:g}, {f['end_s']:g}] s: "
              f"{_fault_verdict(f)}")
    if "false_alarm_count" in s:
        agree = "n/a" if s["agreement"] is None else f"{100 * s['agreement']:.1f} %"
        print(f"  false alarms: {s['false_alarm_count']} ({s['false_alarm_time_s']:.2f} s of "
              f"{s['flown_s']:.1f} s flown); agreement with the true mode {agree}")
    print(f"report: {out.resolve()}")
    return 0 if outcome.ok else 1


def _fault_verdict(f: dict) -> str:
    """One line of a scored fault (the scoring contract's fields)."""
    if not f["reached"]:
        return "not reached (the run ended before its onset)"
    first = f.get("first_declaration")
    standing = f.get("declared_at_onset", "none")
    tail = f" ({standing} already declared at onset)" if standing != "none" else ""
    if not f["detectable"]:
        got = f"; {first['mode']} declared at {first['start_s']:.2f} s" if first else ""
        return f"no bank mode for this surface (not detectable){got}{tail}"
    if f["detected"] and not f["misisolated"]:
        out = f"detected, isolated as {f['isolated_as']} after {f['delay_s']:.2f} s"
    elif f["detected"]:
        out = (f"first declared as {f['isolated_as']} after {f['delay_s']:.2f} s "
               f"(misisolated), detected after {f['detection_delay_s']:.2f} s")
    elif first:
        out = f"misisolated: declared {first['mode']} after {f['delay_s']:.2f} s, never " \
              f"{f['surface']}"
    else:
        out = "not detected"
    if f.get("estimate_rms_deg") is not None:
        out += f", estimate RMS {f['estimate_rms_deg']:.3f} deg"
    clear = f.get("time_to_clear_s")
    if f["detected"]:
        out += ", cleared " + (f"{clear:.2f} s after the end" if clear is not None
                               else "never (still declared at the end)")
    return out + tail


def _cmd_report(args: argparse.Namespace) -> int:
    from pathlib import Path

    out = Path(args.dir)
    if (out / "runs.csv").is_file():
        from fdd_harness.sweep_report import sweep_plots

        written = sweep_plots(out)
    elif (out / "timeseries.csv").is_file() and (out / "summary.json").is_file():
        from fdd_harness.report import run_plots

        written = run_plots(out)
    else:
        print(f"fdd-harness report: {out}: no timeseries.csv + summary.json (a run) or "
              "runs.csv (a sweep) there", file=sys.stderr)
        return 2
    for p in written:
        print(p)
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from fdd_harness.scenario import ScenarioError
    from fdd_harness.sweep import run_sweep

    try:
        summary = run_sweep(args.file, args.out, workers=args.workers,
                            scheduler=args.scheduler, resume=args.resume)
    except ScenarioError as exc:
        _print_errors(exc)
        return 2
    print(json.dumps({k: summary[k] for k in ("sweep", "runs", "failed", "wall_s")}))
    print(f"report: {args.out}")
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

    p = sub.add_parser("validate", help="check scenario files; print ok or every error")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("run", help="run one scenario: CSV, JSON summary and plots")
    p.add_argument("file", metavar="FILE")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    p.add_argument("--no-plots", action="store_true")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("sweep", help="Monte-Carlo sweep of a base scenario")
    p.add_argument("file", metavar="FILE")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--workers", type=int, default=None, help="local processes (all cores)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run on this Dask distributed scheduler instead")
    p.add_argument("--resume", action="store_true", help="do only the runs not in runs.csv")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser("report", help="redraw the plots of a run or a sweep from its files")
    p.add_argument("dir", metavar="DIR")
    p.set_defaults(func=_cmd_report)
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
