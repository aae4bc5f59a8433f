"""The control step's guard, the same for every controller: a step that raises, returns what cannot
be sent, hangs or takes longer than its budget.

First the guard on its own (a ControlStep and controllers that fail, no link), then one short
flight on the built-in vehicle for each way a controller of one's own can fail (loaded from
tests/support_controllers.py by its path, as a user would): the flight ends landed by the
autopilot, or in its offboard-loss failsafe after a hang, with one line that names the fault and
the step, a complete log and exit 1.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import pytest
from support_cli import annpd
from support_files import write_short_mission

from annpd_cli.control import Setpoint, make_controller
from annpd_cli.flight.control_step import ControlStep, unsendable
from annpd_cli.flightlog import read_flight_csv
from annpd_cli.state import Estimate, Reference

HERE = Estimate(10.0, (0.0, 0.0, -2.0), (0.0, 0.0, 0.0))
THERE = Reference((0.0, 0.0, -2.0), yaw_rad=0.3)
LEVEL = (1.0, 0.0, 0.0, 0.0)
SUPPORT = "tests/support_controllers.py"


class Scripted:
    """Answers each step with the next of ``answers`` (a Setpoint, or an exception to raise, or a
    number of seconds to sleep before the last good answer)."""

    def __init__(self, *answers) -> None:
        self.answers = list(answers)
        self.calls = 0

    def reset(self) -> None:
        pass

    def update(self, t_s, reference, estimate):
        self.calls += 1
        answer = self.answers.pop(0)
        if isinstance(answer, BaseException):
            raise answer
        if isinstance(answer, float):
            time.sleep(answer)
            return GOOD
        return answer


GOOD = Setpoint("attitude", attitude_q_wxyz=LEVEL, thrust=0.4, yaw_rad=0.1, hover_thrust=0.35)


def _guarded(controller, kind: str = "attitude", **options) -> ControlStep:
    step = ControlStep(None, kind, **options)
    step.start(controller, 0.5)
    return step


def test_a_step_that_raises_is_a_fault_and_the_safe_setpoint_holds_level_at_the_hover_thrust():
    controller = Scripted(GOOD, RuntimeError("boom\nsecond line"), GOOD)
    step = _guarded(controller)
    assert step.update(1.0, THERE, HERE) is GOOD and step.fault is None
    safe = step.update(1.02, THERE, HERE)
    step.stop()
    assert (step.fault.step, step.fault.t_s, step.fault.reason) == (2, 1.02, "raised RuntimeError: boom second line")
    assert not step.fault.hung
    # Level, the last good yaw, at the hover thrust the controller last used; the fault logged.
    assert safe.kind == "attitude" and safe.thrust == 0.35 and safe.yaw_rad == 0.1
    assert safe.attitude_q_wxyz == pytest.approx((math.cos(0.05), 0.0, 0.0, math.sin(0.05)))
    assert safe.fault == step.fault.reason
    assert step.update(1.04, THERE, HERE) == safe and controller.calls == 2  # never called again


@pytest.mark.parametrize(
    ("answer", "kind", "words"),
    [
        (Setpoint("attitude", attitude_q_wxyz=LEVEL, thrust=math.nan), "attitude", "non-finite thrust"),
        (Setpoint("attitude", attitude_q_wxyz=(math.inf, 0, 0, 0), thrust=0.4), "attitude", "not a unit quaternion"),
        (Setpoint("attitude", attitude_q_wxyz=(0.5, 0, 0, 0), thrust=0.4), "attitude", "not a unit quaternion"),
        (Setpoint("attitude", attitude_q_wxyz=LEVEL, thrust=1.5), "attitude", "thrust 1.5, outside 0..1"),
        (Setpoint("attitude"), "attitude", "without attitude_q_wxyz and thrust"),
        (Setpoint("attitude", attitude_q_wxyz=LEVEL, thrust=0.4, yaw_rad=math.nan), "attitude", "yaw_rad"),
        (Setpoint("position", position_ned_m=(0.0, math.nan, 0.0)), "position", "non-finite position_ned_m"),
        (Setpoint("position", velocity_ned_mps=(math.inf, 0.0, 0.0)), "position", "non-finite velocity_ned_mps"),
        (Setpoint("position", position_ned_m=(0.0, 0.0, 0.0)), "attitude", "'position' setpoint, not the 'attitude'"),
        ("nothing", "attitude", "returned str, not a Setpoint"),
    ],
)
def test_what_cannot_be_sent_is_a_fault_that_says_what(answer, kind, words):
    assert words in unsendable(answer, kind)
    step = _guarded(Scripted(answer), kind)
    safe = step.update(1.0, THERE, HERE)
    step.stop()
    assert step.fault is not None and words in step.fault.reason and step.fault.step == 1
    # Before any good step: level at the vehicle's hover thrust, or hold where it is.
    if kind == "attitude":
        assert (safe.thrust, safe.yaw_rad) == (0.5, 0.3)
    else:
        assert safe.position_ned_m is None and safe.velocity_ned_mps == (0.0, 0.0, 0.0)


def test_the_built_in_controllers_pass_the_same_guard():
    for name in ("annpd", "pid", "fcu"):
        controller = make_controller(name, 0.4, seed=1)
        step = _guarded(controller, "position" if name == "fcu" else "attitude")
        for k in range(50):
            setpoint = step.update(k * 0.02, THERE, HERE)
        step.stop()
        assert step.fault is None and unsendable(setpoint, step.setpoint_kind) is None, name
        assert step.timing.steps == 50


def test_a_step_that_does_not_return_is_stopped_and_nothing_more_is_sent():
    step = _guarded(Scripted(GOOD, 3600.0), hang_after_s=0.3)
    step.update(1.0, THERE, HERE)
    started = time.monotonic()
    assert step.update(1.02, THERE, HERE) is None  # the watchdog stopped the sleep
    step.stop()
    assert time.monotonic() - started < 5.0
    assert step.fault.hung and step.fault.step == 2 and "had not returned after 0.3 s" in step.fault.reason
    assert step.update(1.04, THERE, HERE) is None


def test_ctrl_c_in_a_step_is_no_fault_and_leaves_the_watchdog_nothing_to_stop():
    step = _guarded(Scripted(KeyboardInterrupt()), hang_after_s=0.3)
    with pytest.raises(KeyboardInterrupt):
        step.update(1.0, THERE, HERE)
    time.sleep(0.5)  # past the hang time: a watchdog still watching the step would signal now
    step.stop()
    assert step.fault is None


def test_steps_over_their_budget_are_counted_with_the_slowest():
    step = _guarded(Scripted(GOOD, 0.03, GOOD, 0.05), budget_s=0.02)
    for k in range(4):
        step.update(k * 0.02, THERE, HERE)
    step.stop()
    timing = step.timing
    assert (timing.steps, timing.over_budget, timing.first_over_step, timing.worst_step) == (4, 2, 2, 4)
    assert 0.05 <= timing.worst_s < 1.0 and step.fault is None


def _fly(tmp_path: Path, controller: str, *args: str, timeout_s: float = 180.0):
    done = annpd(
        "fly", write_short_mission(tmp_path), "--controller", f"{SUPPORT}:{controller}", "--quiet",
        "--log-dir", tmp_path / "logs", *args,
        timeout_s=timeout_s,
    )  # fmt: skip
    (log_dir,) = (tmp_path / "logs").iterdir()
    return done, log_dir


def _error_lines(stderr: str) -> list[str]:
    """annpd's error lines, without its warnings (the one about a core run from its source, say)."""
    return [
        text for text in stderr.splitlines() if text.startswith("annpd: ") and not text.startswith("annpd: warning")
    ]


