"""Mode changes count once the HEARTBEAT shows them (annpd_cli/link/mode_change.py), over real MAVLink.

The built-in vehicle refuses what it cannot fly (a mode it does not have, OFFBOARD in the air
without setpoints); a scripted PX4 stand-in that acknowledges DO_SET_MODE but never changes mode
(what a failsafe holding the vehicle elsewhere looks like) shows the retries; a flight that leaves
its geofence lands, and the line says what the heartbeat showed.
"""

from __future__ import annotations

import re

from support_autopilot import ScriptedAutopilot
from support_cli import REPO, annpd
from support_vehicle import mavlink, start_vehicle

from annpd_cli.flight.session import _gps_healthy
from annpd_cli.link import Link, change_mode, px4
from annpd_cli.link.mode_change import ATTEMPTS, CONFIRM_S, TEXT_WAIT_S, ModeChange


def _link_to(vehicle) -> Link:
    link = Link(f"udpin://127.0.0.1:{vehicle.offboard_port}")
    link.wait_heartbeat(10.0)
    return link


def test_the_built_in_vehicle_refuses_modes_it_cannot_fly_and_the_line_says_so():
    with start_vehicle("--seed", "1", speed="1") as vehicle:
        link = _link_to(vehicle)
        try:
            # Not a mode this vehicle has: UNSUPPORTED is final at once.
            mission = change_mode(link, "AUTO.MISSION")
            assert not mission.confirmed and mission.attempts == 1
            assert mission.refusal == (
                "the vehicle refused AUTO.MISSION: UNSUPPORTED (it said: 'Mode AUTO.MISSION not supported')"
            )
            # TEMPORARILY_REJECTED may pass: tried again, then refused.
            acro = change_mode(link, "ACRO")
            assert acro.attempts == ATTEMPTS
            assert acro.refusal == f"the vehicle did not switch to ACRO: TEMPORARILY_REJECTED after {ATTEMPTS} tries"
            assert link.status.mode == "POSCTL"  # where it boots, still
            hold = change_mode(link, "AUTO.LOITER")
            assert hold.confirmed and hold.refusal is None and link.status.mode == "AUTO.LOITER"
        finally:
            link.close()


def test_offboard_without_setpoints_is_refused_in_the_air():
    with start_vehicle("--seed", "1", speed="1") as vehicle:
        link = _link_to(vehicle)
        try:
            # Five GPS fixes make the estimate valid, and SYS_STATUS says so, as annpd fly --connect waits for.
            link.wait_until(lambda: _gps_healthy(link), 10.0, "the GPS to be healthy")
            assert link.commands.run(mavlink.MAV_CMD_NAV_TAKEOFF) == mavlink.MAV_RESULT_ACCEPTED
            assert link.commands.run(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
            link.wait_until(lambda: link.status.armed, 3.0, "armed")
            offboard = change_mode(link, "OFFBOARD")
            assert not offboard.confirmed and offboard.attempts == ATTEMPTS
            assert offboard.refusal.startswith(
                f"the vehicle did not switch to OFFBOARD: TEMPORARILY_REJECTED after {ATTEMPTS} tries (it said: "
                "'Switching to OFFBOARD is currently not possible: no offboard signal')"
            )
            assert link.status.armed and link.status.mode in ("AUTO.TAKEOFF", "AUTO.LOITER")
            assert change_mode(link, "AUTO.LAND").confirmed
        finally:
            link.close()


def test_an_accepted_mode_the_heartbeat_never_shows_is_sent_again_then_refused(udp_ports):
    """Each try waits CONFIRM_S from its ACK for a heartbeat that shows the mode, on the clock of
    whoever polls (vehicle time in a flight, here the test's own), then the refusal waits
    TEXT_WAIT_S for the vehicle's reason."""
    (port,) = udp_ports(1)
    link = Link(f"udpin://127.0.0.1:{port}")
    # Always in POSCTL, every DO_SET_MODE acknowledged ACCEPTED, nothing else answered.
    stubborn = ScriptedAutopilot(port)
    main, sub = px4.mode_ids("POSCTL")
    stubborn.run_in_background(main << 16 | sub << 24, {mavlink.MAV_CMD_DO_SET_MODE: mavlink.MAV_RESULT_ACCEPTED})

    mode_command = mavlink.MAV_CMD_DO_SET_MODE

    def first_sends() -> int:  # confirmation 0: the link's own tries, not its retries of a try
        return sum(1 for command, confirmation in stubborn.commands if (command, confirmation) == (mode_command, 0))

    try:
        link.wait_heartbeat(5.0)
        now_s = 0.0
        change = ModeChange(link, "AUTO.LAND", now_s)
        for attempt in range(1, ATTEMPTS + 1):
            link.wait_until(lambda tries=attempt: first_sends() >= tries, 5.0, f"try {attempt}")
            link.pump()  # its ACK, already in the link's socket
            assert not change.poll(now_s)  # the ACK is seen now: the wait for the heartbeat starts
            assert not change.poll(now_s + CONFIRM_S - 0.001) and change.attempts == attempt
            now_s += CONFIRM_S
            assert not change.poll(now_s)  # sent again, or refusing once the last try is over
        assert change.attempts == ATTEMPTS == first_sends()
        assert not change.poll(now_s + TEXT_WAIT_S - 0.001)
        assert change.poll(now_s + TEXT_WAIT_S + 0.001) and not change.confirmed
    finally:
        stubborn.close()
        link.close()
    assert change.refusal == (
        "the vehicle did not switch to AUTO.LAND: ACCEPTED, but its heartbeat still shows POSCTL "
        f"after {ATTEMPTS} tries"
    )


def test_leaving_the_geofence_lands_and_the_line_says_what_the_heartbeat_shows(tmp_path):
    # PID_pos overshoots the end of dash.toml's 100 m dash by metres: a fence 1 m beyond it is left.
    mission = tmp_path / "fence.toml"
    mission.write_text((REPO / "missions" / "dash.toml").read_text().replace("radius_m = 150.0", "radius_m = 101.0"))
    done = annpd("fly", mission, "--controller", "pid", "--log-dir", tmp_path / "logs", timeout_s=120)
    assert done.returncode == 1, done.stderr
    last = done.stderr.strip().splitlines()[-1]
    assert re.fullmatch(
        r"annpd: geofence left at t = \d+\.\d s: the vehicle is in AUTO\.LAND \(its heartbeat says so\)", last
    ), last
