"""The vehicle's MAVLink endpoint: links that look like PX4 SITL's to any client.

This is the shell around the vehicle facade (:class:`sim.vehicle.Vehicle`): after every physics
step it publishes what is due (:meth:`Endpoint.publish`), it receives and dispatches what came
(:meth:`Endpoint.poll`), and it repeats what the lockstep clock holds at (:meth:`Endpoint.repeat`).
What each message means is elsewhere in :mod:`sim.mavlink`: the builders in ``messages``, the
handlers in ``commands``, ``parameters``, ``setpoints``, ``gcs_heartbeat``, ``ftp`` and
``replies`` (the data link's state in ``link_monitor``), the links in ``link`` and ``transport``.
Nothing received can raise out of :meth:`Endpoint.poll`: bad input is dropped and counted in
:attr:`Endpoint.counters`.
"""

from __future__ import annotations

import select
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink

from sim.clock import Clock, Pacing
from sim.mavlink import (
    commands,
    event_buffer,
    events,
    extra_messages,
    ftp,
    gcs_heartbeat,
    messages,
    parameters,
    px4,
    replies,
    setpoints,
)
from sim.mavlink.context import Context, Handler
from sim.mavlink.counters import EndpointCounters
from sim.mavlink.link import Link, LinkConfig
from sim.mavlink.link_monitor import DATALINK_LOSS_TIMEOUT_S, LinkMonitor
from sim.mavlink.signing import enable_signing, timestamp_from_unix
from sim.mavlink.transport import Address

if TYPE_CHECKING:
    from sim.vehicle import Telemetry, Vehicle

STATUSTEXT_RATE_HZ = 20.0  # PX4's STATUSTEXT stream rate (mavlink_main.cpp)
# In lockstep the links nobody lockstep-waits on (the ground station's) leave at most this many physics
# steps (0.1 s of vehicle time, a few ms of wall time) late, in fewer datagrams.
BATCH_FLUSH_STEPS = 50
MAX_STEPS_PER_TURN = 25  # receive at least every 50 ms of vehicle time
MAX_WAIT_S = 0.05  # wake at least this often (signals, pacing)
_HEARTBEAT = mavlink.MAVLINK_MSG_ID_HEARTBEAT
_LOCAL_POSITION_NED = mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED

#: Every message the vehicle acts on → its handler; any other valid message is counted ``ignored``.
HANDLERS: dict[int, Handler] = {
    **gcs_heartbeat.HANDLERS,
    **commands.HANDLERS,
    **setpoints.HANDLERS,
    **parameters.HANDLERS,
    **replies.HANDLERS,
    **ftp.HANDLERS,
    **events.HANDLERS,
}


