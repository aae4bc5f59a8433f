"""What the live view is shown of a flight, once per control step: a small frozen snapshot.

The flight loop makes one per state sample when a view is attached (``flight/view.py``); the view
reads nothing else, so it can be written and tested without a runner, a link or a vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..state import Estimate, Reference, Vector3


@dataclass(frozen=True, slots=True)
class FlightSnapshot:
    """One control step as the view sees it (mission time in seconds, local NED).

    ``started``: the mission has begun (before, ``t_s`` is -inf and ``phase`` 0); ``phase`` is
    1-based, of ``phase_count``, ``phase_type`` its type; ``duration_s`` the plan's (0 before the
    mission); ``error_m`` the distance between reference and estimate; ``mode`` and ``armed`` what
    the vehicle's heartbeat says; ``failed_motors`` the motors off, sorted; ``events`` this step's
    event tokens; ``u_ann`` and ``alpha`` the controller's (None when it has none or is not flying);
    ``failure`` the latest of what the failure monitor found and what the mission did about it.
    """

    started: bool
    t_s: float
    phase: int
    phase_count: int
    phase_type: str
    duration_s: float
    error_m: float
    mode: str
    armed: bool
    failed_motors: tuple[int, ...]
    events: tuple[str, ...]
    u_ann: Vector3 | None = None
    alpha: Vector3 | None = None
    failure: str | None = None


def position_error_m(reference: Reference, estimate: Estimate) -> float:
    """The distance (m) between the reference's and the estimate's positions."""
    rp, ep = reference.position_ned_m, estimate.position_ned_m
    return math.sqrt((rp[0] - ep[0]) ** 2 + (rp[1] - ep[1]) ** 2 + (rp[2] - ep[2]) ** 2)
