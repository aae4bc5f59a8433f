"""``annpd tune``: space files with file:line:field errors, and small real tunes (seeded TPE, the
study resumed from its SQLite file, best-gains.toml that fly and compare accept)."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest
from support_cli import REPO, annpd, annpd_background, child_processes, pending_signals, process_state, wait_for

from annpd_cli.control import PidPosGains, load_gains
from annpd_cli.plugin.builtin import BUILTINS
from annpd_cli.study.space import SpaceError, declared_space, load_space, space_text
from annpd_cli.study.tune import FAILED_FLIGHT_SCORE_M, flight_score

HOVER = REPO / "missions" / "hover.toml"
# Two PID_pos gains around the authors' (kd 3.75, ki 0.31 s⁻³ horizontally).
SPACE = '["xy.kd_per_s"]\nlow = 2.0\nhigh = 6.0\n\n[xy.ki_per_s3]\nlow = 0.05\nhigh = 1.0\nscale = "log"\n'


def _space(tmp_path: Path, text: str = SPACE) -> Path:
    path = tmp_path / "space.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("controller", ["annpd", "pid", "fcu"])
def test_the_declared_spaces_load_for_their_controllers_and_as_files(tmp_path, controller):
    info = BUILTINS[controller]
    space = declared_space(info)
    assert space.declared and len(space.dimensions) >= 5
    assert all(d.low < d.high for d in space.dimensions)
    from_file = load_space(_space(tmp_path, space_text(info)), info)  # annpd controllers --space writes it
    assert from_file.dimensions == space.dimensions and not from_file.declared


def test_a_space_names_gains_by_dotted_name_with_scales(tmp_path):
    space = load_space(_space(tmp_path), BUILTINS["pid"])
    assert [(d.name, d.low, d.high, d.scale, d.integer) for d in space.dimensions] == [
        ("xy.kd_per_s", 2.0, 6.0, "linear", False),
        ("xy.ki_per_s3", 0.05, 1.0, "log", False),
    ]
    integer = load_space(_space(tmp_path, "[ann_z.n_hidden]\nlow = 3\nhigh = 12\n"), BUILTINS["annpd"])
    assert integer.dimensions[0].integer


@pytest.mark.parametrize(
    ("controller", "text", "line", "field", "words"),
    [
        ("pid", "[xy.kp]\nlow = 1\nhigh = 2\n", 1, "xy.kp", "not a numeric gain of pid; did you mean xy.kp_per_s2?"),
        ("annpd", "[xy.ki_per_s3]\nlow = 1\nhigh = 2\n", 1, "xy.ki_per_s3", "not a numeric gain of annpd"),
        ("annpd", "[integrator]\nlow = 1\nhigh = 2\n", 1, "integrator", "not a numeric gain"),
        ("fcu", "[MPC_XY_Q]\nlow = 1\nhigh = 2\n", 1, "MPC_XY_Q", "did you mean MPC_XY_P?"),
        ("pid", "[xy.kp_per_s2]\nlow = 3\nhigh = 2\n", 3, "xy.kp_per_s2.high", "must be above low (3)"),
        ("pid", "[xy.kp_per_s2]\nlow = 0\nhigh = 2\nscale = 'log'\n", 2, "xy.kp_per_s2.low", "log scale needs low > 0"),
        ("pid", "[xy.kp_per_s2]\nlow = 1\nhigh = 2\nscale = 'cubic'\n", 4, "xy.kp_per_s2.scale", "linear, log"),
        ("pid", "[xy.kp_per_s2]\nlow = 1\nhigh = 2\nstep = 1\n", 4, "xy.kp_per_s2.step", "unknown key"),
        ("pid", "[xy.kp_per_s2]\nhigh = 2\n", 1, "xy.kp_per_s2", "missing low"),
        ("pid", "[xy.kp_per_s2]\nlow = -1\nhigh = 2\n", 2, "xy.kp_per_s2.low", "-1: must be a finite number >= 0"),
        ("pid", "[xy.kp_per_s2]\nlow = '1'\nhigh = 2\n", 2, "xy.kp_per_s2.low", "must be a number"),
        ("pid", "[xy.kp_per_s2]\nlow = nan\nhigh = 2\n", 2, "xy.kp_per_s2.low", "finite"),
        ("annpd", "[ann_z.n_hidden]\nlow = 1.5\nhigh = 9\n", 2, "ann_z.n_hidden.low", "must be an integer"),
        ("pid", "xy = 1\n", 1, "xy", "must be a table"),
        ("pid", "# nothing\n", None, "file", "no gains to tune"),
        ("pid", "[xy.kp_per_s2\n", 1, "toml", ""),
        ("pid", "[xy.kp_per_s2]\nlow = " + "9" * 5000 + "\n", 2, "toml", "thousands of digits"),
    ],
)
def test_each_space_error_names_the_line_and_field(tmp_path, controller, text, line, field, words):
    path = _space(tmp_path, text)
    with pytest.raises(SpaceError) as caught:
        load_space(path, BUILTINS[controller])
    error = caught.value
    assert (error.path, error.line, error.field) == (str(path), line, field), str(error)
    assert words in error.message


def test_a_flight_scores_its_error_when_it_completed_and_the_penalty_when_not():
    assert flight_score({"completed": True, "tracking": {"mean_error_m": 0.25}}) == 0.25
    assert flight_score({"completed": False, "crashed": True, "tracking": {"mean_error_m": 0.25}}) == 100.0
    assert flight_score(None) == FAILED_FLIGHT_SCORE_M == 100.0


def _tune(tmp_path: Path, out: Path, *extra: str, trials: int = 2, controller: str = "pid"):
    return annpd(
        "tune", controller, HOVER, "--params", _space(tmp_path), "--trials", trials, "--seeds", "1",
        "--holdout", "2", "--jobs", "1", "--out", out, "--json", *extra, timeout_s=300,
    )  # fmt: skip


def test_a_tune_writes_best_gains_scores_them_held_out_and_resumes(tmp_path):
    out = tmp_path / "tune"
    done = _tune(tmp_path, out)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result == json.loads((out / "tune.json").read_text())
    assert result["trials"] == {"complete": 2, "failed": 0}
    best = result["best"]
    assert set(best["params"]) == {"xy.kd_per_s", "xy.ki_per_s3"}
    assert 2.0 <= best["params"]["xy.kd_per_s"] <= 6.0 and 0.05 <= best["params"]["xy.ki_per_s3"] <= 1.0
    # The train score is the best trial's flight's own mean error (one seed); the held-out score
    # that of the flight of seed 2 with the best gains.
    (trial_summary,) = (out / "trials" / f"{best['trial']:04d}" / "pid-s1").glob("*/summary.json")
    assert best["train"]["mean"] == json.loads(trial_summary.read_text())["tracking"]["mean_error_m"]
    (holdout_summary,) = (out / "holdout" / "pid-s2").glob("*/summary.json")
    held_out = json.loads(holdout_summary.read_text())
    assert held_out["seed"] == 2 and best["holdout"]["mean"] == held_out["tracking"]["mean_error_m"]
    assert best["holdout"]["completed"] == 1
    # best-gains.toml is PID_pos's gains file with the best values, the rest the defaults; the
    # held-out flight flew exactly it.
    gains = load_gains(out / "best-gains.toml", BUILTINS["pid"])
    assert gains.xy.kd_per_s == best["params"]["xy.kd_per_s"] and gains.xy.ki_per_s3 == best["params"]["xy.ki_per_s3"]
    assert gains.z == PidPosGains().z
    flown = json.loads((holdout_summary.parent / "meta.json").read_text())["controller_gains"]
    assert flown["xy"]["kd_per_s"] == gains.xy.kd_per_s
    first_trials = {p.name for p in (out / "trials").iterdir()}

    more = _tune(tmp_path, out, trials=3)
    assert more.returncode == 0, more.stderr[-2000:]
    assert json.loads(more.stdout.strip().splitlines()[-1])["trials"] == {"complete": 3, "failed": 0}
    assert {p.name for p in (out / "trials").iterdir()} == first_trials | {"0002"}  # one more trial only


def test_the_same_tune_with_jobs_1_is_reproducible_trial_by_trial(tmp_path):
    results = []
    for name in ("a", "b"):
        done = _tune(tmp_path, tmp_path / name)
        assert done.returncode == 0, done.stderr[-2000:]
        trials = sorted((tmp_path / name / "trials").iterdir())
        results.append([(t.name, (t / "gains.toml").read_text()) for t in trials])
        results[-1].append(json.loads(done.stdout.strip().splitlines()[-1])["best"]["train"])
    assert results[0] == results[1]


def test_another_tune_in_the_same_folder_is_refused_and_nothing_is_lost(tmp_path):
    out = tmp_path / "tune"
    done = _tune(tmp_path, out, trials=1)
    assert done.returncode == 0, done.stderr[-2000:]
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    other = annpd(
        "tune", "pid", REPO / "missions" / "hover_failure.toml", "--params", _space(tmp_path), "--trials", "1",
        "--seeds", "1", "--holdout", "2", "--out", out, timeout_s=120,
    )  # fmt: skip
    assert other.returncode == 2
    assert other.stderr.splitlines() == [
        f"annpd: {out}: holds a tune with another mission digest ({_digest(HOVER)!r}, not "
        f"{_digest(REPO / 'missions' / 'hover_failure.toml')!r}): give another --out"
    ]
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    for args, message in (
        (["lqr", HOVER], "controller 'lqr': no such controller; available: annpd, pid, fcu"),
        (["pid", HOVER, "--params", tmp_path / "nowhere.toml"], f"{tmp_path / 'nowhere.toml'}: file: cannot read it"),
    ):
        space = [] if "--params" in args else ["--params", _space(tmp_path)]
        bad = annpd("tune", *args, *space, "--trials", "1", "--seeds", "1", "--holdout", "2", "--out", out, netns=False)
        assert bad.returncode == 2 and len(bad.stderr.splitlines()) == 1 and message in bad.stderr, bad.stderr
        assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def _digest(mission: Path) -> str:
    from annpd_cli.study.bundle import read_bundle

    return read_bundle(mission)[1].digest


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["lqr", HOVER, "--params", "x.toml"], "controller 'lqr': no such controller; available: annpd, pid, fcu"),
        (["pid", HOVER, "--params", "SPACE", "--seeds", "2-1"], "--seeds '2-1': range '2-1' runs backwards"),
        (["pid", HOVER, "--params", "SPACE", "--holdout", "x"], "--holdout 'x': use a list such as 1-10 or 1,3,5"),
        (["pid", HOVER, "--params", "SPACE", "--trials", "0"], "--trials 0: must be at least 1"),
        (["pid", HOVER, "--params", "BAD"], "BAD:1: xy.kp: not a numeric gain of pid; did you mean xy.kp_per_s2?"),
    ],
)
def test_bad_tune_arguments_are_one_line_and_write_nothing(tmp_path, args, message):
    space, bad = _space(tmp_path), tmp_path / "bad.toml"
    bad.write_text("[xy.kp]\nlow = 1\nhigh = 2\n")
    args = [str(space) if a == "SPACE" else str(bad) if a == "BAD" else a for a in args]
    defaults = {"--trials": "2", "--seeds": "1", "--holdout": "2"}
    for option, value in defaults.items():
        if option not in args:
            args += [option, value]
    done = annpd("tune", *args, "--out", tmp_path / "out", netns=False, timeout_s=60)
    assert done.returncode == 2
    (line,) = done.stderr.splitlines()
    assert line.startswith(f"annpd: {message.replace('BAD', str(bad))}"), line
    assert not (tmp_path / "out").exists()


def test_ctrl_c_keeps_the_complete_trials_and_a_rerun_goes_on(tmp_path):
    out = tmp_path / "tune"
    args = ["tune", "pid", HOVER, "--params", _space(tmp_path), "--seeds", "1", "--holdout", "2", "--jobs", "1"]
    tune = annpd_background(*args, "--trials", "3", "--out", out)

    def trial_1_flight() -> int | None:
        """The process flying trial 1 (its warm worker, or its own ``annpd fly``), once it flies."""
        if not any(out.glob("trials/0001/**/flight.csv")):
            return None
        flying = [pid for pid, command in child_processes(tune.pid).items() if "annpd_cli" in " ".join(command)]
        return flying[0] if len(flying) == 1 else None

    wait_for(lambda: tune.poll() is not None or trial_1_flight() is not None, 240, "trial 1's flight")
    assert tune.poll() is None, tune.communicate()
    # Trial 0 is complete (trial 1 is asked for after it). Trial 1's flight is held stopped until
    # the tune, after Ctrl-C, has sent it SIGINT: it cannot end before, so trial 1 is cut short.
    flight = trial_1_flight()
    assert flight is not None
    os.kill(flight, signal.SIGSTOP)
    wait_for(lambda: process_state(flight) == "T", 10, "trial 1's flight to stop")
    tune.send_signal(signal.SIGINT)
    wait_for(lambda: signal.SIGINT in pending_signals(flight), 30, "the tune to stop trial 1's flight")
    os.kill(flight, signal.SIGCONT)
    _, stderr = tune.communicate(timeout=60)
    assert tune.returncode == 130, stderr
    assert stderr.strip().splitlines()[-1] == (
        f"annpd: interrupted: 1 of 3 trials complete in {out / 'optuna.db'}; run it again to resume"
    )
    assert not (out / "best-gains.toml").exists()
    rerun = annpd(*args, "--trials", "3", "--out", out, "--json", timeout_s=300)
    assert rerun.returncode == 0, rerun.stderr[-2000:]
    # The trial cut short is marked failed; three complete ones in all.
    assert json.loads(rerun.stdout.strip().splitlines()[-1])["trials"] == {"complete": 3, "failed": 1}
    assert (out / "best-gains.toml").is_file()
