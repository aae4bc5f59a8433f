"""Commands: COMMAND_LONG, COMMAND_INT and SET_MODE, answered with COMMAND_ACK as PX4 answers them.

The targeting rule and the ACK are PX4's ``mavlink_receiver.cpp`` (``evaluate_target_ok``:
off-target commands get no ACK, unknown ones UNSUPPORTED); what each command does is the
vehicle's, as Commander.cpp has it. :data:`COMMANDS` maps each MAV_CMD to its handler, which gets
the seven params as floats (NaN: unset, as MAVSDK sends them) and returns the MAV_RESULT.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot.modes import CommandResult, FlightMode
from sim.mavlink import messages, px4
from sim.mavlink.context import Context, Handler
from sim.mavlink.link import COMPONENT_ID, Link

ARM_FORCE_MAGIC = 21196  # MAV_CMD_COMPONENT_ARM_DISARM param2 that forces
_INT32_UNSET = 0x7FFFFFFF  # COMMAND_INT x/y: INT32_MAX means "not set"
#: Commands PX4 accepts broadcast to any component (target_component 0 or any).
_BROADCAST_OK = frozenset({mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, mavlink.MAV_CMD_REQUEST_PROTOCOL_VERSION})


class CommandParams(NamedTuple):
    """The seven params of a command (COMMAND_INT's x/y already in degrees, NaN if unset)."""

    p1: float
    p2: float
    p3: float
    p4: float
    p5: float
    p6: float
    p7: float


#: A command handler: (context, link, params) → MAV_RESULT.
Command = Callable[[Context, Link, CommandParams], CommandResult]


def _arm_disarm(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_COMPONENT_ARM_DISARM: p1 1 arms, 0 disarms; p2 21196 forces."""
    forced = math.isfinite(p.p2) and round(p.p2) == ARM_FORCE_MAGIC
    arm = round(p.p1) if math.isfinite(p.p1) else -1
    if arm == 1:
        return ctx.vehicle.arm(forced)
    if arm == 0:
        return ctx.vehicle.disarm(forced)
    return CommandResult.DENIED  # PX4: "Unsupported ARM_DISARM param"


def _do_set_mode(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_DO_SET_MODE: p1 base mode flags, p2 custom main mode, p3 custom sub mode."""
    return set_mode(
        ctx,
        int(p.p1) if math.isfinite(p.p1) else 0,
        int(p.p2) if math.isfinite(p.p2) else 0,
        int(p.p3) if math.isfinite(p.p3) else 0,
    )


def set_mode(ctx: Context, base_mode_flags: int, main_mode: int, sub_mode: int) -> CommandResult:
    """The mode change of DO_SET_MODE and SET_MODE. A mode this vehicle does not fly (ACRO,
    unknown AUTO sub modes) is refused as PX4 refuses a mode that cannot run."""
    wanted = px4.requested_mode(base_mode_flags, main_mode, sub_mode)
    mode = None if wanted is None else FlightMode.from_main_sub(*wanted)
    if mode is None:
        return CommandResult.TEMPORARILY_REJECTED
    return ctx.vehicle.set_mode(mode)


def _takeoff(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_NAV_TAKEOFF: p7 the takeoff altitude AMSL; NaN (unset): MIS_TAKEOFF_ALT."""
    if not math.isfinite(p.p7):
        return ctx.vehicle.takeoff(None)
    return ctx.vehicle.takeoff(p.p7 - ctx.vehicle.telemetry().home_alt_m)


def _land(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_NAV_LAND at the current position."""
    return ctx.vehicle.land()


def _return_to_launch(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_NAV_RETURN_TO_LAUNCH."""
    return ctx.vehicle.return_to_launch()


def _inject_failure(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_INJECT_FAILURE: p1 FAILURE_UNIT, p2 FAILURE_TYPE, p3 instance (0: all), or p3 NaN
    and p4 a bitmask of instances (bit 0 = instance 1, common.xml)."""
    # mavlink_receiver.cpp gates the command itself: SYS_FAILURE_EN = 0 → DENIED.
    if int(ctx.vehicle.params.get("SYS_FAILURE_EN")) == 0:
        return CommandResult.DENIED
    if not (math.isfinite(p.p1) and math.isfinite(p.p2)):
        return CommandResult.DENIED
    unit, failure_type = round(p.p1), round(p.p2)
    if math.isfinite(p.p3):
        return ctx.vehicle.inject_failure(unit, failure_type, round(p.p3))
    if not math.isfinite(p.p4) or int(p.p4) <= 0:
        return CommandResult.DENIED
    mask = int(p.p4)
    results = [ctx.vehicle.inject_failure(unit, failure_type, bit + 1) for bit in range(32) if mask & (1 << bit)]
    return next((r for r in results if r != CommandResult.ACCEPTED), CommandResult.ACCEPTED)


def _set_message_interval(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_SET_MESSAGE_INTERVAL: p1 message id, p2 interval in µs (-1 off, 0 default)."""
    if not (math.isfinite(p.p1) and math.isfinite(p.p2)):
        return CommandResult.FAILED
    schedule = link.schedule
    ok = schedule.set_interval(int(p.p1 + 0.5), p.p2, ctx.vehicle.time_us // schedule.step_us)
    return CommandResult.ACCEPTED if ok else CommandResult.FAILED


def _request_message(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_REQUEST_MESSAGE: p1 the message id."""
    if not math.isfinite(p.p1):
        return CommandResult.DENIED
    return _send_once(ctx, link, round(p.p1))


def _request_autopilot_capabilities(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: AUTOPILOT_VERSION."""
    return _send_once(ctx, link, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION)


def _get_home_position(ctx: Context, link: Link, p: CommandParams) -> CommandResult:
    """MAV_CMD_GET_HOME_POSITION: HOME_POSITION."""
    return _send_once(ctx, link, mavlink.MAVLINK_MSG_ID_HOME_POSITION)


def _send_once(ctx: Context, link: Link, msg_id: int) -> CommandResult:
    """Send one message on request: ACCEPTED, or DENIED if the vehicle cannot produce it
    (``handle_request_message_command``)."""
    if not messages.send(link, msg_id, ctx.vehicle.telemetry(), ctx.vehicle.params):
        return CommandResult.DENIED
    return CommandResult.ACCEPTED


COMMANDS: dict[int, Command] = {
    mavlink.MAV_CMD_COMPONENT_ARM_DISARM: _arm_disarm,
    mavlink.MAV_CMD_DO_SET_MODE: _do_set_mode,
    mavlink.MAV_CMD_NAV_TAKEOFF: _takeoff,
    mavlink.MAV_CMD_NAV_LAND: _land,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: _return_to_launch,
    mavlink.MAV_CMD_INJECT_FAILURE: _inject_failure,
    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: _set_message_interval,
    mavlink.MAV_CMD_REQUEST_MESSAGE: _request_message,
    mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _request_autopilot_capabilities,
    mavlink.MAV_CMD_GET_HOME_POSITION: _get_home_position,
}


# -- the messages that carry commands -----------------------------------------------------------------
def on_command_long(ctx: Context, link: Link, msg: mavlink.MAVLink_message) -> None:
    """COMMAND_LONG."""
    params = CommandParams(msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
    _run_command(ctx, link, msg, msg.command, msg.target_system, msg.target_component, params)


def on_command_int(ctx: Context, link: Link, msg: mavlink.MAVLink_message) -> None:
    """COMMAND_INT, as mavlink_receiver.cpp: x/y INT32_MAX mean "unset"; otherwise degE7 → degrees."""
    unset = msg.x == _INT32_UNSET and msg.y == _INT32_UNSET
    p5 = math.nan if unset else msg.x / 1e7
    p6 = math.nan if unset else msg.y / 1e7
    params = CommandParams(msg.param1, msg.param2, msg.param3, msg.param4, p5, p6, msg.z)
    _run_command(ctx, link, msg, msg.command, msg.target_system, msg.target_component, params)


def on_set_mode(ctx: Context, link: Link, msg: mavlink.MAVLink_message) -> None:
    """SET_MODE: handle_message_set_mode turns it into DO_SET_MODE; Commander ACKs that command."""
    if msg.target_system != ctx.sysid:
        ctx.counters.off_target += 1
        return
    main_mode = (msg.custom_mode >> 16) & 0xFF
    sub_mode = (msg.custom_mode >> 24) & 0xFF
    result = set_mode(ctx, msg.base_mode, main_mode, sub_mode)
    ctx.counters.handled += 1
    link.send(
        link.mav.command_ack_encode(
            mavlink.MAV_CMD_DO_SET_MODE, int(result), 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
        )
    )


def _run_command(
    ctx: Context,
    link: Link,
    msg: mavlink.MAVLink_message,
    command: int,
    target_system: int,
    target_component: int,
    params: CommandParams,
) -> None:
    """evaluate_target_ok, then the command table and the ACK to the sender."""
    if command in _BROADCAST_OK:
        target_ok = target_system in (0, ctx.sysid)
    else:
        target_ok = target_system == ctx.sysid and target_component in (0, COMPONENT_ID)
    sender_system, sender_component = msg.get_srcSystem(), msg.get_srcComponent()
    if not target_ok or (sender_system, sender_component) == (ctx.sysid, COMPONENT_ID):
        ctx.counters.off_target += 1
        return
    handler = COMMANDS.get(command)
    result = CommandResult.UNSUPPORTED if handler is None else handler(ctx, link, params)
    ctx.counters.handled += 1
    link.send(link.mav.command_ack_encode(command, int(result), 0, 0, sender_system, sender_component))


HANDLERS: dict[int, Handler] = {
    mavlink.MAVLINK_MSG_ID_COMMAND_LONG: on_command_long,
    mavlink.MAVLINK_MSG_ID_COMMAND_INT: on_command_int,
    mavlink.MAVLINK_MSG_ID_SET_MODE: on_set_mode,
}
