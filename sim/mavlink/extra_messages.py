"""MAVLink messages of common.xml that the pinned pymavlink's dialect lacks: ESC telemetry and events.

pymavlink 2.4.50's ``common`` dialect knows neither ESC_INFO (290) and ESC_STATUS (291) nor the
events protocol (EVENT 410, CURRENT_EVENT_SEQUENCE 411, REQUEST_EVENT 412, RESPONSE_EVENT_ERROR
413), which PX4 sends (``src/modules/mavlink/streams/ESC_STATUS.hpp``, ``ESC_INFO.hpp``,
``mavlink_events.cpp``). pymavlink decodes such a frame as ``MAVLink_unknown``, without checking
its CRC or signature. Here each message is its common.xml definition (field types, names, array
lengths, in declaration order), from which :class:`MessageSpec` derives what mavgen would: the
wire order (fields sorted by type size, largest first, the sort stable), the struct layout and the
CRC extra byte. A frame packed here is the frame a generated dialect would pack, byte for byte.

:func:`pack_frame` packs one (signed on a signing link, through pymavlink's own packer);
:func:`decode_frame` checks and unpacks a received one (its CRC with the CRC extra, and on a
signing link its signature, as pymavlink does for the messages it knows).
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink.framing import frame_v2

#: Bytes and struct code of each MAVLink field type.
_TYPES: dict[str, tuple[int, str]] = {
    "uint64_t": (8, "Q"),
    "int64_t": (8, "q"),
    "double": (8, "d"),
    "uint32_t": (4, "I"),
    "int32_t": (4, "i"),
    "float": (4, "f"),
    "uint16_t": (2, "H"),
    "int16_t": (2, "h"),
    "uint8_t": (1, "B"),
    "int8_t": (1, "b"),
}


class Field(NamedTuple):
    """One field of a message: its MAVLink type (of one element), name and array length (0: scalar)."""

    type_name: str
    name: str
    array_length: int = 0


class MessageSpec:
    """A message's definition and what mavgen derives from it.

    ``fields`` in common.xml's declaration order (no extension fields). ``wire_fields`` is the
    order on the wire, ``layout`` the little-endian struct of the whole payload (arrays
    flattened), ``crc_extra`` the byte mixed into the frame's CRC (mavparse ``message_checksum``:
    CRC-16/MCRF4XX of the name and of each wire-ordered field's type and name, with its array
    length, folded to one byte).
    """

    __slots__ = ("_slices", "crc_extra", "fields", "layout", "msg_id", "name", "wire_fields")

    def __init__(self, name: str, msg_id: int, fields: Sequence[Field]) -> None:
        self.name = name
        self.msg_id = msg_id
        self.fields = tuple(fields)
        self.wire_fields = tuple(sorted(self.fields, key=lambda f: -_TYPES[f.type_name][0]))
        self.layout = struct.Struct(
            "<" + "".join(_TYPES[f.type_name][1] * max(1, f.array_length) for f in self.wire_fields)
        )
        crc = mavlink.x25crc((name + " ").encode())
        for f in self.wire_fields:
            crc.accumulate((f.type_name + " " + f.name + " ").encode())
            if f.array_length:
                crc.accumulate(bytes((f.array_length,)))
        self.crc_extra = (crc.crc & 0xFF) ^ (crc.crc >> 8)
        slices: list[tuple[str, int, int]] = []
        start = 0
        for f in self.wire_fields:
            count = max(1, f.array_length)
            slices.append((f.name, start, count if f.array_length else 0))
            start += count
        self._slices = tuple(slices)

    def payload(self, values: Mapping[str, object]) -> bytes:
        """The full payload (before MAVLink 2 trims its trailing zeros) of ``values``, field name →
        a number, or a sequence of ``array_length`` numbers for an array field."""
        flat: list[object] = []
        for f in self.wire_fields:
            value = values[f.name]
            if f.array_length:
                items = list(value)  # type: ignore[call-overload]
                if len(items) != f.array_length:
                    raise ValueError(f"{self.name}.{f.name}: {len(items)} values, not {f.array_length}")
                flat.extend(items)
            else:
                flat.append(value)
        return self.layout.pack(*flat)

    def values(self, payload: bytes) -> dict[str, object]:
        """Field name → value (a list for an array field) of a received payload; a payload that
        MAVLink 2 trimmed is extended with its zeros first."""
        size = self.layout.size
        raw = self.layout.unpack(payload[:size].ljust(size, b"\0"))
        out: dict[str, object] = {}
        for name, start, array_length in self._slices:
            out[name] = list(raw[start : start + array_length]) if array_length else raw[start]
        return out


ESC_INFO = MessageSpec(
    "ESC_INFO",
    290,
    (
        Field("uint8_t", "index"),
        Field("uint64_t", "time_usec"),
        Field("uint16_t", "counter"),
        Field("uint8_t", "count"),
        Field("uint8_t", "connection_type"),
        Field("uint8_t", "info"),
        Field("uint16_t", "failure_flags", 4),
        Field("uint32_t", "error_count", 4),
        Field("int16_t", "temperature", 4),
    ),
)
ESC_STATUS = MessageSpec(
    "ESC_STATUS",
    291,
    (
        Field("uint8_t", "index"),
        Field("uint64_t", "time_usec"),
        Field("int32_t", "rpm", 4),
        Field("float", "voltage", 4),
        Field("float", "current", 4),
    ),
)
EVENT = MessageSpec(
    "EVENT",
    410,
    (
        Field("uint8_t", "destination_component"),
        Field("uint8_t", "destination_system"),
        Field("uint32_t", "id"),
        Field("uint32_t", "event_time_boot_ms"),
        Field("uint16_t", "sequence"),
        Field("uint8_t", "log_levels"),
        Field("uint8_t", "arguments", 40),
    ),
)
CURRENT_EVENT_SEQUENCE = MessageSpec(
    "CURRENT_EVENT_SEQUENCE", 411, (Field("uint16_t", "sequence"), Field("uint8_t", "flags"))
)
REQUEST_EVENT = MessageSpec(
    "REQUEST_EVENT",
    412,
    (
        Field("uint8_t", "target_system"),
        Field("uint8_t", "target_component"),
        Field("uint16_t", "first_sequence"),
        Field("uint16_t", "last_sequence"),
    ),
)
RESPONSE_EVENT_ERROR = MessageSpec(
    "RESPONSE_EVENT_ERROR",
    413,
    (
        Field("uint8_t", "target_system"),
        Field("uint8_t", "target_component"),
        Field("uint16_t", "sequence"),
        Field("uint16_t", "sequence_oldest_available"),
        Field("uint8_t", "reason"),
    ),
)
#: Every message defined here, by id.
SPECS: dict[int, MessageSpec] = {
    spec.msg_id: spec
    for spec in (ESC_INFO, ESC_STATUS, EVENT, CURRENT_EVENT_SEQUENCE, REQUEST_EVENT, RESPONSE_EVENT_ERROR)
}

# common.xml enums the vehicle uses.
ESC_CONNECTION_TYPE_DSHOT = 5
MAV_EVENT_ERROR_REASON_UNAVAILABLE = 0
MAV_EVENT_CURRENT_SEQUENCE_FLAGS_RESET = 1


def pack_frame(mav: mavlink.MAVLink, spec: MessageSpec, values: Mapping[str, object]) -> bytes:
    """The MAVLink 2 frame of ``values`` with ``mav``'s sequence number, ids and signing (the
    caller advances ``mav.seq``, as for :func:`sim.mavlink.framing.pack_unsigned`)."""
    payload = spec.payload(values)
    if mav.signing.sign_outgoing:
        packed: bytes = mavlink.MAVLink_message(spec.msg_id, spec.name)._pack(mav, spec.crc_extra, payload)
        return packed
    return frame_v2(mav, spec.msg_id, spec.crc_extra, payload)


class Received(NamedTuple):
    """A frame of a message defined here, checked: its definition, sender and field values."""

    spec: MessageSpec
    src_system: int
    src_component: int
    values: dict[str, object]


_V2_HEADER = struct.Struct("<BBBBBBBHB")


def decode_frame(mav: mavlink.MAVLink, frame: bytes | bytearray) -> Received | None:
    """Check and unpack a MAVLink 2 ``frame`` of a message defined here; None for any other frame.

    Raises ``mavlink.MAVError`` as pymavlink's ``decode`` does for the frames it knows: "invalid
    MAVLink CRC ..." for a bad CRC, "Invalid signature" on a signing ``mav`` for a frame that is
    unsigned or signed with another key.
    """
    if len(frame) < mavlink.HEADER_LEN_V2 + 2 or frame[0] != mavlink.PROTOCOL_MARKER_V2:
        return None
    _, length, incompat, _, _, src_system, src_component, id_low, id_high = _V2_HEADER.unpack_from(frame)
    spec = SPECS.get(id_low | (id_high << 16))
    if spec is None:
        return None
    signed = bool(incompat & mavlink.MAVLINK_IFLAG_SIGNED)
    end = mavlink.HEADER_LEN_V2 + length
    if len(frame) != end + 2 + (mavlink.MAVLINK_SIGNATURE_BLOCK_LEN if signed else 0):
        raise mavlink.MAVError(f"invalid MAVLink message length in {spec.name}")
    crc = mavlink.x25crc(bytes(frame[1:end]) + bytes((spec.crc_extra,))).crc
    if crc != struct.unpack_from("<H", frame, end)[0]:
        raise mavlink.MAVError(f"invalid MAVLink CRC in msgID {spec.msg_id}")
    if mav.signing.secret_key is not None and not (
        signed and mav.check_signature(bytearray(frame), src_system, src_component)
    ):
        raise mavlink.MAVError("Invalid signature")
    return Received(spec, src_system, src_component, spec.values(bytes(frame[mavlink.HEADER_LEN_V2 : end])))
