"""build_summary and the metrics against synthetic flights with known answers.

The synthetic flight (``support_flightlog``) is written with FlightLog itself and read back, so
these tests cover the whole path writer -> flight.csv -> reader -> metrics -> summary.json.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from support_flightlog import (
    DT_S,
    FAILURE_T_S,
    PHASES,
    TOUCHDOWN_T_S,
    synthetic_meta,
    synthetic_rows,
    write_synthetic_flight,
)

from annpd_cli.flightlog import (
    FLIGHT_CSV_COLUMNS,
    FlightLog,
    build_summary,
    read_flight_csv,
    tracking_metrics,
)
from annpd_cli.flightlog.metrics import ABORT_EVENTS, acceleration_mps2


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


def test_summary_json_of_a_finished_log_holds_the_known_answers(tmp_path):
    log_dir = write_synthetic_flight(tmp_path, seed=4, dip_m=0.5)
    assert sorted(p.name for p in log_dir.iterdir()) == ["flight.csv", "meta.json", "summary.json", "telemetry.tlog"]
    summary = json.loads((log_dir / "summary.json").read_text())
    # The synthetic flight's answers by construction (support_flightlog.synthetic_rows).
    mission_rows = round(TOUCHDOWN_T_S / DT_S) + 1
    dip_rows = 25
    expected_mean_m = (dip_rows * math.hypot(1.0, 0.5) + (mission_rows - dip_rows) * 1.0) / mission_rows
    assert (summary["mission"], summary["controller"], summary["seed"], summary["vehicle"]) == (
        "synthetic",
        "annpd",
        4,
        "builtin",
    )
    assert (summary["completed"], summary["landed"], summary["crashed"]) == (True, True, False)
    assert summary["tracking"]["mean_error_m"] == pytest.approx(expected_mean_m, rel=1e-12)
    assert summary["tracking"]["max_error_m"] == pytest.approx(math.hypot(1.0, 0.5), rel=1e-12)
    assert summary["failure"]["motor"] == 1 and summary["failure"]["altitude_drop_m"] == pytest.approx(0.5)
    assert summary["duration_s"] == pytest.approx(TOUCHDOWN_T_S) and summary["rows"] == mission_rows + 50 + 5
    assert summary["log_dir"] == str(log_dir) and summary["truncated"] is False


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
    log.flush()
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
    log.flush()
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
    log.flush()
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
    log.flush()
    summary = build_summary(log.path)
    assert summary["duration_s"] == 9.5 and summary["landed"] is True and summary["completed"] is True
    assert summary["phases"][-1]["t_end_s"] == 9.5
    assert {"t_s": TOUCHDOWN_T_S, "event": "touchdown"} in summary["events"]
