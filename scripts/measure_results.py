"""Write ``docs/results.md`` whole: every measured table of the project, each scored by the
scoring contract (``fdd_harness.scoring``), under a header that says when, at which commit,
with which versions and on which machine it was measured. Never edit that file by hand:
rerun this.

Usage: .venv/bin/python scripts/measure_results.py [--only SECTION,...] [--cache DIR]
                                                   [--list] [--out FILE]

What each section measured (sweep folders, scenario summaries, benchmark output) is kept
under the cache folder (``results/measure`` by default, ignored by git), stamped with the
code it was measured on (the git trees of src/, aircraft/, scenarios/, examples/ and
benchmarks/, plus any uncommitted change there; for the sections other than the search and
the speed, less the files only the search reads, ``SEARCH_ONLY``, and for all but the
speed, less the benchmarks). A measurement whose
stamp matches the code is reused, any other is made again, so the document always
describes one tree; the tables are always written afresh from the measurements. ``--only``
measures the named sections again whatever their stamp. A sweep interrupted (Ctrl-C) is
resumed by the next call. All sections from nothing: about 90 minutes on 2 cores.
"""

from __future__ import annotations

import argparse
import ast
import copy
import datetime as dt
import hashlib
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml

from fdd_harness import versions
from fdd_harness.experiments.scenario import validate_mapping
from fdd_harness.experiments.simulate import run_scenario
from fdd_harness.experiments.sweep import SweepInterrupted, run_sweep
from fdd_harness.flight.plant import Plant
from fdd_harness.output.record import atomic_write
from fdd_harness.rows import read_records, scored_runs

ROOT = Path(__file__).resolve().parents[1]
PRESETS = ("paper", "robust")
SEEDS = range(1, 6)
CODE_PATHS = ("src", "aircraft", "scenarios", "examples", "benchmarks")


# -- the cache: what was measured on which code ---------------------------------------------

def _git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()


#: Files only the worst-case search (and the benchmark that times it) imports or reads: they
#: decide no other section's flights, so a change to them leaves those measurements valid.
SEARCH_ONLY = ("src/fdd_harness/experiments/search.py",
               "src/fdd_harness/output/search_report.py", "scenarios/search/")
#: ... and the benchmarks, which decide only the speed section.
SPEED_ONLY = ("benchmarks/",)


def _files_digest(commit: str, exclude: tuple[str, ...]) -> str:
    """A digest of every file (path and blob) under the code paths at ``commit``, less the
    paths starting with ``exclude``."""
    listing = _git("ls-tree", "-r", commit, "--", *CODE_PATHS).splitlines()
    keep = [line for line in listing if not line.split("\t", 1)[1].startswith(exclude)]
    return hashlib.sha256("\n".join(keep).encode()).hexdigest()[:16]


def code_stamp(exclude: tuple[str, ...] = ()) -> dict:
    """The code a measurement stands for: the commit, a digest of the files under the paths
    that decide results (less ``exclude``), and a digest of any uncommitted change to
    them."""
    specs = [*CODE_PATHS, *(f":(exclude){p}" for p in exclude)]
    dirty = _git("status", "--porcelain", "--untracked-files=all", "--", *specs)
    digest = None
    if dirty:
        h = hashlib.sha256(_git("diff", "HEAD", "--", *specs).encode())
        for line in dirty.splitlines():
            if line.startswith("??"):
                f = ROOT / line[3:]
                if f.is_file() and "__pycache__" not in f.parts:
                    h.update(line.encode() + f.read_bytes())
        digest = h.hexdigest()[:16]
    return {"commit": _git("rev-parse", "--short", "HEAD"), "exclude": list(exclude),
            "files": _files_digest("HEAD", exclude), "uncommitted": digest}


def _same_code(a: dict | None, b: dict) -> bool:
    """Whether a recorded stamp stands for the same code as ``b``. A stamp of the earlier
    form (the trees of whole paths) made on a clean tree is judged by its commit's files."""
    if not a or a.get("uncommitted") != b["uncommitted"]:
        return False
    if ("files" not in a or a.get("exclude") != b.get("exclude")) and "commit" in a:
        # made with another exclusion: judged by its commit's files less this one's
        a = {**a, "files": _files_digest(a["commit"], tuple(b.get("exclude", ())))}
    return a.get("files") == b["files"]


