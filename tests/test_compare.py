"""``annpd compare``: every controller × seed, in parallel, each with its own vehicle; Table 1 out."""

import json
import math
import statistics
from pathlib import Path

import pytest
from support_cli import annpd

from annpd_cli.compare import CompareError, aggregate, parse_gains_options, parse_seeds
from annpd_cli.control import GainsError
from annpd_cli.flight.job import FlightJob, FlightResult, run_flight_job
from annpd_cli.plugin.builtin import BUILTINS


def _result(controller: str, seed: int, mean_error_m: float | None, completed: bool = True) -> FlightResult:
    job = FlightJob(Path("m.toml"), controller, seed, Path("runs"))
    if mean_error_m is None:  # the flight printed no summary
        return FlightResult(job, None, None, "annpd: heartbeat lost")
    summary = {"completed": completed, "crashed": False, "tracking": {"mean_error_m": mean_error_m}}
    return FlightResult(job, summary, None, None if completed else "exit status 1")


def test_seeds_are_ranges_and_lists_and_a_bad_one_says_why():
    assert parse_seeds("1-3,5,2") == [1, 2, 3, 5]
    with pytest.raises(CompareError, match="range '9-1' runs backwards"):
        parse_seeds("9-1")
    with pytest.raises(CompareError, match="use a list such as 1-10"):
        parse_seeds("1,x")


def test_aggregate_gives_mean_sample_std_counts_and_ratios():
    results = [
        _result("annpd", 1, 1.0),
        _result("fcu", 1, 2.0),
        _result("annpd", 2, 3.0, completed=False),
        _result("fcu", 2, None),
        _result("annpd", 3, 2.0),
    ]
    stats = aggregate(results, [BUILTINS["annpd"], BUILTINS["fcu"]])
    annpd_entry, fcu_entry = stats["controllers"]["annpd"], stats["controllers"]["fcu"]
    # 1, 3, 2: mean 2, sample std sqrt(((1-2)² + (3-2)² + 0) / 2) = 1.
    assert annpd_entry["mean_error_m"] == {"mean": 2.0, "std": 1.0, "n": 3}
    assert (annpd_entry["completed"], annpd_entry["crashed"], annpd_entry["runs"]) == (2, 0, 3)
    assert fcu_entry["mean_error_m"] == {"mean": 2.0, "std": 0.0, "n": 1}
    assert (fcu_entry["completed"], fcu_entry["runs"]) == (1, 2)
    assert annpd_entry["landing_error_m"] == {"mean": None, "std": None, "n": 0}
    assert stats["ratios"] == {"annpd_over_fcu": 1.0, "annpd_over_pid": None}
    assert stats["labels"] == {"annpd": "ANN-PD", "fcu": "PID_FCU"}
    assert set(stats["paper"]) == {"annpd", "pid", "fcu"}  # the paper's Table 1, as the built-ins declare it
    assert stats["paper_ratios"] == pytest.approx({"annpd_over_fcu": 0.7707, "annpd_over_pid": 0.6445}, abs=1e-4)
    assert stats["failed_runs"] == [
        {"controller": "annpd", "seed": 2, "error": "exit status 1"},
        {"controller": "fcu", "seed": 2, "error": "annpd: heartbeat lost"},
    ]


