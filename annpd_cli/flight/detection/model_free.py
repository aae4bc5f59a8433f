"""The model-free detector: the vertical acceleration the collective command should give, and does not.

A rotor that stops takes its share of the lift with it while the collective command stays what it
was, so the vehicle climbs less than that command should make it climb, and keeps doing so while
the controller raises the command (the paper's Fig 10: the vertical output steps up at the
failure). Nothing here models the vehicle beyond what every multirotor controller already learns:

- the hover collective ``h`` (the command that holds the vehicle level): the attitude
  controllers' own learnt hover thrust, taken :data:`HOVER_LAG_S` late so that a failure cannot
  hide in the estimate while the estimator learns it; for PID_FCU, whose thrust is PX4's, the
  autopilot's mean motor output, learnt here in slow level flight (:class:`HoverCollective`);
- the rotors' in-plane drag, which lifts a vehicle tilted into its motion and pushes one tilted
  against it down (PX4's EKF2 fuses the same "rotor momentum drag", EKF2_MCOEF): one coefficient,
  learnt by least squares in fault-free flight.

Each state sample the residual between the vertical acceleration measured (the estimate's
vertical velocity, differenced) and the one predicted from the previous sample's command,

    a_pred = g·(c/h)·cosθ − g + k_drag·√(c/h)·(v·t̂)·cosθ      (θ the tilt, t̂ the thrust axis),

feeds a one-sided CUSUM of the deficit: S ← max(0, S − (a_meas − a_pred)·dt − :data:`DRIFT_MPS2`·dt),
a failure once S exceeds :data:`THRESHOLD_MPS` (a velocity: the climb rate lost beyond the
drift). Thresholds, from 60 fault-free paper flights (seeds 1-20, 5 m/s wind, light turbulence,
each controller) and rotor failures in take-off, dash and mapping: in fault-free flight the
windowed residual never fell below −1.7 m/s² and S peaked at 0.17 m/s; a failure makes the
residual −2 to −5 m/s² for seconds.

It sees only what changes the vertical force. For PID_FCU it reads the motor outputs, so a motor
the autopilot itself stopped (its output at zero) leaves no deficit there: that one the motor
outputs report (``outputs.py``).
"""

from __future__ import annotations

import math
from collections import deque

G_MPS2 = 9.80665
DRIFT_MPS2 = 2.0  # a deficit up to this is flight (the worst fault-free one: 1.7 m/s²)
THRESHOLD_MPS = 0.5  # the deficit beyond the drift, integrated: 3x the fault-free peak
HOVER_LAG_S = 1.0  # how late the controller's hover thrust is taken
MAX_GAP_S = 0.5  # samples further apart restart the sum (a link hiccup)
DRAG_TAU_S = 5.0  # the drag regression's memory
DRAG_MIN_EVIDENCE = 5.0  # ∫(regressor)² dt, (m/s)²·s, before the learnt drag is used (a few seconds of 3 m/s)
LEARN_WHILE_BELOW_MPS = 0.05  # the drag is learnt only while S is about zero (no failure building up)


