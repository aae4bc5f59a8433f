"""The controllers' ids and the names the paper gives them, in one place.

An id is what ``--controller``, a gains file's ``controller`` key and a flight log's ``controller``
field hold; a label is how tables and figures name the controller (the paper's Table 1).
"""

from __future__ import annotations

CONTROLLER_LABELS: dict[str, str] = {"annpd": "ANN-PD", "pid": "PID_pos", "fcu": "PID_FCU"}
"""Each controller's id and its label, in the order tables and choices list them."""

CONTROLLER_IDS: tuple[str, ...] = tuple(CONTROLLER_LABELS)
"""The controllers' ids (``annpd``, ``pid``, ``fcu``)."""


def controller_label(controller: str) -> str:
    """The label of ``controller``; an id annpd does not know (a log of another program) as it is."""
    return CONTROLLER_LABELS.get(controller, controller)
