"""A small fuzzing harness for the files annpd reads: document mutators and the checks every reader
must pass. Used by tests/test_fuzz_*.py; meant for every later file format too.

The property, for any reader of a file format::

    the reader accepts the file, or raises the format's own error, which names the file (and,
    where the format has them, the line and the field); never another exception, never a hang,
    never a file written beside the input.

A property test draws a structurally plausible document from a valid skeleton with one of the
strategies below, writes it into a fresh folder and calls the reader in process through
:func:`accepted_or_own_error` inside :func:`no_file_written`; a smaller seeded sample goes through
the program itself with :func:`run_program`. For example, for a hypothetical ``load_study``::

    from support_fuzz import accepted_or_own_error, fresh_folder, fuzz_settings, mutated_lines, no_file_written

    @fuzz_settings(200)
    @given(mutated_lines([SKELETON], keys=STUDY_KEYS))
    def test_study_files_load_or_fail_in_one_line(document):
        with fresh_folder() as folder:
            path = folder / "study.toml"
            path.write_bytes(document)
            with no_file_written(folder):
                accepted_or_own_error(lambda: load_study(path), StudyError, [path])

Strategies (each draws the file's content as ``bytes``):

- :func:`mutated_lines`: up to ``max_edits`` line edits of a text skeleton (TOML, CSV, any
  line-oriented text): delete, duplicate, swap or insert a line (``lines``: e.g. stray ``[[phase]]``
  headers), replace the value of a ``key = value`` line by one of ``values``, rename its key (to one
  of ``keys`` or a near miss), replace, drop or add a comma-separated cell; then :func:`damaged`.
- :func:`mutated_json`: up to ``max_edits`` edits anywhere in the tree of a JSON skeleton: delete a
  key or an element, replace a value by one of ``JSON_VALUES``, add a stray key; dumped as JSON
  text (NaN and Infinity included, as Python's json writes and reads them); then :func:`damaged`.
- :func:`damaged`: most often the bytes as they are; else cut short at some byte, or with
  non-UTF-8 bytes or a NUL inserted somewhere.

Value lists: ``TOML_VALUES`` (nan, inf, -inf, 1e309, huge and negative integers, empty strings,
strings for numbers, arrays, inline tables, booleans, dates), ``JSON_VALUES`` (the same in JSON),
``CSV_CELLS`` (the same as CSV cells).

Checks:

- :func:`accepted_or_own_error` ``(read, error_type, paths)``: runs ``read()`` under
  :func:`time_limit` (``CASE_TIME_LIMIT_S``) and returns an :class:`Outcome`. An ``error_type``
  must name one of ``paths`` at the start of its message; a :class:`FileFieldError` (mission,
  gains, flight log errors) must also have a field, a line inside the file (or None) and the
  ``path:line: field: message`` form. Any other exception propagates, so that hypothesis reports
  and shrinks it.
- :func:`no_file_written` ``(folder, allowed=())``: fails when a file appears in, disappears from or
  changes in ``folder`` (recursively) during the block, except under the ``allowed`` subfolders.
- :func:`run_program` ``(argv, statuses=...)``: runs a program with standard input closed and
  ``PROGRAM_TIME_LIMIT_S``; asserts its exit status is one of ``statuses``, no traceback on stderr,
  and after a failure exactly one line on stderr naming every string in ``names``.

Settings: :func:`fuzz_settings` ``(max_examples)``: derandomized (the same examples on every run),
no example database, no deadline (the machine may be loaded; :func:`time_limit` bounds each case).
"""

from __future__ import annotations

import copy
import json
import os
import signal
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from annpd_cli.mission.errors import FileFieldError

CASE_TIME_LIMIT_S = 10.0  # wall time for one in-process case (a loaded 2-core machine; cases take ms)
PROGRAM_TIME_LIMIT_S = 60.0  # wall time for one run of a program