class ThrustResidual:
    """The CUSUM of the vertical thrust deficit (module docstring); :meth:`update` once per sample.

    ``learn_drag`` False leaves the rotor drag out (zero): how the detector fares without it.
    """

    def __init__(self, learn_drag: bool = True) -> None:
        self.learn_drag = learn_drag
        self.sum_mps = 0.0
        #: The largest ``sum_mps`` so far (how close a flight came to a detection).
        self.peak_mps = 0.0
        self.drag_per_s = 0.0
        self.detected = False
        self._drag_num = 0.0
        self._drag_den = 0.0
        self._hover_history: deque[tuple[float, float]] = deque()
        self._previous: tuple[float, float, float, float, float] | None = None  # t, v_up, cos, along, c/h

    def update(
        self,
        t_s: float,
        v_up_mps: float,
        cos_tilt: float,
        v_along_thrust_mps: float,
        collective: float | None,
        hover: float | None,
        active: bool,
    ) -> bool:
        """One state sample at vehicle time ``t_s``: the estimate's climb rate ``v_up_mps``, the
        tilt's cosine and the velocity along the thrust axis (m/s, of the vehicle's attitude), the
        collective command now sent (0..1, None: none) and the hover collective now known (None:
        not yet); ``active``: the vehicle flies clear of the ground. True at the sample the sum
        first exceeds :data:`THRESHOLD_MPS` (latched after)."""
        hover_then = self._hover_then(t_s, hover)
        previous = self._previous
        self._previous = None
        if collective is not None and hover_then is not None and hover_then > 0.0:
            self._previous = (t_s, v_up_mps, cos_tilt, v_along_thrust_mps, collective / hover_then)
        if previous is None or not active or not 0.0 < t_s - previous[0] <= MAX_GAP_S:
            self.sum_mps = 0.0
            return False
        t0, v0, cos0, along0, ratio = previous
        dt = t_s - t0
        regressor = math.sqrt(max(ratio, 0.0)) * along0 * cos0
        predicted_mps2 = G_MPS2 * (ratio * cos0 - 1.0) + self.drag_per_s * regressor
        residual_mps2 = (v_up_mps - v0) / dt - predicted_mps2
        self.sum_mps = max(0.0, self.sum_mps - (residual_mps2 + DRIFT_MPS2) * dt)
        self.peak_mps = max(self.peak_mps, self.sum_mps)
        if self.learn_drag and self.sum_mps < LEARN_WHILE_BELOW_MPS:
            self._learn_drag(residual_mps2 + self.drag_per_s * regressor, regressor, dt)
        if self.detected or self.sum_mps <= THRESHOLD_MPS:
            return False
        self.detected = True
        return True

    def _hover_then(self, t_s: float, hover: float | None) -> float | None:
        """The hover collective of :data:`HOVER_LAG_S` ago (the oldest known, early on)."""
        history = self._hover_history
        if hover is not None:
            history.append((t_s, hover))
        while len(history) > 1 and history[1][0] <= t_s - HOVER_LAG_S:
            history.popleft()
        return history[0][1] if history else None

    def _learn_drag(self, residual_without_drag_mps2: float, regressor: float, dt_s: float) -> None:
        """One step of the exponentially forgetting least-squares fit of the drag coefficient."""
        forget = math.exp(-dt_s / DRAG_TAU_S)
        self._drag_num = forget * self._drag_num + regressor * residual_without_drag_mps2 * dt_s
        self._drag_den = forget * self._drag_den + regressor * regressor * dt_s
        if self._drag_den > DRAG_MIN_EVIDENCE:
            self.drag_per_s = self._drag_num / self._drag_den


HOVER_TAU_S = 3.0  # the hover collective's memory
HOVER_SLOW_MPS = 3.0  # learnt only below this speed along the thrust axis (the drag is small there) ...
HOVER_STEADY_MPS2 = 1.0  # ... and this vertical acceleration
ACCEL_WINDOW_S = 0.2  # the vertical acceleration over this much vehicle time


class HoverCollective:
    """The collective that holds the vehicle level, learnt from the motor outputs (for PID_FCU):
    c·cosθ / (1 + a_up/g) in slow, steady flight, filtered over :data:`HOVER_TAU_S`; it stops
    learning while ``hold`` (the deficit sum is building up)."""

    def __init__(self) -> None:
        self.value: float | None = None
        self._climb: deque[tuple[float, float]] = deque()
        self._t_s = -math.inf

    def update(
        self, t_s: float, collective: float, cos_tilt: float, v_up_mps: float, v_along_thrust_mps: float, hold: bool
    ) -> None:
        """One in-flight sample at vehicle time ``t_s`` (the same quantities as :meth:`ThrustResidual.update`)."""
        climb = self._climb
        climb.append((t_s, v_up_mps))
        while len(climb) > 1 and climb[1][0] <= t_s - ACCEL_WINDOW_S:
            climb.popleft()
        t0, v0 = climb[0]
        accel_mps2 = (v_up_mps - v0) / (t_s - t0) if t_s > t0 else 0.0
        dt_s, self._t_s = t_s - self._t_s, t_s
        estimate = collective * cos_tilt / (1.0 + accel_mps2 / G_MPS2)
        if self.value is None:
            self.value = estimate
        elif not hold and abs(v_along_thrust_mps) < HOVER_SLOW_MPS and abs(accel_mps2) < HOVER_STEADY_MPS2:
            self.value += (estimate - self.value) * min(1.0, dt_s / HOVER_TAU_S)
