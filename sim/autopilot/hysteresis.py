"""PX4's ``systemlib::Hysteresis`` (``src/lib/hysteresis/hysteresis.cpp``), shared by the land
detector and the failure detector."""

from __future__ import annotations


class Hysteresis:
    """A boolean that takes a requested new value only after the request has held for the time set
    for leaving the current value (0: at once): ``time_from_false_us`` to become true,
    ``time_from_true_us`` to become false (PX4's ``set_hysteresis_time_from``: set them any time)."""

    __slots__ = ("_changed_at_us", "_requested", "state", "time_from_false_us", "time_from_true_us")

    def __init__(self, initial: bool, time_from_false_us: int = 0, time_from_true_us: int = 0) -> None:
        self.state = initial
        self._requested = initial
        self._changed_at_us = 0
        self.time_from_false_us = time_from_false_us
        self.time_from_true_us = time_from_true_us

    def set_state_and_update(self, new_state: bool, now_us: int) -> bool:
        """Request ``new_state`` at ``now_us``; returns the (possibly unchanged) state."""
        if new_state != self.state:
            if new_state != self._requested:
                self._requested = new_state
                self._changed_at_us = now_us
        else:
            self._requested = self.state
        if self._requested != self.state:
            hold_us = self.time_from_true_us if self.state else self.time_from_false_us
            if now_us >= self._changed_at_us + hold_us:
                self.state = self._requested
        return self.state
