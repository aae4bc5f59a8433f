"""What the vehicle says, as it arrives: the last message of each type, its status, its words and ESCs.

:class:`VehicleStatus` is plain data (the flight's parts read it without a link): HEARTBEAT gives
the autopilot, armed, the PX4 mode and the system status, EXTENDED_SYS_STATE the land detector's
state, STATUSTEXT the vehicle's words, a long one put back together from its chunks (common.xml:
chunks share a non-zero ``id``, the last is shorter than the 50-byte field), EVENT its events
(PX4's health and failsafe reports), ESC_STATUS and ESC_INFO each ESC's latest report
(:class:`EscReport`, in motor order: PX4's streams put ESC ``index + j`` in slot ``j``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from . import px4
from .connection import Connection
from .extra_messages import ESC_PER_MESSAGE

_STATUSTEXT_CHUNK_BYTES = 50  # STATUSTEXT.text (common.xml)

_LANDED_NAMES: dict[int, str] = {
    v: k.removeprefix("MAV_LANDED_STATE_")
    for k, v in vars(mavlink).items()
    if k.startswith("MAV_LANDED_STATE_") and k != "MAV_LANDED_STATE_ENUM_END" and isinstance(v, int)
}


def landed_state_name(value: int) -> str:
    """MAV_LANDED_STATE name without its prefix (``ON_GROUND``, ``IN_AIR``, ...)."""
    return _LANDED_NAMES.get(value, "UNDEFINED")


@dataclass(slots=True)
class EscReport:
    """One ESC's latest telemetry (ESC_STATUS, and ESC_INFO's online bit); ``time_us`` is the
    message's ``time_usec`` (PX4: its send time, the vehicle's clock in µs since boot)."""

    time_us: int = 0
    rpm: int = 0
    current_a: float = 0.0
    online: bool = True  # ESC_INFO's ``info`` bit (True until an ESC_INFO says otherwise)


@dataclass(frozen=True, slots=True)
class VehicleEvent:
    """One EVENT of the events protocol: its ``id`` (PX4: ``events::ID(name)``), the vehicle's
    time of it, its log levels (external in the low nibble) and its packed ``arguments``."""

    event_id: int
    time_boot_ms: int
    log_levels: int
    arguments: bytes


@dataclass(slots=True)
class VehicleStatus:
    """What the vehicle's HEARTBEAT, EXTENDED_SYS_STATE and STATUSTEXT say, updated as they arrive.

    ``mode`` is the PX4 mode name (``"OFFBOARD"``; ``"custom <n>"`` from another autopilot),
    ``system_status`` HEARTBEAT's MAV_STATE, ``landed_state`` a MAV_LANDED_STATE,
    ``status_texts`` every text so far as (MAV_SEVERITY, text), ``events`` every EVENT so far,
    ``escs`` each ESC's latest report by 0-based ESC number (empty without ESC telemetry) and
    ``esc_messages`` how many ESC_STATUS arrived.
    """

    autopilot: int = -1
    armed: bool = False
    mode: str = "UNKNOWN"
    system_status: int = 0
    landed_state: int = mavlink.MAV_LANDED_STATE_UNDEFINED
    status_texts: list[tuple[int, str]] = field(default_factory=list)
    events: list[VehicleEvent] = field(default_factory=list)
    escs: list[EscReport] = field(default_factory=list)
    esc_messages: int = 0

    def warnings_since(self, seen: int) -> list[str]:
        """The texts of severity WARNING or worse after the first ``seen`` texts."""
        return [text for severity, text in self.status_texts[seen:] if severity <= mavlink.MAV_SEVERITY_WARNING]

    def said_since(self, seen: int) -> str:
        """The last of :meth:`warnings_since` as `` (it said: '...')`` (PX4 says why it refused
        something in a STATUSTEXT), or "" when there is none."""
        texts = self.warnings_since(seen)
        return f" (it said: {texts[-1]!r})" if texts else ""


class Telemetry:
    """Subscribes to the vehicle's messages on ``connection``: ``messages`` (the last of each
    type) and ``status`` (:class:`VehicleStatus`)."""

    def __init__(self, connection: Connection) -> None:
        self.messages: dict[str, mavlink.MAVLink_message] = {}
        self.status = VehicleStatus()
        self._text_chunks: dict[int, list[str]] = {}  # a long STATUSTEXT's chunks so far, by its id
        connection.subscribe(None, self._keep)
        connection.subscribe("HEARTBEAT", self._on_heartbeat)
        connection.subscribe("EXTENDED_SYS_STATE", self._on_extended_sys_state)
        connection.subscribe("STATUSTEXT", self._on_status_text)
        connection.subscribe("EVENT", self._on_event)
        connection.subscribe("ESC_STATUS", self._on_esc_status)
        connection.subscribe("ESC_INFO", self._on_esc_info)

    def _keep(self, msg: mavlink.MAVLink_message) -> None:
        self.messages[msg.get_type()] = msg

    def _on_heartbeat(self, msg: mavlink.MAVLink_heartbeat_message) -> None:
        status = self.status
        status.autopilot = msg.autopilot
        status.armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        status.mode = (
            px4.mode_name(msg.custom_mode)
            if msg.autopilot == mavlink.MAV_AUTOPILOT_PX4
            else f"custom {msg.custom_mode}"
        )
        status.system_status = msg.system_status

    def _on_extended_sys_state(self, msg: mavlink.MAVLink_extended_sys_state_message) -> None:
        self.status.landed_state = msg.landed_state

    def _on_status_text(self, msg: mavlink.MAVLink_statustext_message) -> None:
        """A STATUSTEXT, or a chunk of a long one, kept whole in ``status.status_texts``."""
        if msg.id == 0:
            self.status.status_texts.append((msg.severity, msg.text))
            return
        chunks = self._text_chunks.setdefault(msg.id, [])
        chunks.append(msg.text)
        if len(msg.text.encode()) < _STATUSTEXT_CHUNK_BYTES:
            del self._text_chunks[msg.id]
            self.status.status_texts.append((msg.severity, "".join(chunks)))

    def _on_event(self, msg: mavlink.MAVLink_message) -> None:
        self.status.events.append(VehicleEvent(msg.id, msg.event_time_boot_ms, msg.log_levels, bytes(msg.arguments)))

    def _escs_from(self, index: int) -> list[EscReport]:
        """The reports of ESCs ``index`` to ``index + 3``, made as they are first heard of."""
        escs = self.status.escs
        while len(escs) < index + ESC_PER_MESSAGE:
            escs.append(EscReport())
        return escs[index : index + ESC_PER_MESSAGE]

    def _on_esc_status(self, msg: mavlink.MAVLink_message) -> None:
        for j, report in enumerate(self._escs_from(msg.index)):
            report.time_us = msg.time_usec
            report.rpm = msg.rpm[j]
            report.current_a = msg.current[j]
        self.status.esc_messages += 1

    def _on_esc_info(self, msg: mavlink.MAVLink_message) -> None:
        for j, report in enumerate(self._escs_from(msg.index)):
            report.online = bool(msg.info >> j & 1)
