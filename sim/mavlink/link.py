"""One MAVLink link of the vehicle: a transport, its own MAVLink encoder, its streams.

Sequence numbers, signing state and the stream schedule are per link, as in PX4 (one ``Mavlink``
instance per link). What is due at one vehicle instant is queued and leaves in one datagram
(:meth:`Link.flush`): one system call and one wake-up of the client instead of many (a datagram of
several whole frames is plain MAVLink over UDP; every parser reads it).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import extra_messages
from sim.mavlink.counters import EndpointCounters
from sim.mavlink.extra_messages import MessageSpec
from sim.mavlink.framing import pack_unsigned, split_frames
from sim.mavlink.streams import StreamSchedule
from sim.mavlink.transport import Address, TransportConfig

COMPONENT_ID = mavlink.MAV_COMP_ID_AUTOPILOT1
_INVALID_SIGNATURE = "Invalid signature"  # the MAVError pymavlink's decode raises for a refused frame


@dataclass(frozen=True)
class LinkConfig:
    """A link: ``name`` (for messages), ``transport`` (how its datagrams travel, e.g.
    :class:`~sim.mavlink.transport.UdpConfig`), ``rates_hz`` (its default streams, message id → Hz)."""

    name: str
    transport: TransportConfig
    rates_hz: Mapping[int, float]


class Link:
    """A transport, the remote it answers, a MAVLink encoder/decoder and a stream schedule.

    ``streamable_ids``: the messages the vehicle can stream (SET_MESSAGE_INTERVAL refuses others);
    ``step_us``: the physics step in µs (stream intervals are whole steps).
    """

    __slots__ = ("_counters", "_queue", "_queued_bytes", "mav", "name", "schedule", "transport")

    def __init__(
        self,
        config: LinkConfig,
        sysid: int,
        step_us: int,
        streamable_ids: frozenset[int],
        counters: EndpointCounters,
    ) -> None:
        self.name = config.name
        self.transport = config.transport.open()
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=COMPONENT_ID)
        self.schedule = StreamSchedule(config.rates_hz, step_us, streamable_ids)
        self._counters = counters
        self._queue: list[bytes] = []
        self._queued_bytes = 0

    # -- sending -----------------------------------------------------------------------------------
    def send(self, msg: mavlink.MAVLink_message) -> None:
        """Pack ``msg`` once with this link's sequence number and queue it for :meth:`flush`."""
        mav = self.mav
        self._queue_frame(msg.pack(mav) if mav.signing.sign_outgoing else pack_unsigned(msg, mav))

    def send_extra(self, spec: MessageSpec, values: Mapping[str, object]) -> None:
        """Queue a message the pymavlink dialect lacks (:mod:`sim.mavlink.extra_messages`)."""
        self._queue_frame(extra_messages.pack_frame(self.mav, spec, values))

    def _queue_frame(self, buf: bytes) -> None:
        mav = self.mav
        mav.seq = (mav.seq + 1) & 0xFF
        if self._queued_bytes + len(buf) > self.transport.max_datagram_bytes:
            self.flush()
        self._queue.append(buf)
        self._queued_bytes += len(buf)
        self._counters.sent += 1

    def flush(self) -> None:
        """Send the queued messages in one datagram."""
        if not self._queue:
            return
        try:
            self.transport.send(b"".join(self._queue))
        except OSError:
            self._counters.send_errors += 1
        self._queue.clear()
        self._queued_bytes = 0

    # -- receiving ---------------------------------------------------------------------------------
    def decode(self, datagram: bytes) -> list[mavlink.MAVLink_message]:
        """The valid messages of one datagram, in order. What is dropped is counted: bytes that
        are no frame and frames that fail the CRC (``malformed``), frames refused for their
        signature (``bad_signature``), well-framed messages of unknown ids (``unknown``)."""
        counters = self._counters
        frames, bad_pieces = split_frames(datagram)
        counters.malformed += bad_pieces
        mav = self.mav
        messages = []
        for frame in frames:
            try:
                msg = mav.decode(frame)
                if isinstance(msg, mavlink.MAVLink_unknown):
                    msg = _decode_extra(mav, frame)
            except mavlink.MAVError as exc:
                if exc.message == _INVALID_SIGNATURE:
                    counters.bad_signature += 1
                else:
                    counters.malformed += 1
                continue
            except Exception:  # noqa: BLE001 - whatever the bytes, the vehicle keeps flying
                counters.malformed += 1
                continue
            if msg is None:
                counters.unknown += 1
                continue
            messages.append(msg)
        return messages

    def answer(self, sender: Address) -> None:
        """A valid message came from ``sender``: the link answers it from now on (PX4's
        ``init_udp``: the remote is set on the first packet received)."""
        self.transport.answer(sender)

    def close(self) -> None:
        """Close the transport."""
        self.transport.close()


def _decode_extra(mav: mavlink.MAVLink, frame: bytearray) -> mavlink.MAVLink_message | None:
    """A frame pymavlink does not know: a message of :mod:`~sim.mavlink.extra_messages`, checked
    (CRC, signature) and given as a plain pymavlink message with its fields as attributes, or None."""
    received = extra_messages.decode_frame(mav, frame)
    if received is None:
        return None
    spec = received.spec
    msg = mavlink.MAVLink_message(spec.msg_id, spec.name)
    msg._header = mavlink.MAVLink_header(
        spec.msg_id, srcSystem=received.src_system, srcComponent=received.src_component
    )
    for name, value in received.values.items():
        setattr(msg, name, value)
    return msg
