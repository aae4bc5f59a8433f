"""Study files: grid keys as dotted mission paths, every value and cell checked by the mission
validator before any flight, one-line errors with file, line and field."""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import pytest
from support_cli import REPO, annpd

from annpd_cli.mission import MissionError
from annpd_cli.study.spec import StudyError, load_study

HOVER = REPO / "missions" / "hover.toml"


def _study(tmp_path: Path, body: str, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(f'mission = "{HOVER}"\n' + body, encoding="utf-8")
    return path


def test_a_study_is_the_product_of_its_grid_each_cell_its_own_mission(tmp_path):
    path = _study(
        tmp_path,
        'controllers = ["annpd", "fcu"]\nseeds = "1-3,5"\n[grid]\n"vehicle.wind.speed_mps" = [0.0, 4.5]\n'
        "[grid.phase.2]\nduration_s = [10, 12.5]\n",  # nested tables mean the same dotted key
    )
    study = load_study(path)
    assert study.name == "study" and study.mission.name == "hover"
    assert study.controllers == ("annpd", "fcu") and study.seeds == (1, 2, 3, 5)
    assert study.grid_keys == ("vehicle.wind.speed_mps", "phase.2.duration_s")
    assert [cell.values for cell in study.cells] == [(0.0, 10), (0.0, 12.5), (4.5, 10), (4.5, 12.5)]
    assert study.flights == 4 * 2 * 4
    for cell in study.cells:
        document = tomllib.loads(cell.bundle.toml)
        assert document["vehicle"]["wind"]["speed_mps"] == cell.values[0]
        assert document["phase"][1] == {"type": "hover", "duration_s": cell.values[1]}
        assert document["geofence"] == {"radius_m": 20.0, "max_altitude_m": 10.0}  # the rest as written
    assert len({cell.bundle.digest for cell in study.cells}) == 4


def test_a_study_without_a_grid_is_one_cell_of_the_mission_as_written(tmp_path):
    study = load_study(_study(tmp_path, 'name = "plain"\ncontrollers = ["pid"]\nseeds = [4, 2, 4]\n'))
    assert study.name == "plain" and study.seeds == (4, 2) and len(study.cells) == 1
    assert study.cells[0].values == ()
    assert tomllib.loads(study.cells[0].bundle.toml) == tomllib.loads(HOVER.read_text())


def test_a_trajectory_csv_travels_inside_the_bundle(tmp_path):
    assert load_study(_study(tmp_path, 'controllers = ["annpd"]\nseeds = "1"\n')).cells[0].bundle.files == ()
    figure8 = tmp_path / "f8.toml"
    figure8.write_text(
        f'mission = "{REPO / "missions" / "figure8.toml"}"\ncontrollers = ["annpd"]\nseeds = "1"\n', encoding="utf-8"
    )
    bundle = load_study(figure8).cells[0].bundle
    (name, text), *_ = bundle.files
    assert text == (REPO / "missions" / "figure8.csv").read_text()
    phases = tomllib.loads(bundle.toml)["phase"]
    assert [p["file"] for p in phases if p["type"] == "trajectory"] == [name]


@pytest.mark.parametrize(
    ("body", "line", "field", "words"),
    [
        ('controllers = ["annpd"]\nseeds = "1"\ncolor = 1\n', 4, "color", "unknown key"),
        ('name = "a b"\ncontrollers = ["annpd"]\nseeds = "1"\n', 2, "name", "must be letters"),
        ('controllers = ["annpd", "lqr"]\nseeds = "1"\n', 2, "controllers[2]", "'lqr': no such controller"),
        ('controllers = ["pid", "pid"]\nseeds = "1"\n', 2, "controllers[2]", "named twice"),
        ("controllers = []\nseeds = '1'\n", 2, "controllers", "non-empty array"),
        ('controllers = ["pid"]\nseeds = "5-1"\n', 3, "seeds", "runs backwards"),
        ('controllers = ["pid"]\nseeds = [1, "2"]\n', 3, "seeds[2]", "must be an integer"),
        ('controllers = ["pid"]\nseeds = [-1]\n', 3, "seeds", "outside 0-"),
        ('controllers = ["pid"]\nseeds = "1"\n[grid]\n"vehicle.mass_kg" = 2.0\n', 5, "grid.vehicle.mass_kg", "array"),
        (
            'controllers = ["pid"]\nseeds = "1"\n[grid]\n"vehicle.mass_kg" = [2.0, 2.0]\n',
            5,
            "grid.vehicle.mass_kg[2]",
            "twice",
        ),
        (
            'controllers = ["pid"]\nseeds = "1"\n[grid]\n"vehicle.windd.speed_mps" = [1.0]\n',
            5,
            "grid.vehicle.windd.speed_mps[1]",
            "1.0 is refused by the mission: vehicle.windd: unknown key",
        ),
        (
            'controllers = ["pid"]\nseeds = "1"\n[grid]\n"vehicle.mass_kg" = [2.0,\n  9.0]\n',
            6,
            "grid.vehicle.mass_kg[2]",
            "9.0 is refused by the mission: vehicle.mass_kg: must be <= 5 kg",
        ),
        (
            'controllers = ["pid"]\nseeds = "1"\n[grid]\n"event.1.motor" = [2]\n',
            5,
            "grid.event.1.motor[1]",
            "not a mission field: event.1: the mission has 0 [[event]] tables",
        ),
        (
            'controllers = ["pid"]\nseeds = "1"\n[grid]\n"phase.x.speed_mps" = [2]\n',
            5,
            "grid.phase.x.speed_mps[1]",
            "phase.N.field",
        ),
        ('controllers = ["pid"]\nseeds = "1"\n[grid]\n"phase.2" = [2]\n', 5, "grid.phase.2[1]", "whole [[phase]]"),
        ('controllers = ["pid"]\nseeds = "1"\n[grid]\n"name.x" = [2]\n', 5, "grid.name.x[1]", "name is not a table"),
        ('controllers = ["pid"]\nseeds = "1"\n[grid]\n"vehicle.seed" = [1, 2]\n', 5, "grid.vehicle.seed", "seeds"),
        (  # each value flies alone, but not together: fence 6 m, takeoff to 8 m
            'controllers = ["pid"]\nseeds = "1"\n[grid]\n"geofence.max_altitude_m" = [6.0, 10.0]\n'
            '"phase.1.altitude_m" = [5.0, 8.0]\n',
            4,
            "grid",
            "the cell geofence.max_altitude_m = 6.0, phase.1.altitude_m = 8.0: 6.0, 8.0 is refused by the mission",
        ),
        ('controllers = ["pid"]\nseeds = "1"\n[gains]\nfcu = "g.toml"\n', 5, "gains.fcu", "not among the study's"),
        ('controllers = ["pid"]\nseeds = = "1"\n', 3, "toml", "Invalid value"),
        ('controllers = ["pid"]\nseeds = ' + "1" * 5000 + "\n", 3, "toml", "thousands of digits"),
    ],
)
def test_each_error_names_the_line_and_field(tmp_path, body, line, field, words):
    path = _study(tmp_path, body)
    with pytest.raises(StudyError) as caught:
        load_study(path)
    error = caught.value
    assert (error.path, error.line, error.field) == (str(path), line, field), str(error)
    assert words in error.message
    assert str(error).count("\n") == 0


def test_a_missing_mission_and_a_bad_mission(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('controllers = ["pid"]\nseeds = "1"\n')
    with pytest.raises(StudyError, match=r"s.toml: mission: missing"):
        load_study(path)
    path.write_text('mission = "nowhere.toml"\ncontrollers = ["pid"]\nseeds = "1"\n')
    with pytest.raises(StudyError, match=r"s.toml:1: mission: no such file: .*nowhere.toml"):
        load_study(path)
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\n[settings]\nrate_hz = "fast"\n')
    path.write_text('mission = "bad.toml"\ncontrollers = ["pid"]\nseeds = "1"\n')
    with pytest.raises(MissionError) as caught:  # the mission's own error, in the mission's file
        load_study(path)
    assert str(caught.value).startswith(f"{bad}:3: settings.rate_hz:")


def _table(out: Path) -> Path:
    out.mkdir()
    table = out / "results.csv"
    table.write_text("controller,seed,completed,digest,host,log_dir\npid,1,true,abc,h,/x\n")
    return table


def test_a_bad_study_is_one_line_and_the_earlier_table_stays(tmp_path):
    table = _table(tmp_path / "out")
    before = table.read_bytes()
    path = _study(tmp_path, 'controllers = ["pid", "lqr"]\nseeds = "1"\n')
    done = annpd("sweep", path, "--out", tmp_path / "out", netns=False, timeout_s=60)
    assert done.returncode == 2
    (line,) = done.stderr.splitlines()
    assert line.startswith(f"annpd: {path}:2: controllers[2]: 'lqr': no such controller; available: annpd, pid, fcu")
    assert table.read_bytes() == before and sorted(p.name for p in table.parent.iterdir()) == ["results.csv"]


def test_another_studys_table_is_refused_and_kept(tmp_path):
    table = _table(tmp_path / "out")
    before = table.read_bytes()
    path = _study(tmp_path, 'controllers = ["pid"]\nseeds = "1"\n[grid]\n"vehicle.mass_kg" = [2.0]\n')
    done = annpd("sweep", path, "--out", tmp_path / "out", netns=False, timeout_s=60)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"annpd: {table}: holds the results of a study with grid keys [], not [vehicle.mass_kg]: give another --out"
    ]
    assert table.read_bytes() == before


def test_an_unreachable_ray_cluster_is_one_line_and_the_table_stays(tmp_path):
    table = _table(tmp_path / "out")
    before = table.read_bytes()
    path = _study(tmp_path, 'controllers = ["pid"]\nseeds = "1"\n')
    # Inside the test's own network namespace nothing listens on 127.0.0.1:9 (on the host, the
    # discard port is closed as well); nothing leaves loopback.
    done = annpd("sweep", path, "--out", tmp_path / "out", "--ray", "127.0.0.1:9", timeout_s=60)
    assert done.returncode == 3, done.stderr
    assert done.stderr.splitlines() == ["annpd: --ray 127.0.0.1:9: no Ray cluster reachable there (Connection refused)"]
    assert table.read_bytes() == before


def test_ray_without_the_cluster_extra_is_one_line_naming_it(tmp_path):
    path = _study(tmp_path, 'controllers = ["pid"]\nseeds = "1"\n')
    import subprocess

    hide_ray = "import sys; sys.modules['ray'] = None; from annpd_cli.cli import main; sys.argv[0] = 'annpd'; main()"
    done = subprocess.run(
        [sys.executable, "-c", hide_ray, "sweep", str(path), "--out", str(tmp_path / "out"), "--ray", "auto"],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=REPO,
    )
    assert done.returncode == 1
    assert done.stderr.splitlines() == ["annpd: --ray needs Ray, the cluster extra: pip install 'annpd[cluster]'"]
    assert not (tmp_path / "out").exists()


def test_an_output_folder_that_is_a_file_is_one_line(tmp_path):
    path = _study(tmp_path, 'controllers = ["pid"]\nseeds = "1"\n')
    taken = tmp_path / "taken"
    taken.write_text("mine\n")
    done = annpd("sweep", path, "--out", taken, netns=False, timeout_s=60)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [f"annpd: --out {taken}: cannot make the folder (File exists)"]
    assert taken.read_text() == "mine\n"
