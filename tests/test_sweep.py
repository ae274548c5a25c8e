"""Sweeps: local pool, a real Dask cluster on 127.0.0.1, a killed worker, resume, bad files."""

import json
import os
import signal
from pathlib import Path

import pandas as pd
import pytest
import yaml

from fdd_harness.experiments.sweep import run_sweep
from helpers import dask_cluster, main_in_process, sweep_rows

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]


def sweep_file(tmp_path, runs=6, **extra):
    base = yaml.safe_load((ROOT / "scenarios" / "paper_floating_aileron.yaml").read_text())
    base.update(duration_s=40, faults=[{"surface": "aileron", "kind": "floating",
                                        "start_s": 15, "end_s": 25, "amplitude_deg": 7}])
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    spec = {"name": "t", "base": "base.yaml", "runs": runs, "seed": 5,
            "vary": {"sensors.noise_std.velocity_mps": {"linspace": [0.0, 0.2]},
                     "sensors.noise_std.angle_deg": {"linspace": [0.0, 0.2]},
                     "sensors.noise_std.rate_dps": {"linspace": [0.0, 0.2]},
                     "faults.0.start_s": {"uniform": [12, 20]}}, **extra}
    p = tmp_path / "sweep.yaml"
    p.write_text(yaml.safe_dump(spec))
    return p


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ref")
    f = sweep_file(tmp)
    summary = run_sweep(f, tmp / "out", workers=2)
    return f, tmp / "out", summary


def test_local_sweep(reference):
    f, out, summary = reference
    df = pd.read_csv(out / "runs.csv")
    assert list(df["run"]) == list(range(6))
    assert df["status"].eq("ok").all()
    assert df["faults.0.start_s"].between(12, 20).all()
    assert df["sensors.noise_std.velocity_mps"].iloc[-1] == pytest.approx(0.2)
    assert df["seed"].nunique() == 6
    s = json.loads((out / "summary.json").read_text())
    assert s["runs"] == 6 and s["failed"] == 0
    a = s["surfaces"]["aileron"]
    assert a["detection_rate"] == pytest.approx(df["f0_detected"].astype(bool).mean())
    assert a["estimate_rms_deg"]["max"] == pytest.approx(df["f0_estimate_rms_deg"].max())
    assert a["estimate_rms_deg"]["max"] < 1.05  # the paper's bound, met with a wide margin
    assert s["false_alarms_per_hour"] == pytest.approx(
        df["false_alarm_count"].sum() / (df["flown_s"].sum() / 3600))
    assert s["false_alarm_time_fraction"] == pytest.approx(
        df["false_alarm_time_s"].sum() / df["flown_s"].sum())
    assert (df["preset"] == "robust").all() and s["presets"] == ["robust"]
    assert s["ramped"][0] == "sensors.noise_std.velocity_mps"
    assert s["base_config"]["fdd"]["preset"] == "robust" and len(s["sweep_sha256"]) == 64
    assert s["noise_study"]["aileron"]["paper"]["velocity_mps"] == 0.16
    assert {p.name for p in (out / "plots").iterdir()} == {
        "rms_capacity.png", "delays.png", "confusion.png"}
    first = df["first_false_alarm_s"].dropna()
    assert (first >= 10.0).all()  # the skipped initial transient never counts
    # `report` redraws a sweep's plots from its files
    for p in (out / "plots").iterdir():
        p.unlink()
    r = _cli("report", out)
    assert r.returncode == 0 and len(list((out / "plots").iterdir())) == 3


def test_interrupted_then_resumed_equals_uninterrupted(reference, tmp_path):
    """Resume reads runs.jsonl: three runs done and the fourth half-written when the
    process died, it flies the other three only (the kept records, wall time included, are
    the reference's to the byte) and the table equals the uninterrupted sweep's."""
    f, out, _ = reference
    lines = (out / "runs.jsonl").read_text().splitlines(keepends=True)
    assert len(lines) == 6
    part = tmp_path / "out"
    part.mkdir()
    (part / ".fdd-harness.json").write_bytes((out / ".fdd-harness.json").read_bytes())
    (part / "runs.jsonl").write_text("".join(lines[:3]) + lines[3][:10])
    flown = []
    run_sweep(f, part, workers=2, resume=True, progress=lambda done, total: flown.append(total))
    assert set(flown) == {3}
    resumed = (part / "runs.jsonl").read_text().splitlines(keepends=True)
    assert resumed[:3] == lines[:3] and len(resumed) == 6
    pd.testing.assert_frame_equal(sweep_rows(part), sweep_rows(out))
    # the kept runs (the first three lines: the first three to finish, in any run order)
    # keep the reference's wall time; runs.csv is in run order
    kept = [json.loads(line)["run"] for line in lines[:3]]
    done = pd.read_csv(part / "runs.csv").set_index("run")
    ref = pd.read_csv(out / "runs.csv").set_index("run")
    assert list(done.loc[kept, "wall_s"]) == list(ref.loc[kept, "wall_s"])