def _intact(log_dir: Path) -> tuple[dict, object]:
    """The log's summary and rows, each file complete (the rows read back whole, the tlog written)."""
    rows = read_flight_csv(log_dir)
    assert not rows.truncated and rows.n_rows > 100
    assert (log_dir / "telemetry.tlog").stat().st_size > 10_000
    return json.loads((log_dir / "summary.json").read_text()), rows


@pytest.mark.parametrize(
    ("controller", "words"),
    [("RaisesAtStep", "raised RuntimeError: boom at step 100"), ("NanAtStep", "returned a non-finite thrust (nan)")],
)
def test_a_controller_that_fails_in_flight_is_landed_by_the_autopilot(tmp_path, controller, words):
    done, log_dir = _fly(tmp_path, controller, "--speed", "max")
    assert done.returncode == 1, done.stderr[-2000:]
    (line,) = _error_lines(done.stderr)
    assert line.startswith("annpd: controller fault at step 100 (t = 1.98 s): ") and words in line, line
    assert line.endswith(f"; the vehicle landed in AUTO.LAND; log in {log_dir}")
    summary, rows = _intact(log_dir)
    assert summary["controller_fault"]["step"] == 100 and words in summary["controller_fault"]["reason"]
    assert summary["landed"] and not summary["crashed"] and not summary["completed"]
    assert summary["controller_fault"]["t_s"] == pytest.approx(99 * 0.02, abs=0.021)  # t = 0 is step 1
    events = [e["event"] for e in summary["events"]]
    assert events.index("controller_fault:100") < events.index("touchdown")
    # The autopilot flew it down: AUTO.LAND after the fault, disarmed at the end of the log.
    fault_row = int(next(i for i, e in enumerate(rows["event"]) if "controller_fault" in e))
    assert "AUTO.LAND" in set(rows["mode"][fault_row:]) and not rows["armed"][-1]
    assert rows["phase_type"][fault_row] == "hover"  # it landed where it was, before the land phase


