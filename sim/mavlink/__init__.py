"""The built-in vehicle's MAVLink endpoint: PX4 SITL's links, streams, commands and parameters.

:mod:`sim.mavlink.px4` holds PX4's encodings as pure functions, :mod:`sim.mavlink.streams` the
per-link stream schedule, :mod:`sim.mavlink.endpoint` the sockets and the message handling,
:mod:`sim.mavlink.counters` what was received, dropped and sent, :mod:`sim.mavlink.signing`
MAVLink 2 signing (``--signing-key``). The pacing (real time, lockstep) is :mod:`sim.clock`.
"""
