"""The MAVLink messages pymavlink's dialect lacks (sim/mavlink/extra_messages.py)."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink import extra_messages
from sim.mavlink.extra_messages import SPECS, Field, MessageSpec, decode_frame, pack_frame
from sim.mavlink.framing import pack_unsigned

KEY = bytes(range(32))


def test_crc_extras_are_those_of_common_xml():
    # mavgen's values for common.xml (the frames PX4 SITL sent checked with these CRC extras).
    assert {spec.name: spec.crc_extra for spec in SPECS.values()} == {
        "ESC_INFO": 251,
        "ESC_STATUS": 10,
        "EVENT": 160,
        "CURRENT_EVENT_SEQUENCE": 106,
        "REQUEST_EVENT": 33,
        "RESPONSE_EVENT_ERROR": 77,
    }
    # The derivation gives pymavlink's own values for messages it knows.
    attitude = MessageSpec(
        "ATTITUDE",
        30,
        [Field("uint32_t", "time_boot_ms")]
        + [Field("float", n) for n in ("roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed")],
    )
    assert attitude.crc_extra == mavlink.MAVLink_attitude_message.crc_extra
    assert attitude.layout.format == mavlink.MAVLink_attitude_message.unpacker.format


def test_a_frame_packs_as_pymavlink_would_pack_it():
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    attitude = MessageSpec(
        "ATTITUDE",
        30,
        [Field("uint32_t", "time_boot_ms")]
        + [Field("float", n) for n in ("roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed")],
    )
    values = {
        "time_boot_ms": 1234,
        "roll": 0.5,
        "pitch": -0.25,
        "yaw": 0.0,
        "rollspeed": 1.0,
        "pitchspeed": 0.0,
        "yawspeed": 0.0,
    }
    expected = pack_unsigned(mav.attitude_encode(*values.values()), mav)
    assert pack_frame(mav, attitude, values) == expected


def esc_status_values(index: int = 4) -> dict[str, object]:
    return {
        "index": index,
        "time_usec": 10**7,
        "rpm": [6500, 6501, 0, 0],
        "voltage": [16.0, 16.0, 0.0, 0.0],
        "current": [3.5, 3.25, 0.0, 0.0],
    }


def test_round_trip_and_the_checks_pymavlink_makes_for_the_messages_it_knows():
    mav = mavlink.MAVLink(None, srcSystem=7, srcComponent=1)
    frame = pack_frame(mav, extra_messages.ESC_STATUS, esc_status_values())
    assert isinstance(mav.decode(bytearray(frame)), mavlink.MAVLink_unknown)  # what a pymavlink client sees
    received = decode_frame(mav, frame)
    assert received is not None and received.spec is extra_messages.ESC_STATUS
    assert (received.src_system, received.src_component) == (7, 1)
    assert received.values == esc_status_values()
    bad = bytearray(frame)
    bad[12] ^= 0xFF
    with pytest.raises(mavlink.MAVError, match="CRC"):
        decode_frame(mav, bad)
    assert decode_frame(mav, pack_unsigned(mav.heartbeat_encode(6, 8, 0, 0, 0), mav)) is None  # not ours


def test_signed_frames_are_signed_and_checked():
    sender = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
    sender.signing.secret_key = KEY
    sender.signing.sign_outgoing = True
    sender.signing.link_id = 0
    sender.signing.timestamp = 1
    frame = pack_frame(
        sender,
        extra_messages.REQUEST_EVENT,
        {"target_system": 1, "target_component": 1, "first_sequence": 3, "last_sequence": 4},
    )
    assert frame[2] & mavlink.MAVLINK_IFLAG_SIGNED
    receiver = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    receiver.signing.secret_key = KEY
    received = decode_frame(receiver, frame)
    assert received is not None and received.values["last_sequence"] == 4
    unsigned = pack_frame(
        mavlink.MAVLink(None, srcSystem=245, srcComponent=190), extra_messages.REQUEST_EVENT, received.values
    )
    with pytest.raises(mavlink.MAVError, match="Invalid signature"):
        decode_frame(receiver, unsigned)
