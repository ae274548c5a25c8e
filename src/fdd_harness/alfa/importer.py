"""One ALFA flight folder to a replay log table and a flight record (docs/alfa.md, "Import").

An ALFA sequence folder holds one CSV per ROS topic, ``<flight>/<flight>-<topic>.csv``, each row a
message with its bag time ``%time`` (integer ns). This module

- takes the ``mavros-imu-data_raw`` rows as the clock (10 per second, each a new gyro sample):
  log row k is IMU row k, ``t_s = k * 0.1`` exactly (a constant step, as replay needs), the IMU
  arrival and header stamps kept as ``imu_time_s`` and ``imu_stamp_s`` (seconds from the first
  log row); a log whose IMU stamps drift from the nominal grid by more than
  ``max_clock_drift_s`` (a dropped IMU sample) is refused, naming the row;
- holds the latest row of every slower topic at or before each log row (causal zero-order hold,
  by bag time), after dropping the first log rows before every topic has spoken;
- carries roll, pitch and heading forward from their 2.6 Hz updates by integrating the gyro
  (Euler kinematics) to each log row;
- turns FLU / ENU into FRD / NED (u = x, v = -y, w = -z; p = x, q = -y, r = -z);
- turns PWM into radians through the aircraft's calibration file;
- rebuilds the aileron and rudder commands from the servo outputs without the failure labels
  (:func:`rebuild_aileron_us`, :func:`rebuild_rudder_us`);
- reads the failures from the ``failure_status-*`` topics for the record and ``true_mode`` only.

Every problem in the input (a missing topic or column, a non-numeric cell, time running
backwards) is collected and raised as one :class:`~fdd_harness.alfa.AlfaError`, each line naming
the file, the column and the row.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fdd_harness.alfa.calibration import Calibration, default_calibration, load_calibration
from fdd_harness.alfa.errors import AlfaError, row_text
from fdd_harness.output.record import atomic_write
from fdd_harness.vocabulary import MODE_SURFACES, SURFACE_MODE


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (:func:`fdd_harness.output.record.
    atomic_write`)."""
    atomic_write(path, lambda p: p.write_text(text, encoding="utf-8", newline="\n"))

DT_S = 0.1  # the IMU clock's nominal step
CLOCK_TOPIC = "mavros-imu-data_raw"
FLIGHTS_FORMAT = "fdd-harness/alfa-flights/1"

#: Topics read, and the columns each must have (besides ``%time``).
TOPICS: dict[str, tuple[str, ...]] = {
    "mavros-imu-data_raw": ("field.header.stamp", "field.angular_velocity.x",
                            "field.angular_velocity.y", "field.angular_velocity.z",
                            "field.linear_acceleration.x", "field.linear_acceleration.y",
                            "field.linear_acceleration.z"),
    "mavros-local_position-odom": ("field.twist.twist.linear.x", "field.twist.twist.linear.y",
                                   "field.twist.twist.linear.z"),
    "mavros-nav_info-roll": ("field.commanded", "field.measured"),
    "mavros-nav_info-pitch": ("field.commanded", "field.measured"),
    "mavros-nav_info-yaw": ("field.measured",),
    "mavros-nav_info-airspeed": ("field.commanded",),
    "mavros-vfr_hud": ("field.airspeed", "field.groundspeed", "field.throttle",
                       "field.altitude", "field.climb"),
    "mavros-wind_estimation": ("field.twist.linear.x", "field.twist.linear.y"),
    "mavros-rc-out": tuple(f"field.channels{i}" for i in range(8)),
    "mavros-global_position-rel_alt": ("field.data",),
}
FAILURE_TOPICS = ("aileron", "elevator", "rudder", "engines")

#: failure_status code -> (surface, kind), per topic (ALFA IJRR 2021, section 3.3; the data).
FAILURE_CODES: dict[str, dict[int, tuple[str, str]]] = {
    "aileron": {1: ("right_aileron", "stuck_at_neutral"), 2: ("left_aileron", "stuck_at_neutral"),
                3: ("both_ailerons", "stuck_at_neutral")},
    "rudder": {1: ("rudder", "stuck_at_neutral"), 2: ("rudder", "hard_over_left"),
               3: ("rudder", "hard_over_right")},
    "elevator": {1: ("elevator", "stuck_at_neutral")},
    "engines": {1: ("engine", "engine_off")},
}
MODE_ORDER = MODE_SURFACES  # the vocabulary's: aileron, elevator, rudder, engine
STATUS_PERIOD_S = 0.5  # failure_status messages come at 2 Hz while a fault is active
STATUS_GAP_S = 1.5  # a longer silence between messages ends a failure
AIRSPEED_ZERO_FRACTION = 0.05  # more exact zeros than this: a dead pitot, no airspeed column
HARD_OVER_US = 350.0  # a rudder offset at least this large is taken as a hard-over, not a mix
G_MPS2 = 9.80665

