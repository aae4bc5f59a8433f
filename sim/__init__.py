"""The built-in vehicle: a Y6 coaxial hexacopter that flies and talks like PX4 SITL.

Run it with ``python -m sim`` (or ``annpd sim``). Physics, environment and autopilot are pure and
seeded; only :mod:`sim.mavlink` does I/O.
"""
