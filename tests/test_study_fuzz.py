"""Property-based fuzzing of the three file formats of studies and tuning: a controller's gains
file, a study file and a tuning space file.

Whatever the text, a loader either accepts it or raises the format's own error (``GainsError``,
``StudyError``, or for a study the mission's ``MissionError``) naming the file, a line inside it
(or none) and a field, on one line; never another exception, never a hang, never a file written
beside the input. Documents are drawn from each format's own keys and from junk, written as valid
TOML, and half the time mutated by a character or two into invalid TOML; others are the shared
harness's line edits of a valid file (tests/support_fuzz.py). Seeded (derandomized) and fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hypothesis import given
from hypothesis import strategies as st
from support_cli import REPO
from support_fuzz import accepted_or_own_error, damaged, fresh_folder, fuzz_settings, mutated_lines, no_file_written

from annpd_cli.control import GainsError, dump_gains, load_gains_file, tunable_fields
from annpd_cli.mission import MissionError
from annpd_cli.plugin.builtin import BUILTINS
from annpd_cli.plugin.registry import known_controllers
from annpd_cli.study.space import SpaceError, load_space, space_text
from annpd_cli.study.spec import StudyError, load_study
from annpd_cli.study.toml_text import dumps

FUZZ = fuzz_settings(120)

_SCALARS = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.sampled_from(["annpd", "pid", "fcu", "clamped", "log", "linear", "code", "1-3", "x"]),
)
_VALUES = st.recursive(
    _SCALARS,
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=8,
)


def _documents(keys: list[str]) -> st.SearchStrategy[dict[str, Any]]:
    """Tables whose keys are mostly the format's own (dotted names nest), with values of any kind."""
    key = st.one_of(st.sampled_from(keys), st.text(min_size=1, max_size=6))
    return st.dictionaries(key, _VALUES, max_size=6).map(_nest)


def _nest(flat: dict[str, Any]) -> dict[str, Any]:
    document: dict[str, Any] = {}
    for dotted, value in flat.items():
        *parents, leaf = dotted.split(".")
        node = document
        for part in parents:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                break
            node = child
        else:
            node[leaf] = value
    return document


@st.composite
def _texts(draw: Any, documents: st.SearchStrategy[dict[str, Any]]) -> bytes:
    """Valid TOML of a drawn document, or that text with a few characters inserted or deleted,
    then perhaps cut short or given non-UTF-8 bytes (the shared harness's ``damaged``)."""
    text = dumps(draw(documents))
    for _ in range(draw(st.integers(min_value=0, max_value=2))):
        at = draw(st.integers(min_value=0, max_value=len(text)))
        if draw(st.booleans()) and text:
            text = text[:at] + text[at + 1 :]
        else:
            text = text[:at] + draw(st.sampled_from(list("[]{}=\"'.,#\n \\x1"))) + text[at:]
    return draw(damaged(text.encode("utf-8")))


def _check(data: bytes, load: Any, errors: tuple[type[Exception], ...], also: tuple[Path, ...] = ()) -> None:
    """Load ``data`` from a fresh folder: accepted, or one of ``errors`` naming the file (or one of
    ``also``: a study's mission), in one line; nothing written beside it."""
    with fresh_folder() as folder:
        path = folder / "input.toml"
        path.write_bytes(data)
        with no_file_written(folder):
            accepted_or_own_error(lambda: load(path), errors, [path, *also])


_GAINS_KEYS = [
    "controller",
    *{name for info in BUILTINS.values() for name in tunable_fields(info.gains)},
    "integrator",
    "ann_xy.hidden",
    "attitude.mapping",
    "ann_z.at_limit",
]


def _load_gains_file(path):
    return load_gains_file(path, known_controllers())


@FUZZ
@given(_texts(_documents(_GAINS_KEYS)))
def test_gains_files_are_accepted_or_refused_in_one_line(data):
    _check(data, _load_gains_file, (GainsError,))


_GAINS_SKELETONS = [dump_gains(info.default_gains(), info.name) for info in BUILTINS.values()]


@FUZZ
@given(mutated_lines(_GAINS_SKELETONS, keys=_GAINS_KEYS))
def test_each_controllers_gains_file_with_line_edits(data):
    """The shared harness's line edits of each controller's full gains file (dump_gains)."""
    _check(data, _load_gains_file, (GainsError,))


_STUDY_KEYS = [
    "name",
    "controllers",
    "seeds",
    "grid.vehicle.mass_kg",
    "grid.vehicle.wind.speed_mps",
    "grid.phase.2.duration_s",
    "grid.event.1.motor",
    "grid.geofence.radius_m",
    "grid.settings.rate_hz",
    "gains.annpd",
]


HOVER = REPO / "missions" / "hover.toml"


@st.composite
def _studies(draw: Any) -> bytes:
    head = f'mission = "{HOVER}"\n'.encode() if draw(st.booleans()) else b""
    return head + draw(_texts(_documents(_STUDY_KEYS)))


_STUDY_SKELETON = (
    f'name = "s"\nmission = "{HOVER}"\ncontrollers = ["annpd", "pid"]\nseeds = "1-3"\n[grid]\n'
    '"vehicle.wind.speed_mps" = [0.0, 3.0]\n"phase.2.duration_s" = [10.0]\n"event.1.motor" = [1]\n'
)


@FUZZ
@given(_studies())
def test_study_files_are_accepted_or_refused_in_one_line(data):
    _check(data, load_study, (StudyError, MissionError, GainsError), also=(HOVER,))


@FUZZ
@given(mutated_lines([_STUDY_SKELETON], keys=[key.removeprefix("grid.") for key in _STUDY_KEYS]))
def test_study_files_with_line_edits(data):
    _check(data, load_study, (StudyError, MissionError, GainsError), also=(HOVER,))


_SPACE_KEYS = [
    f"{name}.{bound}" for name in ("xy.kp_per_s2", "ann_xy.n_hidden", "MPC_XY_P") for bound in ("low", "high", "scale")
]


@FUZZ
@given(_texts(_documents(_SPACE_KEYS)), st.sampled_from(["annpd", "pid", "fcu"]))
def test_space_files_are_accepted_or_refused_in_one_line(data, controller):
    _check(data, lambda path: load_space(path, BUILTINS[controller]), (SpaceError,))


@FUZZ
@given(mutated_lines([space_text(BUILTINS[name]) for name in ("annpd", "pid")], keys=_SPACE_KEYS))
def test_the_declared_spaces_with_line_edits(data):
    _check(data, lambda path: load_space(path, BUILTINS["annpd"]), (SpaceError,))
