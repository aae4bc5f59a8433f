"""Gains files: one TOML file per controller, read and written the same way by fly, compare and tune.

A gains file names its controller and overrides any subset of that controller's gains (a frozen
dataclass: ``gains.py``'s ``AnnPdGains``, ``PidPosGains``, ``FcuGains``, or a plug-in's, docs/
writing-a-controller.md); its keys are the dataclass field names, nested tables for the nested
dataclasses, for example::

    controller = "annpd"
    [xy]
    kd_per_s = 3.0
    [ann_xy]
    gamma_per_s2 = 0.02
    boundary_layer_mps2 = 0.5

PID_FCU's file names PX4 parameters (``controller = "fcu"``, ``MPC_XY_P = 1.2``). Every field not
named keeps its documented default. Unknown keys, wrong types, non-finite or negative numbers,
unknown choices and combinations that the controllers refuse are all a ``GainsError`` naming the
file, the line and the field.

The field types a gains dataclass may have: ``float`` (finite, >= 0; an integer in the file is
read as a float), ``int`` (>= 1), ``bool``, a string of fixed choices (``typing.Literal`` of
strings, or one of the built-in gains' choice fields of ``_CHOICES``) and a nested gains
dataclass. A combination of values the dataclass refuses in its ``__post_init__`` (a
``ValueError``) is an error at its table. Who the gains belong to is a :class:`GainsOwner`: the
controller's ``name`` and its ``gains`` class (``plugin.declaration.ControllerInfo`` is one).
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Protocol, TypeVar

from annpd_cli.control.ann import HIDDEN_LAYERS, SlidingModeANN
from annpd_cli.control.attitude import MAPPINGS, AccelerationToAttitude
from annpd_cli.control.gains import AT_LIMIT_MODES, AnnParams, AttitudeParams, PidPosGains
from annpd_cli.control.pid import INTEGRATORS, PidAxis
from annpd_cli.files import parse_toml, read_settings_text
from annpd_cli.mission.errors import FileFieldError
from annpd_cli.mission.locate import locate_lines

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

_Params = TypeVar("_Params", bound="DataclassInstance")
_Scalar = bool | float | int | str

CONTROLLER_KEY = "controller"
"""The top-level key that says whose gains a file holds (``"annpd"``, ``"pid"``, ``"fcu"``, ...)."""

# The built-in gains' fields whose value is one of a fixed set of names (a plug-in's say so with
# typing.Literal).
_CHOICES = {
    "integrator": INTEGRATORS,
    "mapping": MAPPINGS,
    "hidden": HIDDEN_LAYERS,
    "at_limit": AT_LIMIT_MODES,
    "xy_at_limit": AT_LIMIT_MODES,
    "z_at_limit": AT_LIMIT_MODES,
}
# A hover thrust inside PX4's MPC_THR_HOVER range, only to dry-build the attitude mapping.
_CHECK_HOVER_THRUST = 0.5
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


class GainsOwner(Protocol):
    """Whose gains a file holds: the controller's ``name`` and its gains dataclass ``gains``."""

    @property
    def name(self) -> str: ...

    @property
    def gains(self) -> type[Any]: ...


class GainsError(FileFieldError):
    """A gains file that cannot be used as written.

    Attributes: ``path``, ``line`` (1-based, or None when the error has no place in the file),
    ``field`` (dotted: ``ann_xy.gamma_per_s2``), ``message`` (one sentence, no trailing period).
    ``str(e)`` is ``"{path}:{line}: {field}: {message}"``, or ``"{path}: {field}: {message}"``
    without a line, as ``MissionError`` (so that a CLI prints one line an editor can jump to).
    """


def load_gains(path: str | Path, controller: GainsOwner) -> Any:
    """``controller``'s gains from the file at ``path`` (see the module docstring).

    Raises:
        GainsError: as ``load_gains_file``, and for a file that holds another controller's gains.
    """
    return load_gains_file(path, {controller.name: controller}, expected=controller.name)[1]


def load_gains_file(
    path: str | Path, controllers: Mapping[str, GainsOwner], expected: str | None = None
) -> tuple[GainsOwner, Any]:
    """The controller a file names among ``controllers`` (by name) and the gains it sets.
    ``expected``: the one controller the file must name (a file of another is refused).

    Raises ``GainsError`` for a missing or unreadable file, a TOML syntax error, a missing or
    unknown controller, an unknown key, a value of the wrong type (a table for a scalar or the
    reverse, a string for a number, a boolean for anything but a flag, a number for a flag, a float
    for an int), a non-finite or negative number (every gain, limit and rate here is ≥ 0), an
    unknown choice, or a combination the controllers refuse (e.g. α0 > α_max, or a tilt limit ≥ 90°).
    """
    name = str(path)
    text = read_settings_text(path, GainsError)
    document = parse_toml(text, name, GainsError)
    lines = locate_lines(text)
    error = _error_at(name, lines)
    choices = ", ".join(controllers)
    if CONTROLLER_KEY not in document:
        raise error(CONTROLLER_KEY, f"missing: say whose gains the file holds, one of {choices}")
    named = document.pop(CONTROLLER_KEY)
    if expected is not None and isinstance(named, str) and named != expected:
        raise error(CONTROLLER_KEY, f"the file holds {named} gains, not {expected}'s")
    owner = controllers.get(named) if isinstance(named, str) else None
    if owner is None:
        raise error(CONTROLLER_KEY, f"must be one of {choices}, got {_toml_type(named)} {named!r}")
    return owner, _override(owner.gains(), document, "", error)


