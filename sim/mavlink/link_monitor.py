"""The ground-station data link: alive while a GCS heartbeat comes, reported when it stops.

As PX4's Commander (``Commander.cpp``, "GCS data link loss failsafe"): only a ground station's
HEARTBEAT (MAV_TYPE_GCS, from any link) keeps the link alive; a gap longer than COM_DL_LOSS_T
(10 s by default) is a loss, reported once with a STATUSTEXT, and a heartbeat after it is
"regained". With PX4's default NAV_DLL_ACT = 0 nothing else happens. Times are vehicle time, as
PX4 SITL's lockstep hrt time. The HEARTBEATs reach it through :mod:`~sim.mavlink.gcs_heartbeat`.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sim.mavlink.counters import EndpointCounters

DATALINK_LOSS_TIMEOUT_S = 10.0  # PX4 COM_DL_LOSS_T default
# Commander reports the loss and the return with mavlink_log_info.
_LOST = (mavlink.MAV_SEVERITY_INFO, "Connection to ground station lost")
_REGAINED = (mavlink.MAV_SEVERITY_INFO, "Data link regained")


class LinkMonitor:
    """Tracks the last GCS heartbeat; :meth:`check` declares the loss, :meth:`pop_texts` gives
    the STATUSTEXTs to send (MAV_SEVERITY, text)."""

    def __init__(self, loss_timeout_s: float, counters: EndpointCounters) -> None:
        self._loss_timeout_us = round(loss_timeout_s * 1e6)
        self._counters = counters
        self._heartbeat_us: int | None = None  # vehicle time of the last GCS HEARTBEAT
        self.lost = False
        self._texts: list[tuple[int, str]] = []

    def on_gcs_heartbeat(self, time_us: int) -> None:
        """A ground station's HEARTBEAT arrived at vehicle time ``time_us``."""
        self._heartbeat_us = time_us
        if self.lost:
            self.lost = False
            self._texts.append(_REGAINED)

    def check(self, time_us: int) -> None:
        """Declare the loss (once) if the last GCS heartbeat is older than the timeout."""
        last_us = self._heartbeat_us
        if not self.lost and last_us is not None and time_us - last_us > self._loss_timeout_us:
            self.lost = True
            self._counters.gcs_link_lost += 1
            self._texts.append(_LOST)

    def pop_texts(self) -> list[tuple[int, str]]:
        """The texts of the losses and returns since the last call."""
        out, self._texts = self._texts, []
        return out
