"""Flights against a real PX4 SITL, opt-in: the SIH hexarotor flies the built-in tests' square and
the paper's scenario scaled to it, with each controller, rotor 1 stopped in the second; that
scenario with nothing scripted, rotor 1 stopped by ``annpd fail motor 1`` from a second terminal
mid-mapping, which ANN-PD must find itself and divert to the secure site; and the square with
the SE(3) example controller, loaded from its file as a user would.

Runs when ``PX4_SITL_DIR`` names a PX4-Autopilot checkout built for ``px4_sitl_default`` (SIH
airframe ``10044_sihsim_hex``) and a private network namespace is possible; otherwise each flight
is skipped with one line saying why (``support_px4_sitl.skip_reason``). Nothing of PX4 is in this
repository: the test only starts the build it is pointed at (``support_px4_sitl``), one fresh boot
per flight, inside its own network namespace, since PX4 SITL's ground-station port 14550 is fixed.

PX4 boots with its SITL defaults and what a flight without RC needs (``COM_RC_IN_MODE`` 1, no
datalink-loss action, ``COM_RCL_EXCEPT`` 4), without ``.ulg`` logging; ``MAV_TYPE`` stays the
quadrotor the hexarotor airframe reports, so the motor count must come from ``CA_ROTOR_COUNT``. The
paper-like mission declares ``CA_FAILURE_MODE = 1`` (PX4 stops an injected motor only then), which
``annpd fly --set-params`` sets and restores. What must hold: every flight exits 0
and lands by touchdown (no AUTO.LAND fallback), ANN-PD and PID_FCU within 1 m of the site, PID_pos
(the authors' unclamped integrator) within 2 m; PX4's own console says the rotor was stopped. The
diverting flight: the model-free detector finds the rotor within 2 s of the cut (SIH has no ESC
telemetry and PX4 flags no motor it stopped on request) and ANN-PD lands within 1.5 m of the site.
The crippled hexarotor near full thrust (that mission and ``sih_thrust_limit.toml``, ANN-PD and
PID_pos) must hold its height without the limit cycle and land softly as well.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import support_px4_sitl as px4_sitl
from support_cli import REPO
from support_files import read_csv_rows
from support_thrust_limit import thrust_limit_figures

MISSIONS = REPO / "missions"
SKIP_REASON = px4_sitl.skip_reason()
needs_px4 = pytest.mark.skipif(SKIP_REASON is not None, reason=SKIP_REASON or "")

BOOT_PARAMS = {"COM_RC_IN_MODE": "1", "NAV_DLL_ACT": "0", "COM_RCL_EXCEPT": "4", "SDLOG_BACKEND": "0"}
LANDING_BOUND_M = {"annpd": 1.0, "fcu": 1.0, "pid": 2.0, "se3": 1.0}
SE3 = f"{REPO / 'examples' / 'se3' / 'annpd_se3' / 'controller.py'}:Se3Controller"  # from its file
DIVERT_LANDING_BOUND_M = 1.5  # ANN-PD diverting on five rotors to the site
FLIGHT_TIMEOUT_S = 600.0


def test_without_px4_sitl_dir_the_reason_is_one_line(monkeypatch, tmp_path):
    monkeypatch.delenv("PX4_SITL_DIR", raising=False)
    assert px4_sitl.skip_reason() == "PX4_SITL_DIR is not set (a PX4-Autopilot checkout built for px4_sitl_default)"
    monkeypatch.setenv("PX4_SITL_DIR", str(tmp_path))
    reason = px4_sitl.skip_reason()
    assert reason == f"no PX4 SITL build in {tmp_path}: {tmp_path}/build/px4_sitl_default/bin/px4 is missing"


def _fly_on_px4(mission: str, controller: str, log_dir: Path, *extra: str) -> tuple[dict[str, object], str]:
    """``annpd fly`` of ``mission`` on a freshly booted PX4 SITL; returns the command's result and PX4's console."""
    command = ["fly", str(MISSIONS / mission), "--controller", controller, "--connect", px4_sitl.URL_MARK]
    results = px4_sitl.run_with_px4(
        [[*command, "--yes", "--log-dir", str(log_dir), *extra]], BOOT_PARAMS, timeout_s=FLIGHT_TIMEOUT_S
    )
    flight, console = results
    return flight, str(console["px4_log"])


def _summary(log_dir: Path) -> dict:
    (path,) = log_dir.glob("*/summary.json")
    return json.loads(path.read_text())


def _check_landed_by_touchdown(flight: dict[str, object], summary: dict, bound_m: float) -> None:
    """The flight exited 0 and landed by touchdown (no AUTO.LAND fallback) within ``bound_m`` of the site."""
    assert flight["returncode"] == 0, f"{flight['stderr']}"
    assert summary["completed"] and summary["landed"] and not summary["crashed"], summary
    assert summary["landing"]["fallback"] is None, summary["landing"]
    assert summary["landing"]["error_m"] < bound_m, summary["landing"]


@needs_px4
@pytest.mark.parametrize("controller", ["annpd", "pid", "fcu"])
def test_the_square_on_px4(controller, tmp_path):
    flight, _ = _fly_on_px4("sih_square.toml", controller, tmp_path)
    stderr = str(flight["stderr"])
    # The hexarotor says MAV_TYPE quadrotor; CA_ROTOR_COUNT is the motor count.
    assert "vehicle: 6 motors (CA_ROTOR_COUNT 6)" in stderr
    _check_landed_by_touchdown(flight, _summary(tmp_path), LANDING_BOUND_M[controller])


@needs_px4
def test_a_controller_of_ones_own_flies_the_square_on_px4(tmp_path):
    flight, _ = _fly_on_px4("sih_square.toml", SE3, tmp_path)
    summary = _summary(tmp_path)
    assert summary["controller"] == "se3"
    _check_landed_by_touchdown(flight, summary, LANDING_BOUND_M["se3"])


@needs_px4
@pytest.mark.parametrize("controller", ["annpd", "pid", "fcu"])
def test_the_paper_scaled_to_the_hexarotor_with_rotor_1_stopped(controller, tmp_path):
    flight, console = _fly_on_px4("sih_paper.toml", controller, tmp_path, "--set-params")
    stderr = str(flight["stderr"])
    summary = _summary(tmp_path)
    _check_landed_by_touchdown(flight, summary, LANDING_BOUND_M[controller])
    assert summary["failure"]["motor"] == 1, summary["failure"]
    # PX4 itself stopped the rotor (its control allocator, with the CA_FAILURE_MODE annpd set).
    assert "CMD_INJECT_FAILURE, motor 1 off" in console and "Stopping motors" in console, console[-3000:]
    assert "restored the vehicle's parameters: CA_FAILURE_MODE = 0" in stderr


@needs_px4
def test_a_rotor_stopped_from_a_second_terminal_is_found_and_annpd_diverts_to_the_site(tmp_path):
    """PX4 says nothing of a motor it stopped on request (SIH: no ESC telemetry, no verdict): the
    model-free detector must find it, and ANN-PD land at the secure site within 1.5 m."""
    fly = ["fly", str(MISSIONS / "sih_divert.toml"), "--connect", px4_sitl.URL_MARK, "--yes", "--set-params"]
    fly += ["--log-dir", str(tmp_path)]
    cut = ["fail", "motor", "1", "--connect", px4_sitl.GCS_MARK]
    flight, failure, console = px4_sitl.run_with_px4(
        [px4_sitl.while_flying(fly, tmp_path, 20.0, cut)], BOOT_PARAMS, timeout_s=FLIGHT_TIMEOUT_S
    )
    assert failure["returncode"] == 0 and "ACCEPTED" in str(failure["stdout"]), failure
    cut_by_s = float(failure["mission_s_after"])  # type: ignore[arg-type]
    summary = _summary(tmp_path)
    _check_landed_by_touchdown(flight, summary, DIVERT_LANDING_BOUND_M)
    assert "CMD_INJECT_FAILURE, motor 1 off" in str(console["px4_log"])
    assert summary["failure"] is None  # annpd commanded nothing
    by = {detection["by"]: detection for detection in summary["detection"]["detectors"]}
    assert "model_free" in by and 20.0 < by["model_free"]["t_s"] < cut_by_s + 2.0, (cut_by_s, by)
    assert summary["response"]["action"] == "divert", summary["response"]
    found = {name: round(detection["t_s"], 2) for name, detection in by.items()}
    print(f"cut before t = {cut_by_s:.2f} s; found at {found}; landing {summary['landing']}")


@needs_px4
@pytest.mark.xfail(
    reason="not yet met on PX4 SITL's SIH hexarotor: docs/results.md, 'A crippled vehicle near full thrust'",
    strict=False,
)
@pytest.mark.parametrize("mission", ["sih_paper.toml", "sih_thrust_limit.toml"])
@pytest.mark.parametrize("controller", ["annpd", "pid"])
def test_the_crippled_hexarotor_holds_its_height_without_a_limit_cycle(controller, mission, tmp_path):
    """After rotor 1 stops, the hexarotor near full thrust: from 3 s after the failure the altitude
    within 0.5 m of the reference (PX4's own loop: 0.40-0.89 m), the thrust never at its maximum
    for more than 0.5 s at a time from 2 s after it, touchdown descending at most 1.0 m/s
    (docs/controller.md, "At the thrust limit")."""
    flight, _ = _fly_on_px4(mission, controller, tmp_path, "--set-params")
    _check_landed_by_touchdown(flight, _summary(tmp_path), LANDING_BOUND_M[controller])
    (path,) = tmp_path.glob("*/flight.csv")
    figures = thrust_limit_figures(read_csv_rows(path), hold_from_s=3.0)
    assert figures.hold_error_m <= 0.5, figures
    assert figures.longest_pinned_s <= 0.5, figures
    assert figures.touchdown_descent_mps <= 1.0, figures
