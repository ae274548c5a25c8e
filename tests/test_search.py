"""Worst-case search: the spec's validation, the outputs, worst flights that replay to their
value, and a killed search resumed to the trials an uninterrupted one gives."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

from fdd_harness.config import ConfigError
from fdd_harness.experiments.search import (
    Objective,
    Search,
    _signals_deferred,
    best_so_far,
    ranked,
    run_search,
    value_of,
)
from helpers import dask_cluster, main_in_process

ROOT = Path(__file__).resolve().parents[1]
TIMING = ["wall_s"]


def spec_file(tmp_path, **change):
    base = {"name": "tiny", "duration_s": 25, "seed": 1,
            "initial": {"airspeed_mps": 30, "altitude_m": 300},
            "sensors": {"noise_std": {"velocity_mps": 0.02, "angle_deg": 0.02,
                                      "rate_dps": 0.02}},
            "faults": [{"surface": "aileron", "kind": "lock_in_place", "start_s": 12,
                        "end_s": 25, "position_deg": 3}],
            "fdd": {"preset": "robust"}, "report": {"skip_initial_s": 5, "clear_grace_s": 2}}
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    spec = {"name": "tiny_search", "base": "base.yaml", "seed": 5, "trials": 5, "batch": 2,
            "space": {"initial.airspeed_mps": {"uniform": [22, 50]},
                      "faults.0.position_deg": {"uniform": [-4, 5]},
                      "faults.0.kind": {"choice": ["lock_in_place"]},
                      "seed": {"int": [0, 1000]}},
            "objective": {"maximize": "faults.0.delay_s", "when_null": 13}, "keep": 3}
    spec.update(change)
    p = tmp_path / "search.yaml"
    p.write_text(yaml.safe_dump(spec, sort_keys=False))
    return p


def table(out):
    """trials.csv as its text, cell by cell (no dtype inferred: a column that one failed
    trial leaves empty would read as floats, and a seed of 2**63 does not survive a float)."""
    df = pd.read_csv(out / "trials.csv", dtype=str, keep_default_na=False)
    return df.drop(columns=[c for c in df.columns if c in TIMING or c.endswith("us_per_step")])


#: The command lines here that are not about signals: ``main(argv)`` in this process (the
#: search command's own process is started in the tests that kill or interrupt it).
_cli = main_in_process


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("search")
    f = spec_file(tmp)
    return f, tmp / "out", run_search(f, tmp / "out", workers=2)


def test_objective_values():
    obj = Objective(maximize="faults.0.delay_s", when_null=40.0)
    assert value_of(obj, {"status": "ok", "objective_raw": 1.5}) == 1.5
    assert value_of(obj, {"status": "lost", "objective_raw": None}) == 40.0
    assert value_of(obj, {"status": "ok", "objective_raw": True}) == 1.0
    assert value_of(obj, {"status": "failed", "objective_raw": None}) is None
    assert value_of(Objective(minimize="x", when_failed=-1.0),
                    {"status": "failed"}) == -1.0
    assert best_so_far([None, 2.0, 1.0, 3.0], "maximize") == [None, 2.0, 2.0, 3.0]
    assert best_so_far([2.0, 1.0, 3.0], "minimize") == [2.0, 1.0, 1.0]
    recs = [{"sampler": "random", "run": 0, "value": 5.0},
            {"sampler": "search", "run": 1, "value": 5.0},
            {"sampler": "search", "run": 0, "value": None},
            {"sampler": "search", "run": 2, "value": 7.0}]
    assert [(r["sampler"], r["run"]) for r in ranked(recs, "maximize")] == [
        ("search", 2), ("search", 1), ("random", 0)]
    with pytest.raises(ValueError):
        Objective(maximize="a", minimize="b")


@pytest.mark.slow
def test_search_outputs(reference):
    f, out, s = reference
    df = pd.read_csv(out / "trials.csv")
    assert list(df.columns[:6]) == ["trial", "sampler", "initial.airspeed_mps",
                                    "faults.0.position_deg", "faults.0.kind", "seed"]
    assert "value" in df.columns and "status" in df.columns and "f0_delay_s" in df.columns
    assert len(df) == 10 and (df.groupby("sampler").size() == 5).all()
    assert df["initial.airspeed_mps"].between(22, 50).all()
    assert df["seed"].between(0, 1000).all()
    assert df["status"].eq("ok").all()
    # the objective is the summary's value at the path (when_null for a missed fault)
    assert (df["value"] == df["f0_delay_s"].fillna(13)).all()
    assert s["search_sha256"] and s["trials"] == 5 and s["sampler"] == "tpe"
    for stream in ("search", "random"):
        vals = df[df["sampler"] == stream].sort_values("trial")["value"].tolist()
        assert s["best_so_far"][stream] == best_so_far(vals, "maximize")
        assert s["final_worst"][stream] == max(vals)
    lines = (out / "trials.jsonl").read_text().splitlines()
    worst = ranked([json.loads(line) for line in lines], "maximize")
    assert [w["value"] for w in s["worst"]] == [w["value"] for w in worst[:3]]
    assert sorted(p.name for p in (out / "worst").iterdir()) == ["01.yaml", "02.yaml",
                                                                "03.yaml"]
    assert {p.name for p in (out / "plots").iterdir()} == {"convergence.png",
                                                           "parameters.png"}
    if s["passed_baseline_at_trial"] is not None:
        n = s["passed_baseline_at_trial"]
        assert s["best_so_far"]["search"][n] > s["final_worst"]["random"]


@pytest.mark.slow
def test_worst_flight_replays_to_its_value(reference, tmp_path):
    f, out, s = reference
    r = _cli("run", out / "worst" / "01.yaml", "--out", tmp_path / "run", "--no-plots")
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    delay = summary["faults"][0]["delay_s"]
    assert (13 if delay is None else delay) == s["worst"][0]["value"]
    assert summary["seed"] == s["worst"][0]["seed"]


@pytest.mark.slow
def test_killed_search_resumes_to_the_same_trials(reference, tmp_path):
    """SIGKILL mid-search, then --resume on another number of workers: the same trials,
    values and seeds as the uninterrupted search."""
    f, out, _ = reference
    part = tmp_path / "part"
    p = subprocess.Popen([sys.executable, "-m", "fdd_harness", "search", str(f), "--out",
                          str(part), "--workers", "2"], start_new_session=True,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 240
        while time.time() < deadline:
            jl = part / "trials.jsonl"
            if jl.is_file() and len(jl.read_text().splitlines()) >= 3:
                break
            time.sleep(0.2)
        else:
            pytest.fail("the search saved no trials")
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    assert len((part / "trials.jsonl").read_text().splitlines()) < 10
    r = _cli("search", f, "--out", part)  # without --resume: refused, nothing lost
    assert r.returncode == 2 and "--resume" in r.stderr
    run_search(f, part, workers=1, resume=True)
    got, want = table(part), table(out)
    # the one trial a SIGKILL can catch while it is being asked (its values half-written in
    # the journal) has no values, as docs/search.md says; every other trial is the same
    asked = got["reason"].str.contains("while it was being asked")
    assert asked.sum() <= 1
    if asked.any():
        assert (got.loc[asked, "status"] == "failed").all()
    keep = ~asked.to_numpy()
    pd.testing.assert_frame_equal(got[keep].reset_index(drop=True),
                                  want[keep].reset_index(drop=True))
    if not asked.any():
        assert (part / "worst" / "01.yaml").read_text() == \
            (out / "worst" / "01.yaml").read_text()


@pytest.mark.slow
def test_resume_refuses_another_spec(reference, tmp_path):
    f, out, _ = reference
    import shutil

    shutil.copytree(out, tmp_path / "out")
    g = spec_file(tmp_path, trials=6)
    with pytest.raises(ConfigError, match="another search"):
        run_search(g, tmp_path / "out", resume=True)


@pytest.mark.slow
def test_ctrl_c_stops_a_search_with_exit_130(tmp_path):
    f = spec_file(tmp_path, trials=20)
    p = subprocess.Popen([sys.executable, "-m", "fdd_harness", "search", str(f), "--out",
                          str(tmp_path / "out"), "--workers", "2"], start_new_session=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 240
    jl = tmp_path / "out" / "trials.jsonl"
    while time.time() < deadline and not (jl.is_file() and jl.read_text().strip()):
        time.sleep(0.2)
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "interrupted" in err and "--resume" in err and "Traceback" not in err


def test_a_signal_another_thread_takes_waits_for_the_journal_write():
    """Ctrl-C that the kernel hands to a pool's helper thread (the main thread is busy in a
    journal write) is held until the write is done, then raised once."""
    go, sent = threading.Event(), threading.Event()

    def helper():  # started before the block: a thread that takes the signal
        go.wait(5)
        signal.pthread_kill(threading.get_ident(), signal.SIGINT)
        sent.set()

    # Ctrl-C's own handler: pytest started as a background job (`cmd &`) inherits SIGINT
    # ignored, and Python then leaves it ignored
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        t = threading.Thread(target=helper)
        t.start()
        inside = []
        with pytest.raises(KeyboardInterrupt):
            with _signals_deferred():
                go.set()
                assert sent.wait(5)
                for _ in range(10_000):  # bytecode on which Python runs a pending handler
                    inside.append(1)
                inside = ["done"]
        t.join()
        assert inside == ["done"]
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)


@pytest.mark.parametrize("change,expect", [
    ({"space": {}}, "space"),
    ({"space": {"initial.airspeed_mps": {"uniform": [22, 500]}}}, "space.initial.airspeed_mps"),
    ({"space": {"faults.3.start_s": {"uniform": [1, 2]}}}, "space.faults.3.start_s"),
    ({"space": {"seed": {"uniform": [1, 2]}}}, "space.seed"),
    ({"space": {"initial.airspeed_mps": {"gauss": [1, 2]}}}, "gauss"),
    ({"sampler": "annealing"}, "sampler"),
    ({"trials": 0}, "trials"),
    ({"budget": 4}, "budget"),
    ({"objective": {"maximize": "x", "minimize": "y"}}, "objective"),
    ({"base": "missing.yaml"}, "no such scenario file"),
])
def test_bad_specs_exit_2_before_any_trial(tmp_path, change, expect):
    f = spec_file(tmp_path, **change)
    r = _cli("search", f, "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    assert expect in r.stderr and str(f) in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_an_objective_path_no_summary_has_exits_2(tmp_path):
    f = spec_file(tmp_path, objective={"maximize": "faults.0.dellay_s"})
    r = _cli("search", f, "--out", tmp_path / "out")
    assert r.returncode == 2 and "objective.maximize" in r.stderr and "dellay" in r.stderr
    assert not (tmp_path / "out").exists()


def test_shipped_searches_validate():
    names = sorted(p.name for p in (ROOT / "scenarios" / "search").glob("*.yaml"))
    assert {"false_alarms_fault_free.yaml", "slowest_detection.yaml",
            "lost_with_reconfiguration.yaml"} <= set(names)
    for name in names:
        s = Search(ROOT / "scenarios" / "search" / name)
        assert s.spec.trials >= 20 and s.spec.baseline


class FakeRunner:
    """Answers each trial at once with a made-up record whose objective is the trial's
    airspeed (no flight); ``stop_after`` submissions, it raises KeyboardInterrupt, as a
    Ctrl-C between two asks of a batch would."""

    def __init__(self, stop_after=None):
        self.queue, self.n, self.stop_after = {}, 0, stop_after

    def submit(self, fn, task):
        if self.stop_after is not None and self.n >= self.stop_after:
            raise KeyboardInterrupt
        self.n += 1
        self.queue[self.n] = task
        return self.n

    def wait(self, tickets):
        k = min(self.queue)
        task = self.queue.pop(k)
        return [(k, {"run": task["run"], "seed": task["seed"], "preset": None,
                     "values": task["values"], "status": "ok", "reason": "",
                     "trial": task["run"], "sampler": task["sampler"],
                     "objective_raw": task["values"]["initial.airspeed_mps"]})]

    def close(self, now=False):
        pass


def _fake_search(tmp_path, monkeypatch, runner, out, resume=False, **change):
    import fdd_harness.experiments.search as search

    monkeypatch.setattr(search, "executor", lambda *a, **k: runner)
    monkeypatch.setattr(search, "check_objective", lambda s: None)
    f = spec_file(tmp_path, trials=10, batch=4, **change)
    return search.run_search(f, out, resume=resume)


def _values(out):
    lines = (out / "trials.jsonl").read_text().splitlines()
    return sorted((r["sampler"], r["run"], json.dumps(r["values"], sort_keys=True), r["seed"])
                  for r in map(json.loads, lines))


def test_a_search_cut_inside_a_batch_resumes_to_the_same_trials(tmp_path, monkeypatch):
    """Ctrl-C after 2 of a batch of 4 were asked: the resume asks the other 2 before it
    tells any (as the uninterrupted search did), so every later trial is the same."""
    from fdd_harness.experiments.search import SearchInterrupted

    ref = tmp_path / "ref"
    _fake_search(tmp_path, monkeypatch, FakeRunner(), ref)
    for stop in (6, 9, 13):  # inside the second batch, and later
        part = tmp_path / f"part{stop}"
        with pytest.raises(SearchInterrupted):
            _fake_search(tmp_path, monkeypatch, FakeRunner(stop_after=stop), part)
        s = _fake_search(tmp_path, monkeypatch, FakeRunner(), part, resume=True)
        assert _values(part) == _values(ref), stop
        assert s["counts"]["search"]["ok"] == 10 and s["counts"]["random"]["ok"] == 10


def test_a_stale_journal_lock_does_not_block_resume(tmp_path, monkeypatch):
    out = tmp_path / "out"
    _fake_search(tmp_path, monkeypatch, FakeRunner(), out)
    os.symlink("/nonexistent", out / "journal.log.lock")  # what SIGKILL leaves behind
    s = _fake_search(tmp_path, monkeypatch, FakeRunner(), out, resume=True)
    assert s["counts"]["search"]["ok"] == 10 and not os.path.lexists(out / "journal.log.lock")


def test_minimize_without_baseline(tmp_path, monkeypatch):
    out = tmp_path / "out"
    s = _fake_search(tmp_path, monkeypatch, FakeRunner(), out, baseline=False,
                     objective={"minimize": "initial.airspeed_mps"})
    df = pd.read_csv(out / "trials.csv")
    assert set(df["sampler"]) == {"search"} and len(df) == 10
    assert s["final_worst"]["search"] == df["value"].min() == s["worst"][0]["value"]
    assert "random" not in s["best_so_far"] and s["beats_baseline"] is False


@pytest.mark.slow
def test_shipped_objectives_are_in_a_summary(tmp_path):
    """Each shipped search's objective path, checked as the command checks it (the base
    flown once)."""
    from fdd_harness.experiments.search import check_objective

    for p in sorted((ROOT / "scenarios" / "search").glob("*.yaml")):
        value = check_objective(Search(p))
        assert value is None or isinstance(value, float)


def test_an_objective_path_into_a_list_the_space_fills():
    from fdd_harness.experiments.search import _filled_by_space

    summary = {"faults": [], "flight": {"lost": False}}
    space = {"faults": None}
    assert _filled_by_space(summary, "faults.0.delay_s", space)
    assert not _filled_by_space(summary, "faults.0.delay_s", {"initial.airspeed_mps": None})
    assert not _filled_by_space({"faults": [{"delay_s": 1}]}, "faults.0.dellay_s", space)
    assert not _filled_by_space(summary, "flight.lots", space)


@pytest.mark.slow
def test_a_search_on_a_dask_cluster_gives_the_local_trials(reference, tmp_path):
    """The same spec on a Dask cluster (two worker processes): the same trials, values and
    seeds as on the local pool, whatever ran where."""
    f, out, _ = reference
    with dask_cluster(2) as (addr, _):
        s = run_search(f, tmp_path / "dask", scheduler=addr)
    assert s["trials"] == 5
    pd.testing.assert_frame_equal(table(tmp_path / "dask"), table(out))


@pytest.mark.slow
def test_cmaes_search_is_its_own_sampler_and_reproduced_whatever_the_workers(tmp_path):
    """``sampler: cmaes`` (CMA-ES over the numeric values, a choice drawn at random): the
    same trials on one worker as on two, and not the trials TPE asks for from the same seed."""
    numeric = {"initial.airspeed_mps": {"uniform": [22, 50]},
               "faults.0.position_deg": {"uniform": [-4, 5]},
               "faults.0.kind": {"choice": ["lock_in_place"]}}
    runs = {}
    for name, sampler, workers in (("a", "cmaes", 2), ("b", "cmaes", 1), ("c", "tpe", 2)):
        d = tmp_path / name
        d.mkdir()
        f = spec_file(d, sampler=sampler, trials=6, space=numeric)
        s = run_search(f, d / "out", workers=workers)
        assert s["sampler"] == sampler and s["trials"] == 6
        runs[name] = table(d / "out")
    pd.testing.assert_frame_equal(runs["a"], runs["b"])
    search = {k: v[v["sampler"] == "search"].reset_index(drop=True) for k, v in runs.items()}
    later = slice(2, None)  # past the first batch, which both draw independently
    assert not search["a"]["initial.airspeed_mps"][later].equals(
        search["c"]["initial.airspeed_mps"][later])
    # the random baseline is the same stream whichever sampler searches
    pd.testing.assert_frame_equal(runs["a"][runs["a"]["sampler"] == "random"]
                                  .reset_index(drop=True),
                                  runs["c"][runs["c"]["sampler"] == "random"]
                                  .reset_index(drop=True))
