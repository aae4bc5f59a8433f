"""The failure monitor: every detector, once per state sample of the mission, beside the status reader.

It reads only what the vehicle says (its texts, events, SYS_STATUS, motor outputs and ESC
telemetry: the link's :class:`~annpd_cli.link.telemetry.VehicleStatus` and last messages) and
what the controller sent, never what annpd commanded the vehicle to do (a mission's scripted
failure, ``annpd fail motor``): the same code path runs on the built-in vehicle as on a real PX4.
Each detector reports its first finding once; the monitor stamps it with the sample's time
(a :class:`~annpd_cli.flight.detection.findings.Detection`), appends its flight.csv token and
keeps it in ``detections`` (in the order found). What to do about one is the runner's
(``response.py``).

Where each detector can look (docs/px4.md, "Motor failure detection"):

- PX4's verdict (``verdict.py``): a PX4 with ESC telemetry and ``FD_ACT_EN`` 1 (PX4 SITL's SIH:
  never, it has no ESC telemetry);
- the motor outputs (``outputs.py``): a motor the autopilot stopped (an injected failure, a motor
  ``CA_FAILURE_MODE`` removed);
- the ESC telemetry (``esc.py``): DShot or UAVCAN ESCs that report;
- the model-free detector (``model_free.py``): every vehicle, from the collective command (the
  attitude controllers' thrust, PID_FCU's motor outputs) and the estimate.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from ...link.telemetry import VehicleStatus
from ...state import Estimate, Quaternion, Vector3
from .esc import EscCheck
from .findings import ESC_TELEMETRY, MODEL_FREE, MOTOR_OUTPUT, PX4_EVENT, PX4_HEALTH, PX4_TEXT, Detection, Finding
from .model_free import THRESHOLD_MPS, HoverCollective, ThrustResidual
from .outputs import MotorOutputs
from .verdict import Px4Verdict

AIRBORNE_HEIGHT_M = 0.5  # the detectors judge a vehicle this high above the ground it started from
_SERVOS = tuple(f"servo{n}_raw" for n in range(1, 17))


def thrust_axis(q_wxyz: Quaternion) -> Vector3:
    """The thrust axis (body −z, up) in local NED of the attitude ``q_wxyz`` (body FRD to NED)."""
    w, x, y, z = q_wxyz
    return (-2.0 * (x * z + w * y), -2.0 * (y * z - w * x), -(1.0 - 2.0 * (x * x + y * y)))


class FailureMonitor:
    """The detectors of one flight, reading ``status`` and ``messages`` (the link's) once per sample.

    :meth:`begin` at mission t = 0 (the vehicle's motor count, where its ground is); then
    :meth:`update` at every sample of the mission.
    """

    def __init__(self, status: VehicleStatus, messages: dict[str, mavlink.MAVLink_message]) -> None:
        self.status = status
        self.messages = messages
        self.detections: list[Detection] = []
        self.verdict = Px4Verdict()
        self.thrust = ThrustResidual()
        self.hover = HoverCollective()
        self.outputs = MotorOutputs(0)
        self.escs = EscCheck(0)
        #: How many texts and events the vehicle had said when the mission began.
        self.texts_at_begin = 0
        self.events_at_begin = 0
        self._ground_z_m = 0.0
        self._last_servo_us = -1
        self._collective: float | None = None

    def report(self) -> dict[str, float | None]:
        """How close the model-free detector came to a detection (its peak sum against its
        threshold, m/s), what it learnt (the rotor drag, 1/s; PID_FCU's hover collective): for
        meta.json, so that a fault-free flight's margin can be measured."""
        return {
            "model_free_peak_mps": self.thrust.peak_mps,
            "model_free_threshold_mps": THRESHOLD_MPS,
            "model_free_drag_per_s": self.thrust.drag_per_s,
            "model_free_hover_collective": self.hover.value,
        }

    def begin(self, motors: int, ground_z_m: float) -> None:
        """Mission t = 0: a vehicle of ``motors`` motors, on the ground at ``ground_z_m`` (NED z)."""
        self.outputs = MotorOutputs(motors)
        self.escs = EscCheck(motors)
        self._ground_z_m = ground_z_m
        self.texts_at_begin, self.events_at_begin = len(self.status.status_texts), len(self.status.events)
        self.verdict.begin(self.texts_at_begin, self.events_at_begin)
        servo = self.messages.get("SERVO_OUTPUT_RAW")
        if servo is not None:  # armed at zero thrust: the outputs read their stopped value
            self.outputs.observe_disarmed([getattr(servo, name) for name in _SERVOS])

    def update(
        self,
        t_s: float,
        estimate: Estimate,
        thrust: float | None,
        hover_thrust: float | None,
        flying: bool,
        tokens: list[str],
    ) -> list[Detection]:
        """The sample of mission time ``t_s``: ``estimate``, the thrust the controller sent and its
        hover thrust (None for PID_FCU, whose thrust is PX4's), ``flying``: the controller is in
        charge and has not met the ground. Returns the new detections (their tokens appended)."""
        status = self.status
        airborne = (
            flying
            and status.armed
            and status.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR
            and self._ground_z_m - estimate.position_ned_m[2] > AIRBORNE_HEIGHT_M
        )
        found: list[Detection] = []
        self._note(PX4_EVENT, self.verdict.check_events(status.events), t_s, estimate, found)
        self._note(PX4_TEXT, self.verdict.check_texts(status.status_texts), t_s, estimate, found)
        sys_status = self.messages.get("SYS_STATUS")
        if sys_status is not None:
            health = self.verdict.check_health(
                sys_status.onboard_control_sensors_present,
                sys_status.onboard_control_sensors_enabled,
                sys_status.onboard_control_sensors_health,
            )
            self._note(PX4_HEALTH, health, t_s, estimate, found)
        self._read_outputs(estimate, airborne, t_s, found)
        if status.escs:
            self._note(ESC_TELEMETRY, self.escs.check(estimate.t_s, status.escs, airborne), t_s, estimate, found)
        self._model_free(t_s, estimate, thrust, hover_thrust, airborne, found)
        for detection in found:
            tokens.append(f"failure_detected:{detection.by}{detection.motor_suffix}")
        return found

    def _note(self, by: str, finding: Finding | None, t_s: float, estimate: Estimate, found: list[Detection]) -> None:
        if finding is None or any(d.by == by for d in self.detections):
            return
        detection = Detection(by, round(estimate.t_s * 1000.0), t_s, finding.motor, finding.detail)
        self.detections.append(detection)
        found.append(detection)

    def _read_outputs(self, estimate: Estimate, airborne: bool, t_s: float, found: list[Detection]) -> None:
        """A new SERVO_OUTPUT_RAW: the collective (its mean) and a motor whose output stopped."""
        servo = self.messages.get("SERVO_OUTPUT_RAW")
        if servo is None or servo.time_usec == self._last_servo_us or not self.outputs.motors:
            return
        self._last_servo_us = servo.time_usec
        outputs = self.outputs.normalised([getattr(servo, name) for name in _SERVOS])
        self._collective = sum(outputs) / len(outputs)
        self._note(
            MOTOR_OUTPUT, self.outputs.check_stopped(servo.time_usec * 1e-6, outputs, airborne), t_s, estimate, found
        )

    def _model_free(
        self,
        t_s: float,
        estimate: Estimate,
        thrust: float | None,
        hover_thrust: float | None,
        airborne: bool,
        found: list[Detection],
    ) -> None:
        axis = thrust_axis(estimate.attitude_q_wxyz)
        vn, ve, vd = estimate.velocity_ned_mps
        along = vn * axis[0] + ve * axis[1] + vd * axis[2]
        cos_tilt = -axis[2]
        collective, hover = thrust, hover_thrust
        if thrust is None and self._collective is not None:  # PID_FCU: PX4's outputs, and their hover level
            collective = self._collective
            if airborne:
                self.hover.update(estimate.t_s, collective, cos_tilt, -vd, along, self.thrust.sum_mps > 0.0)
            hover = self.hover.value
        if self.thrust.update(estimate.t_s, -vd, cos_tilt, along, collective, hover, airborne):
            finding = Finding(
                None,
                f"the climb rate fell {self.thrust.sum_mps:.2f} m/s short of what the collective command gives",
            )
            self._note(MODEL_FREE, finding, t_s, estimate, found)
