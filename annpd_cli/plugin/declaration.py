"""What annpd reads of a declared controller, checked once when it is found: :class:`ControllerInfo`.

A controller declares itself with plain attributes (``interface.py``; docs/writing-a-controller.md
lists each with its default). :func:`declare` reads them from the declared object, whatever it is
(a plug-in's class, or one of the built-in declarations of ``builtin.py``), checks each, and
returns the record the rest of annpd uses: nothing outside this package asks a controller's name
what it is, it reads the record. A declaration annpd cannot use is one :class:`ControllerError`
line naming where it came from and the attribute.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from annpd_cli.control import check_gains_class, tunable_fields
from annpd_cli.flightlog.columns import FLIGHT_CSV_COLUMNS
from annpd_cli.plugin.interface import OUTPUTS, SUPPORTED_VERSIONS, Factory

_NAME = re.compile(r"[a-z][a-z0-9_]{0,31}")
_COLUMN = re.compile(r"[a-z][a-z0-9_]{0,63}")


class ControllerError(ValueError):
    """A controller that cannot be found, loaded or used as declared; the message is one line
    that names where it came from (bad input: exit 2)."""


@dataclass(frozen=True)
class NoGains:
    """The gains of a controller that declares none: a gains file then names only its controller."""


@dataclass(frozen=True)
class ControllerInfo:
    """A declared controller, checked (``declare``).

    Attributes:
        name: its id (``--controller``, a gains file's ``controller``, flight logs, tables).
        label: how tables and figures name it (the paper's names for the built-in three).
        output: what ``update`` returns (``interface.OUTPUTS``).
        gains: its gains dataclass (``NoGains`` when it declares none); ``gains()`` are its defaults.
        factory: builds it: ``factory(context, gains)`` (the declared object, called;
            ``plugin.adapters.build`` does it for a flight).
        source: where it came from, in words (``built-in``, an entry point and its package, a file).
        ref: what ``--controller`` takes to load it again in another process (its name for the
            built-in and installed ones; ``MODULE:ATTR`` or an absolute ``FILE.py:ATTR`` otherwise).
        search_space: the default space of ``annpd tune`` (a space file's tables: dotted gain ->
            ``{"low", "high", "scale"}``, ``study/space.py``); empty: ``--params`` is needed.
        log_columns: its own flight.csv columns, after the fixed ones (docs/contracts.md §5).
        paper_results: a published result to print beside its own in ``annpd compare`` (compare's
            metric keys, e.g. ``mean_error_m``); the paper's Table 1 for the built-in three.
        compared_with: the controllers ``annpd compare`` divides its mean error by (``<name>_over_<other>``).
        color: its colour in study figures (a matplotlib colour), or None for the next free one.
        gains_are_px4_params: its gains are PX4 parameters by their names, set on the built-in
            vehicle at boot and refused for a real one (PID_FCU's).
        estimates_hover_thrust: it learns the hover thrust itself, so annpd runs no estimator for it.
    """

    name: str
    label: str
    output: str
    gains: type[Any]
    factory: Factory
    source: str
    ref: str
    search_space: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    log_columns: tuple[str, ...] = ()
    paper_results: Mapping[str, float] = dataclasses.field(default_factory=dict)
    compared_with: tuple[str, ...] = ()
    color: str | None = None
    gains_are_px4_params: bool = False
    estimates_hover_thrust: bool = False

    @property
    def setpoint_kind(self) -> str:
        """What goes to the vehicle: "position" (SET_POSITION_TARGET_LOCAL_NED) or "attitude"."""
        return "position" if self.output == "position" else "attitude"

    def default_gains(self) -> Any:
        """Its gains as it declares them by default."""
        return self.gains()

    def px4_params(self, gains: Any) -> dict[str, float]:
        """The PX4 parameters ``gains`` set, by name: those that differ from the defaults (its
        defaults are the autopilot's); empty unless ``gains_are_px4_params``."""
        if not self.gains_are_px4_params:
            return {}
        default = self.gains()
        return {
            item.name: getattr(gains, item.name)
            for item in dataclasses.fields(gains)
            if getattr(gains, item.name) != getattr(default, item.name)
        }


def declare(declared: object, source: str, ref: str, *, trusted: bool = False) -> ControllerInfo:
    """The record of ``declared`` (a controller class or declaration object) found at ``source``,
    loadable again as ``ref``. ``trusted``: the built-in declarations, whose gains classes the
    test suite checks, skip ``check_gains_class`` (it builds and reads back the defaults: a few
    milliseconds at every start of ``annpd fly``).

    Raises:
        ControllerError: it is no annpd controller, is written for another interface version, or
            an attribute is missing or not what the interface says (the message names it).
    """
    where = source
    version = getattr(declared, "annpd_interface", None)
    if version is None:
        raise ControllerError(
            f"{where}: not an annpd controller: it declares no annpd_interface (docs/writing-a-controller.md)"
        )
    if version not in SUPPORTED_VERSIONS:
        supported = ", ".join(map(str, SUPPORTED_VERSIONS))
        raise ControllerError(f"{where}: written for controller interface {version!r}; this annpd flies {supported}")
    name = _text(declared, "name", where, None)
    if not _NAME.fullmatch(name):
        raise ControllerError(f"{where}: name {name!r}: use a-z, 0-9 and _, starting with a letter (at most 32)")
    where = f"{name} ({source})"
    output = _text(declared, "output", where, None)
    if output not in OUTPUTS:
        raise ControllerError(f"{where}: output {output!r}: one of {', '.join(OUTPUTS)}")
    if not callable(declared):
        raise ControllerError(f"{where}: cannot be called with (context, gains) to build the controller")
    gains = getattr(declared, "gains", None) or NoGains
    problem = None if trusted else check_gains_class(gains)
    if problem is not None:
        raise ControllerError(f"{where}: gains: {problem}")
    info = ControllerInfo(
        name=name,
        label=_text(declared, "label", where, name),
        output=output,
        gains=gains,
        factory=declared,  # checked callable above
        source=source,
        ref=ref,
        search_space=_search_space(declared, where),
        log_columns=_columns(declared, where),
        paper_results=_numbers(declared, "paper_results", where),
        compared_with=tuple(_names(declared, "compared_with", where)),
        color=_optional_text(declared, "color", where),
        gains_are_px4_params=_flag(declared, "gains_are_px4_params", where),
        estimates_hover_thrust=_flag(declared, "estimates_hover_thrust", where),
    )
    if info.gains_are_px4_params and len(tunable_fields(gains)) != len(dataclasses.fields(gains)):
        raise ControllerError(f"{where}: gains_are_px4_params: every gains field must be a number (a PX4 parameter)")
    return info


def _text(declared: object, attribute: str, where: str, default: str | None) -> str:
    value = getattr(declared, attribute, default)
    if value is None:
        raise ControllerError(f"{where}: declares no {attribute}")
    if not isinstance(value, str) or not value:
        raise ControllerError(f"{where}: {attribute} must be a non-empty string, got {value!r}")
    return value


def _optional_text(declared: object, attribute: str, where: str) -> str | None:
    value = getattr(declared, attribute, None)
    return None if value is None else _text(declared, attribute, where, None)


def _flag(declared: object, attribute: str, where: str) -> bool:
    value = getattr(declared, attribute, False)
    if not isinstance(value, bool):
        raise ControllerError(f"{where}: {attribute} must be True or False, got {value!r}")
    return value


def _names(declared: object, attribute: str, where: str) -> list[str]:
    value = getattr(declared, attribute, ())
    if isinstance(value, str) or not isinstance(value, Sequence) or not all(isinstance(v, str) for v in value):
        raise ControllerError(f"{where}: {attribute} must be a sequence of strings, got {value!r}")
    return list(value)


def _columns(declared: object, attribute_where: str) -> tuple[str, ...]:
    columns = _names(declared, "log_columns", attribute_where)
    for column in columns:
        if not _COLUMN.fullmatch(column):
            raise ControllerError(f"{attribute_where}: log_columns: {column!r}: use a-z, 0-9 and _")
        if column in FLIGHT_CSV_COLUMNS or columns.count(column) > 1:
            raise ControllerError(f"{attribute_where}: log_columns: {column!r} is taken (flight.csv's, or twice)")
    return tuple(columns)


def _numbers(declared: object, attribute: str, where: str) -> dict[str, float]:
    value = getattr(declared, attribute, {})
    if not isinstance(value, Mapping):
        raise ControllerError(f"{where}: {attribute} must be a mapping of metric names to numbers")
    numbers: dict[str, float] = {}
    for key, number in value.items():
        if not isinstance(key, str) or isinstance(number, bool) or not isinstance(number, int | float):
            raise ControllerError(f"{where}: {attribute}: {key!r} = {number!r} is not a metric and a number")
        if not math.isfinite(number):
            raise ControllerError(f"{where}: {attribute}: {key} must be finite")
        numbers[key] = float(number)
    return numbers


def _search_space(declared: object, where: str) -> dict[str, Mapping[str, Any]]:
    """The declared space's tables as given (``study.space`` checks their bounds when it is used)."""
    value = getattr(declared, "search_space", {})
    if not isinstance(value, Mapping) or not all(
        isinstance(key, str) and isinstance(table, Mapping) for key, table in value.items()
    ):
        raise ControllerError(f"{where}: search_space must map dotted gain names to {{low, high, scale}} tables")
    return {key: dict(table) for key, table in value.items()}
