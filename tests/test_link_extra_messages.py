"""ESC telemetry and events, which pymavlink's dialect lacks, read by the link as PX4 sends them.

The frames are packed by pymavlink's own packer (``MAVLink_message._pack``, with the message's
CRC extra) from common.xml's field layouts, over real UDP into a real :class:`Link`: the link
checks each frame's CRC (and on a signing link its signature) and its telemetry keeps each ESC's
report by ESC number and every EVENT.
"""

from __future__ import annotations

import socket
import struct

import pytest
from pymavlink.dialects.v20 import common as mavlink

from annpd_cli.link import Link
from annpd_cli.link.extra_messages import ExtraRejected, decode_extra
from annpd_cli.link.transport import UdpInTransport

VEHICLE_SYSID = 7
KEY = bytes(range(32))
HEALTH_ARGUMENTS = struct.pack("<IB", 0xFFFFFFFF, 8)  # a health event's: every mode, motors/ESCs


def _sender(key: bytes | None = None) -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None, srcSystem=VEHICLE_SYSID, srcComponent=1)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
    return mav


def _frame(mav: mavlink.MAVLink, msg_id: int, name: str, crc_extra: int, payload: bytes) -> bytes:
    frame: bytes = mavlink.MAVLink_message(msg_id, name)._pack(mav, crc_extra, payload)
    mav.seq = (mav.seq + 1) % 256
    return frame


def esc_status(mav: mavlink.MAVLink, index: int, time_us: int, rpm: list[int], current: list[float]) -> bytes:
    payload = struct.pack("<Q4i4f4fB", time_us, *rpm, *([16.0] * 4), *current, index)
    return _frame(mav, 291, "ESC_STATUS", 10, payload)


def esc_info(mav: mavlink.MAVLink, index: int, time_us: int, online: int, count: int = 6) -> bytes:
    payload = struct.pack("<Q4IH4H4hBBBB", time_us, *([0] * 4), 1, *([0] * 4), *([2500] * 4), index, count, 5, online)
    return _frame(mav, 290, "ESC_INFO", 251, payload)


def event(mav: mavlink.MAVLink, event_id: int, time_ms: int, arguments: bytes) -> bytes:
    payload = struct.pack("<IIHBBB40s", event_id, time_ms, 65526, 0, 0, 0x22, arguments)
    return _frame(mav, 410, "EVENT", 160, payload)


def heartbeat(mav: mavlink.MAVLink) -> bytes:
    msg = mav.heartbeat_encode(mavlink.MAV_TYPE_HEXAROTOR, mavlink.MAV_AUTOPILOT_PX4, 0, 0, 3)
    return bytes(msg.pack(mav))


def test_a_frame_is_checked_and_unpacked_with_its_fields_names():
    mav = _sender()
    frame = esc_status(mav, 4, 123_456, [6000, 6100, 0, 0], [3.5, 3.6, 0.0, 0.0])
    msg = decode_extra(mavlink.MAVLink(None), frame, allow_unsigned=True)
    assert msg is not None and msg.get_type() == "ESC_STATUS" and msg.get_srcSystem() == VEHICLE_SYSID
    assert (msg.index, msg.time_usec, msg.rpm, msg.current[:2]) == (
        4,
        123_456,
        [6000, 6100, 0, 0],
        [3.5, pytest.approx(3.6)],
    )
    arguments = struct.pack("<IBB", 0xFFFFFFFF, 8, 3)  # the health arguments, then motor 3
    msg = decode_extra(mavlink.MAVLink(None), event(mav, 0x01625319, 9000, arguments), allow_unsigned=True)
    assert msg is not None and (msg.id, msg.event_time_boot_ms, bytes(msg.arguments)[:6]) == (
        0x01625319,
        9000,
        arguments,
    )
    # Not one of these messages: not for this decoder.
    assert decode_extra(mavlink.MAVLink(None), heartbeat(mav), allow_unsigned=True) is None


