"""``annpd fly --connect`` asks before arming a real vehicle; with nobody to answer it says so.

The "real" vehicle is this test's own ``python -m sim`` on free ports. Without a terminal on
standard input (a script, a service) the question once answered itself "annpd: interrupted", exit
130, as if Ctrl-C had been pressed; now it is a "no" (exit 1, nothing armed) saying why.
A terminal (a pseudo-terminal here) answering "n" is the "no" it is compared with.
"""

from __future__ import annotations

import os
import pty
import subprocess

from support_cli import ANNPD, REPO
from support_vehicle import mavlink, mavlink_client, say_hello, start_vehicle, wait_message

EXIT_NOT_CONFIRMED = 1  # what a "no" gives


def _armed(vehicle) -> bool:
    conn = mavlink_client(vehicle.gcs_port)
    try:
        say_hello(conn, vehicle.gcs_local_port)
        heartbeat = wait_message(
            conn, "HEARTBEAT", timeout_s=5.0, condition=lambda m: m.get_srcSystem() == vehicle.sysid
        )
        assert heartbeat is not None, "no heartbeat from the vehicle"
        return bool(heartbeat.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    finally:
        conn.close()


def _fly(vehicle, log_dir, **stdio) -> subprocess.CompletedProcess:
    url = f"udpin://127.0.0.1:{vehicle.offboard_port}"
    command = [*ANNPD, "fly", "missions/hover.toml", "--connect", url, "--log-dir", str(log_dir)]
    return subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=120, **stdio)


def test_no_standard_input_is_a_no_that_says_why(tmp_path):
    with start_vehicle("--seed", "1", speed="1") as vehicle:
        done = _fly(vehicle, tmp_path / "logs", stdin=subprocess.DEVNULL)
        assert done.returncode == EXIT_NOT_CONFIRMED, done.stderr
        last = done.stderr.strip().splitlines()[-1]
        assert last == (
            "annpd: no answer on standard input (it is not a terminal): nothing was armed; "
            "use --yes to skip the question"
        )
        assert "interrupted" not in done.stderr and "Traceback" not in done.stderr
        assert not _armed(vehicle)

        # The same question answered "n" on a terminal exits the same way.
        controller, terminal = pty.openpty()
        try:
            os.write(controller, b"n\n")
            answered = _fly(vehicle, tmp_path / "logs-n", stdin=terminal)
        finally:
            os.close(controller)
            os.close(terminal)
        assert answered.returncode == EXIT_NOT_CONFIRMED, answered.stderr
        question, _, answer = answered.stderr.strip().splitlines()[-1].partition("? [y/N]:")
        assert (
            question.startswith("Arm and fly 'hover'") and answer.strip() == "annpd: not confirmed: nothing was armed"
        )
        assert not _armed(vehicle)
