"""The ``flight.csv`` columns (docs/contracts.md §5), one control step's row in their order, and its formatting.

Frames and units: x, y, z are local NED (north, east, down) in metres and m/s; ``t_s`` is mission
time in seconds, ``time_boot_ms`` the vehicle's clock in milliseconds. :func:`flight_row` is the
one place that puts values in column order.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from annpd_cli.state import Estimate, Quaternion, Reference, Vector3

FLIGHT_CSV_COLUMNS: tuple[str, ...] = (
    "time_boot_ms", "t_s", "phase", "phase_type", "mode", "armed", "landed_state",
    "ref_x_m", "ref_y_m", "ref_z_m", "ref_vx_mps", "ref_vy_mps", "ref_vz_mps",
    "est_x_m", "est_y_m", "est_z_m", "est_vx_mps", "est_vy_mps", "est_vz_mps",
    "err_x_m", "err_y_m", "err_z_m",
    "u_pd_x", "u_pd_y", "u_pd_z", "u_ann_x", "u_ann_y", "u_ann_z", "alpha_x", "alpha_y", "alpha_z",
    "sp_qw", "sp_qx", "sp_qy", "sp_qz", "sp_thrust",
    "sp_x_m", "sp_y_m", "sp_z_m", "sp_vx_mps", "sp_vy_mps", "sp_vz_mps",
    "hover_thrust_est", "hover_thrust_var",
    "failed_motors", "event", "fault",
)  # fmt: skip

# How read_flight_csv types each column; every column not listed here is a float (NaN when empty).
INT_COLUMNS: frozenset[str] = frozenset({"time_boot_ms", "phase"})
BOOL_COLUMNS: frozenset[str] = frozenset({"armed"})
TEXT_COLUMNS: frozenset[str] = frozenset({"phase_type", "mode", "landed_state", "failed_motors", "event", "fault"})

# Several events logged in one control step share the ``event`` field, separated by this (and
# so do the motor numbers in ``failed_motors``).
EVENT_SEPARATOR = ";"
# The event of the control step at which the guard stopped a controller that failed
# (``controller_fault:<step>``; the ``fault`` field of that row says why).
CONTROLLER_FAULT_EVENT = "controller_fault"
# The setpoint's columns, u_pd_x to hover_thrust_var: empty while no controller flies.
_NO_SETPOINT: tuple[None, ...] = (None,) * (
    FLIGHT_CSV_COLUMNS.index("hover_thrust_var") - FLIGHT_CSV_COLUMNS.index("u_pd_x") + 1
)


class SetpointFields(Protocol):
    """What a row reads of a control step's setpoint (:class:`annpd_cli.control.Setpoint`)."""

    @property
    def u_pd(self) -> Vector3 | None: ...
    @property
    def u_ann(self) -> Vector3 | None: ...
    @property
    def alpha(self) -> Vector3 | None: ...
    @property
    def attitude_q_wxyz(self) -> Quaternion | None: ...
    @property
    def thrust(self) -> float | None: ...
    @property
    def position_ned_m(self) -> Vector3 | None: ...
    @property
    def velocity_ned_mps(self) -> Vector3 | None: ...
    @property
    def hover_thrust(self) -> float | None: ...
    @property
    def hover_thrust_var(self) -> float | None: ...
    @property
    def fault(self) -> str | None: ...


