"""PX4 parameters of the built-in vehicle, by their PX4 names, with PX4 defaults.

Defaults are PX4's (``multicopter_position_control_*_params``, ``mc_att_control_params.c``,
``mc_rate_control_params.c``, ``commander_params.yaml``, ``land_detector_params_mc.c``,
``mavlink_params.c``, ``control_allocator/module.yaml``, ``system_params.c``,
``failure_detector_params.c``, ``circuit_breaker_params.c``; the failure detector's and the
failsafe's as the PX4 build of 2026-03 reports them, docs/px4.md) except what an
airframe file sets, as PX4's airframes do (MAV_TYPE = 13 hexarotor, CA_ROTOR_COUNT = 6, and
MPC_THR_HOVER = this vehicle's real hover thrust, which the vehicle sets at boot: PX4's default 0.5
belongs to no vehicle), and SYS_FAILURE_EN = 1 as PX4 SITL's rcS sets it. The paper's own settings
(MPC_XY_VEL_MAX = 20 m/s, MPC_TILTMAX_AIR = 50°) are not defaults here: missions/paper.toml
declares them (``[autopilot] params``), as the authors set them on their PX4. Where PX4's metadata
gives a range (``@min``/``@max``, or an enum's values), it is kept too: :func:`check_boot_value`
enforces it for the values the vehicle boots with (``--param``); PARAM_SET, as on PX4, takes any
finite value.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink

_INF = math.inf


class _Definition(NamedTuple):
    default: float
    is_int: bool
    meaning: str  # meaning and unit: for the reader, nothing reads it
    minimum: float = -_INF  # PX4's @min, where it has one
    maximum: float = _INF  # PX4's @max


_DEFINITIONS: dict[str, _Definition] = {
    "MAV_SYS_ID": _Definition(1, True, "MAVLink system id", 1, 250),
    "MAV_TYPE": _Definition(
        mavlink.MAV_TYPE_HEXAROTOR, True, "vehicle type of the HEARTBEAT (MAV_TYPE; the airframe's, PX4's is 0)", 0
    ),
    "CA_ROTOR_COUNT": _Definition(6, True, "number of rotors (the airframe's; PX4's default is 0)", 0, 12),
    "SYS_FAILURE_EN": _Definition(1, True, "allow MAV_CMD_INJECT_FAILURE (1 as PX4 SITL; PX4's default is 0)", 0, 1),
    "CA_FAILURE_MODE": _Definition(
        0,
        True,
        "allocator on a detected motor failure: 0 ignore, 1 remove the first failed motor from the allocation "
        "(an injected stop stops the motor whatever it says)",
        0,
        1,
    ),
    # PX4's actuator failure detector of 2026-03 (failure_detector_params.c; FD_ACT_EN needs a reboot on PX4).
    "FD_ACT_EN": _Definition(0, True, "actuator failure detection on ESC current (0 off, 1 on)", 0, 1),
    "FD_ACT_MOT_THR": _Definition(0.2, False, "undercurrent check only above this motor command, normalised", 0.0, 1.0),
    "FD_ACT_MOT_C2T": _Definition(35.0, False, "expected ESC current at full command, A (PX4's unit: A/%)", 0.0, 50.0),
    "FD_ACT_MOT_TOUT": _Definition(1000, True, "time a current limit must be exceeded to count, ms", 10, 10000),
    "FD_ACT_LOW_OFF": _Definition(10.0, False, "undercurrent limit below FD_ACT_MOT_C2T x command, A", 0.0, 30.0),
    "FD_ACT_HIGH_OFF": _Definition(10.0, False, "overcurrent limit above FD_ACT_MOT_C2T x command, A", 0.0, 30.0),
    "CBRK_FLIGHTTERM": _Definition(
        121212, True, "circuit breaker: 121212 keeps the motors running on flight termination", 0, 121212
    ),
    "CA_METHOD": _Definition(
        2,
        True,
        "allocation: 0 pseudo-inverse + output clipping, 1 + sequential desaturation, "
        "2 automatic (= 1 on a multicopter)",
    ),
    "COM_OF_LOSS_T": _Definition(1.0, False, "offboard loss timeout, s"),
    "COM_OBL_RC_ACT": _Definition(
        0,
        True,
        "offboard loss action: 0 Position 1 Altitude 2 Stabilized 3 Return 4 Land 5 Hold 6 Terminate 7 Disarm",
    ),
    "COM_ACT_FAIL_ACT": _Definition(
        0, True, "actuator failure action: 0 warn, 1 Hold, 2 Land, 3 Return, 4 terminate (PX4's @max is 3)", 0, 3
    ),
    "COM_FAIL_ACT_T": _Definition(5.0, False, "Hold before a Land or Return failsafe, s (0 off)", 0.0, 25.0),
    "COM_ARM_CHK_ESCS": _Definition(0, True, "ESC checks: offline ESCs and missing telemetry block arming (0/1)", 0, 1),
    "COM_DISARM_LAND": _Definition(2.0, False, "auto-disarm after landing, s (<= 0 off)"),
    "COM_DISARM_PRFLT": _Definition(10.0, False, "auto-disarm if no takeoff after arming, s (<= 0 off)"),
    "MIS_TAKEOFF_ALT": _Definition(2.5, False, "takeoff altitude above home, m"),
    "RTL_RETURN_ALT": _Definition(60.0, False, "RTL minimum return altitude above home, m"),
    "MPC_THR_HOVER": _Definition(
        0.5,
        False,
        "hover thrust the vehicle advertises and the hover-thrust estimator starts from, normalised",
        0.1,
        0.8,
    ),
    "MPC_THR_MIN": _Definition(0.12, False, "minimum collective thrust in position modes, normalised", 0.05, 0.5),
    "MPC_THR_MAX": _Definition(1.0, False, "maximum collective thrust in position modes, normalised", 0.0, 1.0),
    "MPC_THR_XY_MARG": _Definition(0.3, False, "horizontal thrust margin kept at saturation, normalised"),
    "MPC_XY_P": _Definition(0.95, False, "position P gain, 1/s"),
    "MPC_Z_P": _Definition(1.0, False, "altitude P gain, 1/s"),
    "MPC_XY_VEL_P_ACC": _Definition(1.8, False, "horizontal velocity P, (m/s²)/(m/s)"),
    "MPC_XY_VEL_I_ACC": _Definition(0.4, False, "horizontal velocity I, (m/s²)/m"),
    "MPC_XY_VEL_D_ACC": _Definition(0.2, False, "horizontal velocity D, (m/s²)/(m/s²)"),
    "MPC_Z_VEL_P_ACC": _Definition(4.0, False, "vertical velocity P, (m/s²)/(m/s)"),
    "MPC_Z_VEL_I_ACC": _Definition(2.0, False, "vertical velocity I, (m/s²)/m"),
    "MPC_Z_VEL_D_ACC": _Definition(0.0, False, "vertical velocity D, (m/s²)/(m/s²)"),
    "MPC_XY_VEL_MAX": _Definition(12.0, False, "horizontal speed limit, m/s (the paper's: 20)", 0.0, 20.0),
    "MPC_XY_CRUISE": _Definition(5.0, False, "horizontal cruise speed of auto modes, m/s"),
    "MPC_Z_VEL_MAX_UP": _Definition(3.0, False, "climb rate limit, m/s", 0.5, 8.0),
    "MPC_Z_VEL_MAX_DN": _Definition(1.5, False, "descent rate limit, m/s", 0.5, 4.0),
    "MPC_TILTMAX_AIR": _Definition(45.0, False, "tilt limit in air, deg (the paper's: 50)", 20.0, 89.0),
    "MPC_LAND_SPEED": _Definition(0.7, False, "landing descent rate, m/s", 0.6),
    "MPC_LAND_CRWL": _Definition(
        0.3, False, "PX4's crawl speed near the ground, m/s (here only bounds LNDMC_Z_VEL_MAX)", 0.1
    ),
    "MPC_MANTHR_MIN": _Definition(
        0.08, False, "minimum thrust in attitude modes, normalised (land detector)", 0.0, 1.0
    ),
    "LNDMC_Z_VEL_MAX": _Definition(
        0.25, False, "land detector vertical speed limit, m/s (at most min(MPC_LAND_CRWL, MPC_LAND_SPEED)/1.2)", 0.0
    ),
    "LNDMC_XY_VEL_MAX": _Definition(1.5, False, "land detector horizontal speed limit, m/s"),
    "LNDMC_ROT_MAX": _Definition(20.0, False, "land detector roll/pitch rate limit, deg/s"),
    "HTE_HT_NOISE": _Definition(
        0.0036, False, "hover-thrust estimator process noise, normalised thrust/s", 0.0001, 1.0
    ),
    "HTE_ACC_GATE": _Definition(3.0, False, "hover-thrust estimator innovation gate, standard deviations", 1.0, 10.0),
    "HTE_HT_ERR_INIT": _Definition(0.1, False, "hover-thrust estimator initial error, normalised thrust", 0.0, 1.0),
    "HTE_VXY_THR": _Definition(
        10.0, False, "hover-thrust estimator: noise grows above this horizontal speed, m/s", 1.0, 20.0
    ),
    "HTE_VZ_THR": _Definition(
        2.0, False, "hover-thrust estimator: noise grows above this vertical speed, m/s", 1.0, 10.0
    ),
    "HTE_THR_RANGE": _Definition(0.2, False, "hover-thrust estimate range around MPC_THR_HOVER, normalised", 0.01, 0.4),
    "MPC_TKO_SPEED": _Definition(1.5, False, "takeoff climb rate, m/s"),
    "MC_ROLL_P": _Definition(6.5, False, "roll attitude P, 1/s"),
    "MC_PITCH_P": _Definition(6.5, False, "pitch attitude P, 1/s"),
    "MC_YAW_P": _Definition(2.8, False, "yaw attitude P, 1/s"),
    "MC_YAW_WEIGHT": _Definition(0.4, False, "yaw weight of the reduced-attitude controller"),
    "MC_ROLLRATE_MAX": _Definition(220.0, False, "roll rate limit, deg/s"),
    "MC_PITCHRATE_MAX": _Definition(220.0, False, "pitch rate limit, deg/s"),
    "MC_YAWRATE_MAX": _Definition(200.0, False, "yaw rate limit, deg/s"),
    "MC_ROLLRATE_P": _Definition(0.15, False, "roll rate P, normalised torque per rad/s"),
    "MC_ROLLRATE_I": _Definition(0.2, False, "roll rate I"),
    "MC_ROLLRATE_D": _Definition(0.003, False, "roll rate D"),
    "MC_RR_INT_LIM": _Definition(0.30, False, "roll rate integrator limit"),
    "MC_PITCHRATE_P": _Definition(0.15, False, "pitch rate P"),
    "MC_PITCHRATE_I": _Definition(0.2, False, "pitch rate I"),
    "MC_PITCHRATE_D": _Definition(0.003, False, "pitch rate D"),
    "MC_PR_INT_LIM": _Definition(0.30, False, "pitch rate integrator limit"),
    "MC_YAWRATE_P": _Definition(0.2, False, "yaw rate P"),
    "MC_YAWRATE_I": _Definition(0.1, False, "yaw rate I"),
    "MC_YAWRATE_D": _Definition(0.0, False, "yaw rate D"),
    "MC_YR_INT_LIM": _Definition(0.30, False, "yaw rate integrator limit"),
}


class Parameters:
    """A PX4 parameter store: ``get``, ``set``, ``names`` (stable order), ``is_int``.

    ``revision`` increments on every change so that controllers re-read their gains only then (as
    PX4 modules do on ``parameter_update``).
    """

    def __init__(self, overrides: dict[str, float] | None = None) -> None:
        self._values: dict[str, float | int] = {}
        for name, definition in _DEFINITIONS.items():
            default = definition.default
            self._values[name] = int(default) if definition.is_int else float(default)
        self.revision = 0
        for name, value in (overrides or {}).items():
            if not self.set(name, value):
                raise KeyError(f"unknown or invalid parameter override {name}={value!r}")

    def names(self) -> list[str]:
        """All parameter names, in a stable order (the PARAM_VALUE index order)."""
        return list(self._values)

    def is_int(self, name: str) -> bool:
        """True if ``name`` is an INT32 parameter (PX4 encodes those bytewise in PARAM_VALUE)."""
        return _DEFINITIONS[name].is_int

    def get(self, name: str) -> float | int:
        """Value of ``name``; raises KeyError if unknown."""
        return self._values[name]

    def set(self, name: str, value: float) -> bool:
        """Set ``name``; False (and no change) if the name is unknown or the value not finite."""
        if name not in self._values:
            return False
        value = float(value)
        if not math.isfinite(value):
            return False
        self._values[name] = round(value) if self.is_int(name) else value
        self.revision += 1
        return True


def check_boot_value(name: str, text: str) -> float:
    """The value of ``NAME=text`` for the vehicle to boot with (``python -m sim --param``).

    Raises ValueError with a one-line reason (the caller names the assignment): an unknown name,
    text that is not a finite number, a fraction for an integer parameter, or a value outside
    PX4's range for the parameter.
    """
    definition = _DEFINITIONS.get(name)
    if definition is None:
        raise ValueError(f"unknown parameter {name}")
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"not a finite number: {text!r}")
    if definition.is_int and value != round(value):
        raise ValueError(f"{name} is an integer parameter")
    if not definition.minimum <= value <= definition.maximum:
        raise ValueError(f"outside PX4's range {definition.minimum:g} .. {definition.maximum:g} for {name}")
    return value
