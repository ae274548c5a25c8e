"""Ctrl-C, SIGTERM and SIGKILL sent to real process groups mid-work: a run or a sweep ends
within a second or two with one line, no traceback, no temporary file; workers die with
their parent; an interrupted sweep resumes."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

from fdd_harness.experiments.scenario import MAX_DURATION_S
from fdd_harness.experiments.sweep import run_sweep
from helpers import sweep_rows

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
EXE = [sys.executable, "-m", "fdd_harness"]
#: The longest flight a scenario may ask for: hours of work for the tool, so the signal
#: always arrives while it is still working.
LONG_S = MAX_DURATION_S


def start(args, cwd):
    # a session of its own (as a terminal's job), SIGINT at its default (not ignored, as a
    # background job of a non-interactive shell would have it)
    return subprocess.Popen([*EXE, *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def children_of(pid):
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True,
                         text=True).stdout
    return [int(x) for x in out.split()]


def alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:  # a zombie is dead
        return fh.read().split()[2] != "Z"


def temporaries(folder):
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp") or ".stage-" in p.name]


def test_the_command_line_loads_nothing_outside_its_guard():
    """What the console script imports before main() runs is the standard library and the
    error type: everything else loads inside main's guard, so a Ctrl-C in the first
    half-second (pydantic, numpy) is an interrupt before the command started, not a
    traceback (it was one, at 0.4 s on a loaded machine)."""
    code = ("import sys, fdd_harness.cli; print(' '.join(sorted(m for m in sys.modules if "
            "m.split('.')[0] in ('pydantic', 'numpy', 'yaml', 'scipy', 'numba', 'jsbsim') "
            "or m.startswith('fdd_harness.') and m not in ('fdd_harness.cli', "
            "'fdd_harness.errors'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == ""


def test_ctrl_c_while_the_parser_loads_is_an_interrupt_before_start(monkeypatch, capsys):
    from fdd_harness import cli

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "build_parser", interrupted)
    previous = signal.getsignal(signal.SIGINT)
    try:
        assert cli.main(["run", "x.yaml"]) == 130
    finally:
        signal.signal(signal.SIGINT, previous)
    assert capsys.readouterr().err.strip() == "fdd-harness: interrupted before it started"


@pytest.mark.parametrize("delay_s", [0.4, 1.2, 2.0, 2.8, 3.6, 4.5])
def test_ctrl_c_anywhere_in_a_long_run(tmp_path, delay_s):
    scn = tmp_path / "long.yaml"
    scn.write_text(yaml.safe_dump({
        "name": "long", "duration_s": LONG_S,
        "faults": [{"surface": "aileron", "kind": "floating", "start_s": 30, "end_s": 40,
                    "amplitude_deg": 7}]}))
    out = tmp_path / "out"
    p = start(["run", scn, "--out", out], tmp_path)
    time.sleep(delay_s)
    t0 = time.perf_counter()
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=30)
    took = time.perf_counter() - t0
    assert p.returncode == 130, err  # (0 would be a run that finished before the signal)
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert took < 2.5, took
    assert not out.exists() and not temporaries(tmp_path)


def test_sigterm_ends_a_run_as_ctrl_c_does(tmp_path):
    scn = tmp_path / "long.yaml"
    scn.write_text(yaml.safe_dump({"name": "long", "duration_s": LONG_S}))
    p = start(["run", scn, "--out", tmp_path / "out"], tmp_path)
    time.sleep(2.0)
    os.killpg(p.pid, signal.SIGTERM)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err


def _sweep(tmp_path, runs=12):
    """12 runs of a 40 s flight (plumbing, not scores: the paper's base shortened)."""
    base = yaml.safe_load((ROOT / "scenarios" / "paper_floating_aileron.yaml").read_text())
    base.update(duration_s=40, faults=[{**base["faults"][0], "start_s": 15, "end_s": 35}])
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    f = tmp_path / "sw.yaml"
    f.write_text(yaml.safe_dump({"name": "sw", "base": "base.yaml", "runs": runs, "seed": 3,
                                 "vary": {"faults.0.start_s": {"uniform": [12, 25]}}}))
    return f


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The rows of :func:`_sweep` flown without a signal (what a resumed sweep must equal)."""
    tmp = tmp_path_factory.mktemp("uninterrupted")
    run_sweep(_sweep(tmp), tmp / "out", workers=2)
    return sweep_rows(tmp / "out")


def _resume(f, out, cwd):
    r = subprocess.run([*EXE, "sweep", f, "--out", out, "--resume", "--workers", "2"],
                       capture_output=True, text=True, timeout=300, cwd=cwd)
    assert r.returncode == 0, r.stderr


def test_ctrl_c_on_a_sweep_then_resume(tmp_path, uninterrupted):
    f = _sweep(tmp_path)
    out = tmp_path / "out"
    p = start(["sweep", f, "--out", out, "--workers", "2"], tmp_path)
    deadline = time.time() + 120
    while time.time() < deadline:  # wait for some rows
        csv = out / "runs.csv"
        if csv.exists() and len(csv.read_text().splitlines()) >= 3:
            break
        time.sleep(0.2)
    workers = children_of(p.pid)
    t0 = time.perf_counter()
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=30)
    took = time.perf_counter() - t0
    assert p.returncode == 130, err
    # one line says what was kept (besides a progress line, had 10 s passed)
    said = [ln for ln in err.strip().splitlines() if not ln.startswith("sweep sw: ")]
    assert "Traceback" not in err and len(said) == 1, err
    assert "--resume" in err and "runs saved" in err
    assert took < 3.0, took
    time.sleep(1.0)
    assert not [w for w in workers if alive(w)]
    assert not temporaries(out)
    saved = len((out / "runs.jsonl").read_text().splitlines())
    assert 2 <= saved < 12  # interrupted mid-sweep: some runs saved, not all
    _resume(f, out, tmp_path)
    rows = (out / "runs.csv").read_text().splitlines()
    assert len(rows) == 13 and [int(x.split(",")[0]) for x in rows[1:]] == list(range(12))
    pd.testing.assert_frame_equal(sweep_rows(out), uninterrupted)


def test_a_killed_sweeps_workers_die_with_it_and_it_resumes(tmp_path, uninterrupted):
    f = _sweep(tmp_path)
    out = tmp_path / "out"
    p = start(["sweep", f, "--out", out, "--workers", "2"], tmp_path)
    deadline = time.time() + 60
    workers = []
    while time.time() < deadline and len(workers) < 2:
        workers = [w for w in children_of(p.pid)
                   if "spawn_main" in Path(f"/proc/{w}/cmdline").read_text()]
        time.sleep(0.2)
    assert len(workers) == 2
    helpers = children_of(p.pid)  # the workers and the resource tracker
    os.kill(p.pid, signal.SIGKILL)
    p.communicate(timeout=30)
    deadline = time.time() + 5
    while time.time() < deadline and any(alive(w) for w in helpers):
        time.sleep(0.1)
    assert not [w for w in helpers if alive(w)], "left running after their parent died"
    # SIGKILL leaves no chance to tidy up: resume still flies what is missing, once
    assert len((out / "runs.jsonl").read_text().splitlines()) < 12
    _resume(f, out, tmp_path)
    pd.testing.assert_frame_equal(sweep_rows(out), uninterrupted)


def test_an_interrupt_an_extension_turns_into_its_own_error_is_still_an_interrupt(monkeypatch,
                                                                                  capsys):
    """pydantic_core's Rust, interrupted while it loads, raises a PanicException (no
    Exception: a BaseException); numpy an ImportError. After a Ctrl-C either is an
    interrupt (exit 130, one line); without one, a SystemExit still passes."""
    from fdd_harness import cli

    class Panic(BaseException):
        pass

    def panicked(args):
        cli._INTERRUPTED[0] = True  # as the handler main installs records a Ctrl-C
        raise Panic("failed to import the datetime C API")

    monkeypatch.setattr(cli, "_cmd_validate", panicked)
    previous = signal.getsignal(signal.SIGINT)
    try:
        assert cli.main(["validate", "x.yaml"]) == 130
        assert capsys.readouterr().err.startswith("fdd-harness validate: interrupted")

        def exits(args):
            raise SystemExit(4)

        monkeypatch.setattr(cli, "_cmd_validate", exits)
        with pytest.raises(SystemExit):
            cli.main(["validate", "x.yaml"])
    finally:
        signal.signal(signal.SIGINT, previous)


def test_ctrl_c_while_the_command_line_module_loads(monkeypatch, capsys):
    """The console script's entry imports the command line inside its own guard."""
    import importlib.abc

    from fdd_harness import __main__ as entry

    class Interrupting(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "fdd_harness.cli":
                raise KeyboardInterrupt
            return None

    monkeypatch.delitem(sys.modules, "fdd_harness.cli", raising=False)
    monkeypatch.setattr(sys, "meta_path", [Interrupting(), *sys.meta_path])
    assert entry.main() == 130
    assert capsys.readouterr().err.strip() == "fdd-harness: interrupted before it started"
