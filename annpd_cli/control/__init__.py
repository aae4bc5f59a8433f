"""Position controllers: ANN-PD (the paper's), PID_pos and PID_FCU, behind one interface.

Pure, deterministic and I/O-free. ``make_controller(name, hover_thrust, gains, seed)`` builds one;
``reset()`` then ``update(t_s, reference, estimate) -> Setpoint`` once per state sample. Each
controller has its own gains (``AnnPdGains``, ``PidPosGains``, ``FcuGains``), with their derivation
from the authors' code: ``annpd_cli.control.gains``; ``load_gains(path, controller)`` reads a
controller's TOML gains file and ``dump_gains`` writes one (``gains_file``). How the flight loop
finds them, and any controller of one's own, by name: ``annpd_cli.plugin``.
"""

from annpd_cli.control.ann import SlidingModeANN
from annpd_cli.control.attitude import (
    AccelerationToAttitude,
    attitude_to_acceleration,
    euler_to_quaternion,
)
from annpd_cli.control.controllers import (
    AnnPdController,
    ControllerGains,
    FcuController,
    PidPosController,
    PositionController,
    Setpoint,
    make_controller,
)
from annpd_cli.control.gains import (
    AnnParams,
    AnnPdGains,
    AttitudeParams,
    AxisGains,
    FcuGains,
    PdAxisGains,
    PidPosGains,
)
from annpd_cli.control.gains_file import (
    GainsError,
    GainsOwner,
    check_gains_class,
    dump_gains,
    gains_with,
    load_gains,
    load_gains_file,
    tunable_fields,
)
from annpd_cli.control.pid import PidAxis

__all__ = [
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
    "GainsOwner",
    "PdAxisGains",
    "PidAxis",
    "PidPosController",
    "PidPosGains",
    "PositionController",
    "Setpoint",
    "SlidingModeANN",
    "attitude_to_acceleration",
    "check_gains_class",
    "dump_gains",
    "euler_to_quaternion",
    "gains_with",
    "load_gains",
    "load_gains_file",
    "make_controller",
    "tunable_fields",
]
