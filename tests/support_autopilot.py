"""A scripted PX4 stand-in on UDP, for tests of the client's link without a vehicle behind it.

:class:`ScriptedAutopilot` sends to the link's port as a PX4 would (its own sysid, compid 1): the
test sends what it wants (``heartbeat``, or anything through ``mav``), reads what the link sent
(``received``, never blocking), and may keep a heartbeat going in the background in one fixed mode
and acknowledge the commands it is told to (``run_in_background``): a PX4 that accepts a mode
change it never makes, one that never answers. The built-in vehicle is the stand-in of choice
wherever a test needs a PX4 that flies; this one is for what no real PX4 would do on request.
"""

from __future__ import annotations

import threading
import time
from types import TracebackType

from support_vehicle import mavlink, mavutil

HEARTBEAT_PERIOD_S = 0.2  # the background heartbeat (PX4 sends 1 Hz; faster keeps tests short)


class ScriptedAutopilot:
    """A PX4 stand-in that sends to 127.0.0.1:``link_port`` from an OS-chosen port."""

    def __init__(self, link_port: int, sysid: int = 1) -> None:
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{link_port}", dialect="common", source_system=sysid, source_component=1
        )
        self.mav = self.conn.mav
        #: The ``confirmation`` of each COMMAND_LONG the background loop answered or counted.
        self.commands: list[tuple[int, int]] = []
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()

    def heartbeat(self, custom_mode: int = 0, armed: bool = False, mav_type: int = mavlink.MAV_TYPE_HEXAROTOR) -> None:
        """One HEARTBEAT of a PX4 in ``custom_mode`` (``(sub << 24) | (main << 16)``)."""
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
        self.mav.heartbeat_send(mav_type, mavlink.MAV_AUTOPILOT_PX4, base, custom_mode, mavlink.MAV_STATE_STANDBY)

    def received(self, message_type: str) -> list[mavlink.MAVLink_message]:
        """The messages of ``message_type`` the link has sent so far and nobody read (non-blocking;
        a datagram sent on loopback is there at once)."""
        found = []
        while (msg := self.conn.recv_match(type=message_type, blocking=False)) is not None:
            found.append(msg)
        return found

    def run_in_background(self, custom_mode: int, answers: dict[int, int]) -> None:
        """From now on, a heartbeat every HEARTBEAT_PERIOD_S in ``custom_mode``, and every
        COMMAND_LONG whose command is in ``answers`` acknowledged with that MAV_RESULT (the others
        are only counted in ``commands``)."""
        self._thread = threading.Thread(target=self._run, args=(custom_mode, answers), daemon=True)
        self._thread.start()

    def _run(self, custom_mode: int, answers: dict[int, int]) -> None:
        next_heartbeat_s = 0.0
        while not self._stop.is_set():
            if time.monotonic() >= next_heartbeat_s:
                next_heartbeat_s = time.monotonic() + HEARTBEAT_PERIOD_S
                self.heartbeat(custom_mode)
            msg = self.conn.recv_match(type="COMMAND_LONG", blocking=True, timeout=0.05)
            if msg is None:
                continue
            if msg.command in answers:
                self.mav.command_ack_send(
                    msg.command, answers[msg.command], 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
                )
            self.commands.append((msg.command, msg.confirmation))  # after its ACK is out

    def close(self) -> None:
        """Stop the background loop, if any, and close the socket."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        self.conn.close()

    def __enter__(self) -> ScriptedAutopilot:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
