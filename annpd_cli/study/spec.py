"""Study files: a grid over mission fields × controllers × seeds, validated before any flight.

A study file is TOML::

    name = "wind-and-failure"                # names the output folder; default: the file's stem
    mission = "../missions/paper.toml"       # relative to the study file
    controllers = ["annpd", "pid", "fcu"]    # names, MODULE:CLASS or FILE.py:CLASS (relative)
    seeds = "1-5"                            # as compare --seeds, or an array of integers
    [grid]                                   # optional: the product of all lists
    "vehicle.wind.speed_mps" = [0.0, 5.0, 8.0]
    "event.1.motor" = [1, 2, 3, 4, 5, 6]
    [gains]                                  # optional: a controller's gains file (relative)
    annpd = "tuned/best-gains.toml"

Every grid key is a dotted path into the mission's TOML (``bundle.set_field``); every value of
every key, and every cell of the product, is checked by the mission validator first. Errors are
``StudyError`` (``file:line: field: message``); a bad mission or gains file gives its own error.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from annpd_cli.compare import CompareError, parse_seeds
from annpd_cli.control import load_gains
from annpd_cli.files import parse_toml, read_settings_text
from annpd_cli.mission import Mission, MissionError
from annpd_cli.mission.errors import FileFieldError
from annpd_cli.mission.locate import locate_lines
from annpd_cli.plugin.builtin import BUILTINS
from annpd_cli.plugin.declaration import ControllerError, ControllerInfo
from annpd_cli.plugin.registry import find_controller
from annpd_cli.study.bundle import MissionBundle, OverrideError, check_bundle, read_bundle

_KEYS = ("name", "mission", "controllers", "seeds", "grid", "gains")
_NAME = re.compile(r"[A-Za-z0-9_.-]+")
MAX_SEED = 2**32 - 1  # the vehicle's seed range (mission [vehicle] seed)
SEEDED_BY_THE_STUDY = "vehicle.seed"
"""The one mission field a grid may not set: each flight's seed comes from ``seeds``."""


class StudyError(FileFieldError):
    """A study file that cannot be run as written: ``path``, ``line`` (or None), dotted ``field``
    (``grid."vehicle.mass_kg"[2]`` is written ``grid.vehicle.mass_kg[2]``), ``message``."""


@dataclass(frozen=True, slots=True)
class Cell:
    """One point of the grid: ``values`` (one per grid key, in the keys' order) and its mission."""

    values: tuple[Any, ...]
    bundle: MissionBundle


@dataclass(frozen=True, slots=True)
class Study:
    """A validated study file.

    Attributes:
        path: the study file.
        name: the study's name (the default output folder ``logs/studies/<name>/``).
        mission_path: the mission file (resolved against the study file's folder).
        mission: the mission as loaded (its own name, plan, ...).
        controllers: the controllers flown (their names), in the file's order.
        controller_refs: how a flight's ``annpd fly --controller`` loads each, by name.
        seeds: the vehicle seeds, in order, without repeats.
        grid_keys: the grid's dotted keys, as written.
        cells: every point of the grid (the product, in the keys' order; one cell without a grid).
        gains: the gains file text of each controller that has one (it travels with the flights).
        gains_paths: where each of those came from.
    """

    path: Path
    name: str
    mission_path: Path
    mission: Mission
    controllers: tuple[str, ...]
    controller_refs: Mapping[str, str]
    seeds: tuple[int, ...]
    grid_keys: tuple[str, ...]
    cells: tuple[Cell, ...]
    gains: Mapping[str, str]
    gains_paths: Mapping[str, Path]

    @property
    def flights(self) -> int:
        """Flights in the study: cells × controllers × seeds."""
        return len(self.cells) * len(self.controllers) * len(self.seeds)

    @property
    def default_out_dir(self) -> Path:
        """Where the study's results go without ``--out``: ``logs/studies/<name>``."""
        return Path("logs") / "studies" / self.name


