"""Multicopter land detector, as PX4's ``LandDetector.cpp`` + ``MulticopterLandDetector.cpp`` (2026-03).

Three stages, each a :class:`Hysteresis` whose condition must hold for 1/3 s before it turns true
and that drops at once when the condition fails (PX4 ``land_detection_time / 3`` with 1 s, the
vehicle having no distance sensor):

1. **ground contact**: low thrust (the collective thrust setpoint at most MPC_THR_MIN + 30 % of
   the range up to the hover thrust, 60 % while the hover-thrust estimate is valid), no vertical
   movement (|v_z| < LNDMC_Z_VEL_MAX, 2.5 times wider once landed), no horizontal movement
   (|v_xy| ≤ LNDMC_XY_VEL_MAX), and in climb-rate-controlled modes (position, altitude, AUTO and
   offboard position/velocity) a commanded descent until maybe-landed: the trajectory setpoint's
   velocity z at least 1.1 · LNDMC_Z_VEL_MAX (PX4 PR 19560). A position setpoint below the
   ground is no descent: the vehicle then never lands, as on PX4.
2. **maybe landed**: ground contact, the thrust at its minimum (climb-rate control: MPC_THR_MIN +
   10 % of the range up to the hover thrust; attitude or manual control: MPC_MANTHR_MIN + 0.01),
   roll/pitch rate below LNDMC_ROT_MAX (2.5 times wider once landed), and not in free fall
   (specific force below 2 m/s² for 0.3 s). Without a vertical velocity estimate the minimum
   thrust must instead have held for 8 s.
3. **landed**: maybe landed.

Disarmed, every stage is true. The hover thrust of the thresholds is the latest valid hover-thrust
estimate once there has been one, else MPC_THR_HOVER (PX4 since 2026-02, PR 24751; before, the
estimate was used only with MPC_USE_HTE = 1, PX4's default). The stage times are fixed (PX4 PR
25251 removed LNDMC_TRIG_TIME, whose default 1 s gave the same 1/3 s per stage).

Left out, as they change nothing this vehicle publishes: ground effect, "at rest" (vibration
metrics) and the distance-sensor checks (this vehicle has none, so PX4 skips them too).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.autopilot.hysteresis import Hysteresis
from sim.physics.airframe import GRAVITY_MPS2
from sim.physics.rotation import Vec3

_NAN = float("nan")
STAGE_TIME_US = 333_333  # PX4: 1 s land detection time / 3 per stage
FREEFALL_TIME_US = 300_000
FREEFALL_SPECIFIC_FORCE_MPS2 = 2.0  # |specific force| below this is free fall
MINIMUM_THRUST_NO_VZ_TIME_US = 8_000_000  # without a vertical velocity estimate
HOVER_ESTIMATE_TIMEOUT_US = 1_000_000  # a hover-thrust estimate counts as valid this long
LANDED_WIDENING = 2.5  # velocity and rotation thresholds once landed
LOW_THRUST_FRACTION = 0.3  # of the range MPC_THR_MIN .. hover thrust
LOW_THRUST_FRACTION_ESTIMATED = 0.6  # ... with a valid hover-thrust estimate
MINIMUM_THRUST_FRACTION = 0.1  # maybe landed, climb-rate control
MANUAL_MINIMUM_THRUST_MARGIN = 0.01  # maybe landed, attitude control: MPC_MANTHR_MIN + this
DESCENT_MARGIN = 1.1  # commanded descent: v_z setpoint >= this · LNDMC_Z_VEL_MAX


@dataclass(frozen=True, slots=True)
class LandDetectorParams:
    """The thresholds, by their PX4 parameters (defaults = PX4's)."""

    z_vel_max_mps: float = 0.25  # LNDMC_Z_VEL_MAX
    xy_vel_max_mps: float = 1.5  # LNDMC_XY_VEL_MAX
    rot_max_radps: float = math.radians(20.0)  # LNDMC_ROT_MAX (deg/s in PX4)
    thrust_min: float = 0.12  # MPC_THR_MIN, normalised
    thrust_hover: float = 0.5  # MPC_THR_HOVER, normalised
    manual_thrust_min: float = 0.08  # MPC_MANTHR_MIN, normalised


def z_vel_max_limit_mps(land_speed_mps: float, crawl_speed_mps: float) -> float:
    """PX4's upper bound on LNDMC_Z_VEL_MAX (``_update_params``): min(MPC_LAND_CRWL,
    MPC_LAND_SPEED) / 1.2, so that a landing descent is always seen as one."""
    return min(crawl_speed_mps, land_speed_mps) / 1.2


class LandDetector:
    """PX4's multicopter land detector (module docstring): setters, then :meth:`update`.

    Inputs (each kept until set again): :meth:`set_armed`, :meth:`set_local_position`,
    :meth:`set_angular_rate`, :meth:`set_acceleration`, :meth:`set_thrust`,
    :meth:`set_control_mode`, :meth:`set_hover_thrust_estimate`. Outputs after each update:
    ``ground_contact``, ``maybe_landed``, ``landed``, ``freefall`` and the flags behind them
    (``in_descend``, ``has_low_thrust``, ``vertical_movement``, ``horizontal_movement``,
    ``rotational_movement``). The vehicle boots landed.
    """

    def __init__(self, params: LandDetectorParams) -> None:
        self.params = params
        self._freefall = Hysteresis(False, FREEFALL_TIME_US)
        self._ground_contact = Hysteresis(True, STAGE_TIME_US)
        self._maybe_landed = Hysteresis(True, STAGE_TIME_US)
        self._landed = Hysteresis(True, STAGE_TIME_US)
        self._minimum_thrust_8s = Hysteresis(False, MINIMUM_THRUST_NO_VZ_TIME_US)
        # Inputs.
        self._armed = False
        self._velocity_ned_mps: Vec3 = (0.0, 0.0, 0.0)
        self._velocity_valid = False
        self._rate_xy_radps = 0.0
        self._specific_force_mps2 = GRAVITY_MPS2
        self._thrust = 0.0
        self._climb_rate_control = False
        self._velocity_sp_z_mps = _NAN
        self._hover_estimate = _NAN  # the latest valid hover-thrust estimate (NaN before the first)
        self._hover_estimate_time_us: int | None = None
        self._hover_estimate_valid = False
        # Outputs.
        self.in_descend = False
        self.has_low_thrust = False
        self.vertical_movement = False
        self.horizontal_movement = False
        self.rotational_movement = False

    # -- inputs ------------------------------------------------------------------------------------
    def set_armed(self, armed: bool) -> None:
        """Whether the motors are armed (disarmed, every stage is true)."""
        self._armed = armed

    def set_local_position(self, velocity_ned_mps: Vec3, valid: bool) -> None:
        """The velocity estimate (local NED, m/s) and whether it is valid."""
        self._velocity_ned_mps = velocity_ned_mps
        self._velocity_valid = valid

    def set_angular_rate(self, rate_frd_radps: Vec3) -> None:
        """Body rates (FRD, rad/s); only roll and pitch count."""
        self._rate_xy_radps = math.hypot(rate_frd_radps[0], rate_frd_radps[1])

    def set_acceleration(self, acceleration_ned_mps2: Vec3) -> None:
        """The estimated acceleration (local NED, m/s²); its specific force a − g·e_z shows free fall."""
        ax, ay, az = acceleration_ned_mps2
        self._specific_force_mps2 = math.sqrt(ax * ax + ay * ay + (az - GRAVITY_MPS2) ** 2)

    def set_thrust(self, thrust: float) -> None:
        """The collective thrust setpoint, normalised 0..1 (PX4 ``vehicle_thrust_setpoint``)."""
        self._thrust = thrust

    def set_control_mode(self, climb_rate_control: bool, velocity_sp_z_mps: float = _NAN) -> None:
        """Whether the mode controls the climb rate (PX4 ``flag_control_climb_rate_enabled``) and
        the trajectory setpoint's velocity z (NED, m/s; NaN when it has none)."""
        self._climb_rate_control = climb_rate_control
        self._velocity_sp_z_mps = velocity_sp_z_mps

    def set_hover_thrust_estimate(self, hover_thrust: float, time_us: int) -> None:
        """A valid hover-thrust estimate (normalised), published at ``time_us``."""
        self._hover_estimate = hover_thrust
        self._hover_estimate_time_us = time_us

    # -- outputs -----------------------------------------------------------------------------------
    @property
    def freefall(self) -> bool:
        """Free fall detected."""
        return self._freefall.state

    @property
    def ground_contact(self) -> bool:
        """Stage 1: touching the ground."""
        return self._ground_contact.state

    @property
    def maybe_landed(self) -> bool:
        """Stage 2."""
        return self._maybe_landed.state

    @property
    def landed(self) -> bool:
        """Stage 3: landed (MAV_LANDED_STATE_ON_GROUND)."""
        return self._landed.state

    # -- the update --------------------------------------------------------------------------------
    def update(self, time_us: int) -> None:
        """Run the detector once at ``time_us`` (PX4 ``LandDetector::Run``, same order)."""
        self._freefall.set_state_and_update(self._specific_force_mps2 < FREEFALL_SPECIFIC_FORCE_MPS2, time_us)
        self._ground_contact.set_state_and_update(self._ground_contact_state(time_us), time_us)
        self._maybe_landed.set_state_and_update(self._maybe_landed_state(time_us), time_us)
        self._landed.set_state_and_update(not self._armed or self._maybe_landed.state, time_us)

    def _hover_thrust(self) -> float:
        p = self.params
        return p.thrust_hover if math.isnan(self._hover_estimate) else self._hover_estimate

    def _ground_contact_state(self, time_us: int) -> bool:
        """PX4 ``MulticopterLandDetector::_get_ground_contact_state``."""
        p = self.params
        vx, vy, vz = self._velocity_ned_mps
        vz_max = p.z_vel_max_mps * (LANDED_WIDENING if self._landed.state else 1.0)
        self.vertical_movement = not (self._velocity_valid and abs(vz) < vz_max)
        self.horizontal_movement = self._velocity_valid and math.hypot(vx, vy) > p.xy_vel_max_mps
        t_valid = self._hover_estimate_time_us
        estimate_valid_now = t_valid is not None and time_us - t_valid < HOVER_ESTIMATE_TIMEOUT_US
        if not self.in_descend or estimate_valid_now:  # keep a valid estimate through a descent
            self._hover_estimate_valid = estimate_valid_now
        fraction = LOW_THRUST_FRACTION_ESTIMATED if self._hover_estimate_valid else LOW_THRUST_FRACTION
        low_thrust = p.thrust_min + (self._hover_thrust() - p.thrust_min) * fraction
        self.has_low_thrust = self._thrust <= low_thrust
        ground_contact = self.has_low_thrust
        if self._climb_rate_control:
            vz_sp = self._velocity_sp_z_mps
            self.in_descend = not math.isnan(vz_sp) and vz_sp >= DESCENT_MARGIN * p.z_vel_max_mps
            if not self._maybe_landed.state and not self._landed.state:
                ground_contact = ground_contact and self.in_descend
        else:
            self.in_descend = False
        return not self._armed or (ground_contact and not self.horizontal_movement and not self.vertical_movement)

    def _maybe_landed_state(self, time_us: int) -> bool:
        """PX4 ``MulticopterLandDetector::_get_maybe_landed_state``."""
        p = self.params
        if self._climb_rate_control:
            minimum = p.thrust_min + (self._hover_thrust() - p.thrust_min) * MINIMUM_THRUST_FRACTION
        else:
            minimum = p.manual_thrust_min + MANUAL_MINIMUM_THRUST_MARGIN
        minimum_thrust_now = self._thrust <= minimum
        self._minimum_thrust_8s.set_state_and_update(minimum_thrust_now, time_us)
        rot_max = p.rot_max_radps * (LANDED_WIDENING if self._landed.state else 1.0)
        self.rotational_movement = self._rate_xy_radps > rot_max
        # With a vertical velocity estimate ground contact must hold, else the minimum thrust 8 s.
        settled = self._ground_contact.state if self._velocity_valid else self._minimum_thrust_8s.state
        return not self._armed or (
            minimum_thrust_now and not self._freefall.state and not self.rotational_movement and settled
        )