def test_dask_cluster_gives_the_same_rows_and_survives_a_killed_worker(reference, tmp_path):
    f, out, _ = reference
    with dask_cluster(2) as (addr, workers):
        summary = run_sweep(f, tmp_path / "dask", scheduler=addr)
        assert summary["runs"] == 6
        pd.testing.assert_frame_equal(sweep_rows(tmp_path / "dask"), sweep_rows(out))

        # kill one worker while the sweep runs: every run still there, once
        killed = {"done": False}

        def kill_one(done, total):
            if not killed["done"]:
                os.killpg(workers[0].pid, signal.SIGKILL)
                killed["done"] = True

        run_sweep(f, tmp_path / "killed", scheduler=addr, progress=kill_one)
        assert killed["done"]
        df = sweep_rows(tmp_path / "killed")
        assert list(df["run"]) == list(range(6))
        pd.testing.assert_frame_equal(df, sweep_rows(out))


#: ``main(argv)`` in this process (the sweep command's own process: tests/test_signals.py).
_cli = main_in_process


@pytest.mark.parametrize("change,expect", [
    ({"vary": {"sensors.noise_std.velocty_mps": {"linspace": [0, 1]}}},
     "unknown field"),
    ({"vary": {"faults.3.start_s": {"uniform": [1, 2]}}}, "vary.faults.3.start_s"),
    ({"runs": 0}, "runs"),
    ({"base": "missing.yaml"}, "no such scenario file"),
    ({"vary": {"faults.0.start_s": {"gaussian": [1, 2]}}}, "gaussian"),
    ({"vary": {"faults.0.start_s": {"uniform": [5, 1]}}}, "expected a <= b"),
])
def test_bad_sweep_files_exit_2(tmp_path, change, expect):
    f = sweep_file(tmp_path)
    spec = yaml.safe_load(f.read_text())
    spec.update(change)
    f.write_text(yaml.safe_dump(spec))
    r = _cli("sweep", f, "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    assert expect in r.stderr and str(f) in r.stderr
    assert not (tmp_path / "out").exists()


def test_shipped_sweeps_expand():
    from fdd_harness.experiments.sweep import load_sweep

    for name in ("noise_aileron", "noise_elevator", "detection_stats"):
        spec, runs = load_sweep(ROOT / "scenarios" / "sweeps" / f"{name}.yaml")
        assert len(runs) == spec.runs == 100
    spec, runs = load_sweep(ROOT / "scenarios" / "sweeps" / "detection_stats.yaml")
    assert any(r["scenario"]["faults"] == [] for r in runs)


def test_local_worker_killed_mid_sweep_loses_and_duplicates_nothing(reference, tmp_path):
    import multiprocessing

    f, out, _ = reference
    killed = {"done": False}

    def kill_one(done, total):
        kids = multiprocessing.active_children()
        if not killed["done"] and kids:
            os.kill(kids[0].pid, signal.SIGKILL)
            killed["done"] = True

    run_sweep(f, tmp_path / "killed", workers=2, progress=kill_one)
    assert killed["done"]
    raw = pd.read_csv(tmp_path / "killed" / "runs.csv")
    assert list(raw["run"]) == list(range(6))
    pd.testing.assert_frame_equal(sweep_rows(tmp_path / "killed"), sweep_rows(out))


def test_draws_into_a_chosen_value_are_per_run(tmp_path):
    from fdd_harness.experiments.sweep import load_sweep

    f = sweep_file(tmp_path, runs=8)
    spec = yaml.safe_load(f.read_text())
    fault = {"surface": "aileron", "kind": "lock_in_place", "start_s": 15, "end_s": 25}
    spec["vary"] = {"faults": {"choice": [[fault], []]},
                    "faults.0.start_s": {"uniform": [12, 20]}}
    f.write_text(yaml.safe_dump(spec))
    _, runs = load_sweep(f)
    starts = [r["scenario"]["faults"][0]["start_s"] for r in runs if r["scenario"]["faults"]]
    assert len(starts) >= 2 and len(set(starts)) == len(starts)
    assert [r["values"]["faults.0.start_s"] for r in runs if r["scenario"]["faults"]] == starts
    assert any(r["values"]["faults.0.start_s"] is None for r in runs if not r["scenario"]["faults"])


def test_resume_refuses_another_sweeps_runs(reference, tmp_path):
    from fdd_harness.config import ConfigError
    from fdd_harness.output.record import OutputError  # a folder: the same for every command

    f, out, _ = reference
    other = tmp_path / "out"
    other.mkdir()
    (other / ".fdd-harness.json").write_bytes((out / ".fdd-harness.json").read_bytes())
    first = json.loads((out / "runs.jsonl").read_text().splitlines()[0])
    (other / "runs.jsonl").write_text(json.dumps({**first, "seed": first["seed"] + 1}) + "\n")
    with pytest.raises(ConfigError, match="not this sweep's"):
        run_sweep(f, other, resume=True)
    with pytest.raises(ConfigError, match="use --resume"):
        run_sweep(f, out)
    # the same columns, another sweep (another seed; or the file edited): refused
    edited = tmp_path / "edited.yaml"
    spec = yaml.safe_load(f.read_text())
    spec["seed"] = 6
    spec["base"] = str(f.parent / spec["base"])
    edited.write_text(yaml.safe_dump(spec))
    before = (out / "runs.csv").read_bytes()
    with pytest.raises(ConfigError, match="another sweep's runs"):
        run_sweep(edited, out, resume=True)
    assert (out / "runs.csv").read_bytes() == before
    # a folder holding files of someone else's is refused, and left untouched
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="not an fdd-harness output"):
        run_sweep(f, foreign)
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]


