"""One MAVLink link to one autopilot: receive, dispatch, commands with ACK and retries, parameters.

The link never blocks the control loop: every wait (for a heartbeat, an ACK, a parameter) pumps the
link, and each new LOCAL_POSITION_NED from the vehicle goes to ``sample_handler`` wherever the
caller happens to be waiting, so setpoints keep streaming while a command is in flight. Commands
follow MAVSDK's rules (``mavlink_command_sender.cpp``): 0.5 s per try, 3 retries with an
incremented ``confirmation``, IN_PROGRESS extends the wait.
"""

from __future__ import annotations

import math
import select
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from ..state import Quaternion, Vector3
from . import px4
from .errors import HeartbeatLost, LinkError, LinkTimeout
from .signing import signing_timestamp_now
from .transport import Transport, open_transport
from .url import LinkUrl, parse_url

COMMAND_TIMEOUT_S = 0.5
COMMAND_RETRIES = 3
IN_PROGRESS_TIMEOUT_S = 3.0
HEARTBEAT_PERIOD_S = 1.0
PARAM_RETRY_S = 0.5

# MAV_TYPE values that are not vehicles (a GCS or a companion on the same link).
_NON_VEHICLE_TYPES = {
    mavlink.MAV_TYPE_GCS,
    mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
    mavlink.MAV_TYPE_GIMBAL,
    mavlink.MAV_TYPE_ADSB,
    mavlink.MAV_TYPE_CAMERA,
}

_RESULT_NAMES: dict[int, str] = {
    v: k.removeprefix("MAV_RESULT_")
    for k, v in vars(mavlink).items()
    if k.startswith("MAV_RESULT_") and k != "MAV_RESULT_ENUM_END" and isinstance(v, int)
}
_LANDED_NAMES: dict[int, str] = {
    v: k.removeprefix("MAV_LANDED_STATE_")
    for k, v in vars(mavlink).items()
    if k.startswith("MAV_LANDED_STATE_") and k != "MAV_LANDED_STATE_ENUM_END" and isinstance(v, int)
}

_UNSIGNED_MASKS: dict[int, int] = {mavlink.MAV_PARAM_TYPE_UINT8: 0xFF, mavlink.MAV_PARAM_TYPE_UINT16: 0xFFFF}

RESULT_TIMEOUT = -1  # our code for "no COMMAND_ACK after every retry"
# SET_ATTITUDE_TARGET: attitude and thrust only, body rates ignored.
_ATTITUDE_TYPE_MASK = (
    mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
    | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
    | mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
)
# SET_POSITION_TARGET_LOCAL_NED: position, velocity and yaw, no acceleration or yaw rate; a
# position or velocity component that is not given gets its ignore bit.
_POSITION_TYPE_MASK = (
    mavlink.POSITION_TARGET_TYPEMASK_AX_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AY_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_AZ_IGNORE
    | mavlink.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
)
_POSITION_IGNORE_BITS = (
    mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE,
    mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE,
    mavlink.POSITION_TARGET_TYPEMASK_Z_IGNORE,
)
_VELOCITY_IGNORE_BITS = (
    mavlink.POSITION_TARGET_TYPEMASK_VX_IGNORE,
    mavlink.POSITION_TARGET_TYPEMASK_VY_IGNORE,
    mavlink.POSITION_TARGET_TYPEMASK_VZ_IGNORE,
)
_NAN3 = (math.nan, math.nan, math.nan)


def _with_ignore_bits(values: Vector3, bits: tuple[int, int, int]) -> tuple[int, Vector3]:
    """(the ignore bits of the NaN components, the values with NaN sent as 0)."""
    mask = 0
    sent = [0.0, 0.0, 0.0]
    for i in range(3):
        if math.isnan(values[i]):
            mask |= bits[i]
        else:
            sent[i] = values[i]
    return mask, (sent[0], sent[1], sent[2])


def result_name(result: int) -> str:
    """Words for a MAV_RESULT value (or our timeout code)."""
    if result == RESULT_TIMEOUT:
        return "no answer (timeout)"
    return _RESULT_NAMES.get(result, f"result {result}")


def landed_state_name(value: int) -> str:
    """MAV_LANDED_STATE name without its prefix (``ON_GROUND``, ``IN_AIR``, ...)."""
    return _LANDED_NAMES.get(value, "UNDEFINED")