TOML_VALUES: tuple[str, ...] = (
    "nan", "inf", "-inf", "+inf", "1e309", "-1e309", "1e-320", "0", "-0.0", "-1", "0.001", "5e5",
    "100000000", "9223372036854775807", "-9223372036854775808", "99999999999999999999999",
    '""', '"3.0"', '"x"', '"\\u0000"', '"../README.md"', '"/dev/zero"', '"."',
    "[]", "[1]", "[1.0, 2.0]", "[1.0, 2.0, 3.0]", "[nan, 0.0, 3.0]", "[0.0, 0.0, 1e300]",
    "[[1.0, 2.0, 3.0]]", "[[]]", '["a", 1]', "{}", "{ a = 1 }", "{ speed_mps = 1e309 }",
    "true", "false", "1979-05-27", "07:32:00", "1979-05-27T07:32:00Z",
)  # fmt: skip
"""Replacement values for ``key = value`` lines of TOML files, as TOML text."""

JSON_VALUES: tuple[Any, ...] = (
    float("nan"), float("inf"), float("-inf"), 1e308, -1e308, 1e-320, 0, -1, 0.5, 2**63, -(2**63), 10**30,
    "", "3.0", "x", "\u0000", [], [1], [1.0, 2.0], [1.0, 2.0, 3.0], [[1.0, 2.0]], {}, {"a": 1},
    {"type": "land"}, True, False, None,
)  # fmt: skip
"""Replacement values for JSON documents (NaN and the infinities are written as Python's json does)."""

CSV_CELLS: tuple[str, ...] = (
    "nan", "inf", "-inf", "1e309", "-1e309", "1e-320", "", " ", "0", "-0", "-1", "0.001", "1e6", "1e300",
    "9223372036854775807", "99999999999999999999999", "x", '"1.0"', '"a,b"', '"', "true", "#", "0x10", "1_000",
    "motor_failure:1", "motor_failure:x", "motor_failure:", "touchdown", "IN_AIR", "ON_GROUND",
)  # fmt: skip
"""Replacement cells for CSV rows."""

NON_UTF8: tuple[bytes, ...] = (b"\xff", b"\xfe\xff", b"\xc3\x28", b"\xed\xa0\x80", b"\x80abc", b"\x00")


def fuzz_settings(max_examples: int) -> settings:
    """Hypothesis settings for a fuzz test: seeded, no database, no deadline, own folders allowed."""
    return settings(
        max_examples=max_examples,
        derandomize=True,
        database=None,
        deadline=None,
        suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow, HealthCheck.data_too_large],
    )


# -- strategies --------------------------------------------------------------------------------------


@st.composite
def damaged(draw: st.DrawFn, data: bytes) -> bytes:
    """``data`` as it is (most often), or cut short, or with non-UTF-8 bytes or a NUL inserted."""
    kind = draw(st.sampled_from(("intact",) * 8 + ("cut", "bytes")))
    if kind == "intact" or not data:
        return data
    at = draw(st.integers(0, len(data)))
    if kind == "cut":
        return data[:at]
    return data[:at] + draw(st.sampled_from(NON_UTF8)) + data[at:]


def _near_misses(key: str) -> list[str]:
    """Keys a person might write instead of ``key``: another case, a dash, a lost or a doubled letter."""
    return [key.upper(), key.replace("_", "-"), key[:-1], key + key[-1], f'"{key}"', f"{key}.x"]


