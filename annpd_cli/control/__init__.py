"""Position controllers: ANN-PD (the paper's), PID_pos and PID_FCU, behind one interface.

Pure, deterministic and I/O-free. ``make_controller(name, hover_thrust, gains, seed)`` builds one;
``reset()`` then ``update(t_s, reference, estimate) -> Setpoint`` once per state sample. Each
controller has its own gains (``AnnPdGains``, ``PidPosGains``, ``FcuGains``), with their derivation
from the authors' code: ``annpd_cli.control.gains``; ``load_gains(path, controller)`` reads a
controller's TOML gains file and ``dump_gains`` writes one (``gains_file``).
"""

from annpd_cli.control.ann import SlidingModeANN
from annpd_cli.control.attitude import (
    AccelerationToAttitude,
    attitude_to_acceleration,
    euler_to_quaternion,
)
from annpd_cli.control.controllers import (
    AnnPdController,
    FcuController,
    PidPosController,
    PositionController,
    Setpoint,
    make_controller,
)
from annpd_cli.control.gains import (
    GAINS_BY_CONTROLLER,
    AnnParams,
    AnnPdGains,
    AttitudeParams,
    AxisGains,
    ControllerGains,
    FcuGains,
    PdAxisGains,
    PidPosGains,
    controller_of,
)
from annpd_cli.control.gains_file import (
    GainsError,
    dump_gains,
    gains_with,
    load_gains,
    load_gains_file,
    tunable_fields,
)
from annpd_cli.control.names import CONTROLLER_IDS, CONTROLLER_LABELS, controller_label
from annpd_cli.control.pid import PidAxis

__all__ = [
    "CONTROLLER_IDS",
    "CONTROLLER_LABELS",
    "GAINS_BY_CONTROLLER",
    "AccelerationToAttitude",
    "AnnParams",
    "AnnPdController",
    "AnnPdGains",
    "AttitudeParams",
    "AxisGains",
    "ControllerGains",
    "FcuController",
    "FcuGains",
    "GainsError",
    "PdAxisGains",
    "PidAxis",
    "PidPosController",
    "PidPosGains",
    "PositionController",
    "Setpoint",
    "SlidingModeANN",
    "attitude_to_acceleration",
    "controller_label",
    "controller_of",
    "dump_gains",
    "euler_to_quaternion",
    "gains_with",
    "load_gains",
    "load_gains_file",
    "make_controller",
    "tunable_fields",
]
