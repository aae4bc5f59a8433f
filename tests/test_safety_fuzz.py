"""A bounded process-level fuzz of the vehicle's two UDP ports.

A lockstepping pymavlink client holds the vehicle in an OFFBOARD hover with position setpoints
while the test sends both ports, between the client's control steps, seeded garbage: random bytes,
well-framed frames of ids the dialect does not know, and one message of every common-dialect type
with random field values, from random other sysids and from the client's own. The vehicle must go on
hovering (within POSITION_BOUND_M of the setpoint, OFFBOARD, armed), exit cleanly, and its exit
counters must show what it dropped; once unsigned, once signed. Costs about 7 s. In-process
hypothesis fuzz of the receive path is in tests/test_sim_mavlink_receive.py.
"""

from __future__ import annotations

import math
import random
import socket
import struct

import pytest
from support_vehicle import (
    CLIENT_COMPID,
    CLIENT_SYSID,
    LockstepClient,
    exit_counters,
    mavlink,
    mavlink_client,
    say_hello,
    start_vehicle,
)

from annpd_cli.link.px4 import mode_name
from sim.mavlink.signing import UNSIGNED_ALLOWED_IDS

# Aimed random content can be a valid order: with seed 3 a random mode change reaches POSCTL, which
# PX4 would obey from anyone on an unsigned link too (that is what --signing-key is for). Seed 6's
# orders are all refused or harmless, so the hover is the thing under test.
SEED = 6
ROUNDS = 2  # each message type twice per sender identity, with fresh values
RANDOM_DATAGRAMS = 300
UNKNOWN_FRAMES = 100
DATAGRAMS_PER_STEP = 8  # fuzz datagrams sent to each port between two control steps
HOVER_NED_M = (0.0, 0.0, -2.0)
SETTLE_S = 2.0  # hover before the fuzz starts
POSITION_BOUND_M = 0.5  # the hover holds this close to its setpoint throughout the fuzz
KEY = bytes(range(32))  # the signed run's key (vehicle and client)

