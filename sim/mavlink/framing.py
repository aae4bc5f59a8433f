"""MAVLink 2 framing without pymavlink's per-message objects: packing unsigned frames, splitting datagrams.

Sending: pymavlink's ``MAVLink_message.pack`` builds a header object, two CRC objects and several
intermediate buffers for every frame; the vehicle packs a few thousand frames per vehicle second.
:func:`pack_unsigned` produces the same bytes (the same MAVLink 2 frame as ``msg.pack(mav)`` of an
unsigned ``mav``: payload with its trailing zero bytes dropped, header, CRC-16/MCRF4XX over header
and payload plus the message's CRC extra) in one struct call, one join and one CRC call. Messages
with char array fields keep pymavlink's packer (it packs them from a private raw field), as do
signed links.

Receiving: a datagram carries whole frames, so :func:`split_frames` cuts it at the lengths the
headers give (MAVLink 1 or 2, with or without a signature) and each frame goes to pymavlink's
public ``MAVLink.decode``, which checks the CRC and, on a signing link, the signature. Bytes
pymavlink's stream parser (``parse_char``) would report as bad data are counted the same way
here: a run of bytes before a start marker, a truncated last frame, unknown incompatibility flags.
"""

from __future__ import annotations

import operator
import re
import struct
from collections.abc import Callable, Sequence
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

_HEADER = struct.Struct("<BBBBBBBHB")  # magic, len, incompat, compat, seq, sysid, compid, msgid lo16, hi8
_CRC = struct.Struct("<H")
_crc16 = mavlink.x25crc  # CRC-16/MCRF4XX (fastcrc when pymavlink has it)
WireFields = Callable[[mavlink.MAVLink_message], Sequence[object]]
#: Per message class: its payload values in wire order (arrays flattened), or None where
#: pymavlink's own packer is kept.
_wire_getters: dict[type, WireFields | None] = {}


def _flattening_getter(names: Sequence[str], array_lengths: Sequence[int]) -> WireFields:
    """Wire-order values of a message with numeric array fields: each array's first
    ``array_length`` elements in place of the array, as pymavlink's generated ``pack`` indexes them."""
    get = operator.attrgetter(*names)
    shape = tuple(array_lengths)

    def values(msg: mavlink.MAVLink_message) -> list[object]:
        out: list[object] = []
        for value, length in zip(get(msg), shape, strict=True):
            if length:
                out.extend(value[:length])
            else:
                out.append(value)
        return out

    return values


def _wire_getter(cls: Any) -> WireFields | None:
    if cls in _wire_getters:
        return _wire_getters[cls]
    names = cls.ordered_fieldnames
    getter: WireFields | None
    if "s" in cls.unpacker.format or len(names) < 2:
        # Char arrays are packed from a private raw field; attrgetter of one name returns no tuple.
        getter = None
    elif any(cls.array_lengths):
        getter = _flattening_getter(names, cls.array_lengths)
    else:
        getter = operator.attrgetter(*names)
    _wire_getters[cls] = getter
    return getter


def pack_unsigned(msg: mavlink.MAVLink_message, mav: mavlink.MAVLink) -> bytes:
    """The MAVLink 2 frame of ``msg`` with ``mav``'s sequence number and ids, byte for byte what
    ``msg.pack(mav)`` returns when ``mav`` does not sign (the caller advances ``mav.seq``)."""
    cls = type(msg)
    getter = _wire_getter(cls)
    if getter is None:
        packed: bytes = msg.pack(mav)
        return packed
    payload: bytes = cls.unpacker.pack(*getter(msg))
    return frame_v2(mav, cls.id, cls.crc_extra, payload)


def frame_v2(mav: mavlink.MAVLink, msg_id: int, crc_extra: int, payload: bytes) -> bytes:
    """The unsigned MAVLink 2 frame of message ``msg_id`` carrying ``payload`` (its trailing zero
    bytes dropped, at least one kept, as pymavlink's ``_pack``), with ``mav``'s sequence number
    and ids and the message's ``crc_extra``."""
    stripped = payload.rstrip(b"\0") or payload[:1]
    header = _HEADER.pack(
        mavlink.PROTOCOL_MARKER_V2,
        len(stripped),
        0,
        0,
        mav.seq,
        mav.srcSystem,
        mav.srcComponent,
        msg_id & 0xFFFF,
        msg_id >> 16,
    )
    body = header[1:] + stripped
    crc = _crc16(body + bytes((crc_extra,))).crc
    return header[:1] + body + _CRC.pack(crc)


_V1 = mavlink.PROTOCOL_MARKER_V1
_V2 = mavlink.PROTOCOL_MARKER_V2
_SIGNED = mavlink.MAVLINK_IFLAG_SIGNED
_V1_OVERHEAD = mavlink.HEADER_LEN_V1 + 2  # header and CRC around the payload
_V2_OVERHEAD = mavlink.HEADER_LEN_V2 + 2
_SIGNATURE_BYTES = mavlink.MAVLINK_SIGNATURE_BLOCK_LEN
_START_MARKER = re.compile(rb"[\xfd\xfe]")  # PROTOCOL_MARKER_V2, PROTOCOL_MARKER_V1


def split_frames(datagram: bytes) -> tuple[list[bytearray], int]:
    """The frames of ``datagram``, each ready for ``MAVLink.decode``, and how many pieces of it
    are no frame (each would be one BAD_DATA of pymavlink's stream parser).

    A piece is: a run of bytes that starts with no start marker (up to the next marker), a last
    frame cut short (the datagram ends inside it; nothing follows a datagram, so it is dropped),
    a MAVLink 2 frame with incompatibility flags other than "signed".
    """
    buf = bytearray(datagram)  # decode appends to its frame: slices of a bytearray are copies
    end = len(buf)
    frames: list[bytearray] = []
    bad_pieces = 0
    pos = 0
    while pos < end:
        magic = buf[pos]
        if magic != _V2 and magic != _V1:
            marker = _START_MARKER.search(buf, pos + 1)
            pos = end if marker is None else marker.start()
            bad_pieces += 1
            continue
        if end - pos < 3:  # not even the length and flags bytes
            bad_pieces += 1
            break
        flags = buf[pos + 2]
        if magic == _V2:
            size = buf[pos + 1] + _V2_OVERHEAD + (_SIGNATURE_BYTES if flags & _SIGNED else 0)
        else:
            size = buf[pos + 1] + _V1_OVERHEAD
        if pos + size > end:
            bad_pieces += 1
            break
        if magic == _V2 and flags & ~_SIGNED:
            bad_pieces += 1
        else:
            frames.append(buf[pos : pos + size])
        pos += size
    return frames, bad_pieces
