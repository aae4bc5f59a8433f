"""What the autopilot's parts share: the state estimate they fly on and the report they write.

PX4's modules share these as uORB topics (``vehicle_local_position``, ``vehicle_attitude``,
``vehicle_angular_velocity``; ``mavlink_log`` and the ``vehicle_status`` updates that make the
MAVLink module send a HEARTBEAT at once); here they are two small objects the autopilot hands to
the commander and the navigator.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from sim.autopilot.events import Event
from sim.physics.rotation import Quat, Vec3


@dataclass(slots=True)
class Estimate:
    """The state estimate of the latest physics step (what PX4's EKF2 would publish).

    Local NED (m, m/s, m/s²), attitude body FRD → NED, body rates FRD (rad/s).
    """

    position_ned_m: Vec3 = (0.0, 0.0, 0.0)
    velocity_ned_mps: Vec3 = (0.0, 0.0, 0.0)
    acceleration_ned_mps2: Vec3 = (0.0, 0.0, 0.0)
    attitude_q_wxyz: Quat = (1.0, 0.0, 0.0, 0.0)
    rate_frd_radps: Vec3 = (0.0, 0.0, 0.0)
    local_position_valid: bool = False


@dataclass(slots=True)
class Report:
    """Status texts and events for the ground station and a revision that counts state changes.

    ``texts``: (MAV_SEVERITY, text) not yet taken by :meth:`pop_texts`; ``events``: PX4 events not
    yet taken by :meth:`pop_events`; ``revision`` increments on every change of arming, mode or
    landed state (the endpoint sends a HEARTBEAT at once).
    """

    texts: list[tuple[int, str]] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    revision: int = 0

    def text(self, severity: int, text: str) -> None:
        """Queue a STATUSTEXT of MAV_SEVERITY ``severity``."""
        self.texts.append((severity, text))

    def event(self, event_id: int, log_levels: int, arguments: bytes, time_boot_ms: int) -> None:
        """Queue a PX4 event (:mod:`sim.autopilot.events`)."""
        self.events.append(Event(event_id, log_levels, arguments, time_boot_ms))

    def pop_events(self) -> list[Event]:
        """The events queued since the last call, oldest first."""
        out, self.events = self.events, []
        return out

    def changed(self) -> None:
        """Arming, mode or landed state changed."""
        self.revision += 1

    def pop_texts(self) -> list[tuple[int, str]]:
        """The texts queued since the last call, oldest first."""
        out, self.texts = self.texts, []
        return out
