"""Controllers of one's own: the controller interface (version 1) and how annpd finds controllers.

What a controller imports (docs/writing-a-controller.md): ``INTERFACE_VERSION``, ``Context``,
``HoverThrust``, ``Setpoint``, ``AccelerationSetpoint``, ``Reference``, ``Estimate`` (from
``interface.py``). The parts: ``interface`` (the protocol), ``declaration`` (what annpd reads of a
declared controller, checked: ``ControllerInfo``), ``builtin`` (the paper's three, declared the
same way), ``registry`` (names, entry points, ``MODULE:CLASS`` and files), ``context`` (a flight's
context from the vehicle's limits), ``adapters`` (what annpd does around a plug-in's step).
"""

from annpd_cli.plugin.interface import (
    INTERFACE_VERSION,
    OUTPUTS,
    AccelerationSetpoint,
    Context,
    Estimate,
    HoverThrust,
    PositionController,
    Reference,
    Setpoint,
)

__all__ = [
    "INTERFACE_VERSION",
    "OUTPUTS",
    "AccelerationSetpoint",
    "Context",
    "Estimate",
    "HoverThrust",
    "PositionController",
    "Reference",
    "Setpoint",
]
