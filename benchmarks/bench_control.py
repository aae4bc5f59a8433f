"""Time one control step: the built-in controllers, the control step's guard around them, and a
pure-Python controller of one's own (the SE(3) example) with and without what annpd does for it.

Run by hand: ``.venv/bin/python benchmarks/bench_control.py``. Each line is the best-of-REPEATS
mean time of one ``update`` over a 20 s hover-and-move sequence (1000 samples at 50 Hz):

- PD alone (``PidPosController`` with the integrator off), PID_pos, ANN-PD with the authors'
  hidden layer and with the logistic one: the controllers as the flight loop gets them (goal:
  ANN-PD ≤ 2× PD);
- the same through ``ControlStep.update``, the guard every controller flies behind (two clock
  reads, the output's checks): what it adds per step;
- the SE(3) example (``examples/se3``) called directly, behind annpd's plug-in adapter (the
  hover-thrust estimate updated and fed back, its four log columns taken) and behind the guard:
  what a pure-Python plug-in costs per step.
"""

from __future__ import annotations

import math
import sys
import timeit
from dataclasses import replace
from pathlib import Path

from annpd_cli.control import AnnPdGains, ControllerGains, PidPosGains, PositionController, make_controller
from annpd_cli.flight.control_step import ControlStep
from annpd_cli.flight.limits import VehicleLimits
from annpd_cli.plugin.adapters import build
from annpd_cli.plugin.context import make_context
from annpd_cli.plugin.registry import find_controller
from annpd_cli.state import Estimate, Reference

HOVER_THRUST = 0.4
N_SAMPLES = 1000
REPEATS = 7
RATE_HZ = 50.0
SE3 = Path(__file__).resolve().parents[1] / "examples" / "se3" / "annpd_se3" / "controller.py"


def _inputs() -> list[tuple[float, Reference, Estimate]]:
    """A 20 s hover-and-move sequence of (t_s, reference, estimate), precomputed."""
    out = []
    for k in range(N_SAMPLES):
        t = k / RATE_HZ
        ref = Reference((5.0 * math.sin(0.3 * t), -2.0, -3.0), yaw_rad=0.2 * t)
        est = Estimate(
            t,
            (5.0 * math.sin(0.3 * t - 0.2), -2.0 + 0.3 * math.cos(t), -3.0 + 0.1 * math.sin(2 * t)),
            (1.5 * math.cos(0.3 * t - 0.2), -0.3 * math.sin(t), 0.2 * math.cos(2 * t)),
        )
        out.append((t, ref, est))
    return out


def time_per_step_us(controller: PositionController, inputs, guarded: bool = False, kind: str = "attitude") -> float:
    """Best-of-REPEATS mean time of one step in microseconds: ``controller.update``, or
    ``ControlStep.update`` around it (``guarded``; the watchdog off: no main-thread signal here)."""
    step = ControlStep(None, kind, budget_s=1.0 / RATE_HZ)
    step.controller = controller
    update = step.update if guarded else controller.update

    def run() -> None:
        controller.reset()
        step.fault = None
        for t, ref, est in inputs:
            update(t, ref, est)

    best_s = min(timeit.repeat(run, number=1, repeat=REPEATS))
    return best_s / len(inputs) * 1e6


def _builtin(name: str, gains: ControllerGains) -> PositionController:
    return make_controller(name, HOVER_THRUST, gains, seed=0 if name == "annpd" else None)


def _se3() -> tuple[PositionController, PositionController]:
    """The SE(3) example as it declares itself, and as annpd flies it (behind the adapter)."""
    info = find_controller(f"{SE3}:Se3Controller")
    vehicle = VehicleLimits.from_params({"MPC_THR_HOVER": HOVER_THRUST, "MPC_TILTMAX_AIR": 50.0})
    context, gains = make_context(info, info.default_gains(), vehicle, RATE_HZ, 1, None)
    return info.factory(context, gains), build(info, context, gains)


def main() -> None:
    """Print the per-step times and their ratios."""
    inputs = _inputs()
    defaults = AnnPdGains()
    logistic = replace(
        defaults,
        ann_xy=replace(defaults.ann_xy, hidden="logistic"),
        ann_z=replace(defaults.ann_z, hidden="logistic"),
    )
    rows = (
        ("PD alone", "pid", PidPosGains(integrator="none")),
        ("PID_pos", "pid", PidPosGains()),
        ("ANN-PD (code layer)", "annpd", defaults),
        ("ANN-PD (logistic)", "annpd", logistic),
    )
    pd_us = 0.0
    for label, name, gains in rows:
        direct = time_per_step_us(_builtin(name, gains), inputs)
        guarded = time_per_step_us(_builtin(name, gains), inputs, guarded=True)
        pd_us = pd_us or direct
        print(
            f"{label:22s} {direct:7.2f} us/step  ratio to PD {direct / pd_us:4.2f}x  "
            f"guarded {guarded:7.2f} us/step (+{guarded - direct:5.2f})"
        )
    fcu, fcu_guarded = (time_per_step_us(_builtin("fcu", None), inputs, g, "position") for g in (False, True))
    print(f"{'PID_FCU':22s} {fcu:7.2f} us/step                    guarded {fcu_guarded:7.2f} us/step")
    raw, adapted = _se3()
    se3_us = time_per_step_us(raw, inputs)
    adapted_us = time_per_step_us(adapted, inputs)
    guarded_us = time_per_step_us(adapted, inputs, guarded=True)
    print(
        f"{'SE(3) plug-in (Python)':22s} {se3_us:7.2f} us/step  behind the adapter {adapted_us:7.2f}  "
        f"and the guard {guarded_us:7.2f} us/step ({guarded_us / (1e6 / RATE_HZ) * 100:.2f} % of the 20 ms budget)"
    )


if __name__ == "__main__":
    sys.exit(main())