def load_study(path: Path) -> Study:
    """Read and validate the study file at ``path``, its mission and every grid cell.

    Raises:
        StudyError: the study file is unreadable or not TOML, has an unknown or missing key, a value
            of the wrong type, an unknown controller, bad seeds, a grid key that leads nowhere in the
            mission or a value (or combination of values) the mission validator rejects.
        MissionError: the mission file itself is bad (its own file:line: field: message).
        GainsError: a gains file is bad (its own error).
    """
    name_text = str(path)
    text = read_settings_text(path, StudyError)
    data = parse_toml(text, name_text, StudyError)
    lines = locate_lines(text)

    def error(field: str, message: str) -> StudyError:
        probe = field
        while probe and probe not in lines:  # a missing key: the line of the table that lacks it
            probe = probe.rpartition(".")[0]
        return StudyError(name_text, lines.get(probe), field, message)

    for key in data:
        if key not in _KEYS:
            raise error(key, f"unknown key; expected one of {', '.join(_KEYS)}")
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not _NAME.fullmatch(name):
        raise error("name", f"{name!r} (it names the output folder) must be letters, digits, '.', '-' or '_'")
    mission_path, mission, bundle = _mission(data, path, error)
    controllers = _controllers(data, path, error)
    seeds = _seeds(data, error)
    grid = _grid(data.get("grid", {}), error)
    cells = _cells(grid, bundle, error)
    gains, gains_paths = _gains(data.get("gains", {}), path, controllers, error)
    return Study(
        path=path,
        name=name,
        mission_path=mission_path,
        mission=mission,
        controllers=tuple(info.name for info in controllers),
        controller_refs={info.name: info.ref for info in controllers},
        seeds=seeds,
        grid_keys=tuple(key for key, _ in grid),
        cells=cells,
        gains=gains,
        gains_paths=gains_paths,
    )


_Error = Callable[[str, str], StudyError]
"""Makes the error for a dotted field and a message."""


def _mission(data: Mapping[str, Any], path: Path, error: _Error) -> tuple[Path, Mission, MissionBundle]:
    if "mission" not in data:
        raise error("mission", 'missing: the mission file to fly, e.g. mission = "../missions/paper.toml"')
    value = data["mission"]
    if not isinstance(value, str) or not value:
        raise error("mission", "must be the path of a mission file (a string)")
    mission_path = path.parent / value
    if not mission_path.is_file():
        raise error("mission", f"no such file: {mission_path}")
    mission, bundle = read_bundle(mission_path)  # MissionError: the mission's own line
    return mission_path, mission, bundle


def _controllers(data: Mapping[str, Any], path: Path, error: _Error) -> tuple[ControllerInfo, ...]:
    """Each controller of the file: a name, ``MODULE:CLASS`` or ``FILE.py:CLASS`` (relative to the
    study file's folder), found as ``--controller`` finds it."""
    value = data.get("controllers")
    if not isinstance(value, list) or not value:
        raise error("controllers", f"must be a non-empty array of controllers (names such as {', '.join(BUILTINS)})")
    found: list[ControllerInfo] = []
    for number, item in enumerate(value, start=1):
        if not isinstance(item, str):
            raise error(f"controllers[{number}]", f"{item!r} is not a controller's name")
        try:
            info = find_controller(item, relative_to=path.parent, what="")
        except ControllerError as exc:
            raise error(f"controllers[{number}]", str(exc)) from None
        if any(other.name == info.name for other in found):
            raise error(f"controllers[{number}]", f"{info.name} is named twice")
        found.append(info)
    return tuple(found)


def _seeds(data: Mapping[str, Any], error: _Error) -> tuple[int, ...]:
    value = data.get("seeds")
    if isinstance(value, str):
        try:
            seeds = parse_seeds(value, option=None)
        except CompareError as exc:
            raise error("seeds", str(exc)) from None
    elif isinstance(value, list) and value:
        for number, item in enumerate(value, start=1):
            if isinstance(item, bool) or not isinstance(item, int):
                raise error(f"seeds[{number}]", f"must be an integer, got {item!r}")
        seeds = list(dict.fromkeys(value))
    else:
        raise error("seeds", 'must be a list such as "1-10" or "1,3,5", or an array of integers')
    for seed in seeds:
        if not 0 <= seed <= MAX_SEED:
            raise error("seeds", f"seed {seed} is outside 0-{MAX_SEED}")
    return tuple(seeds)


