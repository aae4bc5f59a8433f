"""The built-in vehicle's MAVLink endpoint: PX4 SITL's links, streams, commands and parameters.

:mod:`sim.mavlink.px4` holds PX4's encodings as pure functions, :mod:`sim.mavlink.streams` the
per-link stream schedule, :mod:`sim.mavlink.endpoint` the sockets and the message handling.
"""
