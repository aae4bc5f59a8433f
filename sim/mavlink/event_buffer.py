"""The events sent so far, as PX4's ``src/modules/mavlink/mavlink_events.cpp`` keeps them (``EventBuffer``).

Every event the autopilot emits gets the next number of one 16-bit sequence shared by all links
(PX4 starts it just below the wrap: the first event is 65526) and stays in a ring buffer of the
last 20, from which REQUEST_EVENT is answered (:mod:`sim.mavlink.events`). Also the field values of
EVENT and CURRENT_EVENT_SEQUENCE, which :mod:`sim.mavlink.extra_messages` packs.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot.events import Event
from sim.mavlink import extra_messages

INITIAL_SEQUENCE = 65525  # events::initial_event_sequence: the "latest" before the first event
BUFFER_CAPACITY = 20  # EventBuffer's default capacity


class SequencedEvent:
    """An event with its sequence number, as the buffer keeps it."""

    __slots__ = ("event", "sequence")

    def __init__(self, sequence: int, event: Event) -> None:
        self.sequence = sequence
        self.event = event


class EventBuffer:
    """The events sent so far (the last :data:`BUFFER_CAPACITY`) and the latest sequence number."""

    def __init__(self, capacity: int = BUFFER_CAPACITY) -> None:
        self._capacity = capacity
        self._events: list[SequencedEvent] = []
        self.latest_sequence = INITIAL_SEQUENCE

    def __len__(self) -> int:
        return len(self._events)

    def insert(self, event: Event) -> SequencedEvent:
        """Number ``event`` (the next sequence) and keep it, dropping the oldest beyond the capacity."""
        self.latest_sequence = (self.latest_sequence + 1) & 0xFFFF
        entry = SequencedEvent(self.latest_sequence, event)
        self._events.append(entry)
        if len(self._events) > self._capacity:
            del self._events[0]
        return entry

    def get(self, sequence: int) -> SequencedEvent | None:
        """The event numbered ``sequence``, if still held."""
        for entry in self._events:
            if entry.sequence == sequence:
                return entry
        return None

    def oldest_after(self, sequence: int) -> int:
        """PX4 ``get_oldest_sequence_after``: of the held events other than ``sequence``, the one
        that comes first after it (16-bit wrap-around); the latest number if none is held."""
        best = self.latest_sequence
        best_diff = 0xFFFF
        for entry in self._events:
            diff = (entry.sequence - sequence) & 0xFFFF
            if entry.sequence != sequence and diff < best_diff:
                best, best_diff = entry.sequence, diff
        return best


def event_values(entry: SequencedEvent) -> dict[str, object]:
    """EVENT's fields for a buffered event: addressed to every system and component."""
    event = entry.event
    return {
        "destination_component": mavlink.MAV_COMP_ID_ALL,
        "destination_system": 0,
        "id": event.id,
        "event_time_boot_ms": event.time_boot_ms & 0xFFFFFFFF,
        "sequence": entry.sequence,
        "log_levels": event.log_levels,
        "arguments": event.arguments.ljust(40, b"\0")[:40],
    }


def current_sequence_values(buffer: EventBuffer) -> dict[str, object]:
    """CURRENT_EVENT_SEQUENCE's fields: the latest number, RESET while the buffer is empty."""
    flags = extra_messages.MAV_EVENT_CURRENT_SEQUENCE_FLAGS_RESET if len(buffer) == 0 else 0
    return {"sequence": buffer.latest_sequence, "flags": flags}