#: The log's columns, in order (``meas_airspeed_mps`` only when the pitot works).
LOG_COLUMNS = (
    "t_s", "imu_time_s", "imu_stamp_s",
    "meas_u_mps", "meas_v_mps", "meas_w_mps", "meas_p_rad_s", "meas_q_rad_s", "meas_r_rad_s",
    "meas_phi_rad", "meas_theta_rad", "meas_psi_rad", "meas_attitude_age_s",
    "meas_ax_mps2", "meas_ay_mps2", "meas_az_mps2", "meas_airspeed_mps",
    "roll_demand_rad", "pitch_demand_rad", "airspeed_demand_mps",
    "aileron_cmd_rad", "rudder_cmd_rad",
    "vfr_throttle_out", "vfr_groundspeed_mps", "vfr_altitude_m", "vfr_climb_mps", "rel_alt_m",
    "wind_n_mps", "wind_e_mps",
    "servo_out_elevator_us", "servo_out_throttle_us", "servo_out_rudder_us",
    "servo_out_left_aileron_us", "servo_out_right_aileron_us",
    "true_mode",
)
#: Columns that are post-fault outputs or truth: for plots and scoring, never a detector input.
OUTPUT_COLUMNS = ("vfr_throttle_out", "servo_out_elevator_us", "servo_out_throttle_us",
                  "servo_out_rudder_us", "servo_out_left_aileron_us",
                  "servo_out_right_aileron_us", "true_mode")

# Aileron-command sources of :func:`rebuild_aileron_us`.
SRC_BOTH, SRC_LEFT, SRC_RIGHT, SRC_RUDDER, SRC_NEAREST = range(5)
SOURCE_NAMES = ("both_equal", "left_only", "right_only", "rudder_mix", "nearest_to_mix")


@dataclass(frozen=True)
class Topic:
    """One topic file: bag times (int ns) and numeric columns (float; the header stamp as
    int ns)."""

    file: Path
    time_ns: np.ndarray
    columns: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.time_ns)


@dataclass
class ImportedFlight:
    """A flight: the log table, its record for ``flights.json``, and the per-row command
    sources (for measurement; not written, since a detector must not read them)."""

    name: str
    log: pd.DataFrame
    record: dict[str, Any]
    aileron_source: np.ndarray = field(repr=False)


# ---------------------------------------------------------------------------------------------
# Reading and checking the topic files


def topic_path(folder: Path, flight: str, topic: str) -> Path:
    """``<folder>/<flight>-<topic>.csv``."""
    return folder / f"{flight}-{topic}.csv"


def read_topic(path: Path, columns: Sequence[str], errors: list[str]) -> Topic | None:
    """Read one topic file; problems are appended to ``errors`` (and None returned)."""
    if not path.is_file():
        errors.append(f"{path}: missing topic file; expected an ALFA topic CSV "
                      "(<flight>/<flight>-<topic>.csv)")
        return None
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False, encoding="utf-8")
    except UnicodeDecodeError as exc:
        errors.append(f"{path}: not UTF-8 text (byte {exc.start})")
        return None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as exc:
        msg = str(exc).strip().splitlines()[0][:160] if str(exc).strip() else "empty"
        errors.append(f"{path}: not a CSV table ({msg})")
        return None
    need = ("%time", *columns)
    missing = [c for c in need if c not in df.columns]
    if missing:
        errors.append(f"{path}: missing column(s) {', '.join(missing)}")
        return None
    if len(df) == 0:
        errors.append(f"{path}: no data rows; expected at least one message")
        return None
    n_before = len(errors)
    time_ns = _int_column(path, "%time", df["%time"], errors)
    values = {}
    for c in columns:
        if c == "field.header.stamp":
            values[c] = _int_column(path, c, df[c], errors)
        else:
            values[c] = _float_column(path, c, df[c], errors)
    if len(errors) > n_before:
        return None
    for c in ("%time", "field.header.stamp"):
        t = time_ns if c == "%time" else values.get(c)
        if t is None:
            continue
        back = np.flatnonzero(np.diff(t) < 0)
        if len(back):
            i = int(back[0]) + 1
            errors.append(f"{path}: column {c}, {row_text(i)}: {int(t[i])} after {int(t[i - 1])}; "
                          "expected time that does not run backwards"
                          + (f" ({len(back)} such rows)" if len(back) > 1 else ""))
    if len(errors) > n_before:
        return None
    return Topic(path, time_ns, values)


def _bad_cell(path: Path, col: str, text: pd.Series, bad: np.ndarray, what: str) -> str:
    i = int(bad[0])
    cell = str(text.iloc[i])
    shown = "empty" if cell.strip() == "" else repr(cell[:30])
    more = f" ({len(bad)} such rows)" if len(bad) > 1 else ""
    return f"{path}: column {col}, {row_text(i)}: {shown}; expected {what}{more}"


