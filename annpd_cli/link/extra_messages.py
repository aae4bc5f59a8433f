"""The messages a PX4 sends that pymavlink 2.4.50's dialect does not know: ESC telemetry and events.

PX4 streams ESC_INFO (290) and ESC_STATUS (291) where its ESCs report (``streams/ESC_INFO.hpp``,
``ESC_STATUS.hpp``: 10 Hz on an onboard link, 1 Hz on a ground station's) and sends its health
and failsafe reports as EVENT (410, ``mavlink_events.cpp``). pymavlink hands such a frame over as
``MAVLink_unknown``, unchecked. :func:`decode_extra` checks one as pymavlink checks the messages it
knows (its length, its CRC with the message's CRC extra, on a signing link its signature) and
unpacks it into a plain pymavlink message whose attributes are common.xml's field names.

The layouts are common.xml's fields in MAVLink's wire order (by type size, largest first, in
declaration order within a size), the CRC extras those of MAVLink's generated headers
(``MAVLINK_MSG_ID_ESC_INFO_CRC`` 251, ``_ESC_STATUS_CRC`` 10, ``_EVENT_CRC`` 160).
"""

from __future__ import annotations

import struct
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink

ESC_INFO_ID = 290
ESC_STATUS_ID = 291
EVENT_ID = 410
ESC_PER_MESSAGE = 4  # ESC_INFO and ESC_STATUS carry four ESCs from ``index`` on


class _Layout(NamedTuple):
    """One message: its name, CRC extra, payload struct and (field name, length) in wire order
    (length 0: a scalar; an array's items are consecutive in the struct; a ``bytes`` field is one item)."""

    name: str
    crc_extra: int
    payload: struct.Struct
    fields: tuple[tuple[str, int], ...]


_LAYOUTS: dict[int, _Layout] = {
    ESC_INFO_ID: _Layout(
        "ESC_INFO",
        251,
        struct.Struct("<Q4IH4H4hBBBB"),
        (
            ("time_usec", 0),
            ("error_count", 4),
            ("counter", 0),
            ("failure_flags", 4),
            ("temperature", 4),
            ("index", 0),
            ("count", 0),
            ("connection_type", 0),
            ("info", 0),
        ),
    ),
    ESC_STATUS_ID: _Layout(
        "ESC_STATUS",
        10,
        struct.Struct("<Q4i4f4fB"),
        (("time_usec", 0), ("rpm", 4), ("voltage", 4), ("current", 4), ("index", 0)),
    ),
    EVENT_ID: _Layout(
        "EVENT",
        160,
        struct.Struct("<IIHBBB40s"),
        (
            ("id", 0),
            ("event_time_boot_ms", 0),
            ("sequence", 0),
            ("destination_component", 0),
            ("destination_system", 0),
            ("log_levels", 0),
            ("arguments", 0),
        ),
    ),
}

_HEADER = struct.Struct("<BBBBBBBHB")  # magic, len, incompat, compat, seq, sysid, compid, msgid (24 bits)


class ExtraRejected(ValueError):
    """A frame of one of these messages that fails its checks; ``signature`` says it was its signature."""

    def __init__(self, reason: str, signature: bool = False) -> None:
        super().__init__(reason)
        self.signature = signature


def decode_extra(
    mav: mavlink.MAVLink, frame: bytes | bytearray, allow_unsigned: bool
) -> mavlink.MAVLink_message | None:
    """The message in MAVLink 2 ``frame`` if it is one of this module's, checked; None for any other.

    On a ``mav`` with a signing key the frame must carry a good signature, or be unsigned with
    ``allow_unsigned``. Raises :class:`ExtraRejected` for a frame that fails a check.
    """
    if len(frame) < mavlink.HEADER_LEN_V2 + 2 or frame[0] != mavlink.PROTOCOL_MARKER_V2:
        return None
    _, length, incompat, _, _, sysid, compid, id_low, id_high = _HEADER.unpack_from(frame)
    msg_id = id_low | id_high << 16
    layout = _LAYOUTS.get(msg_id)
    if layout is None:
        return None
    signed = bool(incompat & mavlink.MAVLINK_IFLAG_SIGNED)
    end = mavlink.HEADER_LEN_V2 + length
    if len(frame) != end + 2 + (mavlink.MAVLINK_SIGNATURE_BLOCK_LEN if signed else 0):
        raise ExtraRejected(f"{layout.name}: a frame of the wrong length")
    crc = mavlink.x25crc(bytes(frame[1:end]) + bytes((layout.crc_extra,)))
    if crc.crc != struct.unpack_from("<H", frame, end)[0]:
        raise ExtraRejected(f"{layout.name}: bad CRC")
    if mav.signing.secret_key is not None:
        if signed and not mav.check_signature(bytearray(frame), sysid, compid):
            raise ExtraRejected(f"{layout.name}: bad signature", signature=True)
        if not signed and not allow_unsigned:
            raise ExtraRejected(f"{layout.name}: not signed", signature=True)
    # MAVLink 2 trims a payload's trailing zeros: put them back before unpacking.
    payload = bytes(frame[mavlink.HEADER_LEN_V2 : end]).ljust(layout.payload.size, b"\0")[: layout.payload.size]
    values = layout.payload.unpack(payload)
    msg = mavlink.MAVLink_message(msg_id, layout.name)
    msg._header = mavlink.MAVLink_header(msg_id, incompat, 0, length, frame[4], sysid, compid)
    msg._msgbuf = bytearray(frame)
    msg._signed = signed
    msg._fieldnames = [name for name, _ in layout.fields]
    at = 0
    for name, count in layout.fields:
        if count:
            setattr(msg, name, list(values[at : at + count]))
            at += count
        else:
            setattr(msg, name, values[at])
            at += 1
    return msg
