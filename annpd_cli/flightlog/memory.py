"""The rows of the flight being logged, kept to be read back without parsing flight.csv.

A flight's summary is computed from its rows the moment it lands. Parsing them out of the
flight.csv just written costs about 40 ms for the paper mission (a float() of every field), which
the flight's wall time pays; :class:`RowMemory` keeps the rows as written instead (one tuple per
row) and types them column by column, as ``read_flight_csv`` would, when they are asked for.

Only the value types the flight loop writes are typed from memory: number columns hold floats or
None, integer columns ints, the ``armed`` column bools or ints, text columns str (without a comma,
a quote or a line break, which the CSV would quote or change) or None. Any other value, or more
rows than ``MAX_ROWS``, and :meth:`RowMemory.rows` returns None: the summary then reads flight.csv,
so what it says never depends on which of the two it came from.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from annpd_cli.flightlog.columns import BOOL_COLUMNS, FLIGHT_CSV_COLUMNS, INT_COLUMNS, TEXT_COLUMNS

if TYPE_CHECKING:
    import numpy as np

    from annpd_cli.flightlog.reader import FlightRows

#: 15 minutes at 50 Hz; a row held costs about 1.5 kB (its tuple and float objects), so at most
#: about 70 MB. A longer flight's summary reads its flight.csv back.
MAX_ROWS = 45_000
_NUMBER_TYPES = frozenset({float, type(None)})
_BOOL_TYPES = frozenset({bool, int})
_TEXT_TYPES = frozenset({str, type(None)})
_QUOTED_OR_CHANGED = re.compile(r'[,"\r\n]')  # what the CSV quotes, or turns into a space


class RowMemory:
    """The ``flight.csv`` rows written so far (append each as it is written; ``rows`` at the end),
    of the log's ``columns`` (FLIGHT_CSV_COLUMNS, then a controller's own: numbers)."""

    def __init__(self, columns: Sequence[str] = FLIGHT_CSV_COLUMNS) -> None:
        self._columns = tuple(columns)
        self._rows: list[tuple[object, ...]] | None = []

    def append(self, values: Sequence[object]) -> None:
        """Keep one row: ``values`` in the columns' order, as given to ``FlightLog.write_row``."""
        rows = self._rows
        if rows is None:
            return
        if len(rows) >= MAX_ROWS:
            self._rows = None  # too long to hold: the summary reads the file
            return
        rows.append(tuple(values))

    def rows(self, path: Path) -> FlightRows | None:
        """The rows kept, typed as ``read_flight_csv(path)`` reads them from the complete
        flight.csv at ``path``; None when they are too many or a value is not of a type kept
        exactly (see the module docstring)."""
        if self._rows is None:
            return None
        from annpd_cli.flightlog.reader import FlightRows  # numpy: the writer does not need it

        n_rows = len(self._rows)
        by_column = list(zip(*self._rows, strict=True)) if n_rows else [() for _ in self._columns]
        if len(by_column) != len(self._columns):
            return None
        columns: dict[str, np.ndarray] = {}
        for name, values in zip(self._columns, by_column, strict=True):
            column = _typed(name, values)
            if column is None:
                return None
            columns[name] = column
        first_row_line = 2  # line 1 is the header
        return FlightRows(columns, n_rows, False, path, list(range(first_row_line, first_row_line + n_rows)))


def _typed(name: str, values: tuple[object, ...]) -> np.ndarray | None:
    """One column as ``read_flight_csv`` types it from the text ``format_field`` wrote, or None
    when a value is of a type not kept exactly."""
    import numpy as np  # here: writing a log does not need it (the flight has it by now)

    types = set(map(type, values))
    if name in TEXT_COLUMNS:
        if not types <= _TEXT_TYPES:
            return None
        texts = ["" if value is None else value for value in values]
        if _QUOTED_OR_CHANGED.search("".join(texts)):  # type: ignore[arg-type]  # str, checked above
            return None
        return np.array(texts, dtype=str)
    if name in BOOL_COLUMNS:
        if not types <= _BOOL_TYPES:
            return None
        return np.array([value == 1 for value in values], dtype=bool)  # "1" reads back True, "2" not
    if name in INT_COLUMNS:
        if types - {int}:
            return None
        try:
            return np.array(values, dtype=np.int64)
        except OverflowError:  # the reader refuses it too, naming the line
            return None
    if not types <= _NUMBER_TYPES:
        return None
    return np.array(values, dtype=np.float64)  # None becomes NaN, as an empty field does