@dataclass(slots=True)
class PendingCommand:
    """A COMMAND_LONG on its way: ``result`` is set (MAV_RESULT, or ``RESULT_TIMEOUT``) when done."""

    command: int
    params: tuple[float, ...]
    attempts: int = 0
    sent_wall_s: float = 0.0
    timeout_s: float = COMMAND_TIMEOUT_S
    result: int | None = None

    @property
    def done(self) -> bool:
        return self.result is not None

    @property
    def accepted(self) -> bool:
        return bool(self.result == mavlink.MAV_RESULT_ACCEPTED)


_STATUSTEXT_CHUNK_BYTES = 50  # STATUSTEXT.text (common.xml)


@dataclass(slots=True)
class VehicleStatus:
    """What the vehicle's HEARTBEAT and EXTENDED_SYS_STATE say, updated as they arrive."""

    autopilot: int = -1
    armed: bool = False
    mode: str = "UNKNOWN"
    system_status: int = 0
    landed_state: int = mavlink.MAV_LANDED_STATE_UNDEFINED
    heartbeat_wall_s: float = 0.0
    heartbeats: int = 0
    status_texts: list[tuple[int, str]] = field(default_factory=list)


def encode_param_value(value: float, param_type: int) -> float:
    """The float PARAM_SET carries for ``value`` of a parameter of ``param_type`` (as PARAM_VALUE
    reported it): an integer type bytewise, as PX4 expects (its type must match, or it refuses)."""
    if param_type in (mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_REAL64):
        return float(value)
    packed: float = struct.unpack("<f", struct.pack("<i", round(value)))[0]
    return packed


def decode_param_value(msg: mavlink.MAVLink_param_value_message) -> float | int:
    """A PARAM_VALUE's value, decoding PX4's bytewise integer encoding (int bits in the float field)."""
    if msg.param_type in (mavlink.MAV_PARAM_TYPE_REAL32, mavlink.MAV_PARAM_TYPE_REAL64):
        return float(msg.param_value)
    raw = struct.pack("<f", msg.param_value)
    if msg.param_type in (mavlink.MAV_PARAM_TYPE_UINT8, mavlink.MAV_PARAM_TYPE_UINT16, mavlink.MAV_PARAM_TYPE_UINT32):
        mask = _UNSIGNED_MASKS.get(msg.param_type, 0xFFFFFFFF)
        return int(struct.unpack("<I", raw)[0]) & mask
    value = int(struct.unpack("<i", raw)[0])
    if msg.param_type == mavlink.MAV_PARAM_TYPE_INT8:
        return (value & 0xFF) - 256 if value & 0x80 else value & 0xFF
    if msg.param_type == mavlink.MAV_PARAM_TYPE_INT16:
        return (value & 0xFFFF) - 65536 if value & 0x8000 else value & 0xFFFF
    return value