def gains_with(
    controller: GainsOwner, values: Mapping[str, float], source: str, lines: Mapping[str, int] | None = None
) -> Any:
    """``controller``'s default gains with the dotted fields of ``values`` set (``ann_xy.gamma_per_s2``,
    ``MPC_XY_P``), checked as a gains file's; errors name ``source`` and, from ``lines``, the line
    of each dotted field.

    Raises:
        GainsError: an unknown field, a bad value or a combination the controllers refuse.
    """
    table: dict[str, object] = {}
    for dotted, value in values.items():
        *parents, leaf = dotted.split(".")
        node = table
        for part in parents:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                raise GainsError(source, None, dotted, f"{part} is not a table of gains")
            node = child
        node[leaf] = value
    return _override(controller.gains(), table, "", _error_at(source, lines or {}))


def tunable_fields(gains: type[Any]) -> dict[str, type]:
    """The numeric fields of the gains dataclass ``gains``, dotted (``ann_xy.weight_max_mps2``),
    with their type (float or int): what a tuning space may name."""
    fields: dict[str, type] = {}

    def walk(kind: type, prefix: str) -> None:
        for name, hint in typing.get_type_hints(kind).items():
            if isinstance(hint, type) and dataclasses.is_dataclass(hint):
                walk(hint, f"{prefix}{name}.")
            elif hint in (float, int):
                fields[f"{prefix}{name}"] = hint

    walk(gains, "")
    return fields


def dump_gains(gains: DataclassInstance, controller: str, comment: str | None = None) -> str:
    """``gains`` (of the controller named ``controller``) as the TOML text of a gains file that
    ``load_gains`` reads back to equal gains: ``controller`` first, every field, nested
    dataclasses as tables; ``comment`` (one or more lines) on top."""
    out = [f"# {line}" for line in comment.splitlines()] if comment else []
    out.append(f'{CONTROLLER_KEY} = "{controller}"')
    _dump_table(gains, "", out)
    return "\n".join(out) + "\n"


