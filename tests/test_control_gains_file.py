"""Gains files: one per controller (controller = "annpd" | "pid" | "fcu" | a plug-in's), path:line
errors, and dump_gains reading back to equal gains."""

from __future__ import annotations

import dataclasses

import pytest
from support_cli import annpd

from annpd_cli.control import (
    AnnPdGains,
    FcuGains,
    GainsError,
    PidPosGains,
    check_gains_class,
    dump_gains,
    gains_with,
    load_gains,
    tunable_fields,
)
from annpd_cli.plugin.builtin import BUILTINS
from annpd_cli.plugin.registry import known_controllers

ANNPD, PID, FCU = BUILTINS["annpd"], BUILTINS["pid"], BUILTINS["fcu"]


def load_gains_file(path):
    """The gains of the file, of whichever controller it names."""
    from annpd_cli.control import load_gains_file as load

    return load(path, known_controllers())[1]


def _write(tmp_path, text: str, name: str = "gains.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_an_annpd_file_overrides_only_the_fields_named(tmp_path):
    path = _write(
        tmp_path,
        'controller = "annpd"\n'
        "[xy]\n"
        "kd_per_s = 3\n"  # an integer where a float is due: TOML's 3 is 3.0
        "[ann_xy]\n"
        "gamma_per_s2 = 0.02\n"
        'hidden = "logistic"\n'
        "n_hidden = 5\n"
        'at_limit = "pause"\n'
        "[attitude]\n"
        'mapping = "small_angle"\n',
    )
    gains = load_gains(path, ANNPD)
    default = AnnPdGains()
    assert gains == dataclasses.replace(
        default,
        xy=dataclasses.replace(default.xy, kd_per_s=3.0),
        ann_xy=dataclasses.replace(default.ann_xy, gamma_per_s2=0.02, hidden="logistic", n_hidden=5, at_limit="pause"),
        attitude=dataclasses.replace(default.attitude, mapping="small_angle"),
    )
    assert isinstance(gains.xy.kd_per_s, float)
    assert load_gains_file(path) == gains


def test_a_pid_file_and_an_fcu_file(tmp_path):
    pid = _write(
        tmp_path, 'controller = "pid"\nintegrator = "clamped"\nintegral_limit_mps2 = 2\n[z]\nki_per_s3 = 0.5\n'
    )
    default = PidPosGains()
    assert load_gains(pid, PID) == dataclasses.replace(
        default, integrator="clamped", integral_limit_mps2=2.0, z=dataclasses.replace(default.z, ki_per_s3=0.5)
    )
    fcu = _write(tmp_path, 'controller = "fcu"\nMPC_XY_P = 1.2\nMPC_Z_VEL_I_ACC = 1\n', "fcu.toml")
    gains = load_gains(fcu, FCU)
    assert gains == FcuGains(MPC_XY_P=1.2, MPC_Z_VEL_I_ACC=1.0)
    assert FCU.px4_params(gains) == {"MPC_XY_P": 1.2, "MPC_Z_VEL_I_ACC": 1.0}  # the rest: PX4's defaults
    assert FCU.px4_params(FcuGains()) == {} and PID.px4_params(PidPosGains()) == {}


def test_a_file_of_one_controller_is_refused_for_another(tmp_path):
    path = _write(tmp_path, '# tuned\ncontroller = "pid"\n[xy]\nki_per_s3 = 0.5\n')
    with pytest.raises(GainsError) as caught:
        load_gains(path, ANNPD)
    assert str(caught.value) == f"{path}:2: controller: the file holds pid gains, not annpd's"


def test_tuning_one_controller_leaves_the_others_at_their_defaults(tmp_path):
    """The gains are separate values: ANN-PD's kp set, PID_pos's stays the authors'."""
    tuned = gains_with(ANNPD, {"xy.kp_per_s2": 3.0, "ann_xy.weight_max_mps2": 1.5}, "space.toml")
    assert isinstance(tuned, AnnPdGains) and tuned.xy.kp_per_s2 == 3.0 and tuned.ann_xy.weight_max_mps2 == 1.5
    path = _write(tmp_path, dump_gains(tuned, "annpd"))
    assert load_gains(path, ANNPD) == tuned
    assert PidPosGains().xy.kp_per_s2 == pytest.approx(6.2431, abs=1e-4)


@pytest.mark.parametrize(
    ("name", "gains"),
    [("annpd", AnnPdGains()), ("pid", PidPosGains(integrator="none")), ("fcu", FcuGains(MPC_XY_P=0.5))],
)
def test_dump_gains_reads_back_to_equal_gains(tmp_path, name, gains):
    path = _write(tmp_path, dump_gains(gains, name, comment="two\nlines"))
    assert path.read_text().startswith("# two\n# lines\ncontroller = ")
    assert load_gains_file(path) == gains


def test_tunable_fields_are_the_numeric_fields_by_dotted_name():
    annpd_fields = tunable_fields(AnnPdGains)
    assert annpd_fields["xy.kp_per_s2"] is float and annpd_fields["ann_xy.n_hidden"] is int
    assert "xy.ki_per_s3" not in annpd_fields and "ann_xy.hidden" not in annpd_fields
    assert "integral_limit_mps2" in tunable_fields(PidPosGains) and "ann_xy.gamma_per_s2" not in tunable_fields(
        PidPosGains
    )
    assert list(tunable_fields(FcuGains)) == [
        "MPC_XY_P",
        "MPC_Z_P",
        "MPC_XY_VEL_P_ACC",
        "MPC_XY_VEL_I_ACC",
        "MPC_XY_VEL_D_ACC",
        "MPC_Z_VEL_P_ACC",
        "MPC_Z_VEL_I_ACC",
        "MPC_Z_VEL_D_ACC",
    ]


@pytest.mark.parametrize(
    ("text", "line", "field", "words"),
    [
        ('controller = "annpd"\n[ann_xy]\ngamma = 0.1\n', 3, "ann_xy.gamma", "unknown key"),
        ('controller = "annpd"\nkp = 1.0\n', 2, "kp", "unknown key; expected one of controller, xy, z"),
        ('controller = "annpd"\n[xy]\nki_per_s3 = 0.1\n', 3, "xy.ki_per_s3", "unknown key"),  # ANN-PD has no ki
        ('controller = "ann"\n', 1, "controller", "must be one of annpd, pid, fcu"),
        ("controller = 1\n", 1, "controller", "must be one of annpd, pid, fcu"),
        ('controller = "pid"\n[xy]\nkp_per_s2 = "6"\n', 3, "xy.kp_per_s2", "must be a number, got a string"),
        ('controller = "pid"\n[xy]\nkp_per_s2 = true\n', 3, "xy.kp_per_s2", "must be a number, got a boolean"),
        ('controller = "pid"\nxy = 3.0\n', 2, "xy", "must be a table"),
        ('controller = "annpd"\n[ann_z]\nn_hidden = 9.0\n', 3, "ann_z.n_hidden", "must be an integer, got a float"),
        ('controller = "annpd"\n[ann_z]\nn_hidden = 0\n', 3, "ann_z.n_hidden", "must be >= 1"),
        ('controller = "annpd"\n[ann_xy]\ngamma_per_s2 = -0.1\n', 3, "ann_xy.gamma_per_s2", "finite number >= 0"),
        ('controller = "annpd"\n[ann_xy]\ngamma_per_s2 = nan\n', 3, "ann_xy.gamma_per_s2", "finite number >= 0"),
        ('controller = "fcu"\nMPC_XY_P = -1\n', 2, "MPC_XY_P", "finite number >= 0"),
        ('controller = "fcu"\nMPC_XY_P = 1e999999999999\n', 2, "MPC_XY_P", "finite number >= 0"),
        ('controller = "fcu"\nMPC_XY_Q = 1\n', 2, "MPC_XY_Q", "unknown key"),
        ('controller = "pid"\nintegrator = "windup"\n', 2, "integrator", "must be one of none, unclamped, clamped"),
        ('controller = "pid"\n[attitude]\nmapping = 1\n', 3, "attitude.mapping", "must be a string"),
        ('controller = "annpd"\n[ann_z]\nat_limit = "freeze"\n', 3, "ann_z.at_limit", "must be one of continue"),
        ('controller = "annpd"\n[ann_xy]\nalpha0_mps3 = 50.0\n', 2, "ann_xy", "alpha0 <= alpha_max"),
        ('controller = "annpd"\n[attitude]\ntilt_max_rad = 2.0\n', 2, "attitude", "tilt_max_rad"),
        ('controller = "pid"\nintegrator = "clamped"\n[xy]\nki_per_s3 = 0\n', None, "gains", "clamped integrator"),
        ("[xy]\nkp_per_s2 = 5.0\n", None, "controller", "missing: say whose gains the file holds, one of annpd"),
        ('controller = "annpd"\n[xy]\nkp_s2 = 7.0\n', 3, "xy.kp_s2", "unknown key; expected one of kp_per_s2"),
        ("[ann_xy\n", 1, "toml", ""),
        ('controller = "pid"\n[xy]\nkp_per_s2 = ' + "1" * 5000 + "\n", 3, "toml", "thousands of digits"),
        ('controller = "pid"\n[xy]\nkp_per_s2 = ', 3, "toml", "Invalid value"),  # at end of document
    ],
)
def test_each_error_names_the_line_and_field(tmp_path, text, line, field, words):
    path = _write(tmp_path, text)
    with pytest.raises(GainsError) as caught:
        load_gains_file(path)
    error = caught.value
    assert (error.path, error.line, error.field) == (str(path), line, field)
    assert words in error.message
    where = str(path) if line is None else f"{path}:{line}"
    assert str(error) == f"{where}: {field}: {error.message}"


def test_a_missing_file_has_no_line(tmp_path):
    path = tmp_path / "absent.toml"
    with pytest.raises(GainsError) as caught:
        load_gains(path, ANNPD)
    assert str(caught.value).startswith(f"{path}: file: cannot read it")


@pytest.mark.parametrize(
    ("path", "words"), [("/dev/zero", "larger than 1 MiB"), ("nul\0in-the-name.toml", "cannot read it (ValueError)")]
)
def test_an_endless_file_or_a_nul_in_the_name_is_one_error(path, words):
    with pytest.raises(GainsError) as caught:
        load_gains(path, ANNPD)
    assert (caught.value.line, caught.value.field) == (None, "file") and words in caught.value.message


def test_annpd_fly_refuses_another_controllers_file_in_one_line(tmp_path):
    path = _write(tmp_path, 'controller = "fcu"\nMPC_XY_P = 1.0\n')
    done = annpd("fly", "missions/hover.toml", "--controller", "pid", "--gains", path, netns=False, timeout_s=60)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [f"annpd: {path}:1: controller: the file holds fcu gains, not pid's"]


def _vehicle_takes_boot_params() -> bool:
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "sim", "--help"], capture_output=True, text=True, timeout=60)
    return "--param" in done.stdout