def test_compare_flies_every_controller_and_seed_and_writes_compare_json(tmp_path):
    done = annpd(
        "compare", "missions/hover.toml", "--seeds", "1-2", "--jobs", "2", "--json", "--out", tmp_path, timeout_s=240
    )
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result == json.loads((tmp_path / "compare.json").read_text())
    assert result["mission"] == "hover" and result["seeds"] == [1, 2]
    assert set(result["controllers"]) == {"annpd", "pid", "fcu"}
    assert len(result["runs"]) == 6
    summaries = [json.loads(Path(run).read_text()) for run in result["runs"]]
    for summary in summaries:
        assert summary["completed"] and summary["seed"] in (1, 2)
    for controller, entry in result["controllers"].items():
        assert entry["completed"] == 2 and entry["crashed"] == 0, (controller, entry)
        # The statistics of the two flights' own summary.json files.
        errors_m = [s["tracking"]["mean_error_m"] for s in summaries if s["controller"] == controller]
        stats = entry["mean_error_m"]
        assert stats["n"] == 2 and 0.0 < stats["mean"] < 1.0, (controller, stats)
        assert stats["mean"] == pytest.approx(statistics.mean(errors_m), rel=1e-12)
        assert stats["std"] == pytest.approx(statistics.stdev(errors_m), rel=1e-9), (controller, errors_m)
        assert stats["std"] > 0.0, "two seeds flew identically: the seed did not reach the vehicle"
    ratios = result["ratios"]
    for key, numerator, denominator in (("annpd_over_fcu", "annpd", "fcu"), ("annpd_over_pid", "annpd", "pid")):
        expected = (
            result["controllers"][numerator]["mean_error_m"]["mean"]
            / result["controllers"][denominator]["mean_error_m"]["mean"]
        )
        assert math.isclose(ratios[key], expected, rel_tol=1e-12)
    assert result["figures"] and all(Path(f).stat().st_size > 0 for f in result["figures"])
    assert "ANN-PD" in done.stdout and "paper" in done.stdout


def test_a_flight_that_cannot_start_gives_its_error_line_and_no_summary(tmp_path):
    mission = tmp_path / "bad.toml"
    mission.write_text('name = "bad"\nrate_hz = "fast"\n')
    job = FlightJob(mission, "annpd", 1, tmp_path / "runs", gains_path=tmp_path / "gains.toml")
    assert job.command()[-2:] == ["--gains", str(tmp_path / "gains.toml")]
    result = run_flight_job(job)
    assert result.job == job and result.summary is None and result.log_dir is None
    # The gains file is read first: its error is the one line the child printed.
    assert result.error == f"annpd: {tmp_path / 'gains.toml'}: file: cannot read it (FileNotFoundError)"


def test_gains_options_give_each_controller_its_own_file(tmp_path):
    annpd_file = tmp_path / "annpd.toml"
    annpd_file.write_text('controller = "annpd"\n[ann_xy]\nweight_max_mps2 = 1.5\n')
    pid_file = tmp_path / "pid.toml"
    pid_file.write_text('controller = "pid"\nintegrator = "none"\n')
    other_pid_file = tmp_path / "pid_clamped.toml"
    other_pid_file.write_text('controller = "pid"\nintegrator = "clamped"\n')
    both = list(BUILTINS.values())
    assert parse_gains_options([f"annpd={annpd_file}", str(pid_file)], both) == {"annpd": annpd_file, "pid": pid_file}
    with pytest.raises(CompareError, match="pid already has"):
        parse_gains_options([str(other_pid_file), f"pid={pid_file}"], both)
    with pytest.raises(CompareError, match="pid is not among the controllers flown"):
        parse_gains_options([str(pid_file)], [BUILTINS["annpd"]])
    with pytest.raises(GainsError, match="the file holds pid gains, not annpd's"):
        parse_gains_options([f"annpd={pid_file}"], both)


def test_compare_flies_each_controller_with_its_own_gains(tmp_path):
    gains = tmp_path / "annpd.toml"
    gains.write_text('controller = "annpd"\n[ann_xy]\nweight_max_mps2 = 1.5\n[xy]\nkp_per_s2 = 5.0\n')
    done = annpd(
        "compare", "missions/hover.toml", "--seeds", "1", "--controllers", "annpd,pid", "--gains", f"annpd={gains}",
        "--json", "--out", tmp_path / "out", timeout_s=240,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["gains"] == {"annpd": str(gains)}
    metas = {}
    for run in result["runs"]:
        meta = json.loads((Path(run).parent / "meta.json").read_text())
        metas[meta["controller"]] = meta["controller_gains"]
    assert metas["annpd"]["xy"] == {"kp_per_s2": 5.0, "kd_per_s": pytest.approx(3.7459, abs=1e-4)}
    assert metas["annpd"]["ann_xy"]["weight_max_mps2"] == 1.5
    # PID_pos flew the authors' converted gains, untouched by ANN-PD's file.
    assert metas["pid"]["xy"]["kp_per_s2"] == pytest.approx(6.2431, abs=1e-4) and "ann_xy" not in metas["pid"]
