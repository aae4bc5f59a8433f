"""How every flight ends: the landing rule, the same on PX4 and on the built-in vehicle.

Touchdown is what PX4 means by it: its land detector says ON_GROUND (EXTENDED_SYS_STATE) in the land
phase, or it has disarmed itself (auto-disarm) after our ground contact; the flight loop then
disarms. Our controller stays in control down to touchdown, so the landing error measures it:

- The attitude controllers (ANN-PD, PID_pos) fly the land reference until their ground contact
  (:class:`LandingMonitor`) and then spool the thrust down to zero (``control_step.py``), which
  PX4's detector needs in attitude control (thrust at most MPC_MANTHR_MIN + 0.01 for "maybe
  landed").
- PID_FCU sends position setpoints, and a position setpoint below the ground is no commanded
  descent to PX4's land detector (``MulticopterLandDetector.cpp``): it would never land. So once
  the land reference is over the site and the vehicle is below :data:`RATE_DESCENT_HEIGHT_M`, it
  sends a climb rate instead: velocity z = the land phase's ``descent_mps`` (at least
  :data:`MIN_RATE_DESCENT_MPS`) with the horizontal position held at the site, as PX4's own
  AUTO.LAND descends.

AUTO.LAND is the fallback when touchdown has not come :data:`FALLBACK_AFTER_S` mission seconds
after the land reference reached ground level (the plan's end): the flight is completed by PX4 and
reported so (``landing.fallback`` in summary.json). If even that has not touched down
``overrun_s`` seconds later, the flight fails. A controller that failed hands the vehicle over to
the autopilot at once (:meth:`LandingMonitor.hand_over`): touchdown is then wherever it lands.

:class:`LandingMonitor` applies the rule once per state sample, from our estimate and reference
and from what the vehicle says (its land detector, armed), and watches the geofence; it sends
nothing: the flight loop acts on its flags. It follows the plan given at :meth:`LandingMonitor.begin`
(a response to a failure that replaces the plan gives it the new one).
"""

from __future__ import annotations

import math

from annpd_cli.mission.model import Geofence
from annpd_cli.mission.plan import Plan
from annpd_cli.state import Estimate, Reference, Vector3

RATE_DESCENT_HEIGHT_M = 1.0
# PX4's MPC_LAND_CRWL (0.3 m/s), the slowest descent PX4's own landing flies: a climb rate slower
# than 1.1 * LNDMC_Z_VEL_MAX (0.275 m/s with PX4's defaults) is no descent to its land detector.
MIN_RATE_DESCENT_MPS = 0.3
FALLBACK_AFTER_S = 20.0
FALLBACK_MODE = "AUTO.LAND"
# The reference is over the site once its horizontal distance to it is below this (rounding).
_OVER_SITE_M = 0.01
# Ground contact at the end of the land phase: the reference and the estimate both within this
# height of the ground (the altitude at mission start). From then on an attitude controller stops
# flying and spools the thrust down, as PX4's own landing does once its land detector sees ground
# contact; touchdown itself is the vehicle's word (EXTENDED_SYS_STATE ON_GROUND).
GROUND_CONTACT_HEIGHT_M = 0.10
# ... or, with the reference below ground, the estimate within STALLED_HEIGHT_M of it and its
# vertical speed under STALLED_SPEED_MPS for STALLED_TIME_S (the GPS bias moves the ground level).
STALLED_HEIGHT_M = 0.5
STALLED_SPEED_MPS = 0.1
STALLED_TIME_S = 0.5


def rate_descent_due(reference: Reference, estimate: Estimate, site_ned_m: Vector3, ground_z_m: float) -> bool:
    """Whether a position-setpoint controller should descend by climb rate now (module docstring).

    ``site_ned_m``: the landing site at ground level; ``ground_z_m``: the estimate's z (NED) of
    the ground (where the vehicle stood at mission start). Call it in the land phase only.
    """
    rx, ry, _ = reference.position_ned_m
    over_site = math.hypot(rx - site_ned_m[0], ry - site_ned_m[1]) < _OVER_SITE_M
    height_m = ground_z_m - estimate.position_ned_m[2]
    return over_site and height_m <= RATE_DESCENT_HEIGHT_M


def rate_descent_setpoint(site_ned_m: Vector3, descent_mps: float) -> tuple[Vector3, Vector3]:
    """(position, velocity) of the climb-rate descent, local NED: the site's north and east with
    z not set (NaN), and velocity z = ``descent_mps`` (at least :data:`MIN_RATE_DESCENT_MPS`)
    with north and east not set."""
    nan = math.nan
    return (site_ned_m[0], site_ned_m[1], nan), (nan, nan, max(descent_mps, MIN_RATE_DESCENT_MPS))