def _float_column(path: Path, col: str, text: pd.Series, errors: list[str]) -> np.ndarray:
    arr = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(~np.isfinite(arr))
    if len(bad):
        errors.append(_bad_cell(path, col, text, bad, "a finite number"))
    return arr


def _int_column(path: Path, col: str, text: pd.Series, errors: list[str]) -> np.ndarray:
    s = text.str.strip()
    ok = s.str.fullmatch(r"[+-]?[0-9]{1,19}").to_numpy(dtype=bool)
    bad = np.flatnonzero(~ok)
    if len(bad):
        errors.append(_bad_cell(path, col, text, bad, "an integer time in nanoseconds"))
        return np.zeros(len(s), dtype=np.int64)
    return s.astype(np.int64).to_numpy()


def flight_name(folder: Path) -> str:
    """The sequence name: the folder's name (``carbonZ_<date-time>_<index>_<scenario>``)."""
    return folder.name


def read_flight(folder: str | Path) -> tuple[dict[str, Topic], dict[str, Topic]]:
    """Every topic the import needs, and the ``failure_status-*`` topics present; raises
    :class:`AlfaError` listing every problem of every file."""
    folder = Path(folder)
    if not folder.is_dir():
        raise AlfaError([f"{folder}: no such folder; expected an ALFA sequence folder"])
    name = flight_name(folder)
    errors: list[str] = []
    topics: dict[str, Topic] = {}
    for topic, cols in TOPICS.items():
        t = read_topic(topic_path(folder, name, topic), cols, errors)
        if t is not None:
            topics[topic] = t
    failures: dict[str, Topic] = {}
    for surf in FAILURE_TOPICS:
        p = topic_path(folder, name, f"failure_status-{surf}")
        if p.is_file():
            t = read_topic(p, ("field.data",), errors)
            if t is not None:
                failures[surf] = t
    if errors:
        raise AlfaError(errors)
    return topics, failures


# ---------------------------------------------------------------------------------------------
# The command rebuild (label-free)


def rebuild_aileron_us(left_us: np.ndarray, right_us: np.ndarray, rudder_us: np.ndarray,
                       neutral_us: float = 1500.0, mix: float = 0.5,
                       hard_over_us: float = HARD_OVER_US) -> tuple[np.ndarray, np.ndarray]:
    """The aileron command (PWM, us) from the two aileron outputs and the rudder output,
    without failure labels; returns the command and the source of each sample
    (:data:`SOURCE_NAMES`).

    The rule (offsets from neutral, ``a = left``, ``b = right``, ``d = rudder``):

    1. ``a == b != 0``: both ailerons carry the command (one command drives both).
    2. ``a != b`` and one of them exactly neutral: that one is stuck; the other carries it.
    3. ``a == b == 0``: either flying neutral or both stuck; the rudder, which follows
       ``mix * aileron`` outside rudder failures, gives ``d / mix`` unless it is at a
       hard-over (``|d| >= hard_over_us``) or at neutral itself (then 0).
    4. ``a != b``, neither neutral (a surface caught moving to its fault value between two
       servo samples): the one nearer ``d / mix``, or their mean if the rudder is at a
       hard-over.
    """
    a = np.asarray(left_us, dtype=float) - neutral_us
    b = np.asarray(right_us, dtype=float) - neutral_us
    d = np.asarray(rudder_us, dtype=float) - neutral_us
    mixed = d / mix
    rudder_ok = np.abs(d) < hard_over_us
    cmd = np.where(a == b, a, 0.0)
    src = np.full(a.shape, SRC_BOTH, dtype=np.int8)
    left_only = (a != b) & (b == 0.0)
    right_only = (a != b) & (a == 0.0)
    cmd = np.where(left_only, a, cmd)
    src[left_only] = SRC_LEFT
    cmd = np.where(right_only, b, cmd)
    src[right_only] = SRC_RIGHT
    both_zero = (a == 0.0) & (b == 0.0) & rudder_ok & (d != 0.0)
    cmd = np.where(both_zero, mixed, cmd)
    src[both_zero] = SRC_RUDDER
    neither = (a != b) & (a != 0.0) & (b != 0.0)
    nearer = np.where(np.abs(a - mixed) <= np.abs(b - mixed), a, b)
    cmd = np.where(neither, np.where(rudder_ok, nearer, 0.5 * (a + b)), cmd)
    src[neither] = SRC_NEAREST
    return cmd + neutral_us, src


