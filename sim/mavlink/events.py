"""The events protocol: EVENT, CURRENT_EVENT_SEQUENCE, REQUEST_EVENT and RESPONSE_EVENT_ERROR.

As PX4's ``src/modules/mavlink/mavlink_events.cpp`` (``EventBuffer``, ``SendProtocol``): every
event the autopilot emits gets the next number of one 16-bit sequence shared by all links
(PX4 starts it just below the wrap, the first event is 65526), goes out once on every link as an
EVENT addressed to everyone, and stays in a ring buffer of the last 20. Each link also sends
CURRENT_EVENT_SEQUENCE (the latest number; flag RESET while nothing has been sent yet) every 3 s.
REQUEST_EVENT asks again for a range: each event still in the buffer is sent again, each gone one
answered with RESPONSE_EVENT_ERROR (UNAVAILABLE, with the oldest number still held after it);
a range is answered for at most 256 numbers.
The messages themselves are packed by :mod:`sim.mavlink.extra_messages` (pymavlink's dialect lacks them).
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot.events import Event
from sim.mavlink import extra_messages
from sim.mavlink.context import Context, Handler
from sim.mavlink.link import Link

INITIAL_SEQUENCE = 65525  # events::initial_event_sequence: the "latest" before the first event
BUFFER_CAPACITY = 20  # EventBuffer's default capacity
CURRENT_SEQUENCE_INTERVAL_US = 3_000_000  # SendProtocol::current_sequence_interval
MAX_REQUESTED = 256  # a longer REQUEST_EVENT range is cut here (PX4's send buffer drops the rest)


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


def on_request_event(ctx: Context, link: Link, msg: mavlink.MAVLink_message) -> None:
    """REQUEST_EVENT: send again each event of first_sequence..last_sequence still held, answer
    each one gone with RESPONSE_EVENT_ERROR, on the link it came in on."""
    if not ctx.addressed_to_us(msg.target_system, msg.target_component):
        return
    buffer = ctx.events
    end = (msg.last_sequence + 1) & 0xFFFF
    sequence = msg.first_sequence
    for _ in range(MAX_REQUESTED):
        entry = buffer.get(sequence)
        if entry is not None:
            link.send_extra(extra_messages.EVENT, event_values(entry))
        else:
            error = {
                "target_system": msg.get_srcSystem(),
                "target_component": msg.get_srcComponent(),
                "sequence": sequence,
                "sequence_oldest_available": buffer.oldest_after(sequence),
                "reason": extra_messages.MAV_EVENT_ERROR_REASON_UNAVAILABLE,
            }
            link.send_extra(extra_messages.RESPONSE_EVENT_ERROR, error)
        sequence = (sequence + 1) & 0xFFFF
        if sequence == end:
            break
    ctx.counters.handled += 1


HANDLERS: dict[int, Handler] = {extra_messages.REQUEST_EVENT.msg_id: on_request_event}
