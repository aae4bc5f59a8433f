"""``--signing-key``: the vehicle signs what it sends and drops what is not signed with its key."""

from __future__ import annotations

import hashlib
import subprocess
import sys

import pytest
from support_vehicle import mavlink_client, messages_within, start_vehicle, wait_message

from sim.mavlink.signing import SigningKeyError, load_key

PASSPHRASE = b"correct horse battery staple"


def test_key_file_forms(tmp_path):
    raw = tmp_path / "raw.key"
    raw.write_bytes(bytes(range(32)))
    assert load_key(raw) == bytes(range(32))
    hexed = tmp_path / "hex.key"
    hexed.write_text(bytes(range(32)).hex().upper() + "\n")
    assert load_key(hexed) == bytes(range(32))
    phrase = tmp_path / "phrase.key"
    phrase.write_bytes(PASSPHRASE + b"\n")
    assert load_key(phrase) == hashlib.sha256(PASSPHRASE).digest()  # as MAVProxy's signing setup
    (tmp_path / "empty.key").write_bytes(b"  \n")
    with pytest.raises(SigningKeyError):
        load_key(tmp_path / "empty.key")
    with pytest.raises(SigningKeyError):
        load_key(tmp_path / "missing.key")


def test_unreadable_key_is_one_error_line(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "sim", "--signing-key", str(tmp_path / "missing.key")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2 and out.stdout == ""
    assert len(out.stderr.strip().splitlines()) == 1 and "missing.key" in out.stderr


def test_signed_link(tmp_path):
    key_file = tmp_path / "link.key"
    key_file.write_bytes(PASSPHRASE)
    key = hashlib.sha256(PASSPHRASE).digest()
    with start_vehicle("--signing-key", str(key_file), speed="1") as vehicle:
        conn = mavlink_client(vehicle.offboard_port)
        try:
            conn.setup_signing(key, sign_outgoing=False)
            heartbeat = wait_message(conn, "HEARTBEAT", 3.0)
            assert heartbeat is not None and heartbeat._signed  # everything sent is signed
            conn.mav.ping_send(1, 1, 0, 0)  # unsigned: dropped
            assert messages_within(conn, "PING", 500) == []
            conn.mav.signing.sign_outgoing = True
            conn.mav.ping_send(2, 2, 0, 0)  # signed with the key: answered
            pong = wait_message(conn, "PING", 2.0)
            assert pong is not None and pong.seq == 2 and pong._signed
        finally:
            conn.close()
    counters = dict(kv.split("=") for kv in vehicle.stderr_text.strip().splitlines()[-1].split("; ")[-1].split())
    assert int(counters["bad_signature"]) >= 1