class Endpoint:
    """PX4's MAVLink surface over the vehicle facade, on one or more links.

    ``vehicle``: the facade; ``links``: link configurations (the first is the offboard link, the
    only one whose LOCAL_POSITION_NED samples and setpoints drive the lockstep ``clock``);
    ``sysid``: MAV_SYS_ID; ``signing_key``: 32 bytes to sign and require MAVLink 2 signatures on
    every link, None for none; ``datalink_loss_timeout_s``: vehicle seconds without a GCS
    HEARTBEAT (from any link) after which the ground-station link counts as lost (reported only,
    as PX4 with its default NAV_DLL_ACT = 0); ``log``: where the vehicle's log lines go (a
    scheduled failure that happened; the program prints them on stderr). Raises OSError if a
    link cannot be opened.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        links: Sequence[LinkConfig],
        clock: Clock,
        sysid: int,
        signing_key: bytes | None = None,
        datalink_loss_timeout_s: float = DATALINK_LOSS_TIMEOUT_S,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.counters = EndpointCounters()
        self._log = log
        #: The message type and exception of the last handler that raised (for the exit report).
        self.last_handler_error: str | None = None
        self._vehicle = vehicle
        self._clock = clock
        self._step_us = round(vehicle.PHYSICS_DT_S * 1e6)
        opened: list[Link] = []
        try:
            for config in links:
                opened.append(Link(config, sysid, self._step_us, messages.STREAMABLE_IDS, self.counters))
        except OSError:
            for link in opened:
                link.close()
            raise
        self.links: tuple[Link, ...] = tuple(opened)
        if signing_key is not None:
            timestamp = timestamp_from_unix(time.time())
            for link_id, link in enumerate(self.links):
                enable_signing(link.mav, signing_key, link_id, timestamp)
        self._monitor = LinkMonitor(datalink_loss_timeout_s, self.counters)
        #: The events sent so far (numbered, the last 20 kept for REQUEST_EVENT).
        self.events = event_buffer.EventBuffer()
        self._context = Context(vehicle, self.counters, sysid, clock, self.links[0], self._monitor, self.events)
        self._current_sequence_steps = round(events.CURRENT_SEQUENCE_INTERVAL_US / self._step_us)
        self._next_current_sequence_step = 0
        self._link_of_fd = {link.transport.fileno(): link for link in self.links}
        self._fds = list(self._link_of_fd)
        self._state_revision = vehicle.state_revision
        self._statustext_steps = max(1, round(1e6 / STATUSTEXT_RATE_HZ / self._step_us))
        self._next_statustext_step = 0
        self._statustext_id = 0
        self._next_batch_flush_step = 0
        # Before this physics step nothing is due on any link and nothing waits to be flushed, so
        # publish() returns at once unless the state changed (most steps; 0: work it out again).
        self._quiet_until_step = 0

    # ---- the loop -----------------------------------------------------------------------------
    def run(self, stopped: Callable[[], bool]) -> None:
        """The vehicle's one loop, until ``stopped()``: receive, repeat what the clock holds at, step
        (and publish) while the clock allows, at most MAX_STEPS_PER_TURN steps between two receives.
        Here rather than in ``sim.__main__``: compiled, its calls per physics step are native ones."""
        vehicle, clock = self._vehicle, self._clock
        monotonic = time.monotonic
        while not stopped():
            now = monotonic()
            clock.update(now)
            if clock.take_repeat(now):
                self.repeat()
            self.poll(min(clock.seconds_until_due(now), MAX_WAIT_S))
            now = monotonic()
            clock.update(now)
            steps = 0
            while steps < MAX_STEPS_PER_TURN and clock.may_step(now):
                vehicle.step()
                clock.on_step()
                self.publish()
                steps += 1

    # ---- sending ----------------------------------------------------------------------------
    def publish(self) -> None:
        """Send what is due after the physics step just taken: the streams of each link, a
        HEARTBEAT at once on a state change, and the status texts (20 Hz)."""
        vehicle = self._vehicle
        step = vehicle.time_us // self._step_us
        if step < self._quiet_until_step and vehicle.state_revision == self._state_revision:
            return
        if vehicle.state_revision != self._state_revision:
            self._heartbeat_now(step)
        if step >= self._next_statustext_step:
            self._next_statustext_step = step + self._statustext_steps
            self._monitor.check(vehicle.time_us)
            self._send_status_texts()
            self._send_events(step)
        telemetry = None  # built only when a stream is due (most steps send nothing)
        lockstep_link = self._context.lockstep_link
        for link in self.links:
            if link.schedule.next_any_due > step:
                continue
            if telemetry is None:
                telemetry = vehicle.telemetry()
            for msg_id in link.schedule.take_due(step):
                messages.send(link, msg_id, telemetry, vehicle.params)
                if msg_id == _LOCAL_POSITION_NED and link is lockstep_link:
                    self._clock.on_sample(telemetry.time_us // 1000, time.monotonic())
        # Between two lockstep samples nobody waits for a message before the next sample, so
        # everything up to it leaves together (fewer system calls and client wake-ups).
        if not self._clock.running_free:
            self._flush(lockstep_link, step)
        self._quiet_until_step = min(
            self._next_statustext_step,
            self._next_batch_flush_step,
            *[link.schedule.next_any_due for link in self.links],
        )

    def repeat(self) -> None:
        """Re-send what the clock holds at: in BOOT the whole t = 0 state of every link (so
        clients discover the vehicle), in LOCKSTEP the pending LOCAL_POSITION_NED sample."""
        telemetry = self._vehicle.telemetry()
        if self._clock.pacing is Pacing.BOOT:
            for link in self.links:
                self._send_state(link, telemetry)
        else:
            link = self._context.lockstep_link
            link.send(messages.local_position_ned(link.mav, telemetry, self._vehicle.params))
        self._flush(None, 0)  # a held clock does not step: every link's queue leaves now
        self._quiet_until_step = 0

    def _send_state(self, link: Link, telemetry: Telemetry) -> None:
        """One message of every stream ``link`` carries, from ``telemetry``."""
        params = self._vehicle.params
        for msg_id in link.schedule.streamed_ids():
            messages.send(link, msg_id, telemetry, params)

    def _heartbeat_now(self, step: int) -> None:
        """An out-of-schedule HEARTBEAT on every link: the state (arming, mode, landed) changed."""
        vehicle = self._vehicle
        self._state_revision = vehicle.state_revision
        telemetry = vehicle.telemetry()
        for link in self.links:
            link.send(messages.heartbeat(link.mav, telemetry, vehicle.params))
            link.schedule.mark_sent(_HEARTBEAT, step)

    def _send_status_texts(self) -> None:
        """The vehicle's and the link monitor's texts on every link; a text longer than one
        STATUSTEXT goes in chunks that share a non-zero id."""
        texts = self._vehicle.pop_status_texts() + self._monitor.pop_texts()
        for severity, text in texts:
            chunks = px4.statustext_chunks(text)
            text_id = 0
            if len(chunks) > 1:
                self._statustext_id = self._statustext_id % 0xFFFF + 1
                text_id = self._statustext_id
            for link in self.links:
                for seq, chunk in enumerate(chunks):
                    link.send(link.mav.statustext_encode(severity, chunk, text_id, seq))

    def _send_events(self, step: int) -> None:
        """The autopilot's new events on every link (numbered here), each link's
        CURRENT_EVENT_SEQUENCE every 3 s, and the vehicle's log lines."""
        buffer = self.events
        for event in self._vehicle.pop_events():
            values = event_buffer.event_values(buffer.insert(event))
            for link in self.links:
                link.send_extra(extra_messages.EVENT, values)
        if step >= self._next_current_sequence_step:
            self._next_current_sequence_step = step + self._current_sequence_steps
            values = event_buffer.current_sequence_values(buffer)
            for link in self.links:
                link.send_extra(extra_messages.CURRENT_EVENT_SEQUENCE, values)
        if self._log is not None:
            for line in self._vehicle.pop_log_lines():
                self._log(line)

    def _flush(self, now: Link | None, step: int) -> None:
        """Send what the links have queued: ``now`` at once (the lockstep sample, or the replies to
        what came in on it); in lockstep the other links every BATCH_FLUSH_STEPS physics steps, in real
        time (or with ``now`` None) all at once."""
        batch_due = now is None or self._clock.pacing is not Pacing.LOCKSTEP or step >= self._next_batch_flush_step
        if batch_due:
            self._next_batch_flush_step = step + BATCH_FLUSH_STEPS
        for link in self.links:
            if batch_due or link is now:
                link.flush()

    # ---- receiving --------------------------------------------------------------------------
    def poll(self, timeout_s: float) -> None:
        """Wait up to ``timeout_s`` for datagrams on any link, then handle every one queued."""
        try:
            readable, _, _ = select.select(self._fds, (), (), max(0.0, timeout_s))
        except (OSError, ValueError):
            return
        for fd in readable:
            link = self._link_of_fd[fd]
            while True:
                try:
                    received = link.transport.receive()
                except OSError:
                    self.counters.malformed += 1
                    break
                if received is None:
                    break
                self.handle_datagram(link, *received)

    def handle_datagram(self, link: Link, data: bytes, sender: Address) -> None:
        """Decode one datagram received on ``link`` from ``sender`` and act on each message in it."""
        counters = self.counters
        counters.datagrams += 1
        clock = self._clock
        booting = clock.pacing is Pacing.BOOT
        context = self._context
        for msg in link.decode(data):
            counters.messages += 1
            link.answer(sender)
            clock.on_client_packet(time.monotonic())
            handler = HANDLERS.get(msg.get_msgId())
            if handler is None:
                counters.ignored += 1
                continue
            try:
                handler(context, link, msg)
            except Exception as exc:  # noqa: BLE001 - odd field content must not stop the vehicle
                counters.handler_errors += 1
                self.last_handler_error = f"{msg.get_type()}: {exc!r}"
        if self._vehicle.state_revision != self._state_revision:
            self._heartbeat_now(self._vehicle.time_us // self._step_us)
        if booting and clock.pacing is not Pacing.BOOT:
            # The first client spoke: give it the t = 0 state now rather than at the next
            # once-a-second repeat (a client that talks first need not wait to discover us).
            self._send_state(link, self._vehicle.telemetry())
        self._flush(link, self._vehicle.time_us // self._step_us)
        self._quiet_until_step = 0  # a handler may have started a stream (SET_MESSAGE_INTERVAL)

    # ---- lifetime ---------------------------------------------------------------------------
    def close(self) -> None:
        """Close every link."""
        for link in self.links:
            link.close()
