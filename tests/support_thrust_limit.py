"""What a flight after a rotor failure shows about the height loop at the thrust limit, from its
flight.csv rows (``support_files.read_csv_rows``): for the built-in vehicle's and PX4 SITL's tests
of a crippled vehicle near full thrust."""

from __future__ import annotations

from dataclasses import dataclass

PINNED_THRUST = 0.999
"""A commanded collective thrust at or above this is at its maximum (normalised)."""


@dataclass(frozen=True)
class ThrustLimitFigures:
    """longest_pinned_s: the longest time the thrust sat at its maximum from ``pinned_from_s``
    after the failure; pinned_episodes: how many times it did for 0.2 s or more; hold_error_m: the
    largest altitude error from ``hold_from_s`` after the failure to the land phase; touchdown_descent_mps:
    the fastest descent (NED vz) in the second before the vehicle met the ground (its
    ground contact or, without one, its touchdown)."""

    longest_pinned_s: float
    pinned_episodes: int
    hold_error_m: float
    touchdown_descent_mps: float


def thrust_limit_figures(
    rows: list[dict[str, str]], hold_from_s: float, pinned_from_s: float = 2.0
) -> ThrustLimitFigures:
    """The figures of one flight (its flight.csv rows) with a motor failure, a land phase and a touchdown."""
    rows = [row for row in rows if row["t_s"]]
    timed = [(float(row["t_s"]), row) for row in rows]
    failure_s = next(t_s for t_s, row in timed if row["event"].startswith("motor_failure"))
    land_s = next(t_s for t_s, row in timed if row["phase_type"] == "land")
    # The vehicle meets the ground first; the land detector's touchdown comes up to seconds later.
    touchdown_s = next(t_s for t_s, row in timed if row["event"] in ("ground_contact", "touchdown"))
    runs, start = [], None
    for t_s, row in timed:
        pinned = (
            t_s >= failure_s + pinned_from_s and row["sp_thrust"] != "" and float(row["sp_thrust"]) >= PINNED_THRUST
        )
        if pinned and start is None:
            start = t_s
        elif not pinned and start is not None:
            runs.append(t_s - start)
            start = None
    hold_m = max(
        abs(float(row["ref_z_m"]) - float(row["est_z_m"]))
        for t_s, row in timed
        if failure_s + hold_from_s <= t_s < land_s
    )
    descent_mps = max(float(row["est_vz_mps"]) for t_s, row in timed if touchdown_s - 1.0 <= t_s <= touchdown_s)
    return ThrustLimitFigures(max(runs, default=0.0), sum(run >= 0.2 for run in runs), hold_m, descent_mps)
