"""What the vehicle says, as it arrives: the last message of each type, its status and its STATUSTEXTs.

:class:`VehicleStatus` is plain data (the flight's parts read it without a link): HEARTBEAT gives
the autopilot, armed and the PX4 mode, EXTENDED_SYS_STATE the land detector's state, STATUSTEXT
the vehicle's words, a long one put back together from its chunks (common.xml: chunks share a
non-zero ``id``, the last is shorter than the 50-byte field).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink

from . import px4
from .connection import Connection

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
class VehicleStatus:
    """What the vehicle's HEARTBEAT, EXTENDED_SYS_STATE and STATUSTEXT say, updated as they arrive.

    ``mode`` is the PX4 mode name (``"OFFBOARD"``; ``"custom <n>"`` from another autopilot),
    ``landed_state`` a MAV_LANDED_STATE, ``status_texts`` every text so far as (MAV_SEVERITY, text).
    """

    autopilot: int = -1
    armed: bool = False
    mode: str = "UNKNOWN"
    system_status: int = 0
    landed_state: int = mavlink.MAV_LANDED_STATE_UNDEFINED
    status_texts: list[tuple[int, str]] = field(default_factory=list)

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