def rebuild_rudder_us(aileron_cmd_us: np.ndarray, neutral_us: float = 1500.0,
                      mix: float = 0.5) -> np.ndarray:
    """The rudder command (PWM, us): the autopilot's aileron-to-rudder mix of the rebuilt
    aileron command, ``neutral + mix * (aileron - neutral)`` (the rudder's own output is stuck
    during a rudder failure, and no other rudder demand is recorded)."""
    return neutral_us + mix * (np.asarray(aileron_cmd_us, dtype=float) - neutral_us)


def rebuild_agreement(left_us: np.ndarray, right_us: np.ndarray, rudder_us: np.ndarray,
                      neutral_us: float = 1500.0, mix: float = 0.5) -> dict[str, Any]:
    """How well the rebuild reproduces the command where it is known: over servo samples
    where both aileron outputs agree (healthy: the command is known exactly), the rudder rule
    against the recorded rudder, and the both-ailerons fallback (rule 3, ``d / mix``) against
    the recorded aileron. Errors in us."""
    a = np.asarray(left_us, float) - neutral_us
    b = np.asarray(right_us, float) - neutral_us
    d = np.asarray(rudder_us, float) - neutral_us
    known = a == b
    out: dict[str, Any] = {"samples": int(len(a)), "samples_with_known_command": int(known.sum())}
    if known.sum() == 0:
        return out
    e_rud = d[known] - mix * a[known]
    e_ail = d[known] / mix - a[known]
    out.update({
        "rudder_from_aileron_rms_us": float(np.sqrt(np.mean(e_rud ** 2))),
        "rudder_from_aileron_within_1us": float(np.mean(np.abs(e_rud) <= 1.0)),
        "aileron_from_rudder_rms_us": float(np.sqrt(np.mean(e_ail ** 2))),
        "aileron_from_rudder_within_2us": float(np.mean(np.abs(e_ail) <= 2.0)),
        "aileron_rms_us": float(np.sqrt(np.mean(a[known] ** 2))),
    })
    return out


# ---------------------------------------------------------------------------------------------
# Time base, hold and propagation


def hold_index(source_ns: np.ndarray, clock_ns: np.ndarray) -> np.ndarray:
    """For each clock time, the index of the latest source row at or before it (-1: none)."""
    return np.searchsorted(source_ns, clock_ns, side="right") - 1


def hold_stats(source: np.ndarray, idx: np.ndarray, clock_ns: np.ndarray,
               source_ns: np.ndarray) -> dict[str, Any]:
    """What a hold did: ``held_rows``: log rows with no new message since the previous row;
    ``stale_rows``: log rows whose value did not change from the previous row (held, or a
    message repeating the value); ``max_age_s``: the oldest value used."""
    vals = source[idx].reshape(len(idx), -1)
    new_msg = np.r_[True, np.diff(idx) > 0]
    changed = np.r_[True, np.any(np.diff(vals, axis=0) != 0, axis=1)]
    age = (clock_ns - source_ns[idx]) / 1e9
    return {"held_rows": int((~new_msg).sum()), "stale_rows": int((~changed).sum()),
            "max_age_s": round(float(age.max()), 6)}


def value_updates(values: np.ndarray) -> np.ndarray:
    """Indices of rows whose value differs from the row before (row 0 included): the updates
    of a topic that repeats a slower value."""
    v = values.reshape(len(values), -1)
    return np.flatnonzero(np.r_[True, np.any(np.diff(v, axis=0) != 0, axis=1)])


def euler_rates(phi: float, theta: float, p: float, q: float, r: float) -> tuple[float, ...]:
    """(phi_dot, theta_dot, psi_dot), rad/s, from body rates (FRD) and roll/pitch (rad)."""
    sp, cp = math.sin(phi), math.cos(phi)
    ct = math.cos(theta)
    ct = math.copysign(max(abs(ct), 1e-3), ct)
    phid = p + (q * sp + r * cp) * math.tan(theta)
    thd = q * cp - r * sp
    psid = (q * sp + r * cp) / ct
    return phid, thd, psid