@dataclass
class Ctx:
    cache: Path
    stamp: dict
    commits: set[str] = field(default_factory=set)

    def _fresh(self, stamp_file: Path) -> bool:
        old = json.loads(stamp_file.read_text()) if stamp_file.exists() else None
        if _same_code(old, self.stamp):
            self.commits.add(old["commit"])
            return True
        return False

    def cached(self, section: str, key: str, measure: Callable[[], object]):
        """``measure()`` (a JSON value), or what it gave on this code before."""
        f = self.cache / section / f"{key}.json"
        if self._fresh(f.with_suffix(".stamp.json")):
            return json.loads(f.read_text())
        value = measure()
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(json.dumps(value))
        f.with_suffix(".stamp.json").write_text(json.dumps(self.stamp))
        self.commits.add(self.stamp["commit"])
        return value

    def sweep(self, section: str, name: str, preset: str | None = None,
              spec_file: Path | None = None, fdd: dict | None = None,
              label: str | None = None, base: dict | None = None
              ) -> tuple[dict, list[dict], Path]:
        """A shipped sweep (with its base's preset replaced when ``preset`` is given, and
        the settings ``fdd`` set in its base's ``fdd`` section and the keys ``base`` set in
        its base, keyed ``label``), run into this section's cache, resumed when an earlier
        call was interrupted. Returns its summary, its scored runs and its folder."""
        key = name if preset is None else f"{name}-{preset}"
        key = key if label is None else f"{key}-{label}"
        out = self._output_folder(section, key)
        path = spec_file or ROOT / "scenarios" / "sweeps" / f"{name}.yaml"
        with tempfile.TemporaryDirectory() as tmp:
            if preset is not None:
                path = _sweep_with_preset(path, preset, Path(tmp))
            if fdd or base:
                path = _with_base_fdd(path, fdd or {}, Path(tmp), base)
            print(f"  sweep {key} -> {out}", file=sys.stderr, flush=True)
            try:
                summary = run_sweep(path, out, resume=out.exists())
            except SweepInterrupted:
                raise KeyboardInterrupt from None
        return summary, scored_runs(read_records(out / "runs.jsonl")), out

    def search(self, section: str, name: str, fdd: dict | None = None,
               label: str | None = None) -> tuple[dict, Path]:
        """A shipped search (its base's ``fdd`` section given the settings ``fdd``, keyed
        ``label``) run into this section's cache, resumed when interrupted. Returns its
        summary and folder."""
        from fdd_harness.experiments.search import SearchInterrupted, run_search

        key = name if label is None else f"{name}-{label}"
        out = self._output_folder(section, key)
        path = ROOT / "scenarios" / "search" / f"{name}.yaml"
        # the spec is copied beside a copy of its base in the cache (not a temporary
        # folder): a resumed search must find the same files, the same hash
        spec_dir = out.parent / f"{key}.spec"
        spec_dir.mkdir(exist_ok=True)
        path = _with_base_fdd(path, fdd or {}, spec_dir)
        done = out / "summary.json"
        if done.exists():  # finished on this code: its summary as it was written
            return json.loads(done.read_text()), out
        print(f"  search {key} -> {out}", file=sys.stderr, flush=True)
        try:
            summary = run_search(path, out, resume=(out / "journal.log").exists())
        except SearchInterrupted:
            raise KeyboardInterrupt from None
        return summary, out

    def _output_folder(self, section: str, key: str) -> Path:
        """The cache folder of a sweep or search, emptied when it was measured on other
        code, and stamped with this code when it starts afresh."""
        out = self.folder(section, key)
        stamp_file = out.parent / f"{key}.stamp.json"
        if out.exists() and not self._fresh(stamp_file):
            shutil.rmtree(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        if not stamp_file.exists() or not out.exists():
            stamp_file.write_text(json.dumps(self.stamp))
            self.commits.add(self.stamp["commit"])
        return out

    def folder(self, section: str, key: str) -> Path:
        return self.cache / section / key


def _with_preset(data: dict, preset: str) -> dict:
    data = copy.deepcopy(data)
    fdd = data.setdefault("fdd", {}) or {}
    for k in ("use_alpha_term", "cross_feed"):  # the preset decides these
        fdd.pop(k, None)
    fdd["preset"] = preset
    data["fdd"] = fdd
    return data


def _with_base_fdd(path: Path, fdd: dict, tmp: Path, keys: dict | None = None) -> Path:
    """A copy of a sweep or search file in ``tmp`` whose base (also copied there, with its
    file paths made absolute) has ``fdd`` set in its ``fdd`` section (and ``keys`` set at
    its top level)."""
    from fdd_harness.experiments.scenario import resolve_files

    spec = yaml.safe_load(path.read_text())
    base_path = (path.parent / spec["base"]).resolve()
    base = resolve_files(yaml.safe_load(base_path.read_text()), base_path.parent)
    base["fdd"] = {**(base.get("fdd") or {}), **fdd}
    base.update(keys or {})
    (tmp / "base.yaml").write_text(yaml.safe_dump(base, sort_keys=False))
    spec["base"] = "base.yaml"
    f = tmp / path.name
    f.write_text(yaml.safe_dump(spec, sort_keys=False))
    return f


def _sweep_with_preset(path: Path, preset: str, tmp: Path) -> Path:
    spec = yaml.safe_load(path.read_text())
    base = yaml.safe_load((path.parent / spec["base"]).read_text())
    (tmp / "base.yaml").write_text(yaml.safe_dump(_with_preset(base, preset)))
    spec["base"] = "base.yaml"
    f = tmp / path.name
    f.write_text(yaml.safe_dump(spec))
    return f


# -- formatting -------------------------------------------------------------------------------

def _rng(xs, fmt="{:.3g}"):
    xs = [x for x in xs if x is not None]
    if not xs:
        return "-"
    lo, hi = min(xs), max(xs)
    return fmt.format(lo) if lo == hi else f"{fmt.format(lo)} to {fmt.format(hi)}"


def _ci(ci, scale=1.0, fmt="{:.2f}", unit=""):
    """A figure's 95 % interval as the referee gave it (``<key>_ci95``): `` (lo-hi)``."""
    from fdd_harness.scoring import Interval

    iv = Interval.from_dict(ci)
    return "" if iv is None else \
        f" ({fmt.format(iv.low * scale)}-{fmt.format(iv.high * scale)}{unit})"


def _ci_pct(ci):
    """A share's interval in per cent: `` (25-84 %)``."""
    return _ci(ci, 100, "{:.0f}", " %")


def _pct(x, ci=None):
    return "-" if x is None else f"{100 * x:.0f} %" + _ci(ci, 100, "{:.0f}")


def _d(stats, key):
    """A statistic of a distribution, with its interval where the referee gives one (the
    delay percentiles' ``p50_ci95``, ``p95_ci95``)."""
    return "-" if not stats else f"{stats[key]:.2f}" + _ci(stats.get(f"{key}_ci95"))


def _of(k, n):
    """``k of n`` with the referee's Wilson interval of the share: ``1 of 6 (3-56 %)``."""
    from fdd_harness.scoring import wilson_interval

    iv = wilson_interval(k, n)
    return f"{k} of {n}" + _ci_pct(iv and iv.as_dict())


def _per_h(x, ci=None):
    """False alarms per hour with their interval."""
    return "-" if x is None else f"{x:.1f}" + _ci(ci, fmt="{:.1f}")


def _f(x, fmt="{:.2f}"):
    return "-" if x is None else fmt.format(x)


def _table(header: list[str], rows: list[list]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


# -- sections ---------------------------------------------------------------------------------

SCENARIOS = ("paper_floating", "paper_lip", "no_fault")


def scenarios(ctx: Ctx) -> str:
    plant = Plant()
    rows = []
    for preset in PRESETS:
        for name in SCENARIOS:
            data = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
            scn = validate_mapping(_with_preset(data, preset), name)

            def measure(scn=scn, name=name, preset=preset):
                print(f"  scenario {name} ({preset}), seeds 1-5", file=sys.stderr, flush=True)
                return [run_scenario(scn, seed=s, plant=plant).summary for s in SEEDS]
            sums = ctx.cached("scenarios", f"{name}-{preset}", measure)
            fas = ", ".join(str(s["false_alarm_count"]) for s in sums)
            fat = _rng([s["false_alarm_time_s"] for s in sums])
            agree = _rng([100 * s["agreement"] for s in sums], "{:.1f}") + " %"
            n_faults = len(sums[0]["faults"]) or 1
            for j in range(n_faults):
                fr = [s["faults"][j] for s in sums] if sums[0]["faults"] else []
                fault = (f"{fr[0]['surface']} {fr[0]['kind']} [{fr[0]['start_s']:g}, "
                         f"{fr[0]['end_s']:g}]") if fr else "none"
                iso = ", ".join(str(r["isolated_as"] or "missed") for r in fr) or "-"
                clear = [r["time_to_clear_s"] for r in fr]
                never = sum(c is None for c in clear) if fr else 0
                rows.append([
                    preset, name, fault, iso, _rng([r["detection_delay_s"] for r in fr]),
                    _rng(clear) + (f" ({never} never)" if never else ""),
                    _rng([r["estimate_rms_deg"] for r in fr]),
                    _rng([r["capacity_db"] for r in fr]),
                    f"{fas}; {fat}" if j == 0 else "", agree if j == 0 else ""])
    return _table(["preset", "scenario", "fault", "first declaration (seeds 1-5)",
                   "delay (s)", "time to clear (s)", "estimate RMS (deg)", "capacity (dB)",
                   "false alarms (count; time s)", "agreement"], rows)


PAPER_SWEEPS = ("noise_aileron", "noise_elevator", "noise_aileron_wide",
                "noise_elevator_wide", "detection_stats")


def paper_sweeps(ctx: Ctx) -> str:
    rows = []
    for name in PAPER_SWEEPS:
        for preset in PRESETS:
            s, _, _ = ctx.sweep("paper_sweeps", name, preset)
            for surf, st in s["surfaces"].items():
                if surf == "all" and len(s["surfaces"]) == 2:
                    continue
                tol = "-"
                ns = (s.get("noise_study") or {}).get(surf)
                if ns:
                    ours, p = ns["tolerable_noise"], ns["paper"]
                    tol = ("not reached" if ours is None else
                           f"{ours['velocity_mps']:.2f} m/s, {ours['angle_deg']:.2f} deg, "
                           f"{ours['rate_dps']:.2f} deg/s")
                    tol += (f"; {p['velocity_mps']} m/s, {p['angle_deg']} deg, "
                            f"{p['rate_dps']} deg/s")
                d = st["delay_s"]
                rows.append([
                    f"{name} ({surf})", preset, st["faults"],
                    _pct(st["detection_rate"], st.get("detection_rate_ci95")),
                    _pct(st["misisolation_rate"], st.get("misisolation_rate_ci95")),
                    st["standing_at_onset"],
                    f"{_d(d, 'p50')} / {_d(d, 'p95')} / {_d(d, 'max')}",
                    _per_h(s["false_alarms_per_hour"], s.get("false_alarms_per_hour_ci95")),
                    _f(s["false_alarm_time_fraction"] and 100 * s["false_alarm_time_fraction"],
                       "{:.2f} %"),
                    _d(st["estimate_rms_deg"], "max"), _d(st["capacity_db"], "max"), tol,
                    f"{s.get('lost', 0)} / {s['failed']}"])
    return _table(["sweep", "preset", "faults", "detection", "misisolation",
                   "standing at onset", "delay p50 / p95 / max (s)", "false alarms per hour",
                   "false-alarm time", "RMS max (deg)", "capacity max (dB)",
                   "tolerable noise (ours; paper)", "lost / failed runs"], rows)


def _label_turbulence(v) -> str:
    return "none" if v in (None, "None", "") else ast.literal_eval(str(v))["severity"]


def _label_wind(v) -> str:
    vec = ast.literal_eval(str(v))
    return f"{math.hypot(vec[0], vec[1]):.0f} m/s"


def _label_manoeuvre(v) -> str:
    sched = ast.literal_eval(str(v))
    first = sched[0]
    if "roll_deg" in first:
        return f"turn {first['roll_deg']:+g} deg"
    if "altitude_m" in first:
        return "climb 40 m" if first["altitude_m"] > 300 else "descend 40 m"
    return f"speed to {first['airspeed_mps']:g} m/s"


ENV_SWEEPS = {"turbulence": ("environment.turbulence", _label_turbulence),
              "wind": ("environment.wind_ned_mps", _label_wind),
              "manoeuvres": ("autopilot.schedule", _label_manoeuvre)}


def environment(ctx: Ctx) -> str:
    from fdd_harness.scoring import score_sweep

    rows = []
    for name, (key, label) in ENV_SWEEPS.items():
        for preset in PRESETS:
            _, runs, _ = ctx.sweep("environment", name, preset)
            groups: dict[str, list] = {}
            for r in runs:
                groups.setdefault(label(r.get(key)), []).append(r)
            for cond in sorted(groups):
                s = score_sweep(groups[cond])
                st = s["surfaces"].get("all")
                d = st["delay_s"] if st else None
                frac = s["false_alarm_time_fraction"]
                rows.append([
                    name, cond, preset, st["faults"] if st else 0,
                    _pct(st["detection_rate"], st["detection_rate_ci95"]) if st else "-",
                    _pct(st["misisolation_rate"], st["misisolation_rate_ci95"]) if st else "-",
                    f"{_d(d, 'p50')} / {_d(d, 'p95')}",
                    _per_h(s["false_alarms_per_hour"], s["false_alarms_per_hour_ci95"]),
                    "-" if frac is None else f"{100 * frac:.2f} %",
                    f"{s['fault_free_runs_with_false_alarm']} of {s['fault_free_runs']}"])
    return _table(["sweep", "condition", "preset", "faults", "detection", "misisolation",
                   "delay p50 / p95 (s)", "false alarms per hour", "false-alarm time",
                   "fault-free runs with a false alarm"], rows)


DETECTOR_SWEEPS = ("compare_noise_aileron", "compare_noise_elevator", "compare_detection",
                   "dual_fault", "thresholds")


def detectors(ctx: Ctx) -> str:
    rows, tradeoffs = [], {}
    for name in DETECTOR_SWEEPS:
        s, _, _ = ctx.sweep("detectors", name)
        for r in s["comparison"]:
            dual = "-" if r["dual_isolation_rate"] is None else \
                (f"{_pct(r['dual_isolation_rate'], r.get('dual_isolation_rate_ci95'))} "
                 f"({_f(r['dual_delay_p50_s'])}{_ci(r.get('dual_delay_p50_s_ci95'))})")
            frac = r["false_alarm_time_fraction"]
            rows.append([
                name, f"{r['detector']} ({r['method']})", f"{r['faults']} ({r['ok_runs']})",
                _pct(r["detection_rate"], r.get("detection_rate_ci95")),
                _pct(r["misisolation_rate"], r.get("misisolation_rate_ci95")),
                f"{_f(r['delay_p50_s'])}{_ci(r.get('delay_p50_s_ci95'))} / "
                f"{_f(r['delay_p95_s'])}{_ci(r.get('delay_p95_s_ci95'))}",
                _per_h(r["false_alarms_per_hour"], r.get("false_alarms_per_hour_ci95")),
                "-" if frac is None else f"{100 * frac:.2f} %", dual,
                _f(r["us_per_step"], "{:.1f}")])
        if s.get("tradeoff"):
            tradeoffs[name] = s["tradeoff"]
    out = [_table(["sweep", "detector (method)", "faults (ok runs)", "detection",
                   "misisolation", "delay p50 / p95 (s)", "false alarms per hour",
                   "false-alarm time", "both faulty: isolated (delay p50 s)",
                   "us per step"], rows)]
    for name, tr in tradeoffs.items():
        trows = []
        for det, points in tr.items():
            for p in points:
                k, v = next(iter(p["settings"].items()))
                trows.append([det, f"{k} = {v:g}", p["runs"],
                              _pct(p["detection_rate"], p.get("detection_rate_ci95")),
                              f"{_f(p['delay_p50_s'])}{_ci(p.get('delay_p50_s_ci95'))} / "
                              f"{_f(p['delay_p95_s'])}{_ci(p.get('delay_p95_s_ci95'))}",
                              _per_h(p["false_alarms_per_hour"],
                                     p.get("false_alarms_per_hour_ci95"))])
        out += [f"Trade-off (`{name}`): each detector's threshold, its delay and false "
                "alarms.", _table(["detector", "setting", "runs", "detection",
                                   "delay p50 / p95 (s)", "false alarms per hour"], trows)]
    return "\n\n".join(out)


def _fault_class(row) -> str:
    return f"{row['f0_surface']} {str(row['f0_kind']).replace('_', ' ')}"


def reconfiguration(ctx: Ctx) -> str:
    import pandas as pd

    from fdd_harness.rows import flatten
    from fdd_harness.scoring import score_flights

    _, _, on_dir = ctx.sweep("reconfiguration", "reconfiguration_on")
    _, _, off_dir = ctx.sweep("reconfiguration", "reconfiguration_off")

    def read_runs(folder: Path) -> pd.DataFrame:
        return pd.DataFrame([flatten(r) for r in read_records(folder / "runs.jsonl")])

    def flights(df):
        return [{k: (None if isinstance(v, float) and math.isnan(v) else v)
                 for k, v in r.items() if k.startswith("flight_")}
                for r in df.to_dict("records")]

    on, off = read_runs(on_dir), read_runs(off_dir)
    rows = []
    classes = sorted({_fault_class(r) for _, r in on.iterrows()})
    for cls in [*classes, "all"]:
        def pick(df, c=cls):
            return df if c == "all" else df[[_fault_class(r) == c for _, r in df.iterrows()]]
        a, b = score_flights(flights(pick(off))), score_flights(flights(pick(on)))
        if not a or not b:
            continue
        ts = b["time_to_stable_s"]
        rows.append([cls, b["runs"], f"{a['lost']}{_ci_pct(a.get('lost_rate_ci95'))}",
                     f"{b['lost']}{_ci_pct(b.get('lost_rate_ci95'))}",
                     f"{_d(a['peak_bank_deg'], 'p95')} / {_d(b['peak_bank_deg'], 'p95')}",
                     f"{_d(a['peak_pitch_deg'], 'p95')} / {_d(b['peak_pitch_deg'], 'p95')}",
                     _d(b["altitude_lost_m"], "p50"),
                     f"{_d(ts, 'p50')} / {_d(ts, 'max')} ({b['never_stable']} never)"])
    return _table(["fault", "runs", "lost without", "lost with",
                   "peak bank p95 (deg) without / with", "peak pitch p95 (deg) without / with",
                   "altitude lost p50 (m) with", "declaration to stable p50 / max (s) with"],
                  rows)


#: The robust preset as it stood before the hardening of the worst-case-search issue (commit
#: ccfca9a): the settings that reproduce it exactly on today's code (the "before" column).
BEFORE_HARDENING = {"confirm_samples_per_mps": 0.0, "turbulence_reference_airspeed_mps": 0.0}
#: The robust preset hardened but before the gate and the confirmation read the turbulence
#: by the airspeed (commit 5197fae): the envelope's middle column.
BEFORE_AIRSPEED = {"turbulence_reference_airspeed_mps": 0.0}
#: The envelope table's columns: (label, heading, the settings over today's robust preset).
ENVELOPE_COLUMNS = (("before", "before (robust of ccfca9a)", BEFORE_HARDENING),
                    ("hardened", "hardened (robust of 5197fae)", BEFORE_AIRSPEED),
                    ("after", "after (robust today)", None))
#: The envelope sweeps measured here: the held-out pair (other seeds than the tuning pair
#: ``envelope_fault_free`` and ``envelope_faults`` the hardening was chosen on; never used to
#: choose anything). What the tuning flights gave is in docs/estimator.md.
ENVELOPE = {"held out": ("envelope_fault_free_holdout", "envelope_faults_holdout")}
#: A second held-out fault-free set (another seed), flown with the shipped preset only: with the
#: first, each turbulence severity is flown at least 6 h.
ENVELOPE_FREE_B = "envelope_fault_free_holdout_b"
AILERONS = ("aileron", "right_aileron", "left_aileron")


def _wings_level_aircraft(ctx: Ctx) -> Path:
    """The default aircraft without its reconfigured law's bank (``pitch_by_bank``): the
    reconfiguration as it stood before it, written once into the cache (a resumed sweep must
    find the same folder)."""
    from fdd_harness.aircraft import DEFAULT_AIRCRAFT, load_aircraft

    folder = ctx.cache / "envelope" / f"{DEFAULT_AIRCRAFT}_wings_level"
    if not folder.exists():
        tmp = folder.with_name(folder.name + ".part")
        shutil.rmtree(tmp, ignore_errors=True)
        shutil.copytree(load_aircraft(DEFAULT_AIRCRAFT).folder, tmp)
        spec = yaml.safe_load((tmp / "aircraft.yaml").read_text())
        del spec["reconfiguration"]["pitch_by_bank"]
        (tmp / "aircraft.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))
        tmp.rename(folder)
    return folder


def _severity(r: dict) -> str:
    v = r.get("environment.turbulence.severity", "unset")
    if v == "unset":
        v = r.get("environment.turbulence")
        v = None if v in (None, "None", "") else (v.get("severity") if isinstance(v, dict)
                                                  else _label_turbulence(v))
    return v or "still air"


def _lost(runs: list[dict], surfaces: tuple[str, ...]) -> tuple[int, int]:
    """Lost aircraft among the runs whose fault is on one of ``surfaces``, and their count."""
    sel = [r for r in runs if r["faults"] and r["faults"][0]["surface"] in surfaces]
    return sum(r["status"] == "lost" for r in sel), len(sel)


#: how far the command must leave a stuck surface before the fault shows (deg), and how many
#: of the slowest held-out detections are flown again to show it
VISIBLE_DEG = 0.5
SLOWEST = 8
#: the window after the onset over which the command's distance from the surface is averaged
FIRST_S = 5.0


def _columns_of(surface: str) -> tuple[str, str]:
    """The time series' command and true-position columns of a faulted surface."""
    side = "" if surface in ("aileron", "elevator") else f"{surface.split('_')[0]}_"
    name = "elevator" if surface == "elevator" else "aileron"
    return f"{side}{name}_cmd_deg", f"{side}{name}_actual_deg"


def _slowest(ctx: Ctx, sweep: str, runs: list[dict]) -> str:
    """The slowest (and missed) detections of a held-out fault sweep flown again: when the
    command first left the stuck surface by ``VISIBLE_DEG`` (before that, a surface locked
    where the autopilot holds it flies as a healthy one), and the delay counted from then."""
    import numpy as np

    from fdd_harness.experiments.sweep import load_sweep

    def key(r):
        d = r["faults"][0].get("delay_s") if r["faults"] else None
        return math.inf if d is None else d

    picked = sorted((r for r in runs if r["status"] == "ok" and r["faults"]), key=key,
                    reverse=True)[:SLOWEST]

    def measure():
        _, expanded = load_sweep(ROOT / "scenarios" / "sweeps" / f"{sweep}.yaml")
        by_run = {e["run"]: e for e in expanded}
        out = []
        for r in picked:
            print(f"  slowest: {sweep} run {r['run']}", file=sys.stderr, flush=True)
            e = by_run[r["run"]]
            res = run_scenario(validate_mapping(e["scenario"], f"{sweep} run {r['run']}",
                                                allow_zero_noise=True))
            f = e["scenario"]["faults"][0]
            cmd_col, pos_col = _columns_of(f["surface"])
            t = np.asarray(res.frame["t_s"])
            apart = np.abs(np.asarray(res.frame[cmd_col]) - np.asarray(res.frame[pos_col]))
            after = (t >= f["start_s"]) & (apart > VISIBLE_DEG)
            seen = float(t[after][0] - f["start_s"]) if after.any() else None
            first = (t >= f["start_s"]) & (t < f["start_s"] + FIRST_S)
            rms = float(np.sqrt(np.mean(apart[first] ** 2))) if first.any() else None
            fs = res.summary["faults"][0]
            tb = e["scenario"]["environment"].get("turbulence")
            out.append({"run": r["run"], "fault": f, "delay_s": fs["delay_s"],
                        "isolated_as": fs["isolated_as"], "visible_after_s": seen,
                        "rms_first_deg": rms,
                        "airspeed_mps": float(np.asarray(res.frame["true_airspeed_mps"])[
                            np.searchsorted(t, f["start_s"])]),
                        "turbulence": tb["severity"] if tb else "still air"})
        return out

    rows = []
    for x in ctx.cached("envelope", f"{sweep}-slowest", measure):
        f = x["fault"]
        what = f.get("position_deg", f.get("amplitude_deg"))
        d, v = x["delay_s"], x["visible_after_s"]
        rows.append([x["run"], f"{f['surface']} {f['kind']}" + ("" if what is None
                                                                else f" {what:g} deg"),
                     f"{x['airspeed_mps']:.1f}", x["turbulence"],
                     "missed" if d is None else f"{d:.2f} ({x['isolated_as']})",
                     "never" if v is None else f"{v:.2f}",
                     "-" if d is None or v is None else f"{d - v:.2f}",
                     "-" if x["rms_first_deg"] is None else f"{x['rms_first_deg']:.2f}"])
    return _table(["run", "fault", "airspeed at the onset (m/s)", "turbulence",
                   "delay from the onset (s)",
                   f"command {VISIBLE_DEG:g} deg from the surface after (s)",
                   "delay from then (s)",
                   f"RMS command - surface over the first {FIRST_S:g} s (deg)"], rows)


def envelope(ctx: Ctx) -> str:
    from fdd_harness.scoring import score_sweep

    rows = []
    labels = [label for label, _, _ in ENVELOPE_COLUMNS]
    shipped = {}  # per split, the shipped preset's (fault-free, fault) runs
    for split, (free, faulty) in ENVELOPE.items():
        res = {}
        for label, _, fdd in ENVELOPE_COLUMNS:
            _, ff, _ = ctx.sweep("envelope", free, fdd=fdd, label=label if fdd else None)
            _, fr, _ = ctx.sweep("envelope", faulty, fdd=fdd, label=label if fdd else None)
            res[label] = (ff, fr)
        shipped[split] = res["after"]

        def fa(runs, sev):
            s = score_sweep([r for r in runs if _severity(r) == sev])
            return (s["false_alarms_per_hour"], s["false_alarm_count"], s["flown_h"],
                    s["false_alarms_per_hour_ci95"])

        def delay(runs, sev):
            sel = [r for r in runs if sev is None or _severity(r) == sev]
            st = score_sweep(sel)["surfaces"].get("all") if sel else None
            return st and st["delay_s"], st

        def cells(fn, *a, res=res):
            return [fn(res[k][0 if fn is fa else 1], *a) for k in labels]

        for sev, target in (("light", "at most 0.5"), ("moderate", "at most 0.5")):
            rows.append([split, f"fault-free false alarms per flown hour, {sev} turbulence",
                         target, *(f"{_per_h(c[0], c[3])}, {c[1]} in {c[2]:.1f} h"
                                   for c in cells(fa, sev))])
        for sev, target in (("still air", "at most 1.5"), ("light", "at most 1.5"),
                            ("moderate", "at most 1.5")):
            rows.append([split, f"delay p95 (s), {sev}", target,
                         *("-" if c[1] is None else f"{_d(c[0], 'p95')}, {c[1]['faults']} "
                           f"faults, {_pct(c[1]['detection_rate'], c[1]['detection_rate_ci95'])}"
                           " detected" for c in cells(delay, sev))])
        rows.append([split, "delay p50 / max (s), every single fault", "at most 0.5 / 5",
                     *("-" if c[0] is None else f"{_d(c[0], 'p50')} / {c[0]['max']:.2f}"
                       for c in cells(delay, None))])
        for what, surfaces, target in (("aileron", AILERONS, "no more than before"),
                                       ("elevator", ("elevator",), "at most 10 %")):
            rows.append([split, f"aircraft lost with reconfiguration, single {what} faults",
                         target, *(_of(*c) for c in cells(_lost, surfaces))])
        scored = [score_sweep(res[k][1]) for k in labels]
        rows.append([split, "false alarms per flown hour in the fault sweep (before onsets, "
                     "after clears)", "-",
                     *(_per_h(b["false_alarms_per_hour"], b["false_alarms_per_hour_ci95"])
                       for b in scored)])
    main = _table(["flights", "measure", "target", *(h for _, h, _ in ENVELOPE_COLUMNS)], rows)

    # the shipped preset on both held-out fault-free sets: each severity on at least 6 h
    free, faulty = ENVELOPE["held out"]
    ff_a, banked = shipped["held out"]  # flown above: the "after" column
    _, ff_b, _ = ctx.sweep("envelope", ENVELOPE_FREE_B)
    both = ff_a + ff_b
    sev_rows = []
    for sev in ("light", "moderate"):
        s = score_sweep([r for r in both if _severity(r) == sev])
        sev_rows.append([f"fault-free false alarms per flown hour, {sev} turbulence",
                         "at most 0.5 on at least 6 h",
                         f"{_per_h(s['false_alarms_per_hour'], s['false_alarms_per_hour_ci95'])}"
                         f", {s['false_alarm_count']} in {s['flown_h']:.1f} h"])
    free_table = _table(["measure (robust today; `envelope_fault_free_holdout` and `_b`, "
                         f"{len(both)} flights)", "target", "measured"], sev_rows)

    # the reconfigured law with a stuck elevator: wings level (before its bank) and banked
    _, wl, _ = ctx.sweep("envelope", faulty, label="wings-level",
                         base={"aircraft": str(_wings_level_aircraft(ctx))})

    def elevator(runs):
        kept = [r.get("flight") or {} for r in runs if r["status"] != "lost" and r["faults"]
                and r["faults"][0]["surface"] == "elevator"]

        def largest(key):
            v = [f[key] for f in kept if f.get(key) is not None]
            return f"{max(v):.1f}" if v else "-"

        return [_of(*_lost(runs, ("elevator",))), largest("peak_pitch_deg"),
                largest("peak_bank_deg"), _of(*_lost(runs, AILERONS))]

    law_table = _table(["reconfigured law (robust today, `envelope_faults_holdout`)",
                        "elevator faults lost (target: at most 10 %)",
                        "largest pitch of the kept ones (deg; limit 45)",
                        "largest bank of the kept ones (deg; limit 75)",
                        "aileron faults lost"],
                       [["wings level (the aircraft without `pitch_by_bank`)", *elevator(wl)],
                        ["banked (`pitch_by_bank`, shipped)", *elevator(banked)]])
    return "\n\n".join([main, "Each turbulence severity on both held-out fault-free sets (the "
                         "second, `envelope_fault_free_holdout_b.yaml`, another seed, flown "
                         "with the shipped preset only):", free_table,
                         "The reconfigured law with a stuck elevator (`docs/autopilot.md`, "
                         "\"Reconfiguration\"): the same held-out fault sweep flown with the "
                         "aircraft's bank law removed, beside the shipped one:", law_table,
                         f"The {SLOWEST} slowest or missed detections of the held-out fault "
                         "sweep (shipped preset), flown again: a surface stuck where the "
                         "autopilot holds it flies as a healthy one until the command leaves "
                         "it, so the delay is also counted from when the command first stood "
                         f"{VISIBLE_DEG:g} deg from the stuck surface:",
                         _slowest(ctx, faulty, banked)])


SEARCHES = ("false_alarms_fault_free", "slowest_detection", "lost_with_reconfiguration")


def _short(values: dict) -> str:
    keep = []
    for k, v in values.items():
        parts = k.split(".")
        name = k if k.startswith("faults") else (
            ".".join(parts[-2:]) if parts[-1].isdigit() else parts[-1])
        if isinstance(v, float):
            keep.append(f"{name} {v:.3g}")
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            f = v[0]
            size = f.get("position_deg", f.get("amplitude_deg", ""))
            keep.append(f"{f.get('surface')} {f.get('kind')} {size}".strip())
        else:
            keep.append(f"{name} {v}")
    return "; ".join(keep)


def _stream_rates(r) -> str:
    """A search stream's false alarms per flown hour and lost share, with intervals."""
    if not r:
        return "-"
    lost = (f"{r['lost']} of {r['flights_past_onset']}{_ci_pct(r['lost_rate_ci95'])}"
            if r["flights_past_onset"] else "-")
    return f"{_per_h(r['false_alarms_per_hour'], r['false_alarms_per_hour_ci95'])}; {lost}"


def search(ctx: Ctx) -> str:
    rows, worst = [], []
    for name in SEARCHES:
        out = {}
        for label, fdd in (("before", BEFORE_HARDENING), ("after", None)):
            s, folder = ctx.search("search", name, fdd=fdd, label=label if fdd else None)
            out[label] = s
            if label == "after" and name == SEARCHES[0]:
                img = ROOT / "docs" / "images" / "search_convergence.png"
                shutil.copyfile(folder / "plots" / "convergence.png", img)
        for label in ("before", "after"):
            s = out[label]
            obj = s["objective"]
            direction = "maximize" if "maximize" in obj else "minimize"
            passed = s["passed_baseline_at_trial"]
            c = s["counts"]["search"]
            rows.append([f"`{name}`", label, f"{direction} {obj[direction]}",
                         s["trials"], _f(s["final_worst"]["search"]),
                         _f(s["final_worst"]["random"]),
                         "never" if passed is None else f"trial {passed}",
                         f"{c['ok']} / {c['lost']} / {c['failed']}",
                         _stream_rates((s.get("rates") or {}).get("random")),
                         _f(s["trials_per_s"], "{:.2f}")])
            if s["worst"]:
                w = s["worst"][0]
                worst.append([f"`{name}`", label, _f(w["value"]),
                              f"{w['sampler']} {w['trial']}", w["status"],
                              _short(w["values"]) + f"; seed {w['seed']}"])
    return "\n\n".join([
        _table(["search", "preset", "objective", "trials (each)", "optimiser's worst",
                "random's worst (same budget)", "optimiser passes random's final worst",
                "optimiser's trials ok / lost / failed",
                "random's false alarms per hour; lost of those past an onset",
                "trials per s"], rows),
        "The worst flight each search found (`fdd-harness run DIR/worst/01.yaml` flies it "
        "again to the same value):",
        _table(["search", "preset", "value", "found by (trial)", "status", "the flight"],
               worst),
        "![convergence](images/search_convergence.png)"])


ALFA_DIR = ROOT.parent / "shared" / "data" / "alfa"
ALFA_TYPES = (("rudder_hard_over", "rudder hard-over"),
              ("rudder_stuck", "rudder stuck at neutral (with the left aileron)"),
              ("elevator_stuck", "elevator stuck"), ("one_aileron_stuck", "one aileron stuck"),
              ("both_ailerons_stuck", "both ailerons stuck"), ("engine_off", "engine off"))
#: the ICRA 2019 paper's own figures (its Table I, its own 22 flights): quoted, not measured
ALFA_PUBLISHED = {"rudder_hard_over": "rudder 0.21 / 0.25 s (3)",
                  "rudder_stuck": "rudder+aileron 3.48 s (1)",
                  "elevator_stuck": "0.36 / 0.36 s (2)",
                  "one_aileron_stuck": "aileron 3.31 / 5.6 s (4)",
                  "both_ailerons_stuck": "(in aileron)", "engine_off": "2.28 / 3.37 s (7)"}


#: The ALFA benchmark's variants beside the default (docs/alfa.md, "Thresholds"): each one
#: change undone, and both (the benchmark as it stood before them).
ALFA_VARIANTS = (
    ("before: raw aileron term, thresholds at the largest healthy value x 1.1",
     "before", {"threshold_rule": "largest", "sequential": {"aileron_about_trim": False}}),
    ("the aileron about its trim, thresholds at the largest healthy value x 1.1",
     "trim_largest", {"threshold_rule": "largest"}),
    ("raw aileron term, thresholds for 0.3 false alarms an hour", "raw_tail",
     {"sequential": {"aileron_about_trim": False}}),
    ("the aileron about its trim, thresholds for 1.0 false alarm an hour", "trim_tail_1",
     {"design_false_alarms_per_hour": 1.0}))


def alfa_before_after(s, variant) -> str:
    """``alfa_sequential``'s headline figures, the default against each variant, all held
    out (leave one flight out)."""
    rows = []

    def row(label, summ):
        d = summ["detectors"]["alfa_sequential"]
        one = d["by_failure"].get("one_aileron_stuck", {})
        delay = (f", {_f(one['mean_delay_s'])} / {_f(one['max_delay_s'])} s"
                 if one.get("mean_delay_s") is not None else "")
        fa = _per_h(d["false_alarms_per_hour"], d.get("false_alarms_per_hour_ci95"))
        rows.append([label, f"{d['false_alarms']} ({fa} / h)",
                     " / ".join(f"{_f(d[k])}{_ci(d.get(k + '_ci95'))}"
                                for k in ("precision", "recall", "accuracy")),
                     f"{one.get('detected', '-')} / {one.get('isolated', '-')}{delay}",
                     f"{_f(d['mean_detection_s'])} / {_f(d['max_detection_s'])} s"])
    for label, name, settings in ALFA_VARIANTS:
        row(label, variant(name, {"detectors": ["alfa_sequential"], **settings}))
    row("**the default: the aileron about its trim, thresholds for "
        f"{s['settings']['design_false_alarms_per_hour']:g} false alarms an hour**", s)
    return ("`alfa_sequential` before and after the trim and the design-rate thresholds "
            "(docs/alfa.md, \"Thresholds\"), each on the same 25 flights, leave one flight "
            "out:\n\n"
            + _table(["variant", "false alarms in healthy flight", "precision / recall / "
                      "accuracy (ICRA counts)", "one aileron stuck: detected / isolated, mean "
                      "/ max", "mean / max detection time"], rows))


def alfa(ctx: Ctx) -> str:
    """The ALFA benchmark's per-failure table for every detector, its headline figures and
    protocol, and the simulation-against-reality table; the summary figure is copied to
    docs/images/alfa_summary.png."""
    if not ALFA_DIR.is_dir():
        return f"Not measured: `{ALFA_DIR}` is absent on this machine."

    def benchmark():
        import fdd_harness as fh

        out = ctx.folder("alfa", "benchmark")
        print(f"  alfa benchmark {ALFA_DIR} -> {out}", file=sys.stderr, flush=True)
        return fh.alfa_benchmark(ALFA_DIR, out)

    def sim():
        f = ctx.folder("alfa", "sim_vs_real_out.json")
        print("  scripts/sim_vs_real.py --full-rate", file=sys.stderr, flush=True)
        res = subprocess.run([sys.executable, str(ROOT / "scripts" / "sim_vs_real.py"),
                              "--full-rate", "--json", str(f)], cwd=ROOT,
                             capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"scripts/sim_vs_real.py failed:\n{res.stderr[-2000:]}")
        return json.loads(f.read_text())

    def variant(name, settings):
        def run():
            import fdd_harness as fh

            print(f"  alfa benchmark {ALFA_DIR} ({name})", file=sys.stderr, flush=True)
            return fh.alfa_benchmark(ALFA_DIR, None, settings=settings, plots=False)
        return ctx.cached("alfa", f"summary_{name}", run)

    s = ctx.cached("alfa", "summary", benchmark)
    fig = ctx.folder("alfa", "benchmark") / "plots" / "summary.png"
    if fig.exists():
        shutil.copyfile(fig, ROOT / "docs" / "images" / "alfa_summary.png")
    dets = list(s["detectors"])
    det = s["detectors"]
    out = [f"Protocol: {s['protocol']}. {s['flights_scored']} flights, "
           f"{s['healthy_h']:.3f} h of healthy flight."]
    rows = []
    for key, label in ALFA_TYPES:
        cells, n = [], None
        for d in dets:
            b = det[d]["by_failure"].get(key)
            if b is None:
                cells.append("-")
                continue
            n = b["n"]
            delay = (f", {_f(b['mean_delay_s'])} / {_f(b['max_delay_s'])} s"
                     if b["mean_delay_s"] is not None else "")
            cells.append(f"{b['detected']}{_ci_pct(b.get('detection_rate_ci95'))}"
                         f" / {b['isolated']}{delay}")
        if n is not None:
            rows.append([label, n, *cells, ALFA_PUBLISHED[key]])
    out.append(_table(["failure type", "n", *(f"`{d}`: detected / isolated, mean / max delay"
                                              for d in dets),
                       "published RLS (its own flights), mean / max"], rows))
    rows = [
        ["false alarms in healthy flight (per hour)",
         *(f"{det[d]['false_alarms']}, "
           f"{_per_h(det[d]['false_alarms_per_hour'], det[d].get('false_alarms_per_hour_ci95'))}"
           " / h" for d in dets), "-"],
        ["precision / recall / accuracy (ICRA counts)",
         *(" / ".join(f"{_f(det[d][k])}{_ci(det[d].get(k + '_ci95'))}"
                      for k in ("precision", "recall", "accuracy")) for d in dets),
         "0.88 / 0.88 / 0.86"],
        ["the same, counting only isolated failures",
         *(" / ".join(f"{_f(det[d]['isolating'][k])}{_ci(det[d]['isolating'].get(k + '_ci95'))}"
                      for k in ("precision", "recall", "accuracy")) for d in dets),
         "(does not isolate)"],
        ["mean / max detection time (any declaration)",
         *(f"{_f(det[d]['mean_detection_s'])} / {_f(det[d]['max_detection_s'])} s"
           for d in dets), "2.02 / 5.6 s"]]
    out.append(_table(["", *(f"`{d}`" for d in dets), "published RLS (22 flights)"], rows))
    out.append(alfa_before_after(s, variant))
    sv = ctx.cached("alfa", "sim_vs_real", sim)
    heads = {"full_rate_0.01s": "full rate (0.01 s)", "exact_0.1s": "10 Hz, every channel exact",
             "degraded_alfa_0.1s": "degraded to ALFA's logging"}
    keys = [k for k in heads if k in sv]
    types = sorted({t for k in keys for t in sv[k]["by_type"]})
    rows = []
    for t in types:
        cells = []
        for k in keys:
            b = sv[k]["by_type"].get(t)
            cells.append("-" if b is None else f"{b['detected']}/{b['n']}"
                         f"{_ci_pct(b.get('detection_rate_ci95'))}, "
                         f"{_f(b['mean_delay_s'])} / {_f(b['max_delay_s'])} s")
        rows.append([t, *cells])
    rows.append(["false alarms before the onsets",
                 *(str(sv[k]["false_alarms_before_onset"]) for k in keys)])
    out.append("Simulation against reality: `alfa_sequential` on JSBSim flights "
               "(`aircraft/arcaa_uas` at 20 m/s, each failure type on 3 flights, the model and "
               "thresholds from 4 healthy flights; `scripts/sim_vs_real.py --full-rate`, "
               "`docs/alfa.md`, \"Simulation against reality\"), at the simulation's rate, at "
               "ALFA's 10 Hz with every channel exact, and degraded to ALFA's logging:")
    out.append(_table(["simulated failure", *(heads[k] + ": detected, mean / max delay"
                                              for k in keys)], rows))
    return "\n\n".join(out)


def twin(ctx: Ctx) -> str:
    """The Carbon Z twin against the real flights (fdd-harness alfa twin): window R^2 per axis
    against the ARX model's, and each failure type's delays on the twin and on the real
    flights; its two figures copied to docs/images/."""
    if not ALFA_DIR.is_dir():
        return f"Not measured: `{ALFA_DIR}` is absent on this machine."

    def measure():
        import fdd_harness as fh

        out = ctx.folder("twin", "alfa_twin")
        print(f"  alfa twin {ALFA_DIR} -> {out}", file=sys.stderr, flush=True)
        return fh.alfa_twin(ALFA_DIR, out, flights_per_type=6)

    s = ctx.cached("twin", "summary", measure)
    for name in ("window_r2", "failure_types"):
        fig = ctx.folder("twin", "alfa_twin") / "plots" / f"{name}.png"
        if fig.exists():
            shutil.copyfile(fig, ROOT / "docs" / "images" / f"twin_{name}.png")
    out = [f"{len(s['flights'])} flights; the twin calibrated on "
           f"{len(s['flights_calibrated_on'])} of them (`aircraft/carbonz_t28/"
           f"calibration_fit.yaml`), the ARX model identified on the same ones. Drive: "
           f"{s['commands']}."]
    rows = []
    for title, key in (("every flight", "axes"),
                       ("not calibrated on", "axes_not_calibrated_on")):
        for ax, per_w in (s.get(key) or {}).items():
            for w, v in per_w.items():
                rows.append([title, ax, f"{w} s", _f(v["twin_r2"]), _f(v["arx_r2"]), v["n"],
                             v["windows"]])
    out.append(_table(["flights", "axis", "window", "twin R^2", "ARX free-run R^2", "rows",
                       "windows"], rows))
    ft = s["failure_types"]
    tf = ft["twin_flights"]
    out.append(f"Each ALFA failure type on the twin: {tf['per_type']} flights each (seed "
               f"{tf['seed']}), {tf['duration_s']:g} s, the failure at {tf['onset_s']} s for "
               f"{tf['failure_s']:g} s, {tf['air']}, {tf['logging']}; `{ft['detector']}` at "
               f"thresholds from {ft['thresholds_from']}, the real flights scored at the same "
               "thresholds (the calibration flights among them in sample).")
    rows = []
    for t, v in ft["types"].items():
        tw, rl = v["twin"], v["real"]
        rows.append([t, f"{tw['detected']} / {tw['isolated']} of {tw['n']}",
                     f"{_f(tw['mean_delay_s'])} / {_f(tw['max_delay_s'])} s",
                     f"{rl['detected']} / {rl['isolated']} of {rl['n']}",
                     f"{_f(rl['mean_delay_s'])} / {_f(rl['max_delay_s'])} s",
                     _f(v["delay_ratio_twin_to_real"])])
    out.append(_table(["failure type", "twin: detected / isolated", "twin: mean / max delay",
                       "real: detected / isolated", "real: mean / max delay",
                       "delay ratio twin / real"], rows))
    out.append("![twin R^2](images/twin_window_r2.png)\n\n"
               "![failure types](images/twin_failure_types.png)")
    return "\n\n".join(out)


#: The lean-core issue's reference commit: the speed and memory targets are ratios to it.
SPEED_REFERENCE = "c94b6d6"
#: Each benchmark and its arguments.
BENCHMARKS = {"bank": (), "detectors": (), "online": (), "plant": (), "loop": (), "search": (),
              "versus": (SPEED_REFERENCE, "--pairs", "5", "--sweep-pairs", "2"),
              "floor": ("--pairs", "5")}


def speed(ctx: Ctx) -> str:
    out = []
    for name, args in BENCHMARKS.items():
        def measure(name=name, args=args):
            print(f"  benchmark {name}", file=sys.stderr, flush=True)
            res = subprocess.run([sys.executable, str(ROOT / "benchmarks" / f"{name}.py"),
                                  *args], cwd=ROOT, capture_output=True, text=True)
            if res.returncode != 0:
                raise RuntimeError(f"benchmarks/{name}.py failed:\n{res.stderr[-2000:]}")
            load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
            return f"{res.stdout.strip()}\n(load average before it ended: {load})"
        stdout = ctx.cached("speed", name, measure)
        doc = (ROOT / "benchmarks" / f"{name}.py").read_text().split('"""')[1]
        what = " ".join(doc.split(". ")[0].split())
        call = " ".join((f"benchmarks/{name}.py", *args))
        out.append(f"`{call}`: {what}.\n\n```\n{stdout}\n```")
    return "\n\n".join(out)


@dataclass(frozen=True)
class Section:
    name: str
    title: str
    intro: str
    measure: Callable[[Ctx], str]


SECTIONS = [
    Section("scenarios", "The paper's experiments: the shipped scenarios, seeds 1 to 5", """
The scenarios at the paper's noise (0.02 m/s, 0.02 deg, 0.02 deg/s), both presets:
**paper** (the method as the paper writes it: `alpha_i` dropped, each fault filter fed the
other's latest surface estimate) and **robust** (the default; `docs/estimator.md`). "delay" is
the detection delay; "first declaration" the mode of the first declaration begun in the
fault's window; false alarms are counted and timed after the 10 s skip (`docs/scoring.md`).
The paper: delay about 0.4 s (aileron) and 0.5 s (elevator); estimate RMS under 1.05 deg
(aileron) and 0.97 deg (elevator); no false alarm shown.""", scenarios),
    Section("paper_sweeps", "The noise study and detection statistics", """
100 runs of 150 s each per sweep. The noise sweeps run as the paper ran them: the filters'
R stays at the paper's nominal noise while the true sensor noise ramps from 0 to 0.6 m/s,
0.5 deg, 0.5 deg/s (`noise_*`, bracketing the paper's tolerable noise) or to 4.5 m/s,
3.75 deg, 3.75 deg/s (`noise_*_wide`, to find our own). Tolerable noise: the first crossing
of -13.97 dB, interpolated between runs. `detection_stats`: 8 fault kinds and fault-free
flights, onsets 20 to 100 s. A lost run (the aircraft departed) counts for what it flew; a
failed run (nothing flown) is left out.""", paper_sweeps),
    Section("environment", "Real air and manoeuvres, per condition", """
The turbulence, wind and manoeuvre sweeps at 30 m/s, both presets, each condition scored
on its own rows.""", environment),
    Section("detectors", "Every detector on the same flights", """
The built-in detectors flown on the same runs of each sweep (the sweep summary's
comparison table). "us per step" is each detector's own cost per sample in these runs.""",
            detectors),
    Section("reconfiguration", "Reconfiguration: the same flights with and without", """
`reconfiguration_on` and `reconfiguration_off` fly the same faults and seeds; with
reconfiguration the autopilot flies on the estimator's verdict (`docs/usage.md`).""",
            reconfiguration),
    Section("envelope", "Across the envelope: the robust preset before and after hardening",
            """
Random flights anywhere in the envelope (`scenarios/sweeps/envelope_*.yaml`): 22-55 m/s,
150-1,300 m, light or moderate turbulence (and still air in the fault sweeps), a wind to
7 m/s a horizontal component, one gust to 5 m/s in any direction, a turn to +-30 deg, a speed
change and a climb or descent; 120 s each, 200 flights a sweep. The fault sweeps hold one
aileron or elevator fault to the end (floats 3-8 deg, locks -4 to +5 deg, a right-aileron
hard-over) with reconfiguration on. "Before" is the robust preset as it stood before the
hardening (`docs/estimator.md`, "Confirmation in turbulence"), "hardened" the preset after it
but before the gate and the confirmation read the turbulence by the airspeed (`docs/estimator.md`,
"Turbulence and the airspeed"), each flown on today's code with the settings that restore it;
"after" is the shipped preset. Both changes were chosen on the tuning sweeps
(`envelope_fault_free.yaml`, `envelope_faults.yaml`; what they gave is in `docs/estimator.md`);
the figures here are the held-out twins' (other seeds), never used to choose anything. The
targets are the detection issue's. A lost aircraft counts for what it flew. Every column flies
today's reconfigured autopilot, whose bank with a stuck elevator (`docs/autopilot.md`) was chosen
on `envelope_faults.yaml`'s elevator faults; the last table flies the held-out fault sweep
without it too.""", envelope),
    Section("search", "Worst-case search: the optimiser against random sampling", """
The shipped searches (`docs/search.md`), each with its random baseline at the same budget,
with the robust preset before the hardening and as shipped today (same spec, same seed, same
budget).""", search),
    Section("alfa", "Real flights: the ALFA dataset", """
`fdd-harness alfa benchmark ../shared/data/alfa`: 25 ALFA flights (Carbon Z T-28) imported,
every real-log detector replayed, scored as ALFA scores (`docs/alfa.md`). Every figure of
the first two tables is held out: each flight's onboard model and thresholds come from the
other flights only. The published RLS figures are the ICRA 2019 paper's own, on its own 22
flights, quoted and not reproduced; `icra2019_rls` is our implementation of that detector
as the paper's abstract and Table I describe it, scored here by the same referee.""", alfa),
    Section("twin", "The twin against the real flights", """
`fdd-harness alfa twin ../shared/data/alfa` (docs/aircraft.md, "The twin against the real
flights"): the JSBSim twin of the Carbon Z (`aircraft/carbonz_t28`) started from every healthy
2 s and 5 s window of every shared flight and driven by its logged commands, its roll, pitch
and yaw rates scored by R^2 beside the free run of the per-axis ARX model over the same rows;
then every ALFA failure type flown on the twin and scored as the real flights are.""", twin),
    Section("speed", "Speed", """
The benchmarks, each against a reference measured in the same process (a bank of three
filterpy UKFs on the same model and data, or the plant alone) or, for `versus.py`, against
the lean-core issue's reference commit by paired runs on the same machine: the ratios are what
carry across machines, the absolute figures are this machine's. That issue's targets: a whole
`run --no-plots` of `paper_lip` at most 0.5x the reference's wall time and its peak memory at
most the reference's; the paper's aileron sweep at most 0.5x; the bank at least 100x the
filterpy bank; the plant with its autopilot (the closed loop's floor) at least 0.35 of bare
JSBSim. `floor.py` says how much of a whole run any run pays whatever it flies (a 1 s flight
of the same scenario): with `versus.py`'s reference time it bounds what the 0.5x target
leaves for the flight itself.""", speed),
]


def _header(stamp: dict, commits: set[str]) -> str:
    v = versions()
    cpu = platform.processor() or platform.machine()
    older = sorted(commits - {stamp["commit"]})
    lines = [
        "# Measured results",
        "",
        "Written whole by `.venv/bin/python scripts/measure_results.py` (never edit it by "
        "hand: rerun that). Every figure is scored by the scoring contract "
        "(`src/fdd_harness/scoring.py`, `docs/scoring.md`).",
        "",
        f"- written: {dt.datetime.now(dt.UTC):%Y-%m-%d %H:%M} UTC",
        f"- code: commit {stamp['commit']}"
        + (f" with uncommitted changes ({stamp['uncommitted']})" if stamp["uncommitted"]
           else "")
        + (f"; sections measured at commits {', '.join(older)} whose src/, aircraft/, "
           "scenarios/, examples/ and benchmarks/ are this commit's" if older else ""),
        "- versions: " + ", ".join(f"{k} {val}" for k, val in v.items()),
        f"- machine: {os.cpu_count()} cores ({cpu}), Python {platform.python_version()}, "
        f"{platform.system()} {platform.release()}",
        "- seeds: each sweep's recorded seed (its file's `seed`), each scenario's seeds as "
        "named; every run here is reproduced by its command with that seed.",
        "- intervals: in brackets beside a rate or a delay percentile, its 95 % interval as "
        "the referee gives it (Wilson for shares, exact Poisson for false alarms per hour, a "
        "seeded bootstrap for delay percentiles: `docs/scoring.md`, \"Intervals\").",
        "",
        "Contents: " + ", ".join(f"[{s.title.split(':')[0]}](#{_anchor(s.title)})"
                                 for s in SECTIONS) + ".",
    ]
    return "\n".join(lines)


def _anchor(title: str) -> str:
    keep = "".join(c for c in title.lower() if c.isalnum() or c in " -")
    return keep.replace(" ", "-")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", help="sections to measure again, comma separated")
    ap.add_argument("--cache", type=Path, default=ROOT / "results" / "measure")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results.md")
    ap.add_argument("--list", action="store_true", help="list the sections and stop")
    args = ap.parse_args(argv)
    names = [s.name for s in SECTIONS]
    if args.list:
        for s in SECTIONS:
            print(f"{s.name}: {s.title}")
        return 0
    only = set(args.only.split(",")) if args.only else set()
    if only - set(names):
        ap.error(f"--only: {', '.join(sorted(only - set(names)))}: expected some of "
                 f"{', '.join(names)}")
    stamp = code_stamp()
    stamps = {"speed": stamp, "search": code_stamp(SPEED_ONLY)}
    flights_only = code_stamp(SEARCH_ONLY + SPEED_ONLY)
    ctx = Ctx(args.cache, stamp)
    parts = []
    for s in SECTIONS:
        if s.name in only and (args.cache / s.name).exists():
            shutil.rmtree(args.cache / s.name)
        print(f"section {s.name}", file=sys.stderr, flush=True)
        sctx = replace(ctx, stamp=stamps.get(s.name, flights_only))
        md = s.measure(sctx)
        parts.append(f"## {s.title}\n\n{s.intro.strip()}\n\n{md.strip()}")
    doc = _header(stamp, ctx.commits) + "\n\n" + "\n\n".join(parts) + "\n"
    atomic_write(args.out, lambda p: p.write_text(doc))
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        raise SystemExit(main())
    except KeyboardInterrupt:
        print("interrupted: nothing written to the document; rerun to go on (finished "
              "sweep runs are kept and resumed)", file=sys.stderr)
        raise SystemExit(130) from None
