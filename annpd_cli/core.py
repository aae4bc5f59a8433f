"""Which core runs: the modules the install compiled with mypyc, or their Python source.

A failed compile installs the Python source, which flies the same flights bit for bit but about
1.5 times slower, and ``pip install -q`` hides what the build said. So annpd says it itself: once
per install (and per reason), on stderr, with the build's reason and the command that fixes it.
``annpd --version`` and ``annpd doctor`` say which core runs every time; each flight's meta.json
records it. ``ANNPD_PURE_PYTHON=1`` (the source on purpose) is reported but not warned about.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from typing import TextIO

from . import BUILD_ID, SOURCE_REASON

#: The guard's reason when the user asked for the source (setup.py's ``_GUARD``).
ON_PURPOSE = "ANNPD_PURE_PYTHON=1 is set"


def describe(source_reason: str) -> str:
    """A core in words, as the built-in vehicle says its own: ``compiled`` or ``source (<why>)``."""
    return "compiled" if not source_reason else f"source ({source_reason})"


def client_core() -> str:
    """This process's core, in words (:func:`describe`)."""
    return describe(SOURCE_REASON)


def fix_command() -> str:
    """The command that compiles the core again, with the build's output shown."""
    root = Path(__file__).resolve().parent.parent
    if (root / "pyproject.toml").is_file():  # an editable install or a checkout
        return f"pip install -v -e {root}"
    return "pip install -v --force-reinstall --no-deps annpd"


def warn_if_slow(stream: TextIO | None = None) -> None:
    """Say on ``stream`` (stderr) that the Python source of the core runs and why, unless asked for
    or already said for this install and reason (a marker in annpd's cache folder)."""
    if not SOURCE_REASON or SOURCE_REASON == ON_PURPOSE:
        return
    marker = _marker(SOURCE_REASON)
    if marker is not None and marker.exists():
        return
    print(
        f"annpd: warning: the core runs from its Python source, about 1.5x slower: {SOURCE_REASON}. "
        f"To compile it (a C compiler is needed): {fix_command()}",
        file=stream if stream is not None else sys.stderr,
    )
    if marker is None:
        return
    try:
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.touch()
    except OSError:
        pass  # a read-only home: warned again next time, never silent


def _marker(reason: str) -> Path | None:
    """Where the warning for this build and reason is remembered (None: no build to tie it to)."""
    if not BUILD_ID:
        return None
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "annpd"
    digest = hashlib.sha256(f"{BUILD_ID}\n{reason}".encode()).hexdigest()[:16]
    return cache / f"source-core-warned-{digest}"
