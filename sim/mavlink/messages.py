"""The messages the vehicle sends from its state: one function per message, as PX4's ``streams/*.hpp``.

Each builder turns a :class:`~sim.vehicle.Telemetry` snapshot (and the parameters) into one
pymavlink message for a link's encoder ``mav``; :data:`BUILDERS` finds them by message id for the
stream schedule and for REQUEST_MESSAGE. Adding a message is one function here with its
``@_builds`` line (and, to stream it by default, a rate in :mod:`sim.mavlink.streams`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink

from sim.autopilot.params import Parameters
from sim.mavlink import extra_messages, px4
from sim.mavlink.extra_messages import MessageSpec
from sim.mavlink.link import Link
from sim.physics.airframe import ROTOR_COUNT
from sim.physics.motors import EscReport

if TYPE_CHECKING:
    from sim.vehicle import Telemetry

Builder = Callable[[mavlink.MAVLink, "Telemetry", Parameters], mavlink.MAVLink_message]
#: A builder of a message the pymavlink dialect lacks: the (definition, field values) of each
#: message to send now, as many as the message takes (ESC telemetry: one per four ESCs).
ExtraBuilder = Callable[["Telemetry"], list[tuple[MessageSpec, dict[str, object]]]]

#: Message id → its builder.
BUILDERS: dict[int, Builder] = {}
#: Message id → its builder, for the messages of :mod:`sim.mavlink.extra_messages`.
EXTRA_BUILDERS: dict[int, ExtraBuilder] = {}
_ON_REQUEST_ONLY: set[int] = set()

# Motor outputs as PX4 gz SITL's ESC outputs (SIM_GZ_EC_DIS = 0, SIM_GZ_EC_MAX = 1000): command
# 0..1 → 0..1000 in SERVO_OUTPUT_RAW and ACTUATOR_OUTPUT_STATUS; a stopped or disarmed rotor reads 0.
MOTOR_OUTPUT_FULL_SCALE = 1000.0
ESC_BATCH = 4  # ESCs per ESC_STATUS / ESC_INFO
ESC_FRESH_US = 100_000  # ESC_STATUS.hpp: a report older than this goes out as zeros
_TERMINATED_BASE_MODE = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
BUILTIN_CUSTOM_VERSION = b"annpdsim"  # AUTOPILOT_VERSION.flight_custom_version (8 bytes)
_UNKNOWN_COVARIANCE = [math.nan] * 21


def _builds(msg_id: int, streamable: bool = True) -> Callable[[Builder], Builder]:
    """Register a builder for ``msg_id``; ``streamable`` False: on request only, never streamed."""

    def register(builder: Builder) -> Builder:
        BUILDERS[msg_id] = builder
        if not streamable:
            _ON_REQUEST_ONLY.add(msg_id)
        return builder

    return register


def _deg_e7(deg: float) -> int:
    return round(deg * 1e7)


@_builds(mavlink.MAVLINK_MSG_ID_HEARTBEAT)
def heartbeat(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/HEARTBEAT.hpp``: MAV_TYPE, PX4, base mode from the mode and arming, custom mode."""
    if t.system_status == mavlink.MAV_STATE_FLIGHT_TERMINATION:
        base_mode = _TERMINATED_BASE_MODE  # no control mode flag is set in termination (measured: 129)
    else:
        base_mode = px4.base_mode(t.mode.main_mode, t.armed, t.offboard_body_rates)
    return mav.heartbeat_encode(
        int(params.get("MAV_TYPE")), mavlink.MAV_AUTOPILOT_PX4, base_mode, t.mode.custom_mode, t.system_status
    )


