"""Finding a controller by what ``--controller`` says: a name, ``MODULE:ATTR`` or ``FILE.py:ATTR``.

- A **name**: a built-in controller (``builtin.py``; found without looking at what is installed,
  so flying one costs no discovery), one already loaded in this process, or one an installed
  package registers under the entry-point group :data:`ENTRY_POINT_GROUP`, as
  ``[project.entry-points."annpd.controllers"] NAME = "module:Class"`` in its pyproject.toml.
- ``MODULE:ATTR``: the attribute (dotted for a nested one) of an importable module, the current
  folder first on the path, as ``python -m`` has it.
- ``FILE.py:ATTR``: the attribute of a Python file, loaded under a module name of its own.

Whatever the way, the object found is declared (``declaration.declare``) and kept by its name for
the rest of the process (gains files, the studies' flights name it so). The built-in names are
reserved; two packages that register one name, or a loaded controller whose name another holds,
are a clash. Each failure is one :class:`ControllerError` line (exit 2), before anything is armed.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from annpd_cli.plugin.builtin import BUILTINS
from annpd_cli.plugin.declaration import ControllerError, ControllerInfo, declare

if TYPE_CHECKING:
    from importlib.metadata import EntryPoint

ENTRY_POINT_GROUP = "annpd.controllers"
"""The entry-point group installed packages register their controllers in."""

_loaded: dict[str, ControllerInfo] = {}  # by name: what this process found outside the built-ins


class Listing(NamedTuple):
    """What ``annpd controllers`` shows: every controller found (``controllers``) and every
    problem, one line each (``problems``: an import error, a clash, a bad declaration)."""

    controllers: tuple[ControllerInfo, ...]
    problems: tuple[str, ...]


def find_controller(ref: str, relative_to: Path | None = None, what: str = "controller") -> ControllerInfo:
    """The controller ``ref`` names (module docstring); a relative ``FILE.py`` is taken from
    ``relative_to`` (a study file's folder), else from the current folder. ``what`` starts an
    error's line (the option that gave ``ref``, ``--controller``; empty: nothing).

    Raises:
        ControllerError: not found, cannot be imported, not a controller, or a clash of names.
    """
    if ref in BUILTINS:
        return BUILTINS[ref]
    if ref in _loaded:
        return _loaded[ref]
    target, colon, attribute = ref.rpartition(":")
    if not colon:
        return _by_entry_point(ref, what)
    if not target or not attribute:
        raise ControllerError(f"{what} {ref!r}: use a name, MODULE:ATTR or FILE.py:ATTR".lstrip())
    if target.endswith(".py") or os.sep in target:
        path = Path(target)
        if not path.is_absolute() and relative_to is not None:
            path = relative_to / path
        declared, source, ref = _from_file(path.resolve(), attribute, what)
    else:
        declared, source = _from_module(target, attribute, what), f"module {target}"
    return _keep(declare(declared, f"{source}:{attribute}", ref))


def found(name: str) -> ControllerInfo | None:
    """The built-in controller of that name, or the one this process loaded; None for another
    (nothing is imported or looked up)."""
    return BUILTINS.get(name) or _loaded.get(name)


def controller_label(name: str) -> str:
    """The label of a built-in controller or one loaded in this process; any other name (a log of
    another program's) as it is."""
    info = found(name)
    return info.label if info is not None else name


def controller_color(name: str) -> str | None:
    """The colour a controller declares for figures (the built-in three's, one loaded here); None
    for another."""
    info = found(name)
    return info.color if info is not None else None


def declared_ratios(names: Iterable[str]) -> list[tuple[str, str, str]]:
    """The mean-error ratios the controllers declare (``compared_with``), as ``(key, numerator,
    denominator)`` with key ``<numerator>_over_<denominator>``: those of the built-in three (ANN-PD's
    over each baseline's), then of the controllers ``names`` (those found here)."""
    known = {**BUILTINS, **{name: info for name in names if (info := found(name)) is not None}}
    return [(f"{top}_over_{bottom}", top, bottom) for top, info in known.items() for bottom in info.compared_with]


def known_controllers() -> Mapping[str, ControllerInfo]:
    """Every controller by name, found on first use: the built-ins, those loaded, those installed
    (what a gains file's ``controller`` may name)."""
    return _Known()


def list_controllers() -> Listing:
    """Every controller available, with where each came from, and every problem (``annpd controllers``)."""
    controllers = list(BUILTINS.values())
    problems: list[str] = []
    by_name: dict[str, list[EntryPoint]] = {}
    for entry in _entry_points():
        by_name.setdefault(entry.name, []).append(entry)
    for name, entries in by_name.items():
        try:
            controllers.append(_load_entry_point(name, entries))
        except ControllerError as exc:
            problems.append(str(exc))
    controllers += [info for info in _loaded.values() if info not in controllers]
    return Listing(tuple(controllers), tuple(problems))


class _Known(Mapping[str, ControllerInfo]):
    def __getitem__(self, name: str) -> ControllerInfo:
        if ":" in name:
            raise KeyError(name)
        try:
            return find_controller(name)
        except ControllerError:
            raise KeyError(name) from None

    def __iter__(self) -> Iterator[str]:
        names = [*BUILTINS, *_loaded, *(entry.name for entry in _entry_points())]
        return iter(dict.fromkeys(names))

    def __len__(self) -> int:
        return sum(1 for _ in self)


def _keep(info: ControllerInfo) -> ControllerInfo:
    """Keep ``info`` by its name, refusing a name a built-in or another loaded controller holds."""
    holder = BUILTINS.get(info.name) or _loaded.get(info.name)
    if holder is not None and holder.ref != info.ref:
        raise ControllerError(
            f"{info.source}: its name {info.name!r} is taken by {holder.source}: rename one of them"
            + (" (the built-in names are reserved)" if info.name in BUILTINS else "")
        )
    _loaded[info.name] = info
    return info


def _entry_points() -> list[EntryPoint]:
    """The installed entry points of the group (importlib.metadata only now: 0.1 s at start-up)."""
    from importlib.metadata import entry_points

    return list(entry_points(group=ENTRY_POINT_GROUP))


def _by_entry_point(name: str, what: str) -> ControllerInfo:
    entries = [entry for entry in _entry_points() if entry.name == name]
    if not entries:
        available = ", ".join([*BUILTINS, *sorted({entry.name for entry in _entry_points()})])
        raise ControllerError(
            f"{what} {name!r}: no such controller; available: {available} (annpd controllers lists them), "
            "or give MODULE:CLASS or FILE.py:CLASS".lstrip()
        )
    return _keep(_load_entry_point(name, entries))


def _load_entry_point(name: str, entries: list[EntryPoint]) -> ControllerInfo:
    """The controller of ``name``'s entry points (one, or a clash); ``annpd controllers`` shows a
    built-in name taken by a package as a clash too."""
    sources = [_entry_source(entry) for entry in entries]
    if len(entries) > 1:
        raise ControllerError(
            f"controller {name!r} is registered {len(entries)} times: {'; '.join(sources)}: uninstall all but one"
        )
    if name in BUILTINS:
        raise ControllerError(f"{sources[0]}: {name!r} is a built-in controller's name (reserved): rename it")
    entry, source = entries[0], sources[0]
    try:
        declared = entry.load()
    except Exception as exc:  # noqa: BLE001 - a plug-in's import: any error is one line
        raise ControllerError(f"{source}: cannot import it: {_one_line(exc)}") from None
    info = declare(declared, source, name)
    if info.name != name:
        raise ControllerError(f"{source}: the entry point's name is {name!r}, the controller's {info.name!r}")
    return info


def _entry_source(entry: EntryPoint) -> str:
    dist = entry.dist
    package = f" of {dist.name} {dist.version}" if dist is not None else ""
    return f"entry point {entry.name} = {entry.value}{package}"


def _from_module(module_name: str, attribute: str, what: str) -> Any:
    if os.getcwd() not in sys.path:  # as python -m: a module in the current folder is found
        sys.path.insert(0, os.getcwd())
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001 - a plug-in's import: any error is one line
        raise ControllerError(
            f"{what} {module_name}:{attribute}: cannot import {module_name}: {_one_line(exc)}".lstrip()
        ) from None
    return _attribute(module, attribute, f"module {module_name}")


def _from_file(path: Path, attribute: str, what: str) -> tuple[Any, str, str]:
    """The attribute of the Python file at ``path`` (absolute), its source and its ref."""
    if not path.is_file():
        raise ControllerError(f"{what} {path}:{attribute}: no such file".lstrip())
    # A module name of its own per file, so that two files of one stem do not meet in sys.modules
    # (and the dataclasses in it can find their module).
    module_name = f"annpd_controller_{path.stem}_{hashlib.sha256(str(path).encode()).hexdigest()[:8]}"
    module = sys.modules.get(module_name)
    if module is None:
        spec = importlib.util.spec_from_file_location(module_name, path)
        assert spec is not None and spec.loader is not None  # a .py file
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # noqa: BLE001 - a plug-in's import: any error is one line
            del sys.modules[module_name]
            raise ControllerError(f"{what} {path}:{attribute}: cannot import it: {_one_line(exc)}".lstrip()) from None
    return _attribute(module, attribute, f"file {path}"), f"file {path}", f"{path}:{attribute}"


def _attribute(module: Any, attribute: str, where: str) -> Any:
    value = module
    for part in attribute.split("."):
        if not hasattr(value, part):
            raise ControllerError(f"{where}: has no {attribute}")
        value = getattr(value, part)
    return value


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__
