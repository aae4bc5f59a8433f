"""The MAVLink messages pymavlink's dialect lacks (sim/mavlink/extra_messages.py) and the events
protocol's numbering and buffer (sim/mavlink/events.py)."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot.events import Event
from sim.mavlink import extra_messages
from sim.mavlink.event_buffer import INITIAL_SEQUENCE, EventBuffer, current_sequence_values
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


def event(n: int) -> Event:
    return Event(0x010A2B6F, 0x22, bytes([n]), n)


def test_events_are_numbered_from_px4s_initial_sequence_and_wrap():
    buffer = EventBuffer()
    assert buffer.latest_sequence == INITIAL_SEQUENCE == 65525 and len(buffer) == 0
    assert current_sequence_values(buffer) == {"sequence": 65525, "flags": 1}  # nothing sent yet: RESET
    numbers = [buffer.insert(event(n)).sequence for n in range(15)]
    assert numbers[:3] == [65526, 65527, 65528] and numbers[9] == 65535 and numbers[10] == 0
    assert buffer.get(65530).event == event(4)
    assert current_sequence_values(buffer) == {"sequence": 4, "flags": 0}


def test_the_buffer_keeps_the_last_20_and_names_the_oldest_after_a_gone_one():
    buffer = EventBuffer()
    for n in range(30):
        buffer.insert(event(n))  # 65526 .. 19
    assert len(buffer) == 20 and buffer.get(65535) is None and buffer.get(0) is not None
    # As PX4's get_oldest_sequence_after: the held number that comes first after the one asked for.
    assert buffer.oldest_after(65535) == 0
    assert buffer.oldest_after(5) == 6
    assert buffer.oldest_after(19) == 0  # nothing after the latest: wraps to the oldest held
    assert EventBuffer().oldest_after(3) == INITIAL_SEQUENCE  # nothing held: the latest number
