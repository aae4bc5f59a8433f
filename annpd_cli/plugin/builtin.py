"""The paper's three controllers, declared through the controller interface like any other.

ANN-PD and PID_pos send attitude setpoints and learn the hover thrust themselves; PID_FCU forwards
the reference to the autopilot's position loop, and its gains are PX4 parameters. What else
differs is data here as well: the paper's Table 1 row of each (real flights, one run each: mean
Euclidean error, max speed, max acceleration), ANN-PD's ratios to the two baselines, the colours
of the study figures, and each one's default tuning space for ``annpd tune`` (the ranges and why
are in each space's comment below). These are the only declarations annpd finds without looking
at what is installed, so flying them costs no discovery; their names are reserved.
"""

from __future__ import annotations

from typing import Any

from annpd_cli.control import AnnPdGains, FcuGains, PidPosGains, PositionController, make_controller
from annpd_cli.plugin.declaration import ControllerInfo, declare
from annpd_cli.plugin.interface import INTERFACE_VERSION, Context


def _log_range(low: float, high: float) -> dict[str, Any]:
    return {"low": low, "high": high, "scale": "log"}


def _linear(low: float, high: float) -> dict[str, Any]:
    return {"low": low, "high": high}


# The PD part of ANN-PD and PID_pos: the authors' converted gains (kp 6.24/8.0 s⁻², kd 3.75/4.0 s⁻¹)
# bracketed by about a factor of 3 either way, on a log scale.
_PD_SPACE = {
    "xy.kp_per_s2": _log_range(2.0, 20.0),
    "xy.kd_per_s": _log_range(1.2, 12.0),
    "z.kp_per_s2": _log_range(2.5, 25.0),
    "z.kd_per_s": _log_range(1.3, 13.0),
}

ANNPD_SPACE = {
    **_PD_SPACE,
    # γ 0.01 s⁻² by a factor of 10 either way, and the horizontal weight bound (2.0 m/s²) from 0.5
    # to 8 m/s²; the vertical network keeps its bound g (it carries the weight after a rotor loss).
    "ann_xy.gamma_per_s2": _log_range(0.001, 0.1),
    "ann_xy.weight_max_mps2": _log_range(0.5, 8.0),
    "ann_z.gamma_per_s2": _log_range(0.001, 0.1),
}
"""ANN-PD's default tuning space: its PD part and its networks (names as in its gains file)."""

PID_SPACE = {
    # ki 0.31/0.40 s⁻³ from a tenth to ten times; the integrator stays the faithful unclamped one.
    "xy.kp_per_s2": _PD_SPACE["xy.kp_per_s2"],
    "xy.kd_per_s": _PD_SPACE["xy.kd_per_s"],
    "xy.ki_per_s3": _log_range(0.03, 3.0),
    "z.kp_per_s2": _PD_SPACE["z.kp_per_s2"],
    "z.kd_per_s": _PD_SPACE["z.kd_per_s"],
    "z.ki_per_s3": _log_range(0.04, 4.0),
}
"""PID_pos's default tuning space: its PID per axis."""

FCU_SPACE = {
    # PX4's own ranges (multicopter_position_control_gain_params.c, @min/@max), except
    # MPC_XY_VEL_I_ACC, whose 0-60 is cut to 0-5 (PX4's default is 0.4); the velocity D gains
    # keep PX4's defaults.
    "MPC_XY_P": _linear(0.3, 2.0),
    "MPC_Z_P": _linear(0.3, 1.5),
    "MPC_XY_VEL_P_ACC": _linear(1.2, 5.0),
    "MPC_XY_VEL_I_ACC": _linear(0.0, 5.0),
    "MPC_Z_VEL_P_ACC": _linear(2.0, 15.0),
    "MPC_Z_VEL_I_ACC": _linear(0.2, 3.0),
}
"""PID_FCU's default tuning space: PX4's position-control gains, set on the built-in vehicle at boot."""


class BuiltinController:
    """A built-in controller's declaration (the attributes of ``interface.ControllerClass``, as
    keywords); called with ``(context, gains)`` it builds the controller (``control.make_controller``).
    A plain class, not a dataclass: made at every start of ``annpd fly``."""

    annpd_interface = INTERFACE_VERSION

    def __init__(
        self,
        *,
        name: str,
        label: str,
        output: str,
        gains: type[Any],
        search_space: dict[str, dict[str, Any]],
        paper_results: dict[str, float],
        color: str,
        compared_with: tuple[str, ...] = (),
        gains_are_px4_params: bool = False,
        estimates_hover_thrust: bool = False,
    ) -> None:
        self.name, self.label, self.output, self.gains = name, label, output, gains
        self.search_space, self.paper_results, self.color = search_space, paper_results, color
        self.compared_with = compared_with
        self.gains_are_px4_params = gains_are_px4_params
        self.estimates_hover_thrust = estimates_hover_thrust

    def __call__(self, context: Context, gains: Any) -> PositionController:
        # ANN-PD's seed fixes its networks' initial weights; the hover thrust starts at the
        # advertised one, within the attitude mapping's thrust range (``plugin.context``).
        return make_controller(self.name, hover_thrust=context.hover_thrust.value, gains=gains, seed=context.seed)


DECLARATIONS: tuple[BuiltinController, ...] = (
    BuiltinController(
        name="annpd",
        label="ANN-PD",
        output="attitude",
        gains=AnnPdGains,
        search_space=ANNPD_SPACE,
        paper_results={"mean_error_m": 4.288, "max_speed_mps": 19.489, "max_accel_mps2": 7.759},
        color="tab:blue",
        compared_with=("fcu", "pid"),
        estimates_hover_thrust=True,
    ),
    BuiltinController(
        name="pid",
        label="PID_pos",
        output="attitude",
        gains=PidPosGains,
        search_space=PID_SPACE,
        paper_results={"mean_error_m": 6.653, "max_speed_mps": 19.862, "max_accel_mps2": 9.125},
        color="tab:orange",
        estimates_hover_thrust=True,
    ),
    BuiltinController(
        name="fcu",
        label="PID_FCU",
        output="position",
        gains=FcuGains,
        search_space=FCU_SPACE,
        paper_results={"mean_error_m": 5.564, "max_speed_mps": 18.812, "max_accel_mps2": 5.508},
        color="tab:purple",
        gains_are_px4_params=True,
    ),
)
"""ANN-PD, PID_pos and PID_FCU, in the order tables and choices list them."""

BUILTIN_SOURCE = "built-in"

BUILTINS: dict[str, ControllerInfo] = {
    declared.name: declare(declared, BUILTIN_SOURCE, declared.name, trusted=True) for declared in DECLARATIONS
}
"""The built-in controllers' records, by name."""
