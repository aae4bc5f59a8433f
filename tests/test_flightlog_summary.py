"""build_summary and the metrics against synthetic flights with known answers.

The synthetic flight is written with FlightLog itself and read back, so these tests cover the
whole path writer -> flight.csv -> reader -> metrics -> summary.json.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from annpd_cli.flightlog import FLIGHT_CSV_COLUMNS, FlightLog, build_summary, read_flight_csv, tracking_metrics
from annpd_cli.flightlog.metrics import ABORT_EVENTS, acceleration_mps2

RATE_HZ = 50
DT_S = 1.0 / RATE_HZ
# (type, t_start_s, t_end_s) of the synthetic mission; touchdown ends the land phase.
PHASES = (("takeoff", 0.0, 2.0), ("dash", 2.0, 6.0), ("hover", 6.0, 8.0), ("land", 8.0, 10.0))
FAILURE_T_S = 7.0
TOUCHDOWN_T_S = 10.0
LANDING_TARGET_NE_M = [10.0, 2.0]


def synthetic_meta(failure: bool = True) -> dict:
    """meta for FlightLog.create matching the synthetic mission."""
    return {
        "mission_path": "missions/synthetic.toml",
        "vehicle": "builtin",
        "landing_target_ne_m": LANDING_TARGET_NE_M,
        "failure_plan": [{"type": "motor_failure", "motor": 1, "t_s": FAILURE_T_S}] if failure else [],
        "phases": [{"type": kind, "t_start_s": start, "t_end_s": end} for kind, start, end in PHASES],
    }


def synthetic_rows(
    error_ned_m=(1.0, 0.0, 0.0),
    failure: bool = True,
    dip_m: float = 0.0,
    dip_rows: int = 25,
    dip_descent_mps: float = 0.0,
    final_descent_mps: float = 0.3,
    touchdown_phase: int = 4,
    ann: bool = True,
    end_t_s: float = TOUCHDOWN_T_S + 0.1,
    dash_extra_m: float = 0.0,
) -> list[list]:
    """Rows (in FLIGHT_CSV_COLUMNS order) of a 50 Hz flight from t = -1 s to ``end_t_s``.

    Before t = 0 the rows look like the flight runner's: empty ``t_s``, phase 0 "preflight".

    Known answers by construction:
    - err = ``error_ned_m`` on every row, except that for ``dip_rows`` rows from the failure the
      vehicle is ``dip_m`` below the reference (err_z = -dip_m), descending at ``dip_descent_mps``;
    - the north velocity ramps 0 -> 4 m/s at 2 m/s^2 over t = 2..4 s and back to 0 by t = 6 s,
      so max ground speed is 4 m/s and max acceleration 2 m/s^2; the land phase descends at
      ``final_descent_mps``; the reference runs 1 m/s north, plus ``dash_extra_m`` spread over
      the dash (positions only: the logged velocities stay as above);
    - the vehicle touches down at t = 10 s in phase ``touchdown_phase``, at the reference
      (10, 2) minus the error, and is disarmed from the next row on.
    """
    rows = []
    n_steps = round((end_t_s + 1.0) / DT_S) + 1
    failure_row = None
    for step in range(n_steps):
        t_s = -1.0 + step * DT_S
        t_ms = round(t_s * 1000)
        t_s = t_ms / 1000.0
        phase = 0
        for number, (_, start, _end) in enumerate(PHASES, start=1):
            if t_s >= start - 1e-9:
                phase = number
        if t_s > TOUCHDOWN_T_S + 1e-9:
            phase = len(PHASES)
        if abs(t_s - TOUCHDOWN_T_S) < 1e-9:
            phase = touchdown_phase
        phase_type = PHASES[phase - 1][0] if phase else "preflight"
        vx = float(np.interp(t_s, [2.0, 4.0, 6.0], [0.0, 4.0, 0.0]))
        vz = final_descent_mps if phase == 4 and 8.0 <= t_s <= TOUCHDOWN_T_S + 1e-9 else 0.0
        north_m = min(max(t_s, 0.0), 10.0) + dash_extra_m * min(max((t_s - 2.0) / 4.0, 0.0), 1.0)
        ref = (north_m, 2.0, -3.0 if t_s < 8.0 else -3.0 + 0.3 * (t_s - 8.0))
        if t_s < 0.0:
            ref = (0.0, 2.0, 0.0)  # on the ground, waiting for the mission
        err = list(error_ned_m)
        event = ""
        if failure and abs(t_s - FAILURE_T_S) < 1e-9:
            event = "motor_failure:1"
            failure_row = step
        if failure_row is not None and step - failure_row < dip_rows:
            err[2] = -dip_m
            vz = dip_descent_mps
        on_ground = t_s < 0.5 or t_s >= TOUCHDOWN_T_S - 1e-9
        if abs(t_s - TOUCHDOWN_T_S) < 1e-9:
            event = "touchdown"
        est = [r - e for r, e in zip(ref, err, strict=True)]
        row = {
            "time_boot_ms": 20000 + t_ms,
            "t_s": t_s if t_s >= 0.0 else None,  # as annpd_cli.flight's runner: empty before the mission
            "phase": phase,
            "phase_type": phase_type,
            "mode": "OFFBOARD",
            "armed": int(t_s <= TOUCHDOWN_T_S + 1e-9),
            "landed_state": "ON_GROUND" if on_ground else "IN_AIR",
            "ref_x_m": ref[0], "ref_y_m": ref[1], "ref_z_m": ref[2],
            "ref_vx_mps": 0.0, "ref_vy_mps": 0.0, "ref_vz_mps": 0.0,
            "est_x_m": est[0], "est_y_m": est[1], "est_z_m": est[2],
            "est_vx_mps": vx, "est_vy_mps": 0.0, "est_vz_mps": vz,
            "err_x_m": err[0], "err_y_m": err[1], "err_z_m": err[2],
            "u_pd_x": 2.0 * err[0], "u_pd_y": 2.0 * err[1], "u_pd_z": 2.0 * err[2],
            "u_ann_x": 0.1 * t_s if ann else None, "u_ann_y": 0.0 if ann else None, "u_ann_z": 0.0 if ann else None,
            "alpha_x": 0.1 if ann else None, "alpha_y": 0.1 if ann else None, "alpha_z": 0.1 if ann else None,
            "sp_qw": 1.0, "sp_qx": 0.0, "sp_qy": 0.0, "sp_qz": 0.0, "sp_thrust": 0.5,
            "sp_x_m": None, "sp_y_m": None, "sp_z_m": None, "sp_vx_mps": None, "sp_vy_mps": None, "sp_vz_mps": None,
            "failed_motors": [1] if failure_row is not None else [],
            "event": event,
            "fault": "",
        }  # fmt: skip
        rows.append([row[name] for name in FLIGHT_CSV_COLUMNS])
    return rows


def write_synthetic_flight(root: Path, controller: str = "annpd", seed: int = 1, **row_options) -> Path:
    """Write a complete synthetic flight log under ``root`` and return its directory."""
    log = FlightLog.create(root, "synthetic", controller, seed, synthetic_meta(row_options.get("failure", True)))
    for values in synthetic_rows(**row_options):
        log.write_row(values)
    log.finish(build_summary(log.path))
    return log.path


def test_constant_north_error_gives_known_metrics(tmp_path):
    summary = build_summary(write_synthetic_flight(tmp_path, failure=False))
    tracking = summary["tracking"]
    assert tracking["mean_error_m"] == pytest.approx(1.0, abs=1e-12)
    assert tracking["mae_m"] == pytest.approx({"x": 1.0, "y": 0.0, "z": 0.0}, abs=1e-12)
    assert tracking["rmse_m"] == pytest.approx(1.0, abs=1e-12)
    assert tracking["max_error_m"] == pytest.approx(1.0, abs=1e-12)
    assert summary["max_speed_mps"] == pytest.approx(4.0, abs=1e-9)
    assert summary["max_accel_mps2"] == pytest.approx(2.0, abs=1e-9)
    assert summary["landing"]["position"] == pytest.approx([9.0, 2.0])
    assert summary["landing"]["error_m"] == pytest.approx(1.0)
    assert summary["failure"] is None
    assert summary["duration_s"] == pytest.approx(TOUCHDOWN_T_S)
    assert (summary["completed"], summary["landed"], summary["crashed"]) == (True, True, False)
    assert [p["type"] for p in summary["phases"]] == [kind for kind, _, _ in PHASES]
    for phase, (_, start, end) in zip(summary["phases"], PHASES, strict=True):
        assert (phase["t_start_s"], phase["t_end_s"]) == pytest.approx((start, end))
        assert phase["mean_error_m"] == pytest.approx(1.0)
        assert (phase["planned_t_start_s"], phase["planned_t_end_s"]) == (start, end)
    assert summary["events"] == [{"t_s": TOUCHDOWN_T_S, "event": "touchdown"}]


def test_failure_metrics(tmp_path):
    dip_m, dip_rows = 0.5, 25
    summary = build_summary(write_synthetic_flight(tmp_path, dip_m=dip_m, dip_rows=dip_rows))
    failure = summary["failure"]
    assert failure["motor"] == 1 and failure["t_s"] == pytest.approx(FAILURE_T_S)
    assert failure["restore_t_s"] is None
    assert failure["altitude_drop_m"] == pytest.approx(dip_m)
    rows_after = round((TOUCHDOWN_T_S - FAILURE_T_S) / DT_S) + 1  # touchdown row included
    expected_after_m = (dip_rows * math.hypot(1.0, dip_m) + (rows_after - dip_rows) * 1.0) / rows_after
    assert failure["mean_error_after_m"] == pytest.approx(expected_after_m)
    mission_rows = round(TOUCHDOWN_T_S / DT_S) + 1
    assert summary["tracking"]["mae_m"]["z"] == pytest.approx(dip_rows * dip_m / mission_rows)
    assert summary["completed"] is True


def test_summary_json_written_by_finish_equals_recomputed(tmp_path):
    log_dir = write_synthetic_flight(tmp_path)
    assert json.loads((log_dir / "summary.json").read_text()) == build_summary(log_dir)
    assert sorted(p.name for p in log_dir.iterdir()) == ["flight.csv", "meta.json", "summary.json", "telemetry.tlog"]


def test_touchdown_before_land_phase_is_a_crash(tmp_path):
    summary = build_summary(write_synthetic_flight(tmp_path, touchdown_phase=3))
    assert summary["crashed"] is True and "phase 3 (hover)" in summary["crash_reason"]
    assert summary["completed"] is False


def test_fast_descent_at_touchdown_is_a_crash(tmp_path):
    summary = build_summary(write_synthetic_flight(tmp_path, final_descent_mps=3.0))
    assert summary["crashed"] is True and "3.00 m/s" in summary["crash_reason"]
    assert summary["landed"] is True and summary["completed"] is False


def test_truncated_last_line_is_dropped_and_flight_not_completed(tmp_path):
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta())
    rows = synthetic_rows()
    kept = [values for values in rows if values[1] is None or values[1] <= 5.0]  # killed mid-dash
    for values in kept:
        log.write_row(values)
    log.close()
    with open(log.csv_path, "ab") as f:
        f.write(b"26020,6.02,2,da")  # the row being written when the process died
    flight = read_flight_csv(log.path)
    assert flight.truncated and flight.n_rows == len(kept)
    assert flight["t_s"][-1] == 5.0
    summary = build_summary(log.path)
    assert (summary["completed"], summary["landed"], summary["truncated"]) == (False, False, True)
    assert summary["duration_s"] == 5.0
    assert summary["tracking"]["mean_error_m"] == pytest.approx(1.0)
    assert summary["landing"]["error_m"] is None


def test_log_killed_before_mission_start(tmp_path):
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta())
    rows = synthetic_rows()[:10]
    rows[-1][FLIGHT_CSV_COLUMNS.index("event")] = "interrupted"  # Ctrl-C before t = 0
    for values in rows:
        log.write_row(values)
    summary = build_summary(log.path)
    assert summary["tracking"]["mean_error_m"] is None and summary["max_speed_mps"] is None
    assert summary["phases"] == [] and summary["failure"] is None and summary["completed"] is False
    assert summary["events"] == [{"t_s": None, "event": "interrupted"}]
    log.finish(summary)  # strict JSON: no NaN anywhere


def test_tracking_metrics_mixed_axes():
    err = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, -1.0], [np.nan, 0.0, 0.0]])
    metrics = tracking_metrics(err)
    assert metrics["mean_error_m"] == pytest.approx(3.0)
    assert metrics["mae_m"] == pytest.approx({"x": 1.5, "y": 2.0, "z": 0.5})
    assert metrics["rmse_m"] == pytest.approx(math.sqrt(13.0))
    assert metrics["max_error_m"] == pytest.approx(5.0)


def test_acceleration_is_a_boxcar_over_the_window():
    t_s = np.arange(0.0, 2.0, 0.02)
    velocity = np.zeros((t_s.size, 3))
    velocity[:, 1] = np.where(t_s >= 1.0, 1.0, 0.0)  # a 1 m/s step east at t = 1 s
    accel = acceleration_mps2(t_s, velocity, window_s=0.2)
    assert np.isnan(accel[:10]).all() and not np.isnan(accel[10:]).any()
    # A step spread over the 0.2 s boxcar: 1 m/s / 0.2 s = 5 m/s^2, for one window after it.
    assert np.nanmax(accel) == pytest.approx(5.0)
    assert np.count_nonzero(accel > 0.0) == 10


@pytest.mark.parametrize("token", ABORT_EVENTS)
def test_abort_event_means_not_completed(tmp_path, token):
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta(failure=False))
    event_column = FLIGHT_CSV_COLUMNS.index("event")
    for values in synthetic_rows(failure=False):
        if values[1] == 9.0:  # in the land phase, before touchdown
            values[event_column] = f"{token};other"
        log.write_row(values)
    summary = build_summary(log.path)
    assert summary["landed"] is True and summary["completed"] is False
    assert {"t_s": 9.0, "event": token} in summary["events"]


def test_ground_contact_in_hover(tmp_path):
    # The reference is 3 m up: a 3 m dip puts the vehicle on the ground at the failure.
    soft = build_summary(write_synthetic_flight(tmp_path / "soft", dip_m=3.0, dip_descent_mps=1.0))
    assert soft["ground_contact"] == {"t_s": FAILURE_T_S, "phase": 3, "phase_type": "hover", "descent_mps": 1.0}
    assert soft["crashed"] is False and soft["completed"] is True
    hard = build_summary(write_synthetic_flight(tmp_path / "hard", dip_m=3.0, dip_descent_mps=4.0))
    assert hard["crashed"] is True and hard["completed"] is False
    assert hard["crash_reason"].startswith("hit the ground in phase 3 (hover) at t = 7.00 s, descending at 4.00 m/s")
    assert build_summary(write_synthetic_flight(tmp_path / "none"))["ground_contact"] is None
    # Down softly at the failure and still there when the land phase begins at t = 8 s.
    stays = build_summary(write_synthetic_flight(tmp_path / "stays", dip_m=3.0, dip_descent_mps=1.0, dip_rows=60))
    assert stays["crashed"] is True and stays["crash_reason"].endswith("at t = 7.00 s and did not climb back")


def test_touchdown_is_the_ground_contact_in_the_land_phase(tmp_path):
    # The vehicle reaches the ground at t = 9.5 s; the landed detector reports it at t = 10 s.
    # The estimate reads 0.3 m on the ground (before take-off too): ground level, not home, counts.
    log = FlightLog.create(tmp_path, "synthetic", "annpd", 1, synthetic_meta(failure=False))
    t_column, z_column = FLIGHT_CSV_COLUMNS.index("t_s"), FLIGHT_CSV_COLUMNS.index("est_z_m")
    for values in synthetic_rows(failure=False):
        if values[t_column] is None or values[t_column] >= 9.5:
            values[z_column] = -0.3
        log.write_row(values)
    summary = build_summary(log.path)
    assert summary["duration_s"] == 9.5 and summary["landed"] is True and summary["completed"] is True
    assert summary["phases"][-1]["t_end_s"] == 9.5
    assert {"t_s": TOUCHDOWN_T_S, "event": "touchdown"} in summary["events"]
