"""The built-in vehicle's MAVLink endpoint: PX4 SITL's links, streams, commands and parameters.

:mod:`~sim.mavlink.endpoint` is the shell (publish, poll, dispatch, repeat). Sending:
:mod:`~sim.mavlink.messages` (one builder per message, by id), :mod:`~sim.mavlink.streams` (PX4's
rates, the per-link schedule), :mod:`~sim.mavlink.px4` (PX4's encodings). Receiving, one module per
protocol, each with its ``HANDLERS``: :mod:`~sim.mavlink.commands`, :mod:`~sim.mavlink.setpoints`,
:mod:`~sim.mavlink.parameters`, :mod:`~sim.mavlink.gcs_heartbeat` (for
:mod:`~sim.mavlink.link_monitor`), :mod:`~sim.mavlink.ftp`, :mod:`~sim.mavlink.replies`, given a
:mod:`~sim.mavlink.context`. The wire:
:mod:`~sim.mavlink.link` (encoder, queue, decode), :mod:`~sim.mavlink.transport` (UDP),
:mod:`~sim.mavlink.framing` (packing and splitting frames), :mod:`~sim.mavlink.signing`;
:mod:`~sim.mavlink.counters` counts what was received, dropped and sent. The pacing (real time,
lockstep) is :mod:`sim.clock`.
"""