def flight_row(
    time_boot_ms: int,
    t_s: float | None,
    phase: int,
    phase_type: str,
    mode: str,
    armed: bool,
    landed_state: str,
    reference: Reference,
    estimate: Estimate,
    setpoint: SetpointFields | None,
    failed_motors: set[int],
    events: list[str],
) -> list[object]:
    """One control step's values in FLIGHT_CSV_COLUMNS order.

    Args:
        time_boot_ms: the state sample's vehicle time (ms).
        t_s: mission time (s); None before the mission.
        phase, phase_type: the 1-based phase and its type (0 and ``"preflight"`` before the mission).
        mode, armed, landed_state: what the vehicle says (PX4 mode name, armed, land detector state name).
        reference, estimate: local NED; the error is their difference.
        setpoint: what the controller gave (None while none flies: its columns stay empty).
        failed_motors: the motors off (numbers, written sorted).
        events: this step's event tokens (``motor_failure:2``, ``touchdown``, ...).
    """
    rp, ep = reference.position_ned_m, estimate.position_ned_m
    row: list[object] = [time_boot_ms, t_s, phase, phase_type, mode, int(armed), landed_state]
    row += rp
    row += reference.velocity_ned_mps
    row += ep
    row += estimate.velocity_ned_mps
    row += (rp[0] - ep[0], rp[1] - ep[1], rp[2] - ep[2])
    if setpoint is None:
        row += _NO_SETPOINT
    else:
        row += _triple(setpoint.u_pd) + _triple(setpoint.u_ann) + _triple(setpoint.alpha)
        row += list(setpoint.attitude_q_wxyz) if setpoint.attitude_q_wxyz is not None else [None] * 4
        row.append(setpoint.thrust)
        row += _triple(setpoint.position_ned_m) + _triple(setpoint.velocity_ned_mps)
        row += [setpoint.hover_thrust, setpoint.hover_thrust_var]
    row += [
        EVENT_SEPARATOR.join(str(m) for m in sorted(failed_motors)),
        EVENT_SEPARATOR.join(events),
        setpoint.fault if setpoint is not None and setpoint.fault else "",
    ]
    return row


def _triple(values: Vector3 | None) -> list[float | None]:
    return list(values) if values is not None else [None, None, None]


def format_field(value: object) -> str:
    """Format one value for ``flight.csv``.

    - ``None`` -> empty field (a quantity the controller does not produce).
    - ``bool`` -> ``1`` / ``0``; integers -> decimal.
    - floats (numpy's float64 too, a subclass) -> the shortest text that reads back to the identical
      float (``repr``), so two lockstep runs can be compared bit for bit from their logs; NaN -> ``nan``.
    - a list or tuple (e.g. failed motor numbers) -> its items joined by ``;``.
    - text -> as is; quoted as RFC 4180 when it holds a comma or a quote. Line breaks become
      spaces, so a row is always one line (which is what makes a truncated last row detectable).
    """
    # Exact-type dispatch first: a row is 47 fields at every control step, and the isinstance
    # chain below costs several times more than the formatting itself.
    formatter = _FORMATTERS.get(type(value))
    if formatter is not None:
        return formatter(value)
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(int(value))
    if isinstance(value, float):
        # float.__repr__, not repr(): numpy 2 scalars repr as "np.float64(...)".
        return float.__repr__(float(value))
    if isinstance(value, (list, tuple)):
        return EVENT_SEPARATOR.join(format_field(item) for item in value)
    return _format_text(str(value))


def _format_text(text: str) -> str:
    """``text`` as one CSV field: line breaks to spaces, RFC 4180 quotes when needed."""
    if "\n" in text or "\r" in text:
        text = text.replace("\r\n", " ").replace("\n", " ").replace("\r", " ")
    if "," in text or '"' in text:
        text = '"' + text.replace('"', '""') + '"'
    return text


_FORMATTERS = {
    float: float.__repr__,
    str: _format_text,
    type(None): lambda _: "",
    bool: lambda value: "1" if value else "0",
    int: int.__repr__,
}


def format_row(values: Sequence[object], columns: int = len(FLIGHT_CSV_COLUMNS)) -> bytes:
    """One ``flight.csv`` line (UTF-8, ending in ``\\n``) from values in column order: the
    FLIGHT_CSV_COLUMNS, then the controller's own when it declares any (``columns`` in all).

    Raises ValueError when the number of values is not the number of columns.
    """
    if len(values) != columns:
        raise ValueError(f"a flight.csv row needs {columns} values, got {len(values)}")
    return (",".join([format_field(value) for value in values]) + "\n").encode()


def header_line(columns: Sequence[str] = FLIGHT_CSV_COLUMNS) -> bytes:
    """The header line of a flight.csv of these ``columns``."""
    return (",".join(columns) + "\n").encode()