def propagate_attitude(clock_ns: np.ndarray, rates_frd: np.ndarray, upd_ns: np.ndarray,
                       upd_att: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                     np.ndarray]:
    """Roll, pitch, heading (rad) at each clock time: the latest attitude update at or before
    it, carried forward by integrating the gyro (Euler kinematics, the rates of each clock
    row over the interval that ends at it). Returns the attitude (n x 3), the age of the update
    used (s), whether a new update arrived in the row's interval, and for every update after
    the first its prediction error: (propagated - update, held - update) in roll and pitch
    (m x 4, rad), the measure of what the propagation gains over a hold."""
    n = len(clock_ns)
    att = np.empty((n, 3))
    age = np.empty(n)
    fresh = np.zeros(n, dtype=bool)
    pred_err = []
    j = -1  # the update in use
    state = np.zeros(3)
    t_state = 0
    for k in range(n):
        tk = clock_ns[k]
        jn = int(np.searchsorted(upd_ns, tk, side="right")) - 1
        if jn < 0:
            raise ValueError("no attitude update at or before the first clock row")
        if jn != j:
            if j >= 0 and jn == j + 1:  # the propagated state, carried to the update's time
                h = (upd_ns[jn] - t_state) / 1e9
                rates = euler_rates(state[0], state[1], *rates_frd[k])
                pred = state[:2] + h * np.array(rates[:2])
                pred_err.append([*(pred - upd_att[jn, :2]), *(upd_att[j, :2] - upd_att[jn, :2])])
            j = jn
            state = upd_att[j].copy()
            t_state = upd_ns[j]
            fresh[k] = True
        h = (tk - t_state) / 1e9
        if h > 0:
            p, q, r = rates_frd[k]
            phid, thd, psid = euler_rates(state[0], state[1], p, q, r)
            state = state + h * np.array([phid, thd, psid])
            state[2] = (state[2] + math.pi) % (2 * math.pi) - math.pi
            t_state = tk
        att[k] = state
        age[k] = (tk - upd_ns[j]) / 1e9
    return att, age, fresh, np.array(pred_err).reshape(-1, 4)


# ---------------------------------------------------------------------------------------------
# Failures


def read_failures(failures: Mapping[str, Topic]) -> tuple[list[dict[str, Any]], list[str]]:
    """Failure episodes from the ``failure_status-*`` topics: a run of messages with one code,
    without a silence longer than :data:`STATUS_GAP_S`. Times are bag times (int ns); an unknown
    code is an error."""
    out: list[dict[str, Any]] = []
    errors: list[str] = []
    for surf, topic in failures.items():
        codes = topic.columns["field.data"]
        bad = [i for i, c in enumerate(codes) if c != int(c) or int(c) not in FAILURE_CODES[surf]]
        if bad:
            i = bad[0]
            errors.append(f"{topic.file}: column field.data, {row_text(i)}: {codes[i]:g}; "
                          f"expected a {surf} failure code {sorted(FAILURE_CODES[surf])}")
            continue
        start = 0
        for i in range(1, len(codes) + 1):
            end_run = (i == len(codes) or codes[i] != codes[i - 1]
                       or (topic.time_ns[i] - topic.time_ns[i - 1]) / 1e9 > STATUS_GAP_S)
            if end_run:
                code = int(codes[start])
                surface, kind = FAILURE_CODES[surf][code]
                out.append({"surface": surface, "kind": kind, "status_topic":
                            f"failure_status-{surf}", "status_code": code,
                            "first_ns": int(topic.time_ns[start]),
                            "last_ns": int(topic.time_ns[i - 1]), "messages": i - start})
                start = i
    out.sort(key=lambda f: (f["first_ns"], MODE_ORDER.index(SURFACE_MODE[f["surface"]])))
    return out, errors


def mode_of(surfaces: Sequence[str]) -> str:
    """The mode naming these failed surfaces: ``none`` or modes joined by ``+`` in the order
    aileron, elevator, rudder, engine."""
    modes = {SURFACE_MODE[s] for s in surfaces}
    return "+".join(m for m in MODE_ORDER if m in modes) or "none"


