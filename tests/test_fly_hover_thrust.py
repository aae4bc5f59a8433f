"""The paper mission with the vehicle advertising a hover thrust 30 % off: each controller still flies it.

The built-in vehicle boots with ``--param MPC_THR_HOVER=<0.7 or 1.3 × its real hover thrust>``
(the physics is unchanged): ANN-PD and PID_pos learn the real one in the client
(control/hover_thrust.py), PID_FCU gets it from the autopilot's own estimator (PX4's). Against the
flight with the right parameter, each controller must keep its mean error within 10 % and its
takeoff overshoot within 0.3 m, land at the site (ANN-PD and PID_FCU within 1 m, PID_pos within
3.5 m: its faithful integrator, tests/test_fly_builtin.py) and complete (``fly`` would exit 0); the
attitude controllers must learn the hover thrust they learn when told the right one, within 0.01,
and the still-air hover thrust within 0.02 (in the scenario's 5 m/s wind the rotor drag of the
vehicle leaning into it carries a little of the weight). Nine lockstep flights, about 45 s.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support_fly import fly_with_options, summary_of

from annpd_cli.flightlog import read_flight_csv
from annpd_cli.flightlog.metrics import height_above_ground_m
from sim.physics.airframe import AirframeParams

MISSION = "missions/paper.toml"
TAKEOFF_ALTITUDE_M = 3.0  # phase 1 of paper.toml, then a 2 s hover (phase 2)
TRUE_HOVER = AirframeParams().hover_thrust()  # the physics of the Y6 at the paper's 2.206 kg
LANDING_BOUND_M = {"annpd": 1.0, "fcu": 1.0, "pid": 3.5}


def flight(tmp_path: Path, controller: str, factor: float) -> tuple[dict, float, float]:
    """(summary, takeoff overshoot m, the client's hover-thrust estimate just before the rotor
    failure at 21 s, NaN for PID_FCU). The overshoot is the highest height above the ground in
    the takeoff and the hover after it, minus the takeoff altitude (negative: it never got there)."""
    args = [] if factor == 1.0 else ["--param", f"MPC_THR_HOVER={factor * TRUE_HOVER!r}"]
    log_root = tmp_path / f"{controller}-{factor}"
    summary = summary_of(fly_with_options(MISSION, controller, log_root, vehicle_args=args))
    (log_dir,) = [p for p in log_root.iterdir() if (p / "flight.csv").is_file()]
    rows = read_flight_csv(log_dir / "flight.csv")
    early = (rows["phase"] >= 1) & (rows["phase"] <= 2)
    overshoot_m = float(np.max(height_above_ground_m(rows)[early])) - TAKEOFF_ALTITUDE_M
    before_failure = np.flatnonzero(rows["t_s"] < 21.0)[-1]
    return summary, overshoot_m, float(rows["hover_thrust_est"][before_failure])


@pytest.mark.parametrize("controller", ["annpd", "pid", "fcu"])
def test_a_hover_thrust_30_percent_off_changes_little(tmp_path, controller):
    right, right_overshoot_m, right_learnt = flight(tmp_path, controller, 1.0)
    for factor in (0.7, 1.3):
        summary, overshoot_m, learnt = flight(tmp_path, controller, factor)
        mean_m, right_mean_m = summary["tracking"]["mean_error_m"], right["tracking"]["mean_error_m"]
        print(
            f"{controller} x{factor}: mean error {mean_m:.3f} m (right {right_mean_m:.3f}), takeoff overshoot "
            f"{overshoot_m:+.3f} m (right {right_overshoot_m:+.3f}), landing {summary['landing']['error_m']:.3f} m, "
            f"altitude drop {summary['failure']['altitude_drop_m']:.3f} m"
        )
        assert summary["completed"] and not summary["crashed"] and summary["landing"]["fallback"] is None
        assert abs(mean_m - right_mean_m) <= 0.10 * right_mean_m
        assert overshoot_m <= max(right_overshoot_m, 0.0) + 0.3
        assert summary["landing"]["error_m"] < LANDING_BOUND_M[controller]
        if controller != "fcu":  # the attitude controllers learnt it themselves (PID_FCU: the autopilot)
            assert learnt == pytest.approx(right_learnt, abs=0.01)
            assert learnt == pytest.approx(TRUE_HOVER, abs=0.02)
