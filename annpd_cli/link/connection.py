"""One MAVLink 2 connection to one autopilot: transport, signing, receive and dispatch, heartbeats.

The link's parts (telemetry, commands, parameters, modes, setpoints: :class:`~annpd_cli.link.system.Link`
puts them together, as MAVSDK's plugins share one ``System``) subscribe here to the message types
they read. The connection never blocks the control loop: every wait pumps it, and each new
LOCAL_POSITION_NED from the vehicle goes to ``sample_handler`` wherever the caller happens to be
waiting, so setpoints keep streaming while a command is in flight.
"""

from __future__ import annotations

import math
import select
import time
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from .errors import HeartbeatLost, LinkTimeout
from .extra_messages import ExtraRejected, decode_extra
from .signing import signing_timestamp_now
from .transport import Transport, open_transport
from .url import LinkUrl, parse_url

HEARTBEAT_PERIOD_S = 1.0  # ours, as a ground station (MAVSDK: 1 Hz)

# MAV_TYPE values that are not vehicles (a GCS or a companion on the same link).
_NON_VEHICLE_TYPES = {
    mavlink.MAV_TYPE_GCS,
    mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
    mavlink.MAV_TYPE_GIMBAL,
    mavlink.MAV_TYPE_ADSB,
    mavlink.MAV_TYPE_CAMERA,
}

MessageHandler = Callable[[mavlink.MAVLink_message], None]
"""``handler(msg)``: one message from the vehicle (its system id), of a type subscribed to."""
SampleHandler = Callable[[mavlink.MAVLink_local_position_ned_message], None]
"""``handler(msg)``: one new state sample (a LOCAL_POSITION_NED with a ``time_boot_ms`` not seen before)."""


class Connection:
    """A MAVLink 2 connection to one autopilot (the first one heard, or ``target_system``).

    Args:
        url: connection URL (see :mod:`annpd_cli.link.url`) or a parsed :class:`LinkUrl`.
        source_system, source_component: our MAVLink ids (a ground station: 255/190).
        target_system: talk only to this sysid; ``None`` = the first autopilot heard.
        heartbeat_timeout_s: heartbeat gap (wall seconds) after which waits raise :class:`HeartbeatLost`.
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
        #: The vehicle's heartbeats heard so far, and the wall time (monotonic) of the last one.
        self.heartbeats = 0
        self.heartbeat_wall_s = 0.0
        self.sample_handler: SampleHandler | None = None
        self._last_sample_ms: int | None = None
        self._packet_hook: Callable[[bytes], None] | None = None
        self.set_packet_hook(packet_hook)
        self._every_message: list[MessageHandler] = []
        self._handlers: dict[str, list[MessageHandler]] = {}
        self._on_pump: list[Callable[[float], None]] = []
        self._next_heartbeat_wall_s = 0.0
        self._poll = select.poll()
        self._poll.register(self.transport.fileno(), select.POLLIN)

    def subscribe(self, msg_type: str | None, handler: MessageHandler) -> None:
        """Call ``handler(msg)`` for every message of ``msg_type`` from the vehicle (None: of every
        type, before the handlers of its type), in the order subscribed."""
        if msg_type is None:
            self._every_message.append(handler)
        else:
            self._handlers.setdefault(msg_type, []).append(handler)

    def on_pump(self, tick: Callable[[float], None]) -> None:
        """Call ``tick(now_wall_s)`` (monotonic seconds) at every :meth:`pump`, before it reads (retries)."""
        self._on_pump.append(tick)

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
        for tick in self._on_pump:
            tick(now)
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
        if isinstance(msg, mavlink.MAVLink_unknown):
            # ESC telemetry and events, which pymavlink's dialect lacks (checked here), or nothing we read.
            try:
                extra = decode_extra(self.mav, msg.get_msgbuf(), allow_unsigned=not self.require_signing)
            except ExtraRejected as exc:
                self.rejected_signatures += exc.signature
                return
            if extra is None:
                return
            msg, msg_type = extra, extra.get_type()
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
            if not self._vehicle_heartbeat(msg, sysid):
                return
        elif sysid != self.target_system:
            return
        for handler in self._every_message:
            handler(msg)
        handlers = self._handlers.get(msg_type)
        if handlers is not None:
            for handler in handlers:
                handler(msg)
        if msg_type == "LOCAL_POSITION_NED" and msg.time_boot_ms != self._last_sample_ms:
            self._last_sample_ms = msg.time_boot_ms
            if self.sample_handler is not None:
                self.sample_handler(msg)

    def _vehicle_heartbeat(self, msg: mavlink.MAVLink_heartbeat_message, sysid: int) -> bool:
        """Whether ``msg`` is our vehicle's heartbeat (an autopilot's, compid 1; the first one
        heard adopts its sysid), counted then."""
        if msg.get_srcComponent() != self.target_component or msg.type in _NON_VEHICLE_TYPES:
            return False
        if self.target_system is None:
            self.target_system = sysid
        if sysid != self.target_system:
            return False
        self.heartbeat_wall_s = time.monotonic()
        self.heartbeats += 1
        return True

    # ------------------------------------------------------------------ waiting
    def heartbeat_age_s(self) -> float:
        """Wall seconds since the vehicle's last heartbeat (inf before the first)."""
        if not self.heartbeats:
            return math.inf
        return time.monotonic() - self.heartbeat_wall_s

    def check_heartbeat(self) -> None:
        """Raise :class:`HeartbeatLost` if the vehicle's heartbeat has stopped."""
        if self.heartbeats and self.heartbeat_age_s() > self.heartbeat_timeout_s:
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

    def wait_heartbeat(self, timeout_s: float = 10.0) -> None:
        """Wait for the first heartbeat of an autopilot (compid 1) and adopt its sysid.

        Raises:
            LinkTimeout: none within ``timeout_s`` wall seconds (the line says when it was because
                the vehicle's messages were not signed with our key).
        """
        try:
            self.wait_until(lambda: self.heartbeats > 0, timeout_s, f"a vehicle heartbeat on {self.url}")
        except LinkTimeout:
            if self.rejected_signatures:
                raise LinkTimeout(
                    f"the vehicle on {self.url} is not signed with our key: {self.rejected_signatures} "
                    "unsigned or wrongly signed messages dropped"
                ) from None
            raise

    def close(self) -> None:
        """Close the transport."""
        self.transport.close()