def test_lost_aircraft_count_for_what_they_flew(tmp_path):
    """A run that loses its aircraft is listed as lost and scored for what it flew: its
    flown time and false alarms enter the rate, the faults it reached the detection
    figures (before: it was left out of every figure)."""
    base = yaml.safe_load((ROOT / "scenarios" / "paper_floating_aileron.yaml").read_text())
    base.update(duration_s=25, faults=[])
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    lost = [{"surface": "elevator", "kind": "lock_in_place", "start_s": 11, "end_s": 24,
             "position_deg": -25}]
    fine = [{"surface": "aileron", "kind": "lock_in_place", "start_s": 15, "end_s": 20,
             "position_deg": 3}]
    spec = {"name": "lost", "base": "base.yaml", "runs": 6, "seed": 3,
            "vary": {"faults": {"choice": [lost, fine]}}}
    f = tmp_path / "sweep.yaml"
    f.write_text(yaml.safe_dump(spec))
    s = run_sweep(f, tmp_path / "out", workers=1)
    df = pd.read_csv(tmp_path / "out" / "runs.csv")
    gone = df[df["status"] == "lost"]
    assert len(gone) >= 1 and s["lost"] == len(gone) and s["ok"] == 6 - len(gone)
    assert s["failed"] == 0 and s["scored"] == 6
    assert [r["run"] for r in s["lost_runs"]] == list(gone["run"])
    assert all("plant" in r["reason"] for r in s["lost_runs"])
    assert set(gone["reason_kind"]) == {"plant"}
    # every run's faults count, the lost ones' elevator locks too (reached at 11 s)
    assert s["surfaces"]["elevator"]["faults"] == len(gone)
    assert s["surfaces"]["all"]["faults"] == 6
    # and what they flew: the ok runs their 15 s after the skip, the lost ones less
    assert s["flown_h"] == pytest.approx(df["flown_s"].sum() / 3600)
    assert (df.loc[gone.index, "flown_s"] < 14.0).all()
    # values drawn at random (a choice): each score against each value, as points
    assert {p.name for p in (tmp_path / "out" / "plots").iterdir()} == {
        "parameters.png", "delays.png", "confusion.png"}


def test_a_sweep_whose_runs_all_fail_still_reports(tmp_path):
    base = yaml.safe_load((ROOT / "scenarios" / "paper_floating_aileron.yaml").read_text())
    base.update(duration_s=25, faults=[], initial={"airspeed_mps": 9.0, "altitude_m": 300.0})
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    f = tmp_path / "sweep.yaml"
    f.write_text(yaml.safe_dump({"name": "all_fail", "base": "base.yaml", "runs": 2}))
    s = run_sweep(f, tmp_path / "out", workers=1)  # 9 m/s: no trim, nothing flown
    assert s["failed"] == 2 and s["ok"] == 0 and s["lost"] == 0 and s["surfaces"] == {}
    assert all("no level-flight trim" in r["reason"] for r in s["failed_runs"])
    assert s["false_alarms_per_hour"] is None
    assert len(list((tmp_path / "out" / "plots").iterdir())) == 3