# ---------------------------------------------------------------------------------------------
# The import


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def import_flight(folder: str | Path, calibration: Calibration | None = None, *,
                  max_clock_drift_s: float = 0.3) -> ImportedFlight:
    """Import one ALFA sequence folder (module docstring); raises :class:`AlfaError`."""
    folder = Path(folder)
    cal = calibration if calibration is not None else load_calibration()
    name = flight_name(folder)
    topics, status = read_flight(folder)
    episodes, errors = read_failures(status)
    if errors:
        raise AlfaError(errors)
    imu = topics[CLOCK_TOPIC]
    clock_all = imu.time_ns
    # The first log row: the first IMU row at or after which every topic has spoken.
    first_needed = max(int(t.time_ns[0]) for t in topics.values())
    k0 = int(np.searchsorted(clock_all, first_needed, side="left"))
    n = len(clock_all) - k0
    if n < 2:
        raise AlfaError([f"{imu.file}: {n} IMU rows after every topic has spoken (at bag time "
                         f"{first_needed}); expected at least 2"])
    clock = clock_all[k0:]
    t0 = int(clock[0])
    t_s = np.round(np.arange(n) * DT_S, 9)
    stamp = imu.columns["field.header.stamp"][k0:]
    drift = (stamp - stamp[0]) / 1e9 - t_s
    over = np.flatnonzero(np.abs(drift) > max_clock_drift_s)
    if len(over):
        i = int(over[0]) + k0
        raise AlfaError([f"{imu.file}: column field.header.stamp, {row_text(i)}: the IMU clock is "
                         f"{drift[over[0]]:+.3f} s off the 10 Hz grid (k * {DT_S} s); expected "
                         f"within {max_clock_drift_s} s (a dropped or extra IMU sample)"])
    cols: dict[str, np.ndarray] = {"t_s": t_s, "imu_time_s": (clock - t0) / 1e9,
                                   "imu_stamp_s": (stamp - t0) / 1e9}
    ic = imu.columns
    gyro = np.column_stack([ic["field.angular_velocity.x"][k0:],
                            -ic["field.angular_velocity.y"][k0:],
                            -ic["field.angular_velocity.z"][k0:]])
    cols["meas_p_rad_s"], cols["meas_q_rad_s"], cols["meas_r_rad_s"] = gyro.T
    cols["meas_ax_mps2"] = ic["field.linear_acceleration.x"][k0:]
    cols["meas_ay_mps2"] = -ic["field.linear_acceleration.y"][k0:]
    cols["meas_az_mps2"] = -ic["field.linear_acceleration.z"][k0:]

    stats: dict[str, Any] = {CLOCK_TOPIC: {"rows": len(imu), "rows_in_log": n,
                                           "rows_dropped_at_start": k0,
                                           "updates": int(len(value_updates(gyro)))}}

    def held(topic: str, columns: Sequence[str]) -> list[np.ndarray]:
        t = topics[topic]
        idx = hold_index(t.time_ns, clock)
        vals = np.column_stack([t.columns[c] for c in columns])
        st = hold_stats(vals, idx, clock, t.time_ns)
        stats.setdefault(topic, {"rows": len(t), "updates": int(len(value_updates(vals)))})
        stats[topic].update(st)
        return [vals[idx, i] for i in range(len(columns))]

    ux, uy, uz = held("mavros-local_position-odom", ("field.twist.twist.linear.x",
                                                      "field.twist.twist.linear.y",
                                                      "field.twist.twist.linear.z"))
    cols["meas_u_mps"], cols["meas_v_mps"], cols["meas_w_mps"] = ux, -uy, -uz

    # Attitude: nav_info measured roll/pitch/yaw (deg, aircraft Euler angles), updated at
    # 2.6 Hz in 20 Hz rows; an update is a row whose (roll, pitch, yaw) differs from the last.
    roll_t, pitch_t, yaw_t = (topics[f"mavros-nav_info-{a}"] for a in ("roll", "pitch", "yaw"))
    att_ns, att_deg = _attitude_rows(roll_t, pitch_t, yaw_t)
    upd = value_updates(att_deg)
    upd_ns = att_ns[upd]
    upd_att = np.radians(att_deg[upd])
    first_upd = int(upd_ns[0])
    if first_upd > clock[0]:  # cannot happen after the start trim, but keep the contract
        raise AlfaError([f"{roll_t.file}: no attitude before the first log row"])
    att, age, fresh, perr = propagate_attitude(clock, gyro, upd_ns, upd_att)
    cols["meas_phi_rad"], cols["meas_theta_rad"], cols["meas_psi_rad"] = att.T
    cols["meas_attitude_age_s"] = age
    stats["attitude"] = {"source": "mavros-nav_info-{roll,pitch,yaw} field.measured",
                         "updates": int(len(upd)),
                         "updates_in_log": int(fresh.sum()),
                         "rows_propagated_by_gyro": int((~fresh).sum()),
                         "rows_with_new_update": int(fresh.sum()),
                         "max_age_s": round(float(age.max()), 6),
                         "next_update_error_rms_rad": {
                             "propagated_roll": _rms(perr[:, 0]),
                             "propagated_pitch": _rms(perr[:, 1]),
                             "held_roll": _rms(perr[:, 2]), "held_pitch": _rms(perr[:, 3])}}

    (cols["roll_demand_rad"],) = [np.radians(x) for x in held("mavros-nav_info-roll",
                                                              ("field.commanded",))]
    (cols["pitch_demand_rad"],) = [np.radians(x) for x in held("mavros-nav_info-pitch",
                                                               ("field.commanded",))]
    (cols["airspeed_demand_mps"],) = held("mavros-nav_info-airspeed", ("field.commanded",))
    hud = held("mavros-vfr_hud", ("field.airspeed", "field.throttle", "field.groundspeed",
                                  "field.altitude", "field.climb"))
    hud_air = topics["mavros-vfr_hud"].columns["field.airspeed"]
    zero_frac = float(np.mean(hud_air == 0.0))
    airspeed_valid = zero_frac <= AIRSPEED_ZERO_FRACTION
    if airspeed_valid:
        cols["meas_airspeed_mps"] = hud[0]
    cols["vfr_throttle_out"] = hud[1]
    cols["vfr_groundspeed_mps"], cols["vfr_altitude_m"], cols["vfr_climb_mps"] = hud[2:]
    (cols["rel_alt_m"],) = held("mavros-global_position-rel_alt", ("field.data",))
    wx, wy = held("mavros-wind_estimation", ("field.twist.linear.x", "field.twist.linear.y"))
    # MAVROS writes the vector toward where the wind comes from (data README): the air mass
    # moves along -(x, y) in ENU, i.e. north = -y, east = -x.
    cols["wind_n_mps"], cols["wind_e_mps"] = -wy, -wx

    s = cal.surfaces
    rc_cols = (s.elevator.column, cal.throttle.column, s.rudder.column, s.left_aileron.column,
               s.right_aileron.column)
    el, thr, rud, la, ra = held("mavros-rc-out", rc_cols)
    cols["servo_out_elevator_us"], cols["servo_out_throttle_us"] = el, thr
    cols["servo_out_rudder_us"] = rud
    cols["servo_out_left_aileron_us"], cols["servo_out_right_aileron_us"] = la, ra
    neutral = s.left_aileron.neutral_us
    ail_us, src = rebuild_aileron_us(la, ra, rud, neutral, cal.aileron_to_rudder_mix)
    rud_us = rebuild_rudder_us(ail_us, s.rudder.neutral_us, cal.aileron_to_rudder_mix)
    cols["aileron_cmd_rad"] = s.left_aileron.to_rad(ail_us)
    cols["rudder_cmd_rad"] = s.rudder.to_rad(rud_us)

    # Failures, in the log's time: onset = the first log row at or after the first status
    # message; end = the first log row at or after the last message + one status period.
    rc = topics["mavros-rc-out"]
    failures = []
    true_mode = np.full(n, "none", dtype=object)
    active: list[set[str]] = [set() for _ in range(n)]
    for ep in episodes:
        k_on = int(np.searchsorted(clock, ep["first_ns"], side="left"))
        k_end = int(np.searchsorted(clock, ep["last_ns"] + int(STATUS_PERIOD_S * 1e9),
                                    side="left"))
        onset_s = float(t_s[k_on]) if k_on < n else round(n * DT_S, 9)
        end_s = float(t_s[k_end]) if k_end < n else round(n * DT_S, 9)
        for k in range(min(k_on, n), min(k_end, n)):
            active[k].add(ep["surface"])
        failures.append({"surface": ep["surface"], "mode": SURFACE_MODE[ep["surface"]],
                         "kind": ep["kind"], "status_topic": ep["status_topic"],
                         "status_code": ep["status_code"], "onset_s": onset_s, "end_s": end_s,
                         "onset_time_s": round((ep["first_ns"] - t0) / 1e9, 6),
                         "last_status_time_s": round((ep["last_ns"] - t0) / 1e9, 6),
                         "status_messages": ep["messages"], "in_log": bool(k_on < n)})
    for k in range(n):
        if active[k]:
            true_mode[k] = mode_of(sorted(active[k]))
    cols["true_mode"] = true_mode

    log = pd.DataFrame({c: cols[c] for c in LOG_COLUMNS if c in cols})
    first_onset_ns = min((ep["first_ns"] for ep in episodes), default=None)
    healthy_rc = (rc.time_ns < first_onset_ns) if first_onset_ns is not None else \
        np.ones(len(rc), dtype=bool)
    agreement = rebuild_agreement(rc.columns[s.left_aileron.column][healthy_rc],
                                  rc.columns[s.right_aileron.column][healthy_rc],
                                  rc.columns[s.rudder.column][healthy_rc], neutral,
                                  cal.aileron_to_rudder_mix)
    folder_t0 = min(int(t.time_ns[0]) for t in (*topics.values(), *status.values()))
    files = sorted([*(t.file for t in topics.values()), *(t.file for t in status.values())])
    record = {
        "flight": name,
        "sequence": name,
        "scenario": _scenario(name),
        "log_file": f"{name}.csv",
        "rows": n,
        "dt_s": DT_S,
        "duration_s": round(n * DT_S, 6),
        "time_base": {
            "clock": f"{CLOCK_TOPIC} rows (one per gyro sample)",
            "t_s": f"k * {DT_S} s (nominal grid, k = log row); imu_time_s and imu_stamp_s keep "
                   "the bag time and the header stamp",
            "t0_bag_ns": t0,
            "t0_from_folder_start_s": round((t0 - folder_t0) / 1e9, 6),
            "rows_dropped_at_start": k0,
            "imu_stamp_drift_s": {"min": round(float(drift.min()), 6),
                                  "max": round(float(drift.max()), 6)},
            "hold": "latest row at or before each log row, by bag time (%time)",
        },
        "airspeed": {"valid": airspeed_valid, "zero_fraction": round(zero_frac, 6),
                     "column": "meas_airspeed_mps" if airspeed_valid else None},
        "failures": failures,
        "true_mode_changes": _mode_changes(t_s, true_mode),
        "topics": stats,
        "command_rebuild": {
            "sources": {SOURCE_NAMES[i]: int((src == i).sum()) for i in range(len(SOURCE_NAMES))},
            "agreement_before_first_failure": agreement,
        },
        "columns": list(log.columns),
        "sources": {f.name: _sha256(f) for f in files},
    }
    return ImportedFlight(name, log, record, src)


