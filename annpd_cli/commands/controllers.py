"""``annpd controllers``: every controller annpd can fly, where each came from, and what is wrong.

The built-in three come first, then those installed packages register (``plugin.registry``);
an entry point that cannot be imported, is no controller, or shares a name is one line each.
"""

from __future__ import annotations

from typing import Any


def listing() -> tuple[Any, list[dict[str, Any]], list[str]]:
    """The controllers as a rich table, the same as JSON rows, and the problems found (one line each)."""
    from rich.table import Table

    from annpd_cli.control import tunable_fields
    from annpd_cli.plugin.registry import list_controllers

    found = list_controllers()
    table = Table(title=f"{len(found.controllers)} controllers")
    for column in ("name", "label", "output", "gains", "tunable", "default space", "from"):
        table.add_column(column)
    rows = []
    for info in found.controllers:
        row = {
            "name": info.name,
            "label": info.label,
            "output": info.output,
            "gains": info.gains.__name__,
            "tunable": len(tunable_fields(info.gains)),
            "default_space": len(info.search_space),
            "source": info.source,
            "ref": info.ref,
        }
        rows.append(row)
        cells = [str(row[key]) for key in ("name", "label", "output", "gains", "tunable", "default_space")]
        table.add_row(*cells, info.source)
    return table, rows, list(found.problems)


def space_file(ref: str) -> str:
    """The default tuning space of the controller ``ref`` names, as a space file's text, checked.

    Raises:
        ControllerError: no such controller. SpaceError: it declares none, or a bad one.
    """
    from annpd_cli.plugin.registry import find_controller
    from annpd_cli.study.space import declared_space, space_text

    info = find_controller(ref)
    declared_space(info)
    return space_text(info)
