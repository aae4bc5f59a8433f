"""``annpd mission check MISSION --connect URL``: the mission against a running vehicle's limits.

Reads the PX4 parameters annpd reads at every connect (``VEHICLE_PARAMS``) and those of the
mission's ``[autopilot] params`` from the vehicle, as ``annpd fly`` does before it arms, and
returns the same findings (``flight/limits.py``): what the vehicle allows, the warnings (where the
mission asks more, phase by phase; each ``[autopilot] params`` value the vehicle holds another of)
and the errors (what it cannot fly at all). Nothing is set, armed or commanded.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..failure import SOURCE_COMPONENT, is_builtin_vehicle
from ..link import Link
from ..mission import VEHICLE_PARAMS, Mission
from .limits import VehicleLimits, difference_text, mission_errors, mission_warnings, param_differences

PARAMS_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class VehicleCheck:
    """What :func:`check_on_vehicle` found: ``vehicle_line`` (one line on the vehicle and what it
    allows), ``warnings`` and ``errors`` (one line each)."""

    vehicle: VehicleLimits
    vehicle_line: str
    warnings: list[str]
    errors: list[str]


def check_on_vehicle(
    mission: Mission,
    url: str,
    timeout_s: float = 10.0,
    signing_key: bytes | None = None,
    require_signing: bool = False,
) -> VehicleCheck:
    """Check ``mission`` against the vehicle at ``url`` (its heartbeat awaited ``timeout_s``).

    Raises:
        LinkUrlError, TransportError: a bad or unusable URL.
        LinkTimeout: no heartbeat.
    """
    link = Link(url, source_component=SOURCE_COMPONENT, signing_key=signing_key, require_signing=require_signing)
    try:
        link.wait_heartbeat(timeout_s)
        names = list(dict.fromkeys([*VEHICLE_PARAMS, *(name for name, _ in mission.autopilot_params)]))
        values = {name: float(value) for name, value in link.params.read(names, PARAMS_TIMEOUT_S).items()}
        heartbeat = link.messages.get("HEARTBEAT")
        vehicle = VehicleLimits.from_params(values, heartbeat.type if heartbeat is not None else None)
        builtin = is_builtin_vehicle(link)
        absent = {name for name, _ in mission.autopilot_params if name not in values}
        errors = mission_errors(mission, vehicle, values, link.params.types, absent)
        warnings = []
        if vehicle.assumed:
            warnings.append(f"the vehicle gave no {', '.join(vehicle.assumed)}: PX4's default assumed")
        warnings += [
            difference_text(mission, name, wanted, actual, "annpd fly --set-params sets it for the flight")
            for name, wanted, actual in param_differences(mission, values)
        ]
        # The limits as the vehicle has them now: without --set-params, what a flight gets.
        warnings += [f"{mission.path}: {text}" for text in mission_warnings(mission, vehicle, None, builtin)]
        kind = "the built-in vehicle" if builtin else f"MAV_AUTOPILOT {link.status.autopilot}"
        line = f"vehicle sysid {link.target_system} on {link.url} ({kind}): {vehicle.describe()}"
        return VehicleCheck(vehicle, line, warnings, errors)
    finally:
        link.close()
