"""Value types that cross package boundaries inside ``annpd_cli``.

Frames: every vector here is in the MAVLink local NED frame (x north, y east, z down, metres, origin
at home); attitude quaternions are (w, x, y, z), rotating NED into body FRD, as MAVLink's
``ATTITUDE_QUATERNION`` and ``SET_ATTITUDE_TARGET`` define them. Vectors are plain float tuples: the
control loop runs per axis on Python floats, which is faster than small numpy arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]

ZERO3: Vector3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class Reference:
    """Where the vehicle should be at one instant (local NED).

    ``velocity_ned_mps`` and ``acceleration_ned_mps2`` are feed-forward terms; the "paper" reference
    kind leaves them at zero, as the authors did.
    """

    position_ned_m: Vector3
    velocity_ned_mps: Vector3 = ZERO3
    acceleration_ned_mps2: Vector3 = ZERO3
    yaw_rad: float = 0.0


@dataclass(frozen=True, slots=True)
class Estimate:
    """The vehicle's own state estimate at one instant, as received over MAVLink.

    ``t_s`` is the vehicle's clock (``time_boot_ms`` / 1000), never the wall clock.
    """

    t_s: float
    position_ned_m: Vector3
    velocity_ned_mps: Vector3
    attitude_q_wxyz: Quaternion = (1.0, 0.0, 0.0, 0.0)
