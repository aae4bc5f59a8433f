"""What the vehicle says, read once per state sample: its heartbeat state and its STATUSTEXTs.

The link keeps the vehicle's status as it arrives (:class:`~annpd_cli.link.VehicleStatus`); the
reader turns it into what the flight loop uses: the mode and armed state, whether the land
detector says ON_GROUND, and the motors someone else stopped or restored. A failure injected by
someone else (``annpd fail motor`` from another terminal) shows only in the vehicle's STATUSTEXT:
the built-in vehicle says "Failure injected: motor N off" (or "ok", or "all motors"); motor
outputs cannot tell a stopped rotor from one commanded to zero. A monitor of failures annpd did
not cause (PX4's events, SYS_STATUS health, failsafe modes, ESC telemetry) reads the same status
beside it.
"""

from __future__ import annotations

import re

from pymavlink.dialects.v20 import common as mavlink

from ..link.telemetry import VehicleStatus, landed_state_name

_FAILURE_TEXT = re.compile(r"Failure injected: (?:motor (\d+)|(all motors)) (off|ok)")
DEFAULT_MOTORS = 6  # "all motors" when the vehicle's motor count is not known (the Y6)


class StatusReader:
    """Reads ``status`` (the link's, updated as messages arrive) for one flight; ``failed_motors``
    is the flight's set of motors off, which :meth:`read_texts` updates."""

    def __init__(self, status: VehicleStatus, failed_motors: set[int]) -> None:
        self.status = status
        self.failed_motors = failed_motors
        #: How many motors "all motors" means (the vehicle's, once its parameters are read).
        self.motor_count = DEFAULT_MOTORS
        self._texts_seen = 0

    @property
    def on_ground(self) -> bool:
        """The vehicle's land detector says ON_GROUND (EXTENDED_SYS_STATE)."""
        return self.status.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND

    @property
    def landed_state_name(self) -> str:
        """The land detector's state in words (``ON_GROUND``, ``IN_AIR``, ...)."""
        return landed_state_name(self.status.landed_state)

    def read_texts(self, tokens: list[str]) -> None:
        """The vehicle's STATUSTEXTs since the last call (every one since connect, the first time):
        a motor that it says was stopped or restored, and that ``failed_motors`` does not show so
        yet, changes there and appends ``motor_failure:N`` or ``motor_restore:N`` to ``tokens``."""
        texts = self.status.status_texts
        while self._texts_seen < len(texts):
            _, text = texts[self._texts_seen]
            self._texts_seen += 1
            match = _FAILURE_TEXT.search(text)
            if match is None:
                continue
            motors = range(1, self.motor_count + 1) if match[2] else (int(match[1]),)
            for motor in motors:
                if match[3] == "off" and motor not in self.failed_motors:
                    self.failed_motors.add(motor)
                    tokens.append(f"motor_failure:{motor}")
                elif match[3] == "ok" and motor in self.failed_motors:
                    self.failed_motors.discard(motor)
                    tokens.append(f"motor_restore:{motor}")
