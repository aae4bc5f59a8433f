"""Signing-key files under fuzzing (harness: tests/support_fuzz.py).

Both readers (annpd's ``link.signing.load_signing_key`` and the vehicle's ``sim.mavlink.signing.load_key``)
give the key the documented rule gives (32 bytes as they are, 64 hex digits with whitespace around,
else a passphrase hashed with SHA-256 as MAVProxy's ``signing setup``; empty or over 4096 bytes: an
error), or a SigningKeyError naming the file. A seeded sample goes through ``python -m sim
--signing-key`` (listening, or a one-line error with exit 2) and ``annpd fly --signing-key``. About 15 s.
"""

from __future__ import annotations

import hashlib
import os
import re
import selectors
import signal
import subprocess
import sys

from hypothesis import given
from hypothesis import strategies as st
from support_cli import REPO
from support_fuzz import accepted_or_own_error, damaged, fresh_folder, fuzz_settings, no_file_written, run_program
from support_ports import free_udp_ports

from annpd_cli.link.signing import SigningKeyError, load_signing_key
from sim.mavlink import signing as vehicle_signing

KEY = bytes(range(32))
MAX_BYTES = 4096  # the documented bound of both readers


def _hex_key(draw_bytes: bytes, upper: bool, before: bytes, after: bytes) -> bytes:
    text = draw_bytes.hex()
    return before + (text.upper() if upper else text).encode() + after


_WHITESPACE = st.sampled_from([b"", b"\n", b" ", b"\r\n", b"\t \n", b"\x0b"])
KEY_FILES = st.one_of(
    st.binary(min_size=32, max_size=32),
    st.builds(_hex_key, st.binary(min_size=32, max_size=32), st.booleans(), _WHITESPACE, _WHITESPACE),
    st.text(max_size=80).map(str.encode),
    st.binary(max_size=100),
    st.integers(MAX_BYTES - 2, MAX_BYTES + 2).map(lambda size: b"k" * size),
    st.sampled_from([b"", b" \n", KEY.hex().encode()[:-1], KEY.hex().encode() + b"0", b"\xff" * 31]).flatmap(damaged),
)


def expected_key(data: bytes) -> bytes | None:
    """The key the documented rule gives for a file holding ``data``, or None for an error."""
    if len(data) > MAX_BYTES:
        return None
    if len(data) == 32:
        return data
    if re.fullmatch(rb"\s*[0-9a-fA-F]{64}\s*", data):
        return bytes.fromhex(data.strip().decode())
    passphrase = data.strip()
    return hashlib.sha256(passphrase).digest() if passphrase else None


@fuzz_settings(400)
@given(KEY_FILES)
def test_both_key_readers_give_the_documented_key_or_name_the_file(data):
    with fresh_folder() as folder:
        path = folder / "signing.key"
        path.write_bytes(data)
        with no_file_written(folder):
            annpd = accepted_or_own_error(lambda: load_signing_key(path), SigningKeyError, [path])
            vehicle = accepted_or_own_error(
                lambda: vehicle_signing.load_key(path), vehicle_signing.SigningKeyError, [path]
            )
    assert annpd.value == vehicle.value == expected_key(data)


def test_paths_that_are_no_key_files_are_errors_at_once(tmp_path):
    """A directory, /dev/zero (read to the end once), a FIFO without a writer (a wait for ever once)."""
    os.mkfifo(tmp_path / "fifo")
    for path, words in (
        (tmp_path, "Is a directory"),
        ("/dev/zero", "larger than 4096 bytes"),
        (tmp_path / "fifo", "empty signing key file"),
        (tmp_path / "absent", "No such file"),
    ):
        for read, error_type in (
            (load_signing_key, SigningKeyError),
            (vehicle_signing.load_key, vehicle_signing.SigningKeyError),
        ):
            outcome = accepted_or_own_error(lambda read=read, path=path: read(path), error_type, [path])
            assert words in str(outcome.error), outcome


def _run_vehicle(key_path) -> tuple[int, str, str]:
    """``python -m sim --signing-key KEY`` on free ports: its exit status, stderr and listening line
    (stopped with SIGTERM once listening)."""
    ports = free_udp_ports(4)
    names = ("--offboard-port", "--offboard-local-port", "--gcs-port", "--gcs-local-port")
    command = [sys.executable, "-m", "sim", "--speed", "max", "--signing-key", str(key_path)]
    for name, port in zip(names, ports, strict=True):
        command += [name, str(port)]
    process = subprocess.Popen(
        command, cwd=REPO, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    with selectors.DefaultSelector() as selector:
        selector.register(process.stdout, selectors.EVENT_READ)
        line = process.stdout.readline() if selector.select(timeout=30.0) else ""
    if line:
        process.send_signal(signal.SIGTERM)
    try:
        _, stderr = process.communicate(timeout=30.0)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    return process.returncode, stderr, line


# The sample holds accepted files (most of KEY_FILES) and refused ones.
@fuzz_settings(4)
@given(st.one_of(KEY_FILES.filter(lambda data: expected_key(data) is None), KEY_FILES))
def test_key_files_through_the_vehicle_and_annpd_fly(data):
    with fresh_folder() as folder:
        path = folder / "signing.key"
        path.write_bytes(data)
        expected = expected_key(data)
        with no_file_written(folder):
            status, stderr, line = _run_vehicle(path)
            assert "Traceback" not in stderr, stderr
            if expected is None:
                assert (status, line) == (2, ""), (status, stderr)
                assert stderr.startswith(f"sim: {path}: ") and stderr.count("\n") == 1, stderr
            else:
                assert status == 0 and line.startswith("sim: listening"), (status, stderr)
            # annpd reads the key first, then the (absent) mission: the first bad file is the error.
            mission = folder / "absent.toml"
            run_program(
                [sys.executable, "-m", "annpd_cli", "fly", mission, "--signing-key", path],
                statuses=(2,),
                names=[str(path if expected is None else mission)],
                cwd=REPO,
            )