class Link:
    """A MAVLink 2 link to one autopilot (the first one heard, or ``target_system``).

    Args:
        url: connection URL (see :mod:`annpd_cli.link.url`) or a parsed :class:`LinkUrl`.
        source_system, source_component: our MAVLink ids (a ground station: 255/190).
        target_system: talk only to this sysid; ``None`` = the first autopilot heard.
        heartbeat_timeout_s: heartbeat gap after which waits raise :class:`HeartbeatLost`.
        packet_hook: called as ``hook(packet_bytes)`` for every packet sent or received (the tlog).
        signing_key: 32-byte MAVLink 2 signing key: everything we send is signed.
        require_signing: with a key, drop every unsigned or wrongly signed message (otherwise
            unsigned ones are accepted, wrongly signed ones still dropped).
        transport: the transport of ``url``, already open (the built-in vehicle's client port is
            bound before the vehicle starts, so that it knows where to send); None opens it.
    """

    def __init__(
        self,
        url: str | LinkUrl,
        *,
        source_system: int = 255,
        source_component: int = 190,
        target_system: int | None = None,
        heartbeat_timeout_s: float = 1.5,
        packet_hook: Callable[[bytes], None] | None = None,
        signing_key: bytes | None = None,
        require_signing: bool = False,
        transport: Transport | None = None,
    ) -> None:
        self.url = url if isinstance(url, LinkUrl) else parse_url(url)
        self.transport: Transport = transport if transport is not None else open_transport(self.url)
        self.mav = mavlink.MAVLink(self.transport, srcSystem=source_system, srcComponent=source_component)
        self.mav.robust_parsing = True
        if signing_key is not None:
            signing = self.mav.signing
            signing.secret_key = signing_key
            signing.sign_outgoing = True
            signing.timestamp = signing_timestamp_now()
            signing.allow_unsigned_callback = None if require_signing else (lambda mav, msg_id: True)
        self._signing = signing_key is not None
        self.require_signing = self._signing and require_signing
        self.rejected_signatures = 0
        self.target_system = target_system
        self.target_component = 1
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.status = VehicleStatus()
        self.messages: dict[str, mavlink.MAVLink_message] = {}  # the last of each type
        self.sample_handler: Callable[[mavlink.MAVLink_local_position_ned_message], None] | None = None
        self._packet_hook: Callable[[bytes], None] | None = None
        self.set_packet_hook(packet_hook)
        self._last_sample_ms: int | None = None
        self._commands: list[PendingCommand] = []
        self._outbox: list[Callable[[], None]] = []  # sent right before the next setpoint
        self.params: dict[str, float | int] = {}  # every PARAM_VALUE heard, decoded
        self.param_types: dict[str, int] = {}  # each one's MAV_PARAM_TYPE
        self.param_errors: dict[str, int] = {}  # PARAM_ERROR heard for a name (MAV_PARAM_ERROR)
        self._text_chunks: dict[int, list[str]] = {}  # a long STATUSTEXT's chunks so far, by its id
        self._next_heartbeat_wall_s = 0.0
        self._poll = select.poll()
        self._poll.register(self.transport.fileno(), select.POLLIN)

    def set_packet_hook(self, hook: Callable[[bytes], None] | None) -> None:
        """Call ``hook(packet_bytes)`` for every packet sent or received from now on (None: stop)."""
        self._packet_hook = hook
        if hook is None:
            self.mav.send_callback = None
        else:
            self.mav.set_send_callback(lambda msg: hook(msg.get_msgbuf()))

    # ------------------------------------------------------------------ receive
    def pump(self, timeout_s: float = 0.0) -> int:
        """Wait up to ``timeout_s`` for data, then handle everything waiting. Returns messages handled."""
        now = time.monotonic()
        if now >= self._next_heartbeat_wall_s:
            self._next_heartbeat_wall_s = now + HEARTBEAT_PERIOD_S
            self.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE)
        if self._commands:
            self._retry_commands(now)
        handled = 0
        ready = self._poll.poll(max(0.0, timeout_s) * 1000.0)
        while ready:
            data = self.transport.read()
            if not data:
                break
            msgs = self.mav.parse_buffer(data)
            if msgs:
                for msg in msgs:
                    self._dispatch(msg)
                    handled += 1
            ready = self._poll.poll(0)
        return handled

    def _dispatch(self, msg: mavlink.MAVLink_message) -> None:
        msg_type = msg.get_type()
        if msg_type == "BAD_DATA":
            if msg.reason == "Invalid signature":
                self.rejected_signatures += 1
            return
        packet = msg.get_msgbuf()
        if (
            self._signing
            and packet[0] == mavlink.PROTOCOL_MARKER_V2
            and packet[2] & mavlink.MAVLINK_IFLAG_SIGNED
            and not msg.get_signed()
        ):
            # Accepted by the unsigned callback, but it carries someone else's signature: an intruder.
            self.rejected_signatures += 1
            return
        if self._packet_hook is not None:
            self._packet_hook(packet)
        sysid = msg.get_srcSystem()
        if msg_type == "HEARTBEAT":
            self._on_heartbeat(msg, sysid)
            return
        if sysid != self.target_system:
            return
        self.messages[msg_type] = msg
        if msg_type == "LOCAL_POSITION_NED":
            if msg.time_boot_ms != self._last_sample_ms:
                self._last_sample_ms = msg.time_boot_ms
                if self.sample_handler is not None:
                    self.sample_handler(msg)
        elif msg_type == "COMMAND_ACK":
            self._on_command_ack(msg)
        elif msg_type == "PARAM_VALUE":
            self.params[msg.param_id] = decode_param_value(msg)
            self.param_types[msg.param_id] = msg.param_type
        elif msg_type == "PARAM_ERROR":
            if msg.target_system in (0, self.mav.srcSystem) and msg.param_id:
                self.param_errors[msg.param_id] = msg.error
        elif msg_type == "EXTENDED_SYS_STATE":
            self.status.landed_state = msg.landed_state
        elif msg_type == "STATUSTEXT":
            self._on_status_text(msg)

    def _on_status_text(self, msg: mavlink.MAVLink_statustext_message) -> None:
        """A STATUSTEXT, or a chunk of a long one (common.xml: chunks share a non-zero ``id``, the
        last is shorter than the 50-byte field), kept whole in ``status.status_texts``."""
        if msg.id == 0:
            self.status.status_texts.append((msg.severity, msg.text))
            return
        chunks = self._text_chunks.setdefault(msg.id, [])
        chunks.append(msg.text)
        if len(msg.text.encode()) < _STATUSTEXT_CHUNK_BYTES:
            del self._text_chunks[msg.id]
            self.status.status_texts.append((msg.severity, "".join(chunks)))

    def _on_heartbeat(self, msg: mavlink.MAVLink_heartbeat_message, sysid: int) -> None:
        if msg.get_srcComponent() != self.target_component or msg.type in _NON_VEHICLE_TYPES:
            return
        if self.target_system is None:
            self.target_system = sysid
        if sysid != self.target_system:
            return
        self.messages["HEARTBEAT"] = msg
        status = self.status
        status.autopilot = msg.autopilot
        status.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        status.mode = (
            px4.mode_name(msg.custom_mode)
            if msg.autopilot == mavlink.MAV_AUTOPILOT_PX4
            else f"custom {msg.custom_mode}"
        )
        status.system_status = msg.system_status
        status.heartbeat_wall_s = time.monotonic()
        status.heartbeats += 1

    # ------------------------------------------------------------------ waiting
    def heartbeat_age_s(self) -> float:
        """Wall seconds since the vehicle's last heartbeat (inf before the first)."""
        if not self.status.heartbeats:
            return math.inf
        return time.monotonic() - self.status.heartbeat_wall_s

    def check_heartbeat(self) -> None:
        """Raise :class:`HeartbeatLost` if the vehicle's heartbeat has stopped."""
        if self.status.heartbeats and self.heartbeat_age_s() > self.heartbeat_timeout_s:
            raise HeartbeatLost(f"heartbeat lost: nothing from the vehicle for {self.heartbeat_age_s():.1f} s")

    def wait_until(self, condition: Callable[[], bool], timeout_s: float, what: str) -> None:
        """Pump until ``condition()`` holds.

        Raises:
            LinkTimeout: ``what`` did not happen within ``timeout_s`` wall seconds.
            HeartbeatLost: the vehicle went silent meanwhile.
        """
        deadline = time.monotonic() + timeout_s
        while not condition():
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                raise LinkTimeout(f"timed out after {timeout_s:g} s waiting for {what}")
            self.pump(min(remaining, 0.05))
            self.check_heartbeat()

    def wait_heartbeat(self, timeout_s: float = 10.0) -> VehicleStatus:
        """Wait for the first heartbeat of an autopilot (compid 1) and adopt its sysid."""
        try:
            self.wait_until(lambda: self.status.heartbeats > 0, timeout_s, f"a vehicle heartbeat on {self.url}")
        except LinkTimeout:
            if self.rejected_signatures:
                raise LinkTimeout(
                    f"the vehicle on {self.url} is not signed with our key: {self.rejected_signatures} "
                    "unsigned or wrongly signed messages dropped"
                ) from None
            raise
        return self.status

    # ------------------------------------------------------------------ commands
    def send_command(self, command: int, *params: float, before_next_setpoint: bool = False) -> PendingCommand:
        """Send a COMMAND_LONG (missing params are NaN = unset, as MAVSDK sends for PX4).

        With ``before_next_setpoint`` the command goes out right before the next setpoint, so that a
        lockstepping vehicle applies it at a well-defined sample.
        """
        full = tuple(float(p) for p in params) + (math.nan,) * (7 - len(params))
        pending = PendingCommand(command=command, params=full)
        if before_next_setpoint:
            self._outbox.append(lambda: self._transmit(pending))
        else:
            self._transmit(pending)
        return pending

    def command(self, command: int, *params: float, timeout_s: float = 10.0) -> int:
        """Send a command and wait for its ACK; returns the MAV_RESULT (or ``RESULT_TIMEOUT``)."""
        pending = self.send_command(command, *params, before_next_setpoint=self.sample_handler is not None)
        self.wait_until(lambda: pending.done, timeout_s, f"the answer to command {command}")
        assert pending.result is not None  # done
        return pending.result

    def _transmit(self, pending: PendingCommand) -> None:
        if self.target_system is None:
            raise LinkError("no vehicle heard yet: cannot send a command")
        p = pending.params
        self.mav.command_long_send(
            self.target_system, self.target_component, pending.command, min(pending.attempts, 255), *p
        )
        pending.attempts += 1
        pending.sent_wall_s = time.monotonic()
        if pending not in self._commands:
            self._commands.append(pending)

    def _retry_commands(self, now: float) -> None:
        for pending in list(self._commands):
            if now - pending.sent_wall_s < pending.timeout_s:
                continue
            if pending.attempts > COMMAND_RETRIES:
                pending.result = RESULT_TIMEOUT
                self._commands.remove(pending)
            else:
                pending.timeout_s = COMMAND_TIMEOUT_S
                self._transmit(pending)

    def _on_command_ack(self, msg: mavlink.MAVLink_command_ack_message) -> None:
        if msg.target_system not in (0, self.mav.srcSystem) or msg.target_component not in (0, self.mav.srcComponent):
            return
        for pending in self._commands:
            if pending.command == msg.command:
                if msg.result == mavlink.MAV_RESULT_IN_PROGRESS:
                    pending.timeout_s = IN_PROGRESS_TIMEOUT_S
                    pending.sent_wall_s = time.monotonic()
                    return
                pending.result = msg.result
                self._commands.remove(pending)
                return

    def _flush_outbox(self) -> None:
        outbox, self._outbox = self._outbox, []
        for send in outbox:
            send()

    # ------------------------------------------------------------------ helpers
    def request_param(self, name: str) -> None:
        """Ask for one parameter by name (PARAM_REQUEST_READ); its value lands in ``params``
        (or, on a PX4 that has no such parameter, a PARAM_ERROR in ``param_errors``)."""
        self.params.pop(name, None)
        self.param_errors.pop(name, None)
        self.mav.param_request_read_send(self.target_system, self.target_component, name.encode(), -1)

    def read_param(self, name: str, timeout_s: float = 3.0) -> float | int:
        """Read one parameter by name, waiting for it (PARAM_REQUEST_READ, retried every 0.5 s).

        Raises:
            LinkTimeout: no PARAM_VALUE for ``name`` arrived (or the vehicle said it has none).
        """
        values = self.read_params((name,), timeout_s)
        if name not in values:
            if name in self.param_errors:
                raise LinkTimeout(f"the vehicle has no parameter {name}")
            raise LinkTimeout(f"timed out after {timeout_s:g} s reading parameter {name}")
        return values[name]

    def read_params(self, names: tuple[str, ...] | list[str], timeout_s: float = 3.0) -> dict[str, float | int]:
        """Read several parameters at once (each requested by name, the missing ones again every
        0.5 s); returns those that came within ``timeout_s``. A name the vehicle answers with
        PARAM_ERROR (it has no such parameter) is left out at once: see ``param_errors``."""
        wanted = list(dict.fromkeys(names))
        for name in wanted:
            self.request_param(name)
        deadline = time.monotonic() + timeout_s

        def missing() -> list[str]:
            return [n for n in wanted if n not in self.params and n not in self.param_errors]

        while missing():
            remaining = deadline - time.monotonic()
            if remaining <= 0.0:
                break
            try:
                self.wait_until(lambda: not missing(), min(remaining, PARAM_RETRY_S), "parameters")
            except LinkTimeout:
                for name in missing():
                    self.mav.param_request_read_send(self.target_system, self.target_component, name.encode(), -1)
        return {name: self.params[name] for name in wanted if name in self.params}

    def send_param_set(self, name: str, value: float, before_next_setpoint: bool = False) -> None:
        """PARAM_SET ``name`` = ``value``, typed as the vehicle's last PARAM_VALUE for it said
        (read it first; REAL32 if never read); the answer is a PARAM_VALUE in ``params``. With
        ``before_next_setpoint``, it goes out right before the next setpoint (see :meth:`send_command`)."""
        param_type = self.param_types.get(name, mavlink.MAV_PARAM_TYPE_REAL32)
        self.params.pop(name, None)
        self.param_errors.pop(name, None)

        def send() -> None:
            self.mav.param_set_send(
                self.target_system,
                self.target_component,
                name.encode(),
                encode_param_value(value, param_type),
                param_type,
            )

        if before_next_setpoint:
            self._outbox.append(send)
        else:
            send()

    def set_param(self, name: str, value: float, timeout_s: float = 3.0) -> float | int:
        """Set a parameter and wait for the vehicle's PARAM_VALUE (PARAM_SET retried every 0.5 s);
        returns the value it now has (PX4 answers every PARAM_SET of a known name with the value
        it took).

        Raises:
            LinkTimeout: no answer within ``timeout_s`` (or the vehicle has no such parameter).
        """
        deadline = time.monotonic() + timeout_s
        while True:
            self.send_param_set(name, value)
            try:
                self.wait_until(
                    lambda: name in self.params or name in self.param_errors,
                    max(0.0, min(PARAM_RETRY_S, deadline - time.monotonic())),
                    name,
                )
            except LinkTimeout:
                if time.monotonic() < deadline:
                    continue
                raise LinkTimeout(f"timed out after {timeout_s:g} s setting parameter {name}") from None
            if name in self.param_errors:
                raise LinkTimeout(f"the vehicle has no parameter {name}")
            return self.params[name]

    def set_mode(self, name: str, timeout_s: float = 10.0) -> int:
        """Command a PX4 mode by name (``"OFFBOARD"``, ``"AUTO.LAND"``, ...); returns the MAV_RESULT."""
        return self.command(mavlink.MAV_CMD_DO_SET_MODE, *self._mode_params(name), timeout_s=timeout_s)

    def send_set_mode(self, name: str, before_next_setpoint: bool = False) -> PendingCommand:
        """:meth:`set_mode` without waiting: the pending MAV_CMD_DO_SET_MODE (see :meth:`send_command`)."""
        return self.send_command(
            mavlink.MAV_CMD_DO_SET_MODE, *self._mode_params(name), before_next_setpoint=before_next_setpoint
        )

    def _mode_params(self, name: str) -> tuple[float, float, float]:
        """DO_SET_MODE's (base mode, PX4 main mode, sub mode) for mode ``name``."""
        main, sub = px4.mode_ids(name)
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
            mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.status.armed else 0
        )
        return base, main, sub

    # ------------------------------------------------------------------ setpoints
    def send_attitude_target(self, time_boot_ms: int, q_wxyz: Quaternion, thrust: float) -> None:
        """SET_ATTITUDE_TARGET: attitude (NED→FRD) + normalised collective thrust, body rates ignored."""
        if self._outbox:
            self._flush_outbox()
        self.mav.set_attitude_target_send(
            time_boot_ms, self.target_system, self.target_component, _ATTITUDE_TYPE_MASK, q_wxyz, 0.0, 0.0, 0.0, thrust
        )

    def send_position_target(
        self, time_boot_ms: int, position_ned_m: Vector3, velocity_ned_mps: Vector3 | None, yaw_rad: float
    ) -> None:
        """SET_POSITION_TARGET_LOCAL_NED (LOCAL_NED): position (+ velocity feed-forward when given)
        and yaw. A NaN component is not sent: its ignore bit is set (PX4 then leaves that axis to
        the others, e.g. a climb rate with position z NaN and velocity z set)."""
        if self._outbox:
            self._flush_outbox()
        position_ignored, (x, y, z) = _with_ignore_bits(position_ned_m, _POSITION_IGNORE_BITS)
        velocity_ignored, (vx, vy, vz) = _with_ignore_bits(
            velocity_ned_mps if velocity_ned_mps is not None else _NAN3, _VELOCITY_IGNORE_BITS
        )
        mask = _POSITION_TYPE_MASK | position_ignored | velocity_ignored
        self.mav.set_position_target_local_ned_send(
            time_boot_ms,
            self.target_system,
            self.target_component,
            mavlink.MAV_FRAME_LOCAL_NED,
            mask,
            x,
            y,
            z,
            vx,
            vy,
            vz,
            0.0,
            0.0,
            0.0,
            yaw_rad,
            0.0,
        )

    def close(self) -> None:
        """Close the transport."""
        self.transport.close()
