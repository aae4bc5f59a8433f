"""Controllers of one's own: found by name, entry point, MODULE:CLASS or file; refused in one line
when they cannot be used; flown by fly, compare, sweep and tune like the built-in three.

The example package (examples/se3, a geometric SE(3) controller) is loaded from its path, never
installed: "installed" packages are stand-ins on PYTHONPATH, a ``*.dist-info`` folder with the
entry points a pip install would write, which is what ``importlib.metadata`` reads.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from support_cli import REPO, annpd
from support_files import write_short_mission

from annpd_cli.flightlog import FLIGHT_CSV_COLUMNS, read_flight_csv
from annpd_cli.plugin.builtin import BUILTINS
from annpd_cli.plugin.declaration import ControllerError, declare
from annpd_cli.plugin.registry import find_controller
from annpd_cli.study.space import declared_space

EXAMPLE = REPO / "examples" / "se3"
SE3 = "examples/se3/annpd_se3/controller.py:Se3Controller"
SUPPORT = "tests/support_controllers.py"


def _installed(site: Path, distribution: str, entry_points: dict[str, str]) -> None:
    """A stand-in for ``pip install``: the dist-info of ``distribution`` with its entry points."""
    info = site / f"{distribution.replace('-', '_')}-0.1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {distribution}\nVersion: 0.1.0\n")
    lines = "".join(f"{name} = {value}\n" for name, value in entry_points.items())
    (info / "entry_points.txt").write_text(f"[annpd.controllers]\n{lines}")


def _env(*paths: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(map(str, paths))}


def test_the_built_in_three_are_declared_through_the_interface_as_data():
    assert list(BUILTINS) == ["annpd", "pid", "fcu"]
    assert [info.label for info in BUILTINS.values()] == ["ANN-PD", "PID_pos", "PID_FCU"]
    assert [info.setpoint_kind for info in BUILTINS.values()] == ["attitude", "attitude", "position"]
    assert [info.gains_are_px4_params for info in BUILTINS.values()] == [False, False, True]
    assert BUILTINS["annpd"].compared_with == ("fcu", "pid")
    assert {info.source for info in BUILTINS.values()} == {"built-in"}
    for info in BUILTINS.values():  # what annpd tune searches without --params
        assert len(declared_space(info).dimensions) == len(info.search_space) >= 6


def test_a_controller_is_found_by_file_and_by_module_and_kept_by_its_name():
    info = find_controller(SE3)
    assert (info.name, info.label, info.output) == ("se3", "SE(3)", "attitude")
    assert info.ref == f"{EXAMPLE / 'annpd_se3' / 'controller.py'}:Se3Controller"  # what a child process loads
    assert find_controller("se3") is info  # by name, from now on, in this process
    assert find_controller("tests.support_controllers:Pd").name == "test_pd"  # the current folder is on the path


@pytest.mark.parametrize(
    ("ref", "words"),
    [
        (
            f"{SUPPORT}:Annpd",
            "its name 'annpd' is taken by built-in: rename one of them (the built-in names are reserved)",
        ),
        (f"{SUPPORT}:OtherVersion", "written for controller interface 99; this annpd flies 1"),
        (f"{SUPPORT}:PdGains", "not an annpd controller: it declares no annpd_interface"),
        (f"{SUPPORT}:Nothing", "has no Nothing"),
        ("tests/no_such_file.py:Pd", "no_such_file.py:Pd: no such file"),
        ("no_such_module_here:Pd", "cannot import no_such_module_here: ModuleNotFoundError"),
        ("lqr", "'lqr': no such controller; available: annpd, pid, fcu"),
        ("x:", "use a name, MODULE:ATTR or FILE.py:ATTR"),
    ],
)
def test_a_controller_that_cannot_be_used_is_one_line(ref, words):
    with pytest.raises(ControllerError) as caught:
        find_controller(ref)
    assert words in str(caught.value) and "\n" not in str(caught.value)


def test_each_declared_attribute_is_checked(tmp_path):
    class Bad:
        annpd_interface = 1
        name = "bad"
        output = "torque"

    with pytest.raises(ControllerError, match=r"bad \(here\): output 'torque': one of attitude, acceleration"):
        declare(Bad, "here", "bad")
    Bad.output, Bad.log_columns = "attitude", ("t_s",)
    with pytest.raises(ControllerError, match="log_columns: 't_s' is taken"):
        declare(Bad, "here", "bad")
    Bad.log_columns, Bad.gains = (), dict
    with pytest.raises(ControllerError, match=r"gains: .* is not a dataclass"):
        declare(Bad, "here", "bad")


def test_an_import_error_in_a_controller_file_is_one_line_and_nothing_is_armed(tmp_path):
    broken = tmp_path / "broken.py"
    broken.write_text("import no_such_dependency\n")
    done = annpd("fly", "missions/hover.toml", "--controller", f"{broken}:X", "--log-dir", tmp_path / "logs")
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"annpd: --controller {broken}:X: cannot import it: ModuleNotFoundError: No module named 'no_such_dependency'"
    ]
    assert not (tmp_path / "logs").exists()


def test_annpd_controllers_lists_the_installed_ones_and_says_what_is_wrong(tmp_path):
    site = tmp_path / "site"
    _installed(site, "annpd-se3", {"se3": "annpd_se3:Se3Controller"})
    listed = annpd("controllers", "--json", env=_env(site, EXAMPLE), netns=False)
    assert listed.returncode == 0, listed.stderr
    rows = json.loads(listed.stdout.strip().splitlines()[-1])
    assert [row["name"] for row in rows] == ["annpd", "pid", "fcu", "se3"]
    assert rows[3]["source"] == "entry point se3 = annpd_se3:Se3Controller of annpd-se3 0.1.0"
    assert rows[3]["ref"] == "se3" and rows[0]["source"] == "built-in"
    # A second package with the same name, one that takes a built-in's, one that does not import.
    _installed(site, "other", {"se3": "annpd_se3:Se3Controller", "annpd": "annpd_se3:Se3Controller"})
    _installed(site, "broken", {"broken": "no_such_module:Controller"})
    listed = annpd("controllers", env=_env(site, EXAMPLE), netns=False)
    assert listed.returncode == 1
    problems = [line for line in listed.stderr.splitlines() if not line.startswith("annpd: warning")]
    assert len(problems) == 3 and all(line.startswith("annpd: ") for line in problems), listed.stderr
    for words in (
        "'annpd' is a built-in controller's name (reserved)",
        "entry point broken = no_such_module:Controller of broken 0.1.0: cannot import it: ModuleNotFoundError",
        "controller 'se3' is registered 2 times",
    ):
        assert any(words in line for line in problems), (words, problems)
    # Flying the clashing name: the same line, before anything is armed.
    flown = annpd(
        "fly", "missions/hover.toml", "--controller", "se3", "--log-dir", tmp_path / "logs", env=_env(site, EXAMPLE)
    )
    assert flown.returncode == 2 and "controller 'se3' is registered 2 times" in flown.stderr
    assert not (tmp_path / "logs").exists()
    space = annpd("controllers", "--space", "annpd", netns=False)
    assert space.returncode == 0 and '["ann_xy.weight_max_mps2"]' in space.stdout


def test_an_installed_controller_flies_by_its_name_with_its_own_log_columns(tmp_path):
    site = tmp_path / "site"
    _installed(site, "annpd-se3", {"se3": "annpd_se3:Se3Controller"})
    done = annpd(
        "fly", write_short_mission(tmp_path), "--controller", "se3", "--speed", "max", "--quiet", "--json",
        "--log-dir", tmp_path / "logs", env=_env(site, EXAMPLE), timeout_s=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["controller"] == "se3" and summary["completed"] and summary["tracking"]["mean_error_m"] < 0.5
    log_dir = Path(summary["log_dir"])
    rows = read_flight_csv(log_dir)
    header = (log_dir / "flight.csv").read_text().splitlines()[0].split(",")
    assert header == [*FLIGHT_CSV_COLUMNS, "se3_fx_mps2", "se3_fy_mps2", "se3_fz_mps2", "se3_tilt_error_rad"]
    flown = (rows["t_s"] > 0.5) & (rows["phase_type"] != "land")  # the controller flies, no ground contact
    assert flown.sum() > 100
    assert (rows["se3_tilt_error_rad"][flown] < 0.5).all() and (rows["hover_thrust_est"][flown] > 0.1).all()
    meta = json.loads((log_dir / "meta.json").read_text())
    assert (meta["controller_label"], meta["controller_source"]) == (
        "SE(3)",
        "entry point se3 = annpd_se3:Se3Controller of annpd-se3 0.1.0",
    )
    report = annpd("report", log_dir, "--out", tmp_path / "report", netns=False)
    assert report.returncode == 0 and "SE(3) s1" in report.stdout


def test_compare_sweep_and_tune_fly_a_controller_from_its_file(tmp_path):
    mission = write_short_mission(tmp_path)
    compared = annpd(
        "compare", mission, "--controllers", f"annpd,{SE3}", "--seeds", "1", "--jobs", "2", "--json",
        "--out", tmp_path / "compare", timeout_s=240,
    )  # fmt: skip
    assert compared.returncode == 0, compared.stderr[-2000:]
    result = json.loads(compared.stdout.strip().splitlines()[-1])
    assert list(result["controllers"]) == ["annpd", "se3"] and result["labels"]["se3"] == "SE(3)"
    se3, annpd_entry = result["controllers"]["se3"], result["controllers"]["annpd"]
    assert se3["completed"] == 1 and result["ratios"]["se3_over_annpd"] == pytest.approx(
        se3["mean_error_m"]["mean"] / annpd_entry["mean_error_m"]["mean"]
    )
    assert "SE(3) / ANN-PD mean error" in compared.stdout
    # A study names it by a path relative to the study file; each flight's process loads it.
    study = tmp_path / "studies" / "s.toml"
    study.parent.mkdir()
    relative = os.path.relpath(REPO / SE3, study.parent)
    study.write_text(f'mission = "../short.toml"\ncontrollers = ["{relative}"]\nseeds = "1"\n')
    swept = annpd("sweep", study, "--out", tmp_path / "sweep", "--jobs", "1", "--json", timeout_s=240)
    assert swept.returncode == 0, swept.stderr[-2000:]
    assert json.loads(swept.stdout.strip().splitlines()[-1])["completed"] == 1
    # Its declared space, without --params.
    tuned = annpd(
        "tune", SE3, mission, "--trials", "1", "--seeds", "1", "--holdout", "2", "--jobs", "1",
        "--out", tmp_path / "tune", "--json", timeout_s=240,
    )  # fmt: skip
    assert tuned.returncode == 0, tuned.stderr[-2000:]
    result = json.loads(tuned.stdout.strip().splitlines()[-1])
    assert result["controller"] == "se3" and result["space_declared"]
    assert set(result["best"]["params"]) == {"kx_xy_per_s2", "kv_xy_per_s", "kx_z_per_s2", "kv_z_per_s"}
    assert (tmp_path / "tune" / "best-gains.toml").read_text().count('controller = "se3"') == 1


def test_gains_declared_px4_parameters_are_refused_for_a_real_autopilot(tmp_path):
    """PID_FCU declares its gains PX4 parameters: set on the built-in vehicle, refused with --connect."""
    gains = tmp_path / "fcu.toml"
    gains.write_text('controller = "fcu"\nMPC_XY_P = 1.2\n')
    done = annpd(
        "fly", "missions/hover.toml", "--controller", "fcu", "--gains", gains, "--connect", "udpin://127.0.0.1:9",
        netns=False, timeout_s=60,
    )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"annpd: --gains {gains}: PID_FCU's gains are PX4 parameters set on the built-in vehicle; "
        "on a real autopilot set them there"
    ]
