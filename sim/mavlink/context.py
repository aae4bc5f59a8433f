"""What every message handler is given: the vehicle, the counters, our ids, the lockstep clock.

A handler is a function ``(context, link, message) -> None`` in the module of its protocol
(:mod:`~sim.mavlink.commands`, :mod:`~sim.mavlink.parameters`, :mod:`~sim.mavlink.setpoints`,
...); each module lists its handlers by message id in ``HANDLERS``, and the endpoint dispatches
on those. Handlers answer on the link the message came in on and count what they did.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from sim.clock import Clock
from sim.mavlink.counters import EndpointCounters
from sim.mavlink.event_buffer import EventBuffer
from sim.mavlink.link import COMPONENT_ID, Link
from sim.mavlink.link_monitor import LinkMonitor
from sim.vehicle import Vehicle


@dataclass(frozen=True)
class Context:
    """The endpoint's state that handlers read and act on.

    ``sysid``: MAV_SYS_ID; ``lockstep_link``: the link whose setpoints drive the lockstep
    ``clock``; ``monitor``: the ground-station link monitor; ``events``: the events sent so far.
    """

    vehicle: Vehicle
    counters: EndpointCounters
    sysid: int
    clock: Clock
    lockstep_link: Link
    monitor: LinkMonitor
    events: EventBuffer

    def addressed_to_us(self, target_system: int, target_component: int) -> bool:
        """The setpoint/parameter targeting rule of PX4's receiver: our ids or broadcast 0;
        anything else is counted ``off_target``."""
        ok = (target_system in (0, self.sysid)) and (target_component in (0, COMPONENT_ID))
        if not ok:
            self.counters.off_target += 1
        return ok

    def setpoint_received(self, link: Link, time_boot_ms: int) -> None:
        """An offboard setpoint stamped ``time_boot_ms`` arrived on ``link`` (lockstep rule 2)."""
        if link is self.lockstep_link:
            self.clock.on_setpoint(time_boot_ms, time.monotonic())


#: A message handler.
Handler = Callable[[Context, Link, mavlink.MAVLink_message], None]