def _attitude_rows(roll: Topic, pitch: Topic, yaw: Topic):
    """The three nav_info measured angles, row-aligned (the three topics are written together
    at 20 Hz); rows are matched by order when the counts agree, else each held at the roll
    topic's times."""
    t = roll.time_ns
    cols = []
    for top in (roll, pitch, yaw):
        v = top.columns["field.measured"]
        if len(top) == len(roll):
            cols.append(v)
        else:
            idx = np.maximum(hold_index(top.time_ns, t), 0)
            cols.append(v[idx])
    return t, np.column_stack(cols)


def _rms(x: np.ndarray) -> float | None:
    return round(float(np.sqrt(np.mean(x ** 2))), 6) if len(x) else None


def _scenario(name: str) -> str:
    parts = name.split("_")
    # carbonZ_<date-time>[_<index>]_<scenario...>
    rest = parts[2:] if len(parts) > 2 else []
    if rest and rest[0].isdigit():
        rest = rest[1:]
    return "_".join(rest)


def _mode_changes(t_s: np.ndarray, modes: np.ndarray) -> list[dict[str, Any]]:
    ch = np.r_[0, np.flatnonzero(modes[1:] != modes[:-1]) + 1]
    return [{"t_s": float(t_s[i]), "true_mode": str(modes[i])} for i in ch]