@st.composite
def mutated_lines(
    draw: st.DrawFn,
    skeletons: Sequence[str],
    *,
    values: Sequence[str] = TOML_VALUES,
    lines: Sequence[str] = (),
    keys: Sequence[str] = (),
    max_edits: int = 3,
) -> bytes:
    """A skeleton (drawn from ``skeletons``) with 1 to ``max_edits`` line edits, then :func:`damaged`.

    ``lines`` are inserted as they are (headers such as ``[[phase]]``, or whole ``key = value``
    lines); ``keys`` name the keys a rename or an inserted ``key = value`` may use.
    """
    text_lines = draw(st.sampled_from(list(skeletons))).split("\n")
    edits = ["delete", "duplicate", "swap", "value", "rename", "cell", "add key"] + (["insert"] * bool(lines))
    for _ in range(draw(st.integers(1, max_edits))):
        edit = draw(st.sampled_from(edits))
        index = draw(st.integers(0, max(0, len(text_lines) - 1)))
        line = text_lines[index] if text_lines else ""
        if edit == "delete" and text_lines:
            del text_lines[index]
        elif edit == "duplicate":
            text_lines.insert(index, line)
        elif edit == "swap" and text_lines:
            other = draw(st.integers(0, len(text_lines) - 1))
            text_lines[index], text_lines[other] = text_lines[other], text_lines[index]
        elif edit == "insert":
            text_lines.insert(index, draw(st.sampled_from(list(lines))))
        elif edit == "add key":
            key = draw(st.sampled_from(list(keys) or ["x"]))
            text_lines.insert(index, f"{key} = {draw(st.sampled_from(list(values)))}")
        elif edit == "value" and "=" in line:
            key, _, _ = line.partition("=")
            text_lines[index] = f"{key}= {draw(st.sampled_from(list(values)))}"
        elif edit == "rename" and "=" in line:
            key, _, value = line.partition("=")
            choices = list(keys) + _near_misses(key.strip() or "x")
            text_lines[index] = f"{draw(st.sampled_from(choices))} ={value}"
        elif edit == "cell" and "," in line:
            cells = line.split(",")
            at = draw(st.integers(0, len(cells) - 1))
            how = draw(st.sampled_from(("replace", "replace", "drop", "add")))
            if how == "replace":
                cells[at] = draw(st.sampled_from(list(values)))
            elif how == "drop":
                del cells[at]
            else:
                cells.insert(at, draw(st.sampled_from(list(values))))
            text_lines[index] = ",".join(cells)
    return draw(damaged("\n".join(text_lines).encode()))