def test_a_controller_that_hangs_leaves_the_vehicle_to_its_offboard_loss_failsafe(tmp_path):
    """At real time, as on PX4: the setpoints stop with the hung step, the vehicle's failsafe
    (COM_OBL_RC_ACT 0: hold position) takes over, annpd says so and exits."""
    done, log_dir = _fly(tmp_path, "HangsAtStep", "--speed", "1", timeout_s=120.0)
    assert done.returncode == 1, done.stderr[-2000:]
    (line,) = _error_lines(done.stderr)
    assert line.startswith("annpd: controller fault at step 50 (t = 0.98 s): hung") and "hung" in line, line
    assert "the vehicle's offboard-loss failsafe took over: it is in POSCTL" in line
    rows = read_flight_csv(log_dir)
    fault_row = int(next(i for i, e in enumerate(rows["event"]) if "controller_fault:50" in e))
    # No setpoint after the hung step, and the vehicle left OFFBOARD on its own about 1 s later.
    after = slice(fault_row + 1, None)
    assert all(math.isnan(x) for x in rows["sp_thrust"][after])
    left = fault_row + int(next(i for i, mode in enumerate(rows["mode"][fault_row:]) if mode != "OFFBOARD"))
    assert rows["mode"][left] == "POSCTL" and rows["armed"][left]
    waited_s = (rows["time_boot_ms"][left] - rows["time_boot_ms"][fault_row]) / 1000.0
    assert 0.9 <= waited_s <= 2.5, waited_s  # COM_OF_LOSS_T, 1 s, and the heartbeat that shows it
    summary = json.loads((log_dir / "summary.json").read_text())
    assert summary["controller_fault"]["step"] == 50 and not summary["completed"]


def test_a_step_slower_than_its_budget_is_reported(tmp_path):
    done, log_dir = _fly(tmp_path, "SlowSteps", "--speed", "max")
    assert done.returncode == 0, done.stderr[-2000:]
    assert "took longer than its budget of 20 ms (the control period at real time)" in done.stderr
    timing = json.loads((log_dir / "meta.json").read_text())["control_timing"]
    assert timing["budget_s"] == 0.02 and timing["over_budget"] >= timing["steps"] // 20 - 1
    assert timing["first_over_step"] == 20 and timing["worst_s"] >= 0.03