@_builds(mavlink.MAVLINK_MSG_ID_SYS_STATUS)
def sys_status(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/SYS_STATUS.hpp``: sensors present/enabled/healthy and the battery.

    MOTOR_OUTPUTS is the motors/ESCs health component (``fillOutComponent``): present (and
    enabled) while ESC telemetry comes, enabled too when unhealthy, healthy unless a health check
    fails on it; PREARM_CHECK is cleared while a health failure keeps the vehicle from arming.
    """
    present = px4.SENSORS_PRESENT
    health = px4.SENSORS_PRESENT
    if not t.sensors_healthy:
        health &= ~(px4.SENSORS_IMU_GPS | mavlink.MAV_SYS_STATUS_PREARM_CHECK)
    if not (t.local_position_valid and t.global_position_valid):
        # No fix fused yet: PX4 reports GPS unhealthy, so MAVSDK's health_all_ok waits for it.
        health &= ~(mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_PREARM_CHECK)
    if not t.motors_present:
        present &= ~mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    enabled = present
    if not t.motors_healthy:
        health &= ~mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        enabled |= mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    if t.health_blocks_arming:
        health &= ~mavlink.MAV_SYS_STATUS_PREARM_CHECK
    # load is not measured: 0 (MAVLink: per mille of the main loop).
    return mav.sys_status_encode(
        present,
        enabled,
        health,
        0,
        round(t.battery_voltage_v * 1000.0),
        round(t.battery_current_a * 100.0),
        round(t.battery_remaining_pct),
        0,
        0,
        0,
        0,
        0,
        0,
    )


@_builds(mavlink.MAVLINK_MSG_ID_ATTITUDE)
def attitude(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/ATTITUDE.hpp``: ZYX Euler angles of the estimate and the body rates."""
    roll, pitch, yaw = px4.euler_from_quaternion(*t.attitude_q_wxyz)
    p, q, r = t.angular_rate_frd_radps
    return mav.attitude_encode(t.time_us // 1000, roll, pitch, yaw, p, q, r)


@_builds(mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION)
def attitude_quaternion(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/ATTITUDE_QUATERNION.hpp``: the estimate's quaternion and body rates."""
    w, x, y, z = t.attitude_q_wxyz
    p, q, r = t.angular_rate_frd_radps
    return mav.attitude_quaternion_encode(t.time_us // 1000, w, x, y, z, p, q, r)


@_builds(mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED)
def local_position_ned(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/LOCAL_POSITION_NED.hpp``: the estimate in local NED (the lockstep sample)."""
    x, y, z = t.position_ned_m
    vx, vy, vz = t.velocity_ned_mps
    return mav.local_position_ned_encode(t.time_us // 1000, x, y, z, vx, vy, vz)


@_builds(mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT)
def global_position_int(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/GLOBAL_POSITION_INT.hpp``: degE7, mm, cm/s, heading in cdeg."""
    vx, vy, vz = t.velocity_ned_mps
    yaw = px4.euler_from_quaternion(*t.attitude_q_wxyz)[2]
    heading_cdeg = round(math.degrees(yaw) * 100.0) % 36000
    return mav.global_position_int_encode(
        t.time_us // 1000,
        _deg_e7(t.lat_deg),
        _deg_e7(t.lon_deg),
        round(t.alt_msl_m * 1000.0),
        round(t.alt_rel_m * 1000.0),
        round(vx * 100.0),
        round(vy * 100.0),
        round(vz * 100.0),
        heading_cdeg,
    )


@_builds(mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW)
def servo_output_raw(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/SERVO_OUTPUT_RAW.hpp``: the six motor outputs, 0..1000 as gz SITL's ESCs."""
    out = [round(u * MOTOR_OUTPUT_FULL_SCALE) for u in t.motor_outputs]
    return mav.servo_output_raw_encode(t.time_us & 0xFFFFFFFF, 0, *out, 0, 0)


@_builds(mavlink.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS)
def actuator_output_status(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/ACTUATOR_OUTPUT_STATUS.hpp``: the output count in ``active``, 32 outputs."""
    actuator = [u * MOTOR_OUTPUT_FULL_SCALE for u in t.motor_outputs] + [0.0] * (32 - ROTOR_COUNT)
    return mav.actuator_output_status_encode(t.time_us, ROTOR_COUNT, actuator)


@_builds(mavlink.MAVLINK_MSG_ID_BATTERY_STATUS)
def battery_status(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/BATTERY_STATUS.hpp``. Cell voltages are not modelled: the pack voltage goes
    in cell 0, the rest UINT16_MAX."""
    voltages = [min(round(t.battery_voltage_v * 1000.0), 0xFFFE)] + [0xFFFF] * 9
    return mav.battery_status_encode(
        0,
        mavlink.MAV_BATTERY_FUNCTION_ALL,
        mavlink.MAV_BATTERY_TYPE_LIPO,
        0x7FFF,
        voltages,
        round(t.battery_current_a * 100.0),
        -1,
        -1,
        round(t.battery_remaining_pct),
        0,
        mavlink.MAV_BATTERY_CHARGE_STATE_OK,
    )


@_builds(mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, streamable=False)
def autopilot_version(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``mavlink_main.cpp`` ``send_autopilot_capabilities``: PX4's capabilities and version.

    flight_custom_version holds PX4's git hash; ours names the build, so that a client can tell the
    built-in vehicle (which stops a failed motor without CA_FAILURE_MODE) from a real PX4.
    """
    return mav.autopilot_version_encode(
        px4.PX4_CAPABILITIES,
        px4.PX4_FLIGHT_SW_VERSION,
        px4.PX4_FLIGHT_SW_VERSION,
        0,
        0,
        list(BUILTIN_CUSTOM_VERSION),
        [0] * 8,
        [0] * 8,
        0,
        0,
        mav.srcSystem,
    )


@_builds(mavlink.MAVLINK_MSG_ID_HOME_POSITION)
def home_position(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/HOME_POSITION.hpp``: home in degE7/mm and local NED, level quaternion."""
    x, y, z = t.home_ned_m
    return mav.home_position_encode(
        _deg_e7(t.home_lat_deg),
        _deg_e7(t.home_lon_deg),
        round(t.home_alt_m * 1000.0),
        x,
        y,
        z,
        [1.0, 0.0, 0.0, 0.0],
        0.0,
        0.0,
        0.0,
        t.time_us,
    )


@_builds(mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE)
def extended_sys_state(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/EXTENDED_SYS_STATE.hpp``: the landed state (no VTOL)."""
    return mav.extended_sys_state_encode(mavlink.MAV_VTOL_STATE_UNDEFINED, int(t.landed_state))


@_builds(mavlink.MAVLINK_MSG_ID_ODOMETRY)
def odometry(mav: mavlink.MAVLink, t: Telemetry, params: Parameters) -> mavlink.MAVLink_message:
    """PX4 ``streams/ODOMETRY.hpp`` for EKF2's output: pose and velocity in local NED
    (child_frame_id follows the velocity frame), variances unknown (NaN)."""
    x, y, z = t.position_ned_m
    vx, vy, vz = t.velocity_ned_mps
    p, q, r = t.angular_rate_frd_radps
    return mav.odometry_encode(
        t.time_us,
        mavlink.MAV_FRAME_LOCAL_NED,
        mavlink.MAV_FRAME_LOCAL_NED,
        x,
        y,
        z,
        list(t.attitude_q_wxyz),
        vx,
        vy,
        vz,
        p,
        q,
        r,
        _UNKNOWN_COVARIANCE,
        _UNKNOWN_COVARIANCE,
        0,
        mavlink.MAV_ESTIMATOR_TYPE_AUTOPILOT,
        0,
    )


def _esc_batches(t: Telemetry) -> list[tuple[int, list[EscReport | None]]]:
    """PX4 ``ESC_STATUS.hpp``/``ESC_INFO.hpp`` (motor order): (first motor index, its four
    reports) of each batch of four ESCs with at least one report younger than 100 ms; a stale
    report or a slot without an ESC is None. Nothing without ESC telemetry."""
    reports = t.esc_reports
    batches: list[tuple[int, list[EscReport | None]]] = []
    if reports is None:
        return batches
    now_us = t.time_us
    for first in range(0, len(reports), ESC_BATCH):
        batch: list[EscReport | None] = [None] * ESC_BATCH
        any_fresh = False
        for j in range(ESC_BATCH):
            if first + j < len(reports):
                report = reports[first + j]
                if report.timestamp_us != 0 and now_us < report.timestamp_us + ESC_FRESH_US:
                    batch[j] = report
                    any_fresh = True
        if any_fresh:
            batches.append((first, batch))
    return batches


def esc_status(t: Telemetry) -> list[tuple[MessageSpec, dict[str, object]]]:
    """ESC_STATUS (291) per batch of four ESCs: rpm, voltage, current as the ESCs report them
    (zeros for a stale report); ``time_usec`` is the time of sending, as PX4."""
    out: list[tuple[MessageSpec, dict[str, object]]] = []
    for first, batch in _esc_batches(t):
        values: dict[str, object] = {
            "index": first,
            "time_usec": t.time_us,
            "rpm": [0 if r is None else r.rpm for r in batch],
            "voltage": [0.0 if r is None else r.voltage_v for r in batch],
            "current": [0.0 if r is None else r.current_a for r in batch],
        }
        out.append((extra_messages.ESC_STATUS, values))
    return out


def esc_info(t: Telemetry) -> list[tuple[MessageSpec, dict[str, object]]]:
    """ESC_INFO (290) per batch of four ESCs: the sample counter, the ESC count, DShot, the
    online bits of the batch, no failure flags or errors, temperatures in cdegC (0 when stale)."""
    out: list[tuple[MessageSpec, dict[str, object]]] = []
    count = 0 if t.esc_reports is None else len(t.esc_reports)
    for first, batch in _esc_batches(t):
        online = 0
        for j, r in enumerate(batch):
            if r is not None and r.online:
                online |= 1 << j
        values: dict[str, object] = {
            "index": first,
            "time_usec": t.time_us,
            "counter": t.esc_counter,
            "count": count,
            "connection_type": extra_messages.ESC_CONNECTION_TYPE_DSHOT,
            "info": online,
            "failure_flags": [0] * ESC_BATCH,
            "error_count": [0] * ESC_BATCH,
            "temperature": [0 if r is None else round(r.temperature_c * 100.0) for r in batch],
        }
        out.append((extra_messages.ESC_INFO, values))
    return out


EXTRA_BUILDERS[extra_messages.ESC_STATUS.msg_id] = esc_status
EXTRA_BUILDERS[extra_messages.ESC_INFO.msg_id] = esc_info

#: Messages a link may stream (SET_MESSAGE_INTERVAL); the others are sent on request only.
STREAMABLE_IDS: frozenset[int] = frozenset((BUILDERS.keys() - _ON_REQUEST_ONLY) | EXTRA_BUILDERS.keys())


def send(link: Link, msg_id: int, telemetry: Telemetry, params: Parameters) -> bool:
    """Build message ``msg_id`` from ``telemetry`` and queue it on ``link``: one message, or as
    many as its :data:`EXTRA_BUILDERS` entry makes (none for ESC telemetry the vehicle lacks).
    False if the vehicle cannot build that message."""
    builder = BUILDERS.get(msg_id)
    if builder is not None:
        link.send(builder(link.mav, telemetry, params))
        return True
    extra_builder = EXTRA_BUILDERS.get(msg_id)
    if extra_builder is None:
        return False
    for spec, values in extra_builder(telemetry):
        link.send_extra(spec, values)
    return True