def _dump_table(params: DataclassInstance, prefix: str, out: list[str]) -> None:
    """Append the scalars of the dataclass ``params``, then its nested dataclasses as ``[tables]``."""
    nested: list[tuple[str, DataclassInstance]] = []
    for item in dataclasses.fields(params):
        value = getattr(params, item.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            nested.append((item.name, value))
        else:
            out.append(f"{item.name} = {_toml_scalar(value)}")
    for name, value in nested:
        out.append(f"\n[{prefix}{name}]")
        _dump_table(value, f"{prefix}{name}.", out)


def _toml_scalar(value: object) -> str:
    """A gains value as TOML: true/false, an integer, a float that reads back exactly, a string."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # finite: the files and gains_with refuse anything else
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str) and _BARE_KEY.fullmatch(value):
        return f'"{value}"'  # the choices are plain names
    raise TypeError(f"no TOML form for {value!r}")  # a new field type in gains.py


def _error_at(name: str, lines: Mapping[str, int]) -> Callable[[str, str], GainsError]:
    def error(field: str, message: str) -> GainsError:
        return GainsError(name, lines.get(field), field, message)

    return error


def _override(
    default: _Params, table: Mapping[str, object], prefix: str, error: Callable[[str, str], GainsError]
) -> _Params:
    """``default`` (a dataclass instance) with the values of ``table``, checked field by field."""
    hints = typing.get_type_hints(type(default))
    names = [f.name for f in dataclasses.fields(default)]
    changes: dict[str, object] = {}
    for key, value in table.items():
        field = f"{prefix}{key}"
        if key not in hints:
            expected = [CONTROLLER_KEY, *names] if not prefix else names
            raise error(field, f"unknown key; expected one of {', '.join(expected)}")
        kind = hints[key]
        current = getattr(default, key)
        if isinstance(kind, type) and dataclasses.is_dataclass(kind):
            if not isinstance(value, Mapping):
                raise error(field, f"must be a table of {kind.__name__} fields")
            changes[key] = _override(current, value, f"{field}.", error)
        else:
            changes[key] = _scalar(value, kind, key, field, error)
    table_name = prefix.rstrip(".") or "gains"
    try:
        result = dataclasses.replace(default, **changes)
    except ValueError as exc:  # the dataclass's own check (a plug-in's __post_init__)
        raise error(table_name, str(exc)) from exc
    _check_combination(result, table_name, error)
    return result


def _scalar(value: object, kind: object, key: str, field: str, error: Callable[[str, str], GainsError]) -> _Scalar:
    """One checked scalar value of type ``kind`` (bool, float, int or str)."""
    if kind is bool:
        if not isinstance(value, bool):
            raise error(field, f"must be true or false, got {_toml_type(value)}")
        return value
    if kind is float:
        # TOML has no float-only literal for whole numbers: 6 means 6.0 here.
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise error(field, f"must be a number, got {_toml_type(value)}")
        try:
            value = float(value)
        except OverflowError:  # an integer beyond any float
            raise error(field, "must be a finite number >= 0, got a huge integer") from None
        if not math.isfinite(value) or value < 0.0:
            raise error(field, f"must be a finite number >= 0, got {value}")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise error(field, f"must be an integer, got {_toml_type(value)}")
        if value < 1:
            raise error(field, f"must be >= 1, got {value}")
        return value
    if kind is str or typing.get_origin(kind) is Literal:
        if not isinstance(value, str):
            raise error(field, f"must be a string, got {_toml_type(value)}")
        choices = _choices(kind, key)
        if value not in choices:
            raise error(field, f"must be one of {', '.join(choices)}, got {value!r}")
        return value
    raise TypeError(f"no reader for {kind} ({field})")  # a new field type in gains.py


def _choices(kind: object, key: str) -> tuple[str, ...]:
    """The names a string field may hold: its Literal's, or a built-in choice field's."""
    return tuple(typing.get_args(kind)) if typing.get_origin(kind) is Literal else tuple(_CHOICES[key])


def check_gains_class(gains: type[Any]) -> str | None:
    """Why ``gains`` cannot be a controller's gains class (not a dataclass, no defaults for all
    its fields, a field type a gains file cannot hold: module docstring, defaults a gains file
    would refuse), or None when it can."""
    if not (isinstance(gains, type) and dataclasses.is_dataclass(gains)):
        return f"{gains!r} is not a dataclass"
    try:
        defaults = gains()
    except Exception as exc:  # noqa: BLE001 - a plug-in's class: any error is its own
        return f"{gains.__name__}() cannot be built with its defaults ({type(exc).__name__}: {exc})"
    problem = _field_types_problem(gains)
    if problem is not None:
        return problem
    out: list[str] = []
    _dump_table(defaults, "", out)
    try:  # the defaults as a gains file would write them: each must read back (finite, >= 0, ...)
        _override(defaults, parse_toml("\n".join(out), "defaults", GainsError), "", _error_at("defaults", {}))
    except (GainsError, TypeError) as exc:
        return f"its defaults are not a valid gains file: {exc}"
    return None


def _field_types_problem(kind: type[Any]) -> str | None:
    """The first field of the dataclass ``kind`` (or of one nested in it) of a type a gains file
    cannot hold, in words; None when there is none."""
    try:
        hints = typing.get_type_hints(kind)
    except Exception as exc:  # noqa: BLE001 - a plug-in's annotations: any error is its own
        return f"{kind.__name__}: its annotations cannot be read ({type(exc).__name__}: {exc})"
    for item in dataclasses.fields(kind):
        hint = hints[item.name]
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            nested = _field_types_problem(hint)
            if nested is not None:
                return f"{item.name}.{nested}"
        elif typing.get_origin(hint) is Literal:
            if not all(isinstance(choice, str) and _BARE_KEY.fullmatch(choice) for choice in typing.get_args(hint)):
                return f"{item.name}: a Literal of plain names (letters, digits, '_', '-') only"
        elif hint is str and item.name not in _CHOICES:
            return f"{item.name}: a string field needs its choices, as typing.Literal[...]"
        elif hint not in (bool, float, int, str):
            return f"{item.name}: {hint!r} is not a type a gains file holds (float, int, bool, Literal, a dataclass)"
    return None


def _check_combination(params: object, table: str, error: Callable[[str, str], GainsError]) -> None:
    """Build what ``params`` configures, so that cross-field limits fail here, with a line."""
    try:
        if isinstance(params, AnnParams):
            SlidingModeANN(
                params.n_hidden,
                params.alpha0_mps3,
                params.gamma_per_s2,
                0,
                alpha_max=params.alpha_max_mps3,
                weight_max=params.weight_max_mps2,
                boundary_layer=params.boundary_layer_mps2,
                alpha_leak=params.alpha_leak_per_s,
                hidden=params.hidden,
            )
        elif isinstance(params, AttitudeParams):
            AccelerationToAttitude(_CHECK_HOVER_THRUST, params)
        elif isinstance(params, PidPosGains):
            limit = params.integral_limit_mps2 if params.integrator == "clamped" else math.inf
            PidAxis(params.xy, params.integrator, limit)
            PidAxis(params.z, params.integrator, limit)
    except ValueError as exc:
        raise error(table, str(exc)) from exc


def _toml_type(value: object) -> str:
    """The TOML name of a parsed value's type, for messages."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a float"
    return f"a {type(value).__name__}"