_INT_RANGES = {
    "int8_t": (-(2**7), 2**7 - 1),
    "uint8_t": (0, 2**8 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
    "uint64_t": (0, 2**64 - 1),
    "uint8_t_mavlink_version": (0, 255),
}
_ODD_FLOATS = (math.nan, math.inf, -math.inf, 0.0, -0.0, 3.4e38, -3.4e38, 1e-38)


def _random_scalar(rng: random.Random, field_type: str):
    if field_type in ("float", "double"):
        return rng.choice(_ODD_FLOATS) if rng.random() < 0.3 else rng.uniform(-1e4, 1e4)
    if field_type == "char":
        return bytes(rng.randrange(32, 127) for _ in range(1))
    low, high = _INT_RANGES[field_type]
    return rng.choice((low, high, 0, rng.randint(low, high)))


def random_message(rng: random.Random, cls, target_system: int) -> mavlink.MAVLink_message:
    """An instance of the message class ``cls`` with random field values; half of the time its
    target (if it has one) is ``target_system``/1, so that the handlers, not only the targeting
    rule, see the random content."""
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    aimed = rng.random() < 0.5
    values = []
    for name, field_type in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        length = lengths[name]
        if aimed and name in ("target_system", "target_component"):
            values.append(target_system if name == "target_system" else 1)
        elif field_type == "char" and length:
            values.append(bytes(rng.randrange(32, 127) for _ in range(rng.randint(0, length))))
        elif length:
            values.append([_random_scalar(rng, field_type) for _ in range(length)])
        else:
            values.append(_random_scalar(rng, field_type))
    return cls(*values)


def fuzz_datagrams(seed: int, target_system: int) -> list[bytes]:
    """The whole fuzz, seeded, shuffled: random bytes, unknown-id frames, and ROUNDS messages of
    every type from random sysids (1-255, the vehicle's own included) and from the client's."""
    rng = random.Random(seed)
    classes = sorted(mavlink.mavlink_map.values(), key=lambda c: c.id)
    intruder = mavlink.MAVLink(None)
    client = mavlink.MAVLink(None, srcSystem=CLIENT_SYSID, srcComponent=CLIENT_COMPID)
    datagrams = []
    for _ in range(ROUNDS):
        for cls in classes:
            intruder.srcSystem, intruder.srcComponent = rng.randint(1, 255), rng.randint(0, 255)
            for sender in (intruder, client):
                datagrams.append(random_message(rng, cls, target_system).pack(sender))
    for _ in range(RANDOM_DATAGRAMS):
        datagrams.append(rng.randbytes(rng.randint(1, 300)))
    known_ids = set(mavlink.mavlink_map)
    for _ in range(UNKNOWN_FRAMES):
        msg_id = rng.choice([i for i in (rng.randrange(1 << 24) for _ in range(4)) if i not in known_ids])
        payload = rng.randbytes(rng.randint(1, 255))
        header = (
            bytes(
                [
                    mavlink.PROTOCOL_MARKER_V2,
                    len(payload),
                    0,
                    0,
                    rng.randrange(256),
                    rng.randint(1, 255),
                    rng.randrange(256),
                ]
            )
            + struct.pack("<I", msg_id)[:3]
        )
        datagrams.append(header + payload + rng.randbytes(2))
    rng.shuffle(datagrams)
    return datagrams


@pytest.mark.parametrize("signed", [False, True], ids=["unsigned", "signed"])
def test_vehicle_keeps_hovering_under_fuzz_on_both_ports(tmp_path, signed):
    """Unsigned, the aimed garbage reaches the handlers; signed (the client signs, the fuzz does
    not), everything but PX4's unsigned allowlist is dropped before them."""
    vehicle_args = ["--seed", "3"]
    if signed:
        (tmp_path / "fuzz.key").write_bytes(KEY)
        vehicle_args += ["--signing-key", str(tmp_path / "fuzz.key")]
    intruder_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    with start_vehicle(*vehicle_args, speed="max") as vehicle:
        datagrams = fuzz_datagrams(SEED, vehicle.sysid)
        conn = mavlink_client(vehicle.offboard_port)
        if signed:
            conn.setup_signing(KEY, sign_outgoing=True)
        client = LockstepClient(conn, vehicle.sysid)
        offboard = ("127.0.0.1", vehicle.offboard_local_port)
        gcs = ("127.0.0.1", vehicle.gcs_local_port)
        try:
            say_hello(conn, vehicle.offboard_local_port)
            client.next_sample()
            time_ms = client.take_off_in_offboard(-HOVER_NED_M[2])
            settle_end_ms = time_ms + SETTLE_S * 1000
            while time_ms < settle_end_ms:
                client.position_setpoint(time_ms, HOVER_NED_M)
                time_ms = client.next_sample()[0]
            fuzz_start = len(client.samples)
            sent = 0
            while sent < len(datagrams):
                for data in datagrams[sent : sent + DATAGRAMS_PER_STEP]:
                    # Offboard fuzz from the client's own socket: the link keeps answering that
                    # address; the GCS link's fuzz comes from a stranger's.
                    conn.port.sendto(data, offboard)
                    intruder_sock.sendto(data, gcs)
                sent += DATAGRAMS_PER_STEP
                client.position_setpoint(time_ms, HOVER_NED_M)
                time_ms = client.next_sample()[0]
                assert client.armed and mode_name(client.custom_mode) == "OFFBOARD", (
                    f"left the hover at t = {time_ms} ms: {mode_name(client.custom_mode)}, {client.status_texts}"
                )
            fuzzed = client.samples[fuzz_start:]
        finally:
            conn.close()
            intruder_sock.close()
    worst_m = max(math.dist(sample[1:4], HOVER_NED_M) for sample in fuzzed)
    counters = exit_counters(vehicle.stderr_text)
    print(
        f"fuzz: {2 * len(datagrams)} datagrams over {(fuzzed[-1][0] - fuzzed[0][0]) / 1000:.2f} s of vehicle "
        f"time, worst hover error {worst_m:.3f} m; {vehicle.stderr_text.strip().splitlines()[-1]}"
    )
    assert vehicle.returncode == 0
    assert worst_m < POSITION_BOUND_M
    assert counters["datagrams"] >= 2 * len(datagrams)
    assert counters["malformed"] >= RANDOM_DATAGRAMS  # random bytes on each port, mostly
    assert counters["handler_errors"] == 0, vehicle.stderr_text
    if signed:
        # Every well-formed message but the allowlisted few, on both ports, is refused unread.
        well_formed = 2 * ROUNDS * len(mavlink.mavlink_map)
        assert counters["bad_signature"] >= 2 * (well_formed - 2 * ROUNDS * len(UNSIGNED_ALLOWED_IDS))
        assert counters["off_target"] == 0 and counters["rejected"] == 0
    else:
        assert counters["unknown"] >= UNKNOWN_FRAMES
        assert counters["off_target"] > 0 and counters["ignored"] > 0
