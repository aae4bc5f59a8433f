"""What ``Link`` puts on the wire: MAVLink 2 frames, with no ``MAVLINK20`` environment variable."""

from __future__ import annotations

import os
import socket
import subprocess
import sys

from support_cli import REPO

# A ground station's first heartbeat and a setpoint, sent to the port given on the command line by
# a process that has never seen MAVLINK20 (pymavlink reads it at import time).
_SENDER = """
import sys
from annpd_cli.link import Link
link = Link(f"udpout://127.0.0.1:{sys.argv[1]}")
link.pump()
link.target_system = 1
link.setpoints.send_attitude(0, (1.0, 0.0, 0.0, 0.0), 0.5)
link.close()
"""


def test_link_sends_mavlink2_frames_without_the_environment_variable():
    receiver = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    receiver.bind(("127.0.0.1", 0))
    receiver.settimeout(10.0)
    try:
        env = {key: value for key, value in os.environ.items() if key != "MAVLINK20"}
        done = subprocess.run(
            [sys.executable, "-c", _SENDER, str(receiver.getsockname()[1])],
            cwd=REPO,
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert done.returncode == 0, done.stderr
        frames = [receiver.recv(2048) for _ in range(2)]
    finally:
        receiver.close()
    # MAVLink 2: magic 0xFD, then length, incompat and compat flags, sequence, sysid, compid, and
    # the 24-bit message id (HEARTBEAT = 0, SET_ATTITUDE_TARGET = 82).
    assert [frame[0] for frame in frames] == [0xFD, 0xFD]
    assert [int.from_bytes(frame[7:10], "little") for frame in frames] == [0, 82]
    assert [(frame[5], frame[6]) for frame in frames] == [(255, 190), (255, 190)]
