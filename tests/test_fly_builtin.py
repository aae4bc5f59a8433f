"""``annpd fly`` on the built-in vehicle: the whole paper scenario, each controller, lockstep.

Each flight is a real ``annpd fly`` process that starts its own ``python -m sim`` and talks to it
over MAVLink on UDP loopback, inside a private network namespace where the test has one.
"""

import json
from pathlib import Path

import pytest
from pymavlink import mavutil
from support_cli import annpd

from annpd_cli.core import client_core
from annpd_cli.flightlog import build_summary


def _summary(done) -> dict:
    assert done.returncode == 0, f"exit {done.returncode}: {done.stderr[-2000:]}"
    return json.loads(done.stdout.strip().splitlines()[-1])


def _log_dir(root: Path) -> Path:
    (log_dir,) = [p for p in root.iterdir() if (p / "flight.csv").is_file()]
    return log_dir


# Horizontal distance from the secure site at touchdown. PID_pos is the authors' PID with their
# unclamped integrator: the 100 m dash winds it up, and it unwinds with a time constant kp/ki = 20 s,
# so it still holds 2-3 m off the site when the land phase descends (2.60 ± 0.26 m over seeds 1-10
# since the vehicle has realistic rotor drag, 1.48 ± 0.11 m before). That is the faithful baseline's
# real behaviour, reported as such, not a tolerance to tune away (missions/gains/pid_clamped.toml
# lands within 0.2 m).
LANDING_BOUND_M = {"annpd": 1.0, "fcu": 1.0, "pid": 3.5}


@pytest.mark.parametrize("controller", ["annpd", "pid", "fcu"])
def test_paper_mission_completes_survives_the_failure_and_lands_at_the_site(tmp_path, monkeypatch, controller):
    done = annpd(
        "fly",
        "missions/paper.toml",
        "--controller",
        controller,
        "--speed",
        "max",
        "--quiet",
        "--json",
        "--log-dir",
        tmp_path,
    )
    summary = _summary(done)
    print(
        f"{controller}: mean error {summary['tracking']['mean_error_m']:.3f} m, max speed "
        f"{summary['max_speed_mps']:.2f} m/s, landing error {summary['landing']['error_m']:.3f} m, "
        f"altitude drop after failure {summary['failure']['altitude_drop_m']:.3f} m"
    )
    assert summary["controller"] == controller
    assert summary["completed"] and summary["landed"] and not summary["crashed"]
    assert summary["landing"]["fallback"] is None  # touched down under its own control
    assert summary["failure"] is not None and summary["failure"]["motor"] == 1
    assert summary["landing"]["error_m"] < LANDING_BOUND_M[controller]
    assert summary["failure"]["altitude_drop_m"] < 1.0
    log_dir = _log_dir(tmp_path)
    for name in ("flight.csv", "telemetry.tlog", "summary.json", "meta.json"):
        assert (log_dir / name).stat().st_size > 0, name
    assert "motor_failure:1" in (log_dir / "flight.csv").read_text()
    # One build compiled (or failed to compile) both the client's core and the vehicle's.
    meta = json.loads((log_dir / "meta.json").read_text())
    assert meta["core"] == {"client": client_core(), "vehicle": client_core()}
    # The summary came from the rows the flight kept in memory: flight.csv read back says the same.
    assert json.loads((log_dir / "summary.json").read_text()) == build_summary(log_dir)
    monkeypatch.setenv("MAVLINK20", "1")  # mavutil picks its MAVLink 2 parser when the log is opened
    senders = _tlog_senders(log_dir / "telemetry.tlog")
    assert senders.get((1, 1), 0) > 1000 and senders.get((255, 190), 0) > 1000, senders  # both directions


def _tlog_senders(path: Path) -> dict:
    """(sysid, compid) → message count in a tlog, read back with pymavlink as MAVExplorer would."""
    log = mavutil.mavlink_connection(str(path), dialect="common")
    counts: dict = {}
    while (msg := log.recv_match()) is not None:
        key = (msg.get_srcSystem(), msg.get_srcComponent())
        counts[key] = counts.get(key, 0) + 1
    return counts


def test_lockstep_flights_with_the_same_seed_are_identical(tmp_path):
    logs = []
    for run in ("a", "b"):
        done = annpd(
            "fly",
            "missions/hover_failure.toml",
            "--speed",
            "max",
            "--quiet",
            "--seed",
            "7",
            "--log-dir",
            tmp_path / run,
        )
        assert done.returncode == 0, done.stderr[-2000:]
        logs.append((_log_dir(tmp_path / run) / "flight.csv").read_bytes())
    assert logs[0] == logs[1]
    assert len(logs[0].splitlines()) > 100