def test_a_bad_crc_or_a_bad_signature_is_refused():
    frame = bytearray(esc_info(_sender(), 0, 1, 0b1111))
    frame[12] ^= 0xFF  # a payload byte
    with pytest.raises(ExtraRejected, match="CRC"):
        decode_extra(mavlink.MAVLink(None), frame, allow_unsigned=True)
    receiver = mavlink.MAVLink(None)
    receiver.signing.secret_key = KEY
    signed_elsewhere = esc_info(_sender(bytes(32)), 0, 1, 0b1111)
    with pytest.raises(ExtraRejected) as caught:
        decode_extra(receiver, signed_elsewhere, allow_unsigned=True)
    assert caught.value.signature
    with pytest.raises(ExtraRejected, match="not signed"):
        decode_extra(receiver, esc_info(_sender(), 0, 1, 0b1111), allow_unsigned=False)
    fresh = mavlink.MAVLink(None)  # pymavlink remembers the stream's last timestamp, good signature or not
    fresh.signing.secret_key = KEY
    assert decode_extra(fresh, esc_info(_sender(KEY), 0, 1, 0b1111), allow_unsigned=False) is not None


def test_the_link_keeps_each_escs_report_and_every_event():
    vehicle = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    vehicle.bind(("127.0.0.1", 0))
    transport = UdpInTransport("127.0.0.1", 0)
    port = transport.local_port
    link = Link(f"udpin://127.0.0.1:{port}", transport=transport)
    try:
        mav = _sender()
        frames = [
            heartbeat(mav),
            esc_status(mav, 0, 2_000_000, [6000, 6010, 6020, 6030], [3.0, 3.1, 3.2, 3.3]),
            esc_status(mav, 4, 2_000_000, [5990, 0, 0, 0], [2.9, 0.0, 0.0, 0.0]),
            esc_info(mav, 0, 2_000_000, 0b1111),
            esc_info(mav, 4, 2_000_000, 0b0001),  # ESC 6 offline
            event(mav, 0x010A2B6F, 2000, struct.pack("<IB", 0xFFFFFFFF, 8)),
        ]
        vehicle.sendto(b"".join(frames), ("127.0.0.1", port))
        link.wait_until(lambda: len(link.status.events) == 1, 5.0, "the frames")
    finally:
        link.close()
        vehicle.close()
    escs = link.status.escs
    assert [report.rpm for report in escs[:6]] == [6000, 6010, 6020, 6030, 5990, 0]
    assert [report.online for report in escs[:6]] == [True] * 5 + [False]
    assert escs[4].current_a == pytest.approx(2.9) and escs[0].time_us == 2_000_000
    assert link.status.esc_messages == 2
    assert link.status.events[0].event_id == 0x010A2B6F and link.status.events[0].time_boot_ms == 2000


def test_the_client_reads_what_the_built_in_vehicle_packs():
    """Two readings of common.xml, written apart (annpd_cli never imports sim): the vehicle's
    packer derives layouts and CRC extras from the definitions, the client's decoder has them
    written out; a frame of each message from one reads back field for field in the other."""
    from sim.mavlink import extra_messages as vehicle

    mav = _sender()
    values = {
        vehicle.ESC_STATUS: {
            "index": 4,
            "time_usec": 7_000_000,
            "rpm": [6000, -10, 0, 0],
            "voltage": [16.5, 16.5, 0.0, 0.0],
            "current": [3.25, 0.5, 0.0, 0.0],
        },
        vehicle.ESC_INFO: {
            "index": 0,
            "time_usec": 7_000_000,
            "counter": 350,
            "count": 6,
            "connection_type": 5,
            "info": 0b1011,
            "failure_flags": [0, 32, 0, 0],
            "error_count": [0, 1, 0, 0],
            "temperature": [2540, -100, 0, 0],
        },
        vehicle.EVENT: {
            "destination_component": 0,
            "destination_system": 0,
            "id": 0x010A2B6F,
            "event_time_boot_ms": 7000,
            "sequence": 65526,
            "log_levels": 0x22,
            "arguments": list(HEALTH_ARGUMENTS) + [0] * 35,
        },
    }
    for spec, fields in values.items():
        msg = decode_extra(mavlink.MAVLink(None), vehicle.pack_frame(mav, spec, fields), allow_unsigned=True)
        assert msg is not None and msg.get_type() == spec.name
        read = {name: getattr(msg, name) for name in fields}
        if spec is vehicle.EVENT:
            read["arguments"] = list(read["arguments"])
        assert read == fields, spec.name  # the floats are exact in float32