# ---------------------------------------------------------------------------------------------
# Writing


def log_to_csv(log: pd.DataFrame) -> str:
    """The log as CSV text: floats as Python's shortest round-trip repr, text as is."""
    out = [",".join(log.columns)]
    arrays = [log[c].to_numpy() for c in log.columns]
    kinds = [a.dtype.kind for a in arrays]
    for i in range(len(log)):
        out.append(",".join(repr(float(a[i])) if k == "f" else str(a[i])
                            for a, k in zip(arrays, kinds, strict=True)))
    return "\n".join(out) + "\n"


def write_flight(out_dir: str | Path, flight: ImportedFlight) -> Path:
    """Write ``DIR/<flight>.csv`` atomically; returns its path."""
    path = Path(out_dir) / flight.record["log_file"]
    atomic_write_text(path, log_to_csv(flight.log))
    return path


def write_flights_json(out_dir: str | Path, flights: Sequence[ImportedFlight],
                       calibration_path: str | Path | None = None) -> Path:
    """Write ``DIR/flights.json`` (every flight's record) atomically; returns its path."""
    cp = Path(calibration_path) if calibration_path is not None else default_calibration()
    doc = {"format": FLIGHTS_FORMAT,
           "calibration": {"file": str(cp), "sha256": _sha256(cp) if cp.is_file() else None},
           "flights": [f.record for f in flights]}
    path = Path(out_dir) / "flights.json"
    atomic_write_text(path, json.dumps(doc, indent=1, allow_nan=False) + "\n")
    return path


def flight_folders(root: str | Path) -> list[Path]:
    """Every ALFA sequence folder under ``root`` (a folder holding its own
    ``<name>-mavros-imu-data_raw.csv``), sorted by name."""
    root = Path(root)
    if not root.is_dir():
        raise AlfaError([f"{root}: no such folder; expected a folder of ALFA sequences"])
    return sorted(p for p in root.iterdir()
                  if p.is_dir() and topic_path(p, p.name, CLOCK_TOPIC).is_file())


def import_folder(root: str | Path, out_dir: str | Path | None = None,
                  calibration_path: str | Path | None = None) -> list[ImportedFlight]:
    """Import every sequence under ``root``; with ``out_dir``, write each log and
    ``flights.json``. Errors of every flight are collected into one :class:`AlfaError`."""
    cal = load_calibration(calibration_path)
    folders = flight_folders(root)
    if not folders:
        raise AlfaError([f"{root}: no ALFA sequence folders (none holds "
                         f"<name>/<name>-{CLOCK_TOPIC}.csv)"])
    flights, errors = [], []
    for f in folders:
        try:
            flights.append(import_flight(f, cal))
        except AlfaError as exc:
            errors.extend(exc.errors)
    if errors:
        raise AlfaError(errors)
    if out_dir is not None:
        for fl in flights:
            write_flight(out_dir, fl)
        write_flights_json(out_dir, flights, calibration_path)
    return flights