def test_fcu_gains_are_set_on_the_built_in_vehicle(tmp_path):
    """PID_FCU's gains file sets PX4 parameters at the vehicle's boot: a quarter of PX4's altitude P
    gain (MPC_Z_P 0.25 instead of 1.0) lets the reference run further ahead in the climb."""
    if not _vehicle_takes_boot_params():
        pytest.skip("the built-in vehicle has no --param NAME=VALUE yet")
    import json

    slow = _write(tmp_path, 'controller = "fcu"\nMPC_Z_P = 0.25\n', "fcu.toml")
    errors = []
    for gains in ([], ["--gains", slow]):
        done = annpd(
            "fly", "missions/hover.toml", "--controller", "fcu", "--speed", "max", "--json", "--quiet",
            "--log-dir", tmp_path / "logs", *gains, timeout_s=120,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr[-2000:]
        summary = json.loads(done.stdout.strip().splitlines()[-1])
        errors.append(summary["phases"][0]["mean_error_m"])  # the takeoff
        meta = json.loads((tmp_path / "logs" / summary["log_dir"].rsplit("/", 1)[-1] / "meta.json").read_text())
        assert meta["controller_gains"]["MPC_Z_P"] == (0.25 if gains else 1.0)
    default_error, slow_error = errors
    assert slow_error > 1.5 * default_error, errors


def test_the_shipped_pid_variant_is_the_faithful_pid_with_a_clamped_integrator():
    """missions/gains/pid_clamped.toml: PID_pos a user would fly (docs/controller.md, "PID_pos")."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "missions" / "gains" / "pid_clamped.toml"
    variant = load_gains(path, PID)
    faithful = PidPosGains()
    assert faithful.integrator == "unclamped"
    assert variant == dataclasses.replace(faithful, integrator="clamped", integral_limit_mps2=2.0)


def test_the_built_in_gains_classes_pass_the_checks_every_plug_in_gets():
    """The built-in declarations skip check_gains_class at start-up (``trusted``): it holds here."""
    for info in BUILTINS.values():
        assert check_gains_class(info.gains) is None, info.name
