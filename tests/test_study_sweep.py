"""``annpd sweep`` with the local process pool: small studies of real flights on the built-in
vehicle, results.csv and summary.json against each flight's own summary.json, resume, Ctrl-C at
chosen instants, and ``annpd report`` redrawing a study folder."""

from __future__ import annotations

import hashlib
import json
import signal
import statistics
from pathlib import Path

import pytest
from support_cli import REPO, annpd, annpd_background, wait_for
from support_files import read_csv_rows

HOVER = REPO / "missions" / "hover.toml"


def _last_json(stdout: str) -> dict:
    return json.loads(stdout.strip().splitlines()[-1])


def test_a_two_key_sweep_writes_its_table_summary_and_figures_and_resumes(tmp_path):
    study = tmp_path / "wind.toml"
    study.write_text(
        f'name = "wind"\nmission = "{HOVER}"\ncontrollers = ["annpd", "fcu"]\nseeds = "1"\n'
        '[grid]\n"vehicle.wind.speed_mps" = [0.0, 3.0]\n"vehicle.mass_kg" = [2.206]\n'
    )
    out = tmp_path / "out"
    done = annpd("sweep", study, "--out", out, "--jobs", "2", "--json", timeout_s=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert _last_json(done.stdout) == {"runs": 4, "completed": 4, "skipped": 0, "failed": 0, "out": str(out)}
    rows = read_csv_rows(out / "results.csv")
    header = list(rows[0])
    assert header[:5] == ["vehicle.wind.speed_mps", "vehicle.mass_kg", "controller", "seed", "completed"]
    assert header[-3:] == ["digest", "host", "log_dir"] and "tracking.mean_error_m" in header
    assert "landing.target" not in header and "phases" not in header  # lists are left out
    assert sorted((r["vehicle.wind.speed_mps"], r["controller"]) for r in rows) == [
        ("0.0", "annpd"), ("0.0", "fcu"), ("3.0", "annpd"), ("3.0", "fcu"),
    ]  # fmt: skip
    for row in rows:
        flown = json.loads((Path(row["log_dir"]) / "summary.json").read_text())
        assert row["tracking.mean_error_m"] == repr(flown["tracking"]["mean_error_m"])
        assert row["landing.error_m"] == repr(flown["landing"]["error_m"])
        assert row["completed"] == "true" and flown["completed"] and row["seed"] == "1"
        meta = json.loads((Path(row["log_dir"]) / "meta.json").read_text())
        flown_mission = Path(meta["mission_path"]).read_text()
        assert f"speed_mps = {row['vehicle.wind.speed_mps']}" in flown_mission  # the override was flown
        assert Path(meta["mission_path"]).parent.name == row["digest"]
    calm, windy = (r for r in rows if r["controller"] == "annpd")
    assert calm["digest"] != windy["digest"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["grid"] == {"vehicle.wind.speed_mps": [0.0, 3.0], "vehicle.mass_kg": [2.206]}
    assert summary["in_table"] == 4 and len(summary["cells"]) == 2
    for cell in summary["cells"]:
        mine = [r for r in rows if float(r["vehicle.wind.speed_mps"]) == cell["grid"]["vehicle.wind.speed_mps"]]
        for controller in ("annpd", "fcu"):
            errors = [float(r["tracking.mean_error_m"]) for r in mine if r["controller"] == controller]
            stats = cell["controllers"][controller]["tracking.mean_error_m"]
            assert stats == {"mean": pytest.approx(statistics.mean(errors)), "std": 0.0, "n": 1}
        annpd_error = cell["controllers"]["annpd"]["tracking.mean_error_m"]["mean"]
        fcu_error = cell["controllers"]["fcu"]["tracking.mean_error_m"]["mean"]
        assert cell["ratios"]["annpd_over_fcu"] == pytest.approx(annpd_error / fcu_error)
    figures = sorted(Path(f).name for f in summary["figures"])
    assert figures == ["error_by_vehicle.mass_kg.png", "error_by_vehicle.wind.speed_mps.png", "heatmap_mean_error.png"]
    assert all(Path(f).stat().st_size > 10_000 for f in summary["figures"])

    table_before = (out / "results.csv").read_bytes()
    again = annpd("sweep", study, "--out", out, "--json", timeout_s=120)
    assert again.returncode == 0, again.stderr[-2000:]
    assert _last_json(again.stdout) == {"runs": 4, "completed": 4, "skipped": 4, "failed": 0, "out": str(out)}
    assert (out / "results.csv").read_bytes() == table_before

    # A changed grid value is another flight; the unchanged one is found done.
    study.write_text(study.read_text().replace("[0.0, 3.0]", "[0.0, 2.0]"))
    grown = annpd("sweep", study, "--out", out, "--json", timeout_s=300)
    assert _last_json(grown.stdout) == {"runs": 4, "completed": 4, "skipped": 2, "failed": 0, "out": str(out)}
    assert len(read_csv_rows(out / "results.csv")) == 6
    summary = json.loads((out / "summary.json").read_text())
    assert [cell["grid"]["vehicle.wind.speed_mps"] for cell in summary["cells"]] == [0.0, 2.0]

    # annpd report redraws a study folder from results.csv alone.
    for figure in (out / "figures").iterdir():
        figure.unlink()
    (out / "summary.json").unlink()
    report = annpd("report", out, "--json", netns=False, timeout_s=120)
    assert report.returncode == 0, report.stderr[-2000:]
    redrawn = json.loads((out / "summary.json").read_text())
    assert redrawn == _last_json(report.stdout)
    assert redrawn["in_table"] == 6 and len(redrawn["cells"]) == 3  # every row, the old 3.0 m/s too
    assert sorted(p.name for p in (out / "figures").iterdir()) == figures


class _Flights:
    """The flights of a running sweep by their log folders (whichever process flies them), in the
    order they appeared, as last polled; those without a summary.json yet are running."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.earlier = set(self._logs())  # the log folders of earlier runs
        self.seen: list[Path] = []
        self.running: list[Path] = []

    def _logs(self) -> list[Path]:
        return sorted(path.parent for path in self.out.glob("runs/*/*/*/flight.csv"))

    def poll(self) -> _Flights:
        self.seen += [log for log in self._logs() if log not in self.earlier and log not in self.seen]
        self.running = [log for log in self.seen if not (log / "summary.json").is_file()]
        return self


# Instants for Ctrl-C, each seen as it happens, one per run of the sweep: the second flight
# starting, which the sweep does as it writes the row of the first; the first flight ended (its
# summary written), not necessarily in the table yet; the first flight starting.
INSTANTS = {
    "a row being written": lambda flights: len(flights.poll().seen) >= 2,
    "between flights": lambda flights: bool(flights.poll().seen) and flights.seen[0] not in flights.running,
    "a flight starting": lambda flights: len(flights.poll().seen) >= 1,
}


def _sweep_interrupted(study: Path, out: Path, instant: str) -> str:
    """``annpd sweep --jobs 1`` sent SIGINT at ``instant``; returns its stderr once it exited 130."""
    sweep = annpd_background("sweep", study, "--out", out, "--jobs", "1", "--json")
    flights = _Flights(out)
    wait_for(lambda: sweep.poll() is not None or INSTANTS[instant](flights), 240, instant)
    assert sweep.poll() is None, sweep.communicate()
    sweep.send_signal(signal.SIGINT)
    _, stderr = sweep.communicate(timeout=60)
    assert sweep.returncode == 130, (instant, stderr)
    return stderr


def test_ctrl_c_keeps_every_flight_that_ended_and_a_rerun_flies_only_the_rest(tmp_path):
    study = tmp_path / "seeds.toml"
    study.write_text(f'name = "seeds"\nmission = "{HOVER}"\ncontrollers = ["pid"]\nseeds = "1-4"\n')
    out = tmp_path / "out"
    table = out / "results.csv"
    for instant in INSTANTS:
        stderr = _sweep_interrupted(study, out, instant)
        kept = read_csv_rows(table) if table.is_file() else []
        assert stderr.strip().splitlines()[-1] == (
            f"annpd: interrupted: {len(kept)} of 4 flights are in {table}; run it again to resume"
        ), instant
        # Whole flights only, and every flight that ended (its own summary says completed) is in.
        for row in kept:
            assert json.loads((Path(row["log_dir"]) / "summary.json").read_text())["completed"]
        ended = {
            int(path.parent.parent.name.removeprefix("pid-s"))
            for path in out.glob("runs/*/pid-s*/*/summary.json")
            if json.loads(path.read_text())["completed"]
        }
        assert sorted(int(row["seed"]) for row in kept) == sorted(ended), instant
    assert len(kept) < 4
    rerun = annpd("sweep", study, "--out", out, "--jobs", "2", "--json", timeout_s=300)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    assert _last_json(rerun.stdout) == {"runs": 4, "completed": 4, "skipped": len(kept), "failed": 0, "out": str(out)}
    rows = read_csv_rows(table)
    assert rows[: len(kept)] == kept and sorted(int(r["seed"]) for r in rows) == [1, 2, 3, 4]


def test_a_flight_that_cannot_start_is_reported_and_left_for_the_next_run(tmp_path):
    """A worker that cannot write the flight's gains file (here a folder is in its way): the flight
    fails with that error, nothing enters the table, the next run tries it again."""
    gains = tmp_path / "pid.toml"
    gains.write_text('controller = "pid"\n')
    study = tmp_path / "g.toml"
    study.write_text(f'name = "g"\nmission = "{HOVER}"\ncontrollers = ["pid"]\nseeds = "1"\n[gains]\npid = "{gains}"\n')
    out = tmp_path / "out"
    in_the_way = out / "gains" / f"{hashlib.sha256(gains.read_bytes()).hexdigest()[:16]}.toml"
    in_the_way.mkdir(parents=True)
    done = annpd("sweep", study, "--out", out, "--json", timeout_s=120)
    assert done.returncode == 1
    assert _last_json(done.stdout) == {"runs": 1, "completed": 0, "skipped": 0, "failed": 1, "out": str(out)}
    assert "cannot write the flight's files" in done.stderr
    assert not (out / "results.csv").exists()
    (failure,) = json.loads((out / "summary.json").read_text())["failed_runs"]
    assert failure["controller"] == "pid" and "Is a directory" in failure["error"]
    in_the_way.rmdir()
    again = annpd("sweep", study, "--out", out, "--json", timeout_s=120)
    assert _last_json(again.stdout) == {"runs": 1, "completed": 1, "skipped": 0, "failed": 0, "out": str(out)}


def test_a_flight_aborted_in_the_air_is_a_result_that_did_not_complete(tmp_path):
    """PID_pos overshoots the end of the 100 m dash by metres: with the geofence 1 m beyond it, annpd
    fly aborts the flight (and prints no summary), but the flight flew: its row says not completed,
    and a rerun does not fly it again."""
    study = tmp_path / "fence.toml"
    study.write_text(
        f'name = "fence"\nmission = "{REPO / "missions" / "dash.toml"}"\ncontrollers = ["pid"]\nseeds = "1"\n'
        '[grid]\n"geofence.radius_m" = [101.0]\n'
    )
    out = tmp_path / "out"
    done = annpd("sweep", study, "--out", out, "--json", timeout_s=120)
    assert _last_json(done.stdout) == {"runs": 1, "completed": 0, "skipped": 0, "failed": 0, "out": str(out)}
    (row,) = read_csv_rows(out / "results.csv")
    assert row["completed"] == "false" and row["geofence.radius_m"] == "101.0"
    flown = json.loads((Path(row["log_dir"]) / "summary.json").read_text())
    assert any(event["event"].startswith("geofence") for event in flown["events"]), flown["events"]
    again = annpd("sweep", study, "--out", out, "--json", timeout_s=120)
    assert _last_json(again.stdout)["skipped"] == 1
