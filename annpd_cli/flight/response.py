"""What a flight does once it detects a motor failure: the mission's ``[failure]`` response.

``continue`` flies the plan on (the paper's flight: Table 1 stays comparable); ``divert`` abandons
the rest of the plan for the secure site (the land phase's site): climb to the response's
altitude (or hold a higher one), fly there at its speed, hold, land; ``land`` holds where the
vehicle is and lands there. Either new plan starts where the vehicle is when the failure is
detected (``mission.plan.response_plan``); the runner replaces its plan with it and hands it to
the landing monitor and the event scheduler. A detection by the model-free detector alone only
warns when the mission says ``model_free = "warn"``; the response then waits for a trusted one.
Once the plan's land phase has begun there is nothing left to change: the vehicle is landing.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..mission import Mission, Plan
from ..mission.model import Land
from ..mission.plan import response_plan
from ..state import Vector3
from .detection import Detection
from .detection.findings import NAMES


@dataclass(frozen=True)
class Response:
    """What the flight does about ``detection``: ``action`` (``continue``, ``divert``, ``land`` or
    ``warn``) and the plan it flies from now on (None: the one it had)."""

    action: str
    detection: Detection
    plan: Plan | None

    def describe(self) -> str:
        """One line for the live view and ``fly``'s output."""
        words = {
            "continue": "the mission flies its plan on",
            "divert": "diverting to the secure site",
            "land": "landing where it is",
            "warn": "the mission acts only on a detection it trusts: flying on",
        }
        return f"{words[self.action]} (the response to {NAMES[self.detection.by]})"


class FailureResponder:
    """The ``[failure]`` response of ``mission``, given once (a warning does not count)."""

    def __init__(self, mission: Mission) -> None:
        self.mission = mission
        self.responded = False

    def respond(self, detection: Detection, plan: Plan, position_ned_m: Vector3) -> Response | None:
        """The response to ``detection`` at the mission time it was made, the vehicle at
        ``position_ned_m``; None once the flight has responded."""
        if self.responded:
            return None
        config = self.mission.failure
        if not detection.trusted and config.model_free == "warn":
            return Response("warn", detection, None)
        self.responded = True
        land_start_s = plan.phases[-1].t_start_s
        if config.response == "continue" or detection.t_s >= land_start_s:
            return Response("continue", detection, None)
        land = self.mission.phases[-1]
        assert isinstance(land, Land)  # the loader insists on it
        site = plan.landing_site_ned_m
        divert = config.response == "divert"
        altitude_m = config.altitude_m
        if altitude_m is None:  # the altitude the plan approaches the site at
            altitude_m = -plan.reference(land_start_s).position_ned_m[2]
        new_plan = response_plan(
            plan,
            detection.t_s,
            position_ned_m,
            (site[0], site[1]) if divert else None,
            altitude_m=altitude_m,
            speed_mps=config.speed_mps,
            hover_s=config.hover_s,
            descent_mps=land.descent_mps,
            smooth_limits=self.mission.smooth_limits,
            limits=self.mission.limits,
        )
        return Response(config.response, detection, new_plan)
