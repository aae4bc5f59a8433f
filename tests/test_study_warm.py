"""Warm workers (``annpd_cli/flight/worker.py``; the vehicle's ``--serve``): a study flown in warm
workers gives the cold engine's results bit for bit, and a worker that dies mid-flight costs that
flight only."""

from __future__ import annotations

import json
import os
import signal
import threading
from pathlib import Path

from support_cli import annpd, child_processes, wait_for
from support_files import SHORT_MISSION_TOML, read_csv_rows, write_mission
from test_client_digests import MISSION as DIGEST_MISSION

from annpd_cli.flight.job import FlightJob
from annpd_cli.flight.worker import FlightWorker

VARY_BY_RUN = {"host", "log_dir"}


def _sweep(tmp_path: Path, engine: str) -> tuple[list[dict[str, str]], dict[tuple[str, str], dict]]:
    """A three-flight study (two controllers, two seeds, a rotor lost, wind and turbulence) in one
    job: its results.csv rows and each flight's summary.json by (controller, seed)."""
    mission = write_mission(tmp_path, DIGEST_MISSION, "digest.toml")
    study = tmp_path / "study.toml"
    study.write_text(f'name = "warm"\nmission = "{mission}"\ncontrollers = ["annpd", "pid"]\nseeds = "3-4"\n')
    out = tmp_path / f"out-{engine}"
    done = annpd(
        "sweep", study, "--out", out, "--jobs", "1", "--json", env=dict(os.environ, ANNPD_STUDY_WORKERS=engine)
    )
    assert done.returncode == 0, done.stderr[-2000:]
    rows = read_csv_rows(out / "results.csv")
    summaries = {
        (row["controller"], row["seed"]): json.loads((Path(row["log_dir"]) / "summary.json").read_text())
        for row in rows
    }
    return rows, summaries


def test_a_study_in_warm_workers_reproduces_the_cold_engines_results_bit_for_bit(tmp_path):
    cold_rows, cold_summaries = _sweep(tmp_path, "cold")
    warm_rows, warm_summaries = _sweep(tmp_path, "warm")
    assert len(warm_rows) == 4 and all(row["completed"] == "true" for row in warm_rows)

    def kept(row: dict[str, str]) -> dict[str, str]:
        return {key: value for key, value in row.items() if key not in VARY_BY_RUN}

    def by_key(rows: list[dict[str, str]]) -> dict[tuple[str, str], dict[str, str]]:
        return {(row["controller"], row["seed"]): kept(row) for row in rows}

    assert list(warm_rows[0]) == list(cold_rows[0])
    assert by_key(warm_rows) == by_key(cold_rows)
    for key, cold in cold_summaries.items():
        warm = warm_summaries[key]
        assert {k: v for k, v in warm.items() if k != "log_dir"} == {k: v for k, v in cold.items() if k != "log_dir"}
    # Each flight's vehicle log holds its own run only (the warm vehicle's stderr moves on).
    for row in warm_rows:
        lines = (Path(row["log_dir"]) / "vehicle.log").read_text().strip().splitlines()
        assert sum(line.startswith("sim: stopped at") for line in lines) == 1 and lines[-1].startswith("sim: stopped")


def _vehicle_pids(worker: FlightWorker) -> list[int]:
    assert worker._process is not None
    return [pid for pid, command in child_processes(worker._process.pid).items() if "--serve" in command]


def test_a_worker_keeps_its_vehicle_and_one_killed_mid_flight_costs_that_flight_only(tmp_path):
    mission = write_mission(tmp_path, SHORT_MISSION_TOML)
    worker = FlightWorker()
    try:
        first = worker.run(FlightJob(mission, "pid", 1, tmp_path / "first"))
        assert first.error is None and first.summary is not None and first.summary["completed"]
        assert worker._process is not None
        worker_pid, vehicle_pids = worker._process.pid, _vehicle_pids(worker)
        second = worker.run(FlightJob(mission, "annpd", 2, tmp_path / "second"))
        assert second.error is None and second.summary is not None and second.summary["seed"] == 2
        assert worker._process.pid == worker_pid and _vehicle_pids(worker) == vehicle_pids and len(vehicle_pids) == 1
        results = []
        killed_job = FlightJob(mission, "pid", 2, tmp_path / "killed")
        flying = threading.Thread(target=lambda: results.append(worker.run(killed_job)))
        flying.start()
        wait_for(lambda: any((tmp_path / "killed").glob("*/flight.csv")), 60.0, "the second flight's log")
        assert worker._process is not None
        os.kill(worker._process.pid, signal.SIGKILL)
        flying.join(60.0)
        (killed,) = results
        assert killed.summary is None and killed.error is not None and "worker died" in killed.error
        third = worker.run(FlightJob(mission, "pid", 3, tmp_path / "third"))
        assert third.error is None and third.summary is not None and third.summary["completed"]
        assert third.summary["seed"] == 3 and worker._process.pid != worker_pid
    finally:
        worker.close()
