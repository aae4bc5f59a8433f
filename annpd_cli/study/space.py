"""Tuning spaces: the gains ``annpd tune`` searches and their ranges, one TOML table per gain.

::

    ["ann_xy.weight_max_mps2"]      # NAME as in the controller's gains file, dotted
    low = 0.5
    high = 4.0
    scale = "log"                   # "linear" (default) or "log" (low > 0)

``[ann_xy.weight_max_mps2]`` (nested tables) means the same. For PID_FCU the names are the PX4
parameters of its gains file (``MPC_XY_P``, ...). A name that is not a numeric gain of the
controller, a bound the controller's gains refuse, ``low >= high`` and the like are a
``SpaceError`` naming the file, the line and the field.

Every controller may declare its default space (``search_space``, the same tables as data:
``plugin.builtin`` has the built-in three's); ``declared_space`` checks it the same way, and
``space_text`` writes it as a file to start one's own from.
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from annpd_cli.control import GainsError, gains_with, tunable_fields
from annpd_cli.files import parse_toml, read_settings_text
from annpd_cli.mission.errors import FileFieldError
from annpd_cli.mission.locate import locate_lines
from annpd_cli.plugin.declaration import ControllerInfo

SCALES = ("linear", "log")
_BOUND_KEYS = ("low", "high", "scale")


class SpaceError(FileFieldError):
    """A space file that cannot be searched as written (``path``, ``line``, ``field``, ``message``)."""


_Error = Callable[[str, str], SpaceError]


@dataclass(frozen=True, slots=True)
class Dimension:
    """One gain to search: its dotted ``name``, ``low`` and ``high`` bounds (inclusive), ``scale``
    and whether it is an ``integer`` (``n_hidden``)."""

    name: str
    low: float
    high: float
    scale: str
    integer: bool


@dataclass(frozen=True, slots=True)
class Space:
    """A validated space file: its ``path``, the ``controller`` it tunes, its ``dimensions`` in the
    file's order and ``digest`` (of the file's text: a resumed tune must search the same space);
    ``declared``: the controller's own default space, not a file (``path`` then names it)."""

    path: Path
    controller: str
    dimensions: tuple[Dimension, ...]
    digest: str
    declared: bool = False


def load_space(path: Path, controller: ControllerInfo) -> Space:
    """Read and validate the space file at ``path`` for ``controller``.

    Raises:
        SpaceError: unreadable, not TOML, empty, a name that is not one of the controller's numeric
            gains, bounds that are not finite numbers with low < high (integers for an integer
            gain, low > 0 for a log scale), an unknown scale or key, or a bound the controller's
            gains refuse on their own (a negative gain, say).
    """
    name_text = str(path)
    text = read_settings_text(path, SpaceError)
    return _space(parse_toml(text, name_text, SpaceError), path, locate_lines(text), text, controller)


def declared_space(controller: ControllerInfo) -> Space:
    """The default space ``controller`` declares (``search_space``), checked as a file is; its
    errors name it as ``<name>.search_space`` (no line).

    Raises:
        SpaceError: it declares none, or one that is not valid (as ``load_space``).
    """
    source = Path(f"{controller.name}.search_space")
    if not controller.search_space:
        raise SpaceError(str(source), None, "file", f"{controller.name} declares no search space: give --params FILE")
    space = _space(controller.search_space, source, {}, space_text(controller, comment=False), controller)
    return dataclasses.replace(space, declared=True)


def space_text(controller: ControllerInfo, comment: bool = True) -> str:
    """The space ``controller`` declares, as the text of a space file (``annpd controllers --space``);
    ``comment``: a first line saying whose it is."""
    out = [f"# {controller.label}'s default tuning space ({controller.source})"] if comment else []
    for name, table in controller.search_space.items():
        out.append(f'\n["{name}"]')
        out += [
            f"{key} = {value!r}" if not isinstance(value, str) else f'{key} = "{value}"' for key, value in table.items()
        ]
    return "\n".join(out) + "\n"


def _space(
    data: Mapping[str, Any], path: Path, lines: Mapping[str, int], text: str, controller: ControllerInfo
) -> Space:
    """The space of the tables ``data`` (from ``path``, whose fields are at ``lines``)."""
    name_text = str(path)

    def error(field: str, message: str) -> SpaceError:
        return SpaceError(name_text, lines.get(field), field, message)

    fields = tunable_fields(controller.gains)
    if not fields:
        raise SpaceError(name_text, None, "file", f"{controller.name} has no numeric gains to tune")
    dimensions = [
        _dimension(name, table, fields, controller, name_text, error) for name, table in _leaves(data, "", error)
    ]
    if not dimensions:
        raise SpaceError(
            name_text, None, "file", f"no gains to tune: add a table per gain, e.g. [{next(iter(fields))}]"
        )
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    return Space(path, controller.name, tuple(dimensions), digest)


def _leaves(node: Mapping[str, Any], prefix: str, error: _Error) -> list[tuple[str, Mapping[str, Any]]]:
    """The (dotted name, bounds table) of each gain: a table with ``low`` is one, others nest."""
    leaves: list[tuple[str, Mapping[str, Any]]] = []
    for key, value in node.items():
        name = f"{prefix}{key}"
        if not isinstance(value, dict):
            raise error(name, 'must be a table: low = ..., high = ..., scale = "linear" or "log"')
        if "low" in value or "high" in value or "scale" in value:
            leaves.append((name, value))
        else:
            leaves.extend(_leaves(value, f"{name}.", error))
    return leaves


def _dimension(
    name: str,
    table: Mapping[str, Any],
    fields: Mapping[str, type],
    controller: ControllerInfo,
    path: str,
    error: _Error,
) -> Dimension:
    if name not in fields:
        close = [field for field in fields if field.startswith(name)] or difflib.get_close_matches(
            name, list(fields), n=1
        )
        hint = f"did you mean {close[0]}?" if close else f"expected one of {', '.join(fields)}"
        raise error(name, f"not a numeric gain of {controller.name}; {hint}")
    for key in table:
        if key not in _BOUND_KEYS:
            raise error(f"{name}.{key}", f"unknown key; expected {', '.join(_BOUND_KEYS)}")
    integer = fields[name] is int
    bounds = []
    for key in ("low", "high"):
        if key not in table:
            raise error(name, f"missing {key}")
        value = table[key]
        kind_ok = isinstance(value, int) if integer else isinstance(value, (int, float))
        if isinstance(value, bool) or not kind_ok:
            raise error(f"{name}.{key}", f"must be {'an integer' if integer else 'a number'}, got {value!r}")
        try:
            number = float(value)
        except OverflowError:
            raise error(f"{name}.{key}", "must be a finite number") from None
        if not math.isfinite(number):
            raise error(f"{name}.{key}", f"must be a finite number, got {value!r}")
        try:
            gains_with(controller, {name: value}, path)
        except GainsError as exc:
            raise error(f"{name}.{key}", f"{value!r}: {exc.message}") from None
        bounds.append(number)
    low, high = bounds
    if not low < high:
        raise error(f"{name}.high", f"must be above low ({low:g}), got {high:g}")
    scale = table.get("scale", "linear")
    if scale not in SCALES:
        raise error(f"{name}.scale", f"must be one of {', '.join(SCALES)}, got {scale!r}")
    if scale == "log" and not low > 0.0:
        raise error(f"{name}.low", f"a log scale needs low > 0, got {low:g}")
    return Dimension(name, low, high, scale, integer)