def _grid(table: Any, error: _Error) -> list[tuple[str, tuple[Any, ...]]]:
    """The grid's (dotted key, values), nested tables flattened (``[grid.vehicle] mass_kg = [...]``)."""
    if not isinstance(table, dict):
        raise error("grid", "must be a table of dotted mission paths, each with an array of values")
    grid: list[tuple[str, tuple[Any, ...]]] = []

    def walk(node: Mapping[str, Any], prefix: str) -> None:
        for key, value in node.items():
            dotted = f"{prefix}{key}"
            if isinstance(value, dict):
                walk(value, f"{dotted}.")
            elif not isinstance(value, list) or not value:
                raise error(f"grid.{dotted}", "must be a non-empty array of the values to fly")
            else:
                for number, item in enumerate(value, start=1):
                    if value.index(item) != number - 1:
                        raise error(f"grid.{dotted}[{number}]", f"{item!r} is given twice")
                if dotted == SEEDED_BY_THE_STUDY:
                    raise error(f"grid.{dotted}", "each flight's seed comes from the study's seeds: grid those")
                grid.append((dotted, tuple(value)))

    walk(table, "")
    return grid


def _cells(grid: list[tuple[str, tuple[Any, ...]]], base: MissionBundle, error: _Error) -> tuple[Cell, ...]:
    """Every cell's mission, checked: first each value alone, then each combination."""
    for key, values in grid:
        for number, value in enumerate(values, start=1):
            _checked(base, {key: value}, error, f"grid.{key}[{number}]", "")
    keys = [key for key, _ in grid]
    cells = []
    for values in itertools.product(*(values for _, values in grid)):
        overrides = dict(zip(keys, values, strict=True))
        where = ", ".join(f"{key} = {value!r}" for key, value in overrides.items())
        bundle = _checked(base, overrides, error, "grid", f"the cell {where}: ")
        cells.append(Cell(tuple(values), bundle))
    return tuple(cells)


def _checked(
    base: MissionBundle, overrides: Mapping[str, Any], error: _Error, field: str, prefix: str
) -> MissionBundle:
    """``base`` with ``overrides``, validated; a failure is ``error(field, prefix + why)``."""
    try:
        bundle = base.with_overrides(overrides)
    except OverrideError as exc:
        raise error(field, f"{prefix}not a mission field: {exc}") from None
    try:
        check_bundle(bundle)
    except MissionError as exc:
        value = ", ".join(repr(v) for v in overrides.values())
        raise error(field, f"{prefix}{value} is refused by the mission: {exc.field}: {exc.message}") from None
    return bundle


def _gains(
    table: Any, path: Path, controllers: tuple[ControllerInfo, ...], error: _Error
) -> tuple[dict[str, str], dict[str, Path]]:
    if not isinstance(table, dict):
        raise error("gains", "must be a table: controller = gains file")
    by_name = {info.name: info for info in controllers}
    texts: dict[str, str] = {}
    paths: dict[str, Path] = {}
    for controller, value in table.items():
        field = f"gains.{controller}"
        if controller not in by_name:
            raise error(field, f"{controller!r} is not among the study's controllers ({', '.join(by_name)})")
        if not isinstance(value, str) or not value:
            raise error(field, "must be the path of a gains file (a string)")
        gains_path = path.parent / value
        if not gains_path.is_file():
            raise error(field, f"no such file: {gains_path}")
        load_gains(gains_path, by_name[controller])  # GainsError: the file's own line
        texts[controller] = gains_path.read_text(encoding="utf-8")
        paths[controller] = gains_path
    return texts, paths


__all__ = ["Cell", "MissionError", "Study", "StudyError", "load_study"]
