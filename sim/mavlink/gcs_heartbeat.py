"""HEARTBEAT received: a ground station's keeps the data link of :mod:`~sim.mavlink.link_monitor` alive."""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink.context import Context, Handler
from sim.mavlink.link import Link


def on_heartbeat(ctx: Context, link: Link, msg: mavlink.MAVLink_message) -> None:
    """HEARTBEAT: a ground station's keeps the data link alive (PX4's telemetry_status
    ``heartbeat_type_gcs``); other components' are of no use here."""
    if msg.type != mavlink.MAV_TYPE_GCS:
        ctx.counters.ignored += 1
        return
    ctx.monitor.on_gcs_heartbeat(ctx.vehicle.time_us)
    ctx.counters.handled += 1


HANDLERS: dict[int, Handler] = {mavlink.MAVLINK_MSG_ID_HEARTBEAT: on_heartbeat}