def test_a_sweep_runs_every_detector_and_compares_them(tmp_path):
    base = yaml.safe_load((ROOT / "scenarios" / "paper_floating_aileron.yaml").read_text())
    base.update(duration_s=40, faults=[{"surface": "aileron", "kind": "lock_in_place",
                                        "start_s": 15, "end_s": 25, "position_deg": 3}],
                compare=[{"name": "chi2", "fdd": {"method": "residual_chi2"}},
                         {"name": "surf", "fdd": {"method": "surface_estimate"}}])
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    spec = {"name": "cmp", "base": "base.yaml", "runs": 4, "seed": 2,
            "vary": {"fdd.ratio_threshold": {"choice": [5, 50]},
                     "compare.0.fdd.chi2_false_alarm_probability": {"choice": [1e-2, 1e-5]}}}
    f = tmp_path / "sweep.yaml"
    f.write_text(yaml.safe_dump(spec))
    s = run_sweep(f, tmp_path / "out", workers=2)
    df = pd.read_csv(tmp_path / "out" / "runs.csv")
    for name in ("", "chi2.", "surf."):
        for col in ("method", "f0_detected", "f0_detection_delay_s", "false_alarm_count",
                    "us_per_step"):
            assert f"{name}{col}" in df.columns
    assert set(df["chi2.method"]) == {"residual_chi2"} and set(df["method"]) == {"mmae_ukf"}
    table = {r["detector"]: r for r in s["comparison"]}
    assert list(table) == ["primary", "chi2", "surf"]
    assert table["primary"]["detection_rate"] == s["surfaces"]["all"]["detection_rate"]
    assert table["primary"]["false_alarms_per_hour"] == s["false_alarms_per_hour"]
    for name, key in (("chi2", "chi2."), ("surf", "surf.")):
        det = df[f"{key}f0_detected"].astype(str).eq("True")
        assert table[name]["detection_rate"] == pytest.approx(det.mean())
        assert table[name]["us_per_step"] > 0
    assert set(s["tradeoff"]) == {"primary", "chi2"}  # whose settings the sweep varies
    for name, key, lead in (("primary", "ratio_threshold", "fdd."),
                            ("chi2", "chi2_false_alarm_probability", "compare.0.fdd.")):
        pts = s["tradeoff"][name]
        assert sorted(p["settings"][key] for p in pts) == sorted(set(df[lead + key]))
        assert sum(p["runs"] for p in pts) == 4
    plots = tmp_path / "out" / "plots"
    assert (plots / "comparison.png").stat().st_size > 0
    assert (plots / "tradeoff.png").stat().st_size > 0


def test_a_record_edited_by_hand_is_named_on_resume_and_report(reference, tmp_path):
    """A runs.jsonl whose scores no longer read as the referee wrote them (a field deleted,
    a value of the wrong kind): resume and report refuse it with the file, the run, the
    detector and the field, exit 2, and the folder as it was; nothing is scored silently
    without it."""
    import shutil

    from fdd_harness.errors import InputError
    from fdd_harness.rows import read_records

    f, out, _ = reference
    lines = (out / "runs.jsonl").read_text().splitlines()
    rec = json.loads(lines[2])
    name = rec["primary"]
    for change, says in ((lambda ft: ft.pop("detected"), "no detected"),
                         (lambda ft: ft.update(first_declaration=[1, 2]),
                          "first_declaration: [1, 2]; expected a mapping or null")):
        bad = tmp_path / f"bad{len(says)}"
        shutil.copytree(out, bad)
        r = json.loads(lines[2])
        change(r["detectors"][name]["faults"][0])
        (bad / "runs.jsonl").write_text("\n".join([*lines[:2], json.dumps(r), *lines[3:]])
                                        + "\n")
        before = {p.name: p.read_bytes() for p in bad.iterdir() if p.is_file()}
        where = f"{bad / 'runs.jsonl'}: run {rec['run']}, detector {name}, faults[0]: {says}"
        with pytest.raises(InputError) as err:
            read_records(bad / "runs.jsonl")
        assert str(err.value).startswith(where), str(err.value)
        with pytest.raises(InputError, match="detector"):
            run_sweep(f, bad, resume=True)
        p = main_in_process("report", bad)
        assert p.returncode == 2 and where in p.stderr and "Traceback" not in p.stderr, p.stderr
        assert {p.name: p.read_bytes() for p in bad.iterdir() if p.is_file()} == before
