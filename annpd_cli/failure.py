"""``annpd fail motor N``: MAV_CMD_INJECT_FAILURE to a running vehicle, from any terminal.

PX4 gates failure injection with ``SYS_FAILURE_EN`` (``SYS_FAILURE_EN``=0 → DENIED) and, on real
PX4, only stops a motor when ``CA_FAILURE_MODE`` > 0 (``docs/en/debug/failure_injection.md``): it
acknowledges the command either way, so both are read first and a useless ACCEPTED is called out.
The motor must be one the vehicle has: CA_ROTOR_COUNT where it is set, else what MAV_TYPE says
(``flight/limits.py``); the built-in Y6 has 6, in the paper's numbering.
"""

from __future__ import annotations

from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from .flight.limits import VehicleLimits
from .link import RESULT_TIMEOUT, Link, LinkTimeout, result_name

# Our component id for this one-shot tool: a second ground-station component beside `annpd fly` (190).
SOURCE_COMPONENT = 191
# AUTOPILOT_VERSION.flight_custom_version of the built-in vehicle (sim/mavlink).
BUILTIN_CUSTOM_VERSION = b"annpdsim"


class FailureRefused(RuntimeError):
    """The vehicle refused or cannot act on the failure; the message says what to change."""


class MotorNotOnVehicle(FailureRefused):
    """The motor number is beyond the vehicle's motors; the message says how many it has."""


def inject_motor_failure(
    url: str,
    motor: int,
    restore: bool = False,
    target_system: int | None = None,
    timeout_s: float = 10.0,
    warn: Callable[[str], None] = print,
    signing_key: bytes | None = None,
    require_signing: bool = False,
) -> str:
    """Stop (``restore=False``) or restore one motor; returns the vehicle's answer in words.

    Args:
        url: the vehicle's URL, e.g. the ground-station port ``udpin://0.0.0.0:14550``.
        motor: 1 to the vehicle's motor count (PX4 instance = motor); the built-in Y6: 1-6, the
            paper's numbering.
        target_system: sysid to address; ``None`` = the first autopilot heard.
        timeout_s: how long to wait for the vehicle's heartbeat.
        warn: where warnings go (one line each).
        signing_key, require_signing: MAVLink 2 signing, as :class:`~annpd_cli.link.Link`.

    Raises:
        MotorNotOnVehicle: the vehicle has fewer motors (nothing is sent).
        FailureRefused: ``SYS_FAILURE_EN`` is 0 or the vehicle did not accept the command.
    """
    link = Link(
        url,
        source_component=SOURCE_COMPONENT,
        target_system=target_system,
        signing_key=signing_key,
        require_signing=require_signing,
    )
    try:
        link.wait_heartbeat(timeout_s)
        _check_vehicle(link, motor, restore, warn)
        failure_type = mavlink.FAILURE_TYPE_OK if restore else mavlink.FAILURE_TYPE_OFF
        result = link.commands.run(
            mavlink.MAV_CMD_INJECT_FAILURE, mavlink.FAILURE_UNIT_SYSTEM_MOTOR, failure_type, motor
        )
        action = "restore" if restore else "stop"
        if result != mavlink.MAV_RESULT_ACCEPTED:
            answer = "gave no answer" if result == RESULT_TIMEOUT else f"answered {result_name(result)}"
            raise FailureRefused(f"motor {motor} {action}: sysid {link.target_system} {answer}")
        return f"motor {motor} {action}: sysid {link.target_system} answered ACCEPTED"
    finally:
        link.close()


def _check_vehicle(link: Link, motor: int, restore: bool, warn: Callable[[str], None]) -> None:
    """Read the vehicle's motor count and failure-injection parameters: raise where the command
    cannot work (:class:`MotorNotOnVehicle`, :class:`FailureRefused`), ``warn`` where it may not."""
    names = ("CA_ROTOR_COUNT", "MAV_TYPE", "SYS_FAILURE_EN", "CA_FAILURE_MODE")
    values = {name: float(value) for name, value in link.params.read(names, timeout_s=2.0).items()}
    heartbeat = link.messages.get("HEARTBEAT")
    vehicle = VehicleLimits.from_params(values, heartbeat.type if heartbeat is not None else None)
    if vehicle.motors is not None and motor > vehicle.motors:
        raise MotorNotOnVehicle(
            f"motor {motor}: sysid {link.target_system} has {vehicle.motors} motors ({vehicle.motors_from})"
        )
    if vehicle.motors is None:
        warn(f"cannot tell how many motors sysid {link.target_system} has ({vehicle.motors_from})")
    if "SYS_FAILURE_EN" in values and not vehicle.failure_injection:
        raise FailureRefused(
            f"SYS_FAILURE_EN is 0 on sysid {link.target_system}: set it to 1 "
            "(PX4 shell: param set SYS_FAILURE_EN 1; PX4 reads it at boot) and try again"
        )
    if "SYS_FAILURE_EN" not in values:
        warn("could not read SYS_FAILURE_EN; sending the command anyway")
    if not restore and "CA_FAILURE_MODE" in values and vehicle.failure_mode == 0 and not is_builtin_vehicle(link):
        warn(
            "CA_FAILURE_MODE is 0: PX4 acknowledges the failure but keeps the motor running; "
            "set CA_FAILURE_MODE 1 to really stop it"
        )


def is_builtin_vehicle(link: Link) -> bool:
    """The built-in vehicle stops motors without CA_FAILURE_MODE; it names itself in AUTOPILOT_VERSION."""
    link.commands.run(mavlink.MAV_CMD_REQUEST_MESSAGE, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, timeout_s=3.0)
    try:
        link.wait_until(lambda: "AUTOPILOT_VERSION" in link.messages, 1.0, "AUTOPILOT_VERSION")
    except LinkTimeout:
        return False
    version = link.messages["AUTOPILOT_VERSION"]
    return bytes(version.flight_custom_version).rstrip(b"\0") == BUILTIN_CUSTOM_VERSION
