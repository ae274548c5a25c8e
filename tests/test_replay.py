"""Replay of recorded logs: a run's own output replays to that run's declarations exactly,
and bad logs are refused naming the column and row."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from fdd_harness.experiments.replay import faults_from_true_mode, replay
from fdd_harness.experiments.scenario import validate_mapping
from fdd_harness.experiments.simulate import exact_columns, run_scenario
from fdd_harness.flight.plant import Plant
from fdd_harness.flight_log import LogError, read_log
from fdd_harness.output.record import write_columns
from helpers import main_in_process

ROOT = Path(__file__).resolve().parents[1]
SCN = {"name": "rp", "duration_s": 30, "seed": 4,
       "faults": [{"surface": "aileron", "kind": "lock_in_place", "start_s": 12.0,
                   "end_s": 20.0, "position_deg": 3}],
       "compare": [{"name": "chi2", "fdd": {"method": "residual_chi2"}},
                   {"name": "paper", "fdd": {"preset": "paper"}}]}


@pytest.fixture(scope="module")
def logged(tmp_path_factory):
    """A run and its timeseries.csv as the run command writes it."""
    tmp = tmp_path_factory.mktemp("log")
    scn = validate_mapping(SCN, "rp.yaml")
    out = run_scenario(scn, plant=Plant())
    write_columns(tmp / "timeseries.csv", out.frame, exact_columns())
    (tmp / "rp.yaml").write_text(yaml.safe_dump(SCN))
    return scn, out, tmp


def test_a_runs_output_replays_to_its_declarations_exactly(logged):
    scn, out, tmp = logged
    summary, table = replay(tmp / "timeseries.csv", scn)
    assert list(table["declared_mode"]) == list(out.frame["declared_mode"])
    for name in ("chi2", "paper"):
        assert list(table[f"declared_mode_{name}"]) == list(out.frame[f"declared_mode_{name}"])
    assert summary["scored_against"] == "scenario"
    for name, det in out.summary["detectors"].items():
        got = summary["detectors"][name]
        assert got["false_alarms"] == det["false_alarms"]
        assert got["declarations"] == det["declarations"]
        drop = ("estimate_rms_deg", "capacity_db")  # need the true surfaces: not in a log
        assert [{k: v for k, v in f.items() if k not in drop} for f in got["faults"]] == \
            [{k: v for k, v in f.items() if k not in drop} for f in det["faults"]]
    assert summary["faults"][0]["detected"]


def test_true_mode_gives_the_fault_windows(logged):
    scn, out, tmp = logged
    log = read_log(tmp / "timeseries.csv")
    (f,) = faults_from_true_mode(log.record.t_s, log.true_mode)
    assert (f.surface, f.start_s, f.end_s) == ("aileron", 12.0, 20.0)
    bare = validate_mapping({"name": "x", "duration_s": 30}, "x")
    summary, _ = replay(tmp / "timeseries.csv", bare)
    assert summary["scored_against"] == "true_mode"
    assert summary["faults"][0]["detection_delay_s"] == out.summary["faults"][0][
        "detection_delay_s"]


def _console(*args):
    """The console script (the replay command end to end, once)."""
    return subprocess.run([sys.executable, "-m", "fdd_harness", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


#: Every other command line here: ``main(argv)`` in this process.
_cli = main_in_process


def test_replay_cli_writes_its_outputs_and_replaces_them(logged, tmp_path):
    scn, out, tmp = logged
    r = _console("replay", tmp / "timeseries.csv", "--out", tmp_path / "rp", "--scenario",
             tmp / "rp.yaml")
    assert r.returncode == 0, r.stderr
    assert "scored against scenario" in r.stdout and "chi2 (residual_chi2)" in r.stdout
    s = json.loads((tmp_path / "rp" / "summary.json").read_text())
    assert s["log_sha256"] and s["versions"]["fdd_harness"] and s["rows"] == 3001
    df = pd.read_csv(tmp_path / "rp" / "declarations.csv")
    assert list(df["declared_mode"]) == list(out.frame["declared_mode"])
    assert (tmp_path / "rp" / "plots" / "detectors.png").stat().st_size > 0
    r = _cli("replay", tmp / "timeseries.csv", "--out", tmp_path / "rp", "--no-plots")
    assert r.returncode == 0, r.stderr  # an earlier replay's folder is replaced whole
    assert not (tmp_path / "rp" / "plots").exists()
    r = _cli("replay", tmp / "timeseries.csv", "--out", tmp)  # a folder of other files
    assert r.returncode == 2 and "--out" in r.stderr and "Traceback" not in r.stderr
    assert "timeseries.csv" in r.stderr  # the foreign files are named


def _bad(tmp_path, logged, edit):
    scn, out, tmp = logged
    df = pd.read_csv(tmp / "timeseries.csv", dtype=str, keep_default_na=False)
    df = edit(df)
    p = tmp_path / "bad.csv"
    if df is not None:
        df.to_csv(p, index=False)
    return p


@pytest.mark.parametrize("edit,piece", [
    (lambda d: d.drop(columns=["meas_q_rad_s"]), "missing column(s) meas_q_rad_s"),
    (lambda d: d.assign(meas_p_rad_s=d["meas_p_rad_s"].where(d.index != 41, "")),
     "column meas_p_rad_s, row 42 (line 43): empty"),
    (lambda d: d.assign(throttle_cmd=d["throttle_cmd"].where(d.index != 7, "abc")),
     "column throttle_cmd, row 8 (line 9): 'abc'"),
    (lambda d: d.assign(t_s=d["t_s"].where(d.index != 100, "0.5")),
     "column t_s, row 101 (line 102): 0.5 after 0.99"),
    (lambda d: d.drop(index=[200]).reset_index(drop=True),
     "column t_s, row 201 (line 202): step 0.02 s where the log's step is 0.01 s"),
    (lambda d: d.assign(true_mode=d["true_mode"].where(d.index != 3, "flaps")),
     "column true_mode, row 4 (line 5): 'flaps'"),
    (lambda d: d.head(1), "1 data rows; expected at least 2"),
])
def test_bad_logs_are_refused_naming_column_and_row(tmp_path, logged, edit, piece):
    p = _bad(tmp_path, logged, edit)
    with pytest.raises(LogError) as exc:
        read_log(p)
    assert piece in str(exc.value), str(exc.value)
    r = _cli("replay", p, "--out", tmp_path / "o")
    assert r.returncode == 2 and piece in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()


def test_a_missing_command_is_nan_and_refused_for_a_detector_that_needs_it(tmp_path, logged):
    p = _bad(tmp_path, logged, lambda d: d.drop(columns=["elevator_cmd_rad", "elevator_cmd_deg"]))
    log = read_log(p)  # commands are optional in the format
    assert np.isnan(log.record.cmd[:, 1]).all() and not np.isnan(log.record.cmd[:, 0]).any()
    assert log.command_columns == ("aileron_cmd_rad", "rudder_cmd_rad", "throttle_cmd")
    assert log.record.commands == ("aileron", "rudder", "throttle")
    r = _cli("replay", p, "--out", tmp_path / "o")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "missing column elevator_cmd_rad (or elevator_cmd_deg): detector(s) primary " \
        "(mmae_ukf) read it" in r.stderr, r.stderr
    assert not (tmp_path / "o").exists()


def test_other_numeric_columns_are_channels_and_outputs_never(tmp_path, logged):
    log = read_log(logged[2] / "timeseries.csv")
    ch = log.record.channels
    assert "est_p_rad_s" in ch and "aileron_cmd_deg" not in ch  # read as the command
    assert not any(c.startswith("true_") for c in ch)  # the truth is never a channel
    assert "declared_mode" in log.unusable and "true_p_rad_s" in log.unusable
    assert log.columns()["meas_p_rad_s"] is not None and "elevator_cmd_rad" in log.columns()


def test_a_log_without_air_data_needs_a_preset_without_them(tmp_path, logged):
    p = _bad(tmp_path, logged, lambda d: d.drop(columns=["meas_airspeed_mps", "meas_alpha_rad",
                                                         "meas_beta_rad"]))
    r = _cli("replay", p, "--out", tmp_path / "o")
    assert r.returncode == 2 and "use the air data" in r.stderr
    paper = tmp_path / "paper.yaml"
    paper.write_text(yaml.safe_dump({"name": "p", "duration_s": 30,
                                     "fdd": {"preset": "paper"}}))
    r = _cli("replay", p, "--out", tmp_path / "o", "--scenario", paper)
    assert r.returncode == 0, r.stderr


def test_a_step_other_than_the_scenarios_is_refused(tmp_path, logged):
    scn, out, tmp = logged
    other = tmp_path / "fast.yaml"
    other.write_text(yaml.safe_dump({**SCN, "dt_s": 0.005}))
    r = _cli("replay", tmp / "timeseries.csv", "--out", tmp_path / "o", "--scenario", other)
    assert r.returncode == 2 and "column t_s: the log's step is 0.01 s" in r.stderr


def test_degrees_and_not_a_csv(tmp_path, logged):
    p = _bad(tmp_path, logged, lambda d: d.drop(columns=["aileron_cmd_rad"]))
    log = read_log(p)  # aileron_cmd_deg instead: read, converted
    assert abs(log.record.cmd[:, 0]).max() > 0
    binary = tmp_path / "x.csv"
    binary.write_bytes(b"\x00\x01\x02")
    with pytest.raises(LogError, match="binary"):
        read_log(binary)
    shutil.copy(ROOT / "README.md", tmp_path / "readme.csv")
    with pytest.raises(LogError, match="not a CSV table|missing column|fields; expected"):
        read_log(tmp_path / "readme.csv")


def test_times_count_from_the_logs_first_sample(logged, tmp_path):
    scn, out, tmp = logged
    df = pd.read_csv(tmp / "timeseries.csv", dtype=str, keep_default_na=False)
    df["t_s"] = [repr(1000.0 + float(t)) for t in df["t_s"]]  # a log on another clock
    p = tmp_path / "gps.csv"
    df.to_csv(p, index=False)
    summary, table = replay(p, scn)
    assert summary["t_offset_s"] == 1000.0 and summary["flown_s"] == out.summary["flown_s"]
    assert list(table["declared_mode"]) == list(out.frame["declared_mode"])
    assert summary["faults"][0]["detection_delay_s"] == out.summary["faults"][0][
        "detection_delay_s"]


def test_report_redraws_a_replay(logged, tmp_path):
    scn, out, tmp = logged
    r = _cli("replay", tmp / "timeseries.csv", "--out", tmp_path / "rp", "--no-plots")
    assert r.returncode == 0, r.stderr
    r = _cli("report", tmp_path / "rp")
    assert r.returncode == 0 and "detectors.png" in r.stdout, r.stderr


def test_malformed_tables_get_one_clear_line(tmp_path, logged):
    scn, out, tmp = logged
    lines = (tmp / "timeseries.csv").read_text().splitlines()
    header = lines[0].split(",")
    cases = {
        "dup.csv": "\n".join([",".join(header + ["meas_p_rad_s"])]
                             + [ln + ",0.5" for ln in lines[1:50]]),
        "short.csv": "\n".join(lines[:10] + [",".join(lines[10].split(",")[:10])]
                               + lines[11:50]),
        "long.csv": "\n".join(lines[:10] + [lines[10] + ",1"] + lines[11:50]),
        "empty.csv": "",
        "throttle.csv": None,
    }
    expect = {"dup.csv": "column 'meas_p_rad_s' appears twice (columns",
              "short.csv": "row 10 (line 11) has 10 fields; expected",
              "long.csv": "row 10 (line 11) has",
              "empty.csv": "empty file",
              "throttle.csv": "column throttle_cmd, row 3 (line 4): 50.0; expected 0 to 1"}
    for name, text in cases.items():
        p = tmp_path / name
        if text is None:
            df = pd.read_csv(tmp / "timeseries.csv", dtype=str, keep_default_na=False)
            df.loc[2, "throttle_cmd"] = "50.0"
            df.to_csv(p, index=False)
        else:
            p.write_text(text)
        with pytest.raises(LogError) as exc:
            read_log(p)
        assert len(exc.value.errors) == 1 and expect[name] in exc.value.errors[0], \
            exc.value.errors
    (tmp_path / "adir").mkdir()
    with pytest.raises(LogError, match="is a folder"):
        read_log(tmp_path / "adir")


def test_a_scenario_whose_faults_come_after_the_log_says_so(logged, tmp_path):
    scn, out, tmp = logged
    late = validate_mapping({**SCN, "duration_s": 100, "faults": [
        {"surface": "aileron", "kind": "lock_in_place", "start_s": 60.0, "end_s": 70.0}]},
        "late.yaml")
    summary, _ = replay(tmp / "timeseries.csv", late)
    assert any("after the log ends" in n for n in summary["notes"])
    assert summary["faults"][0]["reached"] is False


def test_degrade_alfa_replays_a_run_as_alfa_would_have_logged_it(logged, tmp_path):
    scn, out, tmp = logged
    rls = tmp_path / "rls.yaml"
    rls.write_text(yaml.safe_dump({"name": "d", "duration_s": 30, "fdd": {
        "method": "icra2019_rls", "pairs": [["aileron_cmd_rad", "meas_phi_rad"]],
        "warmup_s": 2.0}, "report": {"skip_initial_s": 2}}))
    r = _cli("replay", tmp / "timeseries.csv", "--degrade", "alfa", "--degrade-seed", "7",
             "--scenario", rls, "--out", tmp_path / "d", "--no-plots")
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert s["dt_s"] == 0.1 and s["rows"] == 301
    assert s["degraded"]["to"] == "alfa" and s["degraded"]["seed"] == 7
    assert "elevator_cmd_rad" not in s["degraded"]["columns"]  # ALFA logs no elevator command
    assert s["detectors"]["primary"]["method"] == "icra2019_rls"
    # a rigid-body detector cannot run on what ALFA logs: the columns are named
    r = _cli("replay", tmp / "timeseries.csv", "--degrade", "alfa", "--scenario",
             tmp / "rp.yaml", "--out", tmp_path / "d2")
    assert r.returncode == 2 and "missing column elevator_cmd_rad" in r.stderr, r.stderr
    assert not (tmp_path / "d2").exists()
