"""The events protocol: EVENT, CURRENT_EVENT_SEQUENCE, REQUEST_EVENT and RESPONSE_EVENT_ERROR.

As PX4's ``src/modules/mavlink/mavlink_events.cpp`` (``SendProtocol``): every event goes out once on
every link as an EVENT addressed to everyone (numbered and kept by :mod:`sim.mavlink.event_buffer`).
Each link also sends CURRENT_EVENT_SEQUENCE (the latest number; flag RESET while nothing has been
sent yet) every 3 s. REQUEST_EVENT asks again for a range: each event still in the buffer is sent
again, each gone one answered with RESPONSE_EVENT_ERROR (UNAVAILABLE, with the oldest number still
held after it); a range is answered for at most 256 numbers. The messages themselves are packed by
:mod:`sim.mavlink.extra_messages` (pymavlink's dialect lacks them).
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import extra_messages
from sim.mavlink.context import Context, Handler
from sim.mavlink.event_buffer import event_values
from sim.mavlink.link import Link

CURRENT_SEQUENCE_INTERVAL_US = 3_000_000  # SendProtocol::current_sequence_interval
MAX_REQUESTED = 256  # a longer REQUEST_EVENT range is cut here (PX4's send buffer drops the rest)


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
