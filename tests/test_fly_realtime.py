"""Real time, two terminals: ``annpd fly`` a hover while ``annpd fail motor 3`` cuts a rotor.

The vehicle is this test's own ``python -m sim`` on free ports; the flight connects to it as to
any PX4 (``--connect``, ``--yes``), and the failure comes from a second process on the vehicle's
ground-station port, as a user would type it in another terminal. The flight knows nothing of it
but what the vehicle says and how it flies: its failure monitor must find it (the stopped motor
output, its ESC's 0 rpm, the model-free detector), at real time, within 2 s of the cut.
"""

import json
import time
from pathlib import Path

import numpy as np
from support_cli import annpd, annpd_background
from support_vehicle import start_vehicle

from annpd_cli.flightlog import read_flight_csv


def _wait_for_mission_time(flight, log_root: Path, t_s: float, timeout_s: float) -> Path:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if flight.poll() is not None:
            raise AssertionError(f"annpd fly ended early ({flight.returncode}): {flight.stderr.read()[-2000:]}")
        logs = [p for p in log_root.glob("*") if (p / "flight.csv").is_file()] if log_root.is_dir() else []
        if logs:
            rows = read_flight_csv(logs[0] / "flight.csv")
            if rows.n_rows and np.nanmax(np.append(rows["t_s"], -1.0)) >= t_s:
                return logs[0]
        time.sleep(0.2)
    raise AssertionError(f"the flight did not reach t = {t_s} s within {timeout_s} s")


def test_hover_survives_a_motor_cut_from_another_terminal(tmp_path):
    with start_vehicle("--seed", "2", speed="1") as vehicle:
        flight = annpd_background(
            "fly",
            "missions/hover.toml",
            "--connect",
            f"udpin://127.0.0.1:{vehicle.offboard_port}",
            "--yes",
            "--quiet",
            "--json",
            "--log-dir",
            tmp_path,
            netns=False,
        )
        try:
            log_dir = _wait_for_mission_time(flight, tmp_path, 8.0, timeout_s=40.0)
            cut = annpd(
                "fail", "motor", "3", "--connect", f"udpin://127.0.0.1:{vehicle.gcs_port}", netns=False, timeout_s=30
            )
            cut_by_s = float(np.nanmax(read_flight_csv(log_dir / "flight.csv")["t_s"]))  # it came before this row
            assert cut.returncode == 0, cut.stderr
            assert "ACCEPTED" in cut.stdout
            assert "CA_FAILURE_MODE" not in cut.stderr  # the built-in vehicle names itself: no PX4 warning
            stdout, stderr = flight.communicate(timeout=90)
        finally:
            if flight.poll() is None:
                flight.kill()
    assert flight.returncode == 0, stderr[-2000:]
    summary = json.loads(stdout.strip().splitlines()[-1])
    assert summary["failure"] is None  # annpd did not cause it: nothing scripted
    by = {detection["by"]: detection for detection in summary["detection"]["detectors"]}
    # The stopped rotor's ESC reads 0 rpm while the others turn; the autopilot's output for it is 0.
    assert set(by) == {"motor_output", "esc_telemetry", "model_free"}, by
    assert by["motor_output"]["motor"] == 3 and by["esc_telemetry"]["motor"] == 3, by
    assert all(8.0 < detection["t_s"] < cut_by_s + 2.0 for detection in by.values()), (cut_by_s, by)
    rows = read_flight_csv(log_dir / "flight.csv")
    t = rows["t_s"]
    t_fail = summary["detection"]["t_s"]
    error = np.sqrt(rows["err_x_m"] ** 2 + rows["err_y_m"] ** 2 + rows["err_z_m"] ** 2)
    hover_end = summary["phases"][1]["t_end_s"]
    recovered = (t > t_fail + 6.0) & (t < hover_end)
    print(
        f"cut before t = {cut_by_s:.2f} s, found at t = {t_fail:.2f} s ({', '.join(sorted(by))}); "
        f"peak error after it {np.nanmax(error[t > t_fail]):.2f} m; "
        f"mean error 6 s on {np.nanmean(error[recovered]):.2f} m"
    )
    assert recovered.any()
    assert np.nanmean(error[recovered]) < 1.0, "no recovery after the failure"
    assert summary["completed"] and not summary["crashed"]