def _json_paths(node: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path (keys and indices from the root) to a value of a JSON tree, the root's included."""
    paths = [path]
    if isinstance(node, dict):
        for key, value in node.items():
            paths += _json_paths(value, (*path, key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            paths += _json_paths(value, (*path, index))
    return paths


@st.composite
def mutated_json(draw: st.DrawFn, skeleton: Any, *, keys: Sequence[str] = (), max_edits: int = 3) -> bytes:
    """The JSON value ``skeleton`` with 1 to ``max_edits`` edits anywhere in its tree, as JSON text
    (indented, as annpd writes its JSON files), then :func:`damaged`. ``keys`` are stray keys an
    edit may add to an object."""
    document = copy.deepcopy(skeleton)
    for _ in range(draw(st.integers(1, max_edits))):
        path = draw(st.sampled_from(_json_paths(document)))
        edit = draw(st.sampled_from(("delete", "replace", "replace", "add key")))
        if not path:
            if edit == "replace":
                document = copy.deepcopy(draw(st.sampled_from(JSON_VALUES)))
            continue
        parent = document
        for step in path[:-1]:
            parent = parent[step]
        if edit == "delete":
            del parent[path[-1]]
        elif edit == "replace":
            parent[path[-1]] = copy.deepcopy(draw(st.sampled_from(JSON_VALUES)))
        elif isinstance(parent[path[-1]], dict):
            stray = draw(st.sampled_from([*keys, "x", ""]))
            parent[path[-1]][stray] = copy.deepcopy(draw(st.sampled_from(JSON_VALUES)))
    return draw(damaged((json.dumps(document, indent=2) + "\n").encode()))


# -- checks ------------------------------------------------------------------------------------------


class CaseTimeout(AssertionError):
    """A case did not finish within its time limit (a hang, as far as the test is concerned)."""


@contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    """Raise :class:`CaseTimeout` in the block after ``seconds`` of wall time (SIGALRM; main thread).

    An alarm already set (pytest-timeout's) is suspended and re-armed with what is left of it.
    """

    def expire(signum: int, frame: object) -> None:
        raise CaseTimeout(f"no answer within {seconds:g} s")

    previous_handler = signal.signal(signal.SIGALRM, expire)
    outer_left_s, outer_interval_s = signal.setitimer(signal.ITIMER_REAL, seconds)
    started = time.monotonic()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous_handler)
        if outer_left_s:
            left_s = max(outer_left_s - (time.monotonic() - started), 0.001)
            signal.setitimer(signal.ITIMER_REAL, left_s, outer_interval_s)


@dataclass(frozen=True)
class Outcome:
    """What a reader made of a document: its result (``accepted``) or its own error."""

    value: Any = None
    error: BaseException | None = None

    @property
    def accepted(self) -> bool:
        return self.error is None


def check_names_file(error: BaseException, paths: Sequence[Path | str]) -> None:
    """Assert that ``error`` starts by naming one of ``paths``; for a :class:`FileFieldError`, also
    that it has a field, a line inside its file (or None), and the ``path:line: field: message`` form."""
    text = str(error)
    assert "\n" not in text, f"an error message is one line: {text!r}"
    named = [str(path) for path in paths if text.startswith(f"{path}:")]
    assert named, f"{type(error).__name__} does not start with one of {[str(p) for p in paths]}: {text!r}"
    if isinstance(error, FileFieldError):
        assert error.path in named, (error.path, named)
        assert error.field, f"no field in {text!r}"
        if error.line is not None:
            line_count = Path(error.path).read_bytes().count(b"\n") + 1
            assert 1 <= error.line <= line_count, f"line {error.line} of a {line_count}-line file: {text!r}"
        where = error.path if error.line is None else f"{error.path}:{error.line}"
        assert text == f"{where}: {error.field}: {error.message}", text


def accepted_or_own_error(
    read: Callable[[], Any],
    error_type: type[BaseException] | tuple[type[BaseException], ...],
    paths: Sequence[Path | str],
    time_limit_s: float = CASE_TIME_LIMIT_S,
) -> Outcome:
    """``read()``'s result, or its ``error_type`` error checked by :func:`check_names_file`.

    Any other exception, or no answer within ``time_limit_s``, fails the test.
    """
    with time_limit(time_limit_s):
        try:
            return Outcome(value=read())
        except error_type as error:
            check_names_file(error, paths)
            return Outcome(error=error)


def _snapshot(folder: Path, allowed: Sequence[str]) -> dict[str, tuple[int, int]]:
    """Size and modification time of every file under ``folder``, except under ``allowed`` subfolders."""
    files = {}
    for root, dirs, names in os.walk(folder):
        relative_root = Path(root).relative_to(folder)
        dirs[:] = [d for d in dirs if str(relative_root / d) not in allowed]
        for name in [*names, *dirs]:
            stat = (Path(root) / name).lstat()
            files[str(relative_root / name)] = (stat.st_size, stat.st_mtime_ns)
    return files


@contextmanager
def no_file_written(folder: Path | str, allowed: Sequence[str] = ()) -> Iterator[None]:
    """Fail when the block creates, deletes or changes anything in ``folder`` (recursively), except
    under the subfolders named in ``allowed`` (relative to ``folder``)."""
    folder = Path(folder)
    before = _snapshot(folder, allowed)
    yield
    after = _snapshot(folder, allowed)
    changed = sorted(name for name in before.keys() | after.keys() if before.get(name) != after.get(name))
    assert not changed, f"files written beside the input in {folder}: {changed}"


@contextmanager
def fresh_folder() -> Iterator[Path]:
    """A new empty folder for one example, removed afterwards (hypothesis reuses function fixtures)."""
    with tempfile.TemporaryDirectory(prefix="annpd-fuzz-") as folder:
        yield Path(folder)


def run_program(
    argv: Sequence[str | os.PathLike[str]],
    *,
    statuses: Sequence[int],
    names: Sequence[str] = (),
    cwd: Path | str | None = None,
    timeout_s: float = PROGRAM_TIME_LIMIT_S,
) -> subprocess.CompletedProcess[str]:
    """Run ``argv`` with standard input closed and check it as a user would see it: exit status in
    ``statuses``, no traceback, and after a failure exactly one line on stderr naming each of ``names``."""
    done = subprocess.run(
        [os.fspath(arg) for arg in argv],
        cwd=cwd,
        capture_output=True,
        text=True,
        errors="replace",
        stdin=subprocess.DEVNULL,
        timeout=timeout_s,
    )
    assert "Traceback" not in done.stderr, done.stderr
    assert done.returncode in statuses, (done.returncode, done.stderr)
    if done.returncode != 0:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert len(lines) == 1, done.stderr
        for name in names:
            assert name in lines[0], (name, lines[0])
    return done