class LandingMonitor:
    """The landing rule and the geofence, once per state sample of the mission (module docstring).

    Args:
        geofence: the mission's; leaving it sets ``geofence_breached`` (the flight task lands).
        descent_mps: the land phase's descent rate (PID_FCU's climb-rate descent).
        sample_period_s: the state samples' period (how long the stall takes).
        fallback_after_s: mission seconds after the plan's end without touchdown before AUTO.LAND.
        overrun_s: mission seconds after that before ``overran`` (the flight fails).

    Flags (latched; mission time in seconds): ``ground_contact`` (and ``ground_contact_t_s``),
    ``rate_descent``, ``landing_fallback`` (AUTO.LAND is due: the loop commands it),
    ``handed_over`` (the controller failed: the autopilot lands the vehicle, in any phase),
    ``touched_down``, ``geofence_breached``, ``overran``.
    """

    def __init__(
        self, geofence: Geofence, descent_mps: float, sample_period_s: float, fallback_after_s: float, overrun_s: float
    ) -> None:
        self.geofence = geofence
        self.descent_mps = descent_mps
        self.sample_period_s = sample_period_s
        self.fallback_after_s = fallback_after_s
        self.overrun_s = overrun_s
        self.plan: Plan | None = None
        self.ground_z_m = 0.0
        self.ground_contact = False
        self.ground_contact_t_s = 0.0
        self.rate_descent = False
        self.landing_fallback = False
        self.handed_over = False
        self.touched_down = False
        self.geofence_breached = False
        self.overran = False
        self._stalled_samples = 0

    def begin(self, plan: Plan, ground_z_m: float) -> None:
        """Follow ``plan`` from now on; ``ground_z_m``: the estimate's z (NED) of the ground, where
        the vehicle stood at mission start."""
        self.plan = plan
        self.ground_z_m = ground_z_m

    def hand_over(self) -> None:
        """The controller failed: from now on the autopilot lands the vehicle wherever it is."""
        self.handed_over = True

    def _land_phase_started(self, t_s: float) -> bool:
        plan = self.plan
        return plan is not None and t_s >= plan.phases[-1].t_start_s

    def watch_ground(self, t_s: float, reference: Reference, estimate: Estimate, tokens: list[str]) -> None:
        """Ground contact from our estimate and reference (appends ``ground_contact`` to ``tokens``)."""
        plan = self.plan
        assert plan is not None  # the mission has begun
        if self.ground_contact or not (self._land_phase_started(t_s) and plan.phases[-1].type == "land"):
            return
        height_m = self.ground_z_m - estimate.position_ned_m[2]
        reference_down = self.ground_z_m - reference.position_ned_m[2] <= GROUND_CONTACT_HEIGHT_M
        # Stopped although the reference goes on down: on the ground, whatever a drifting GPS
        # bias says the height is (the estimate's ground level moves by centimetres in a flight).
        stalled = (
            reference_down and height_m < STALLED_HEIGHT_M and abs(estimate.velocity_ned_mps[2]) < STALLED_SPEED_MPS
        )
        self._stalled_samples = self._stalled_samples + 1 if stalled else 0
        if reference_down and (
            height_m <= GROUND_CONTACT_HEIGHT_M or self._stalled_samples * self.sample_period_s >= STALLED_TIME_S
        ):
            self.ground_contact = True
            self.ground_contact_t_s = t_s
            tokens.append("ground_contact")

    def watch_vehicle(self, t_s: float, estimate: Estimate, on_ground: bool, armed: bool, tokens: list[str]) -> None:
        """Touchdown (the vehicle's land detector says ``on_ground``, or it disarmed after our ground
        contact), the landing fallback, the geofence and the overrun; each appends its token."""
        plan = self.plan
        assert plan is not None  # the mission has begun
        landing = self.handed_over or (self._land_phase_started(t_s) and plan.phases[-1].type == "land")
        if landing and not self.touched_down and self.on_the_ground(t_s, on_ground, armed):
            self.touched_down = True
            tokens.append("touchdown")
        due = not (self.touched_down or self.landing_fallback or self.handed_over)
        if due and t_s > plan.duration_s + self.fallback_after_s:
            self.landing_fallback = True
            tokens.append(f"landing_fallback:{FALLBACK_MODE}")  # flightlog.metrics.LANDING_FALLBACK_EVENT
        if not self.geofence_breached and not self.geofence.contains(estimate.position_ned_m):
            self.geofence_breached = True
            tokens.append("geofence")
        if t_s > plan.duration_s + self.fallback_after_s + self.overrun_s:
            self.overran = True

    def on_the_ground(self, t_s: float, on_ground: bool, armed: bool) -> bool:
        """At mission time ``t_s``, in the land phase with the vehicle down: its land detector says
        ``on_ground``, or it has disarmed itself (PX4's auto-disarm) after our ground contact; once
        handed over, in any phase: on the ground or disarmed (PX4 disarms a multicopter only landed)."""
        if self.handed_over:
            return on_ground or not armed
        return self._land_phase_started(t_s) and (on_ground or (self.ground_contact and not armed))

    def controller_flies(self, mode: str, setpoint_kind: str) -> bool:
        """Whether our controller is still flying (else idle setpoints go out): the mission has
        begun, no touchdown, not handed over to the fallback (the vehicle has left OFFBOARD
        after it), and an attitude controller only until ground contact."""
        handed_over = (self.landing_fallback or self.handed_over) and mode != "OFFBOARD"
        return (
            self.plan is not None
            and not self.touched_down
            and not handed_over
            and (not self.ground_contact or setpoint_kind == "position")
        )

    def descend_by_rate(self, t_s: float, reference: Reference, estimate: Estimate, tokens: list[str]) -> bool:
        """Whether PID_FCU descends by climb rate now (:func:`rate_descent_due`), latched once due
        (appends ``rate_descent`` then)."""
        plan = self.plan
        assert plan is not None  # the mission has begun
        if (
            not self.rate_descent
            and self._land_phase_started(t_s)
            and rate_descent_due(reference, estimate, plan.landing_site_ned_m, self.ground_z_m)
        ):
            self.rate_descent = True
            tokens.append("rate_descent")
        return self.rate_descent

    def rate_descent_target(self) -> tuple[Vector3, Vector3]:
        """(position, velocity) of the climb-rate descent over the plan's landing site
        (:func:`rate_descent_setpoint`)."""
        assert self.plan is not None  # the mission has begun
        return rate_descent_setpoint(self.plan.landing_site_ned_m, self.descent_mps)
