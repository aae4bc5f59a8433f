"""The checks that several commands share, each value checked once where the options are built.

Every refusal is a ``BadInput`` whose one line names the option and its value.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from annpd_cli.commands.errors import BadInput

if TYPE_CHECKING:
    from annpd_cli.plugin.declaration import ControllerInfo


def controller(ref: str, option: str = "--controller") -> ControllerInfo:
    """The controller ``ref`` names: a built-in's or an installed one's name, ``MODULE:CLASS`` or
    ``FILE.py:CLASS`` (``plugin.registry.find_controller``; its ``ControllerError``, naming
    ``option``, is the error)."""
    from annpd_cli.plugin.registry import find_controller

    return find_controller(ref, what=option)


def controller_list(text: str) -> list[ControllerInfo]:
    """The controllers of ``--controllers annpd,pid,FILE.py:CLASS``, in its order, each once."""
    refs = [ref.strip() for ref in text.split(",") if ref.strip()]
    if not refs:
        raise BadInput(f"--controllers {text!r}: name one or more, e.g. annpd,pid,fcu")
    chosen = [controller(ref, "--controllers") for ref in refs]
    names = [info.name for info in chosen]
    for info in chosen:
        if names.count(info.name) > 1:
            raise BadInput(f"--controllers {text!r}: {info.name} is named twice")
    return chosen


def speed(text: str) -> str:
    """The built-in vehicle's ``--speed``: ``1`` (real time), a positive factor, or ``max``."""
    if text == "max":
        return text
    try:
        value = float(text)
    except ValueError:
        raise BadInput(f"--speed {text!r}: use 1, a factor such as 10, or max") from None
    if not value > 0:
        raise BadInput(f"--speed {text!r}: the factor must be positive")
    return text


def at_least_one(value: int | None, option: str) -> None:
    """Refuse a count below 1 (``--jobs``, ``--trials``); None (the option not given) is fine."""
    if value is not None and value < 1:
        raise BadInput(f"{option} {value}: must be at least 1")


def connect_url(url: str) -> str:
    """``--connect``'s URL, when ``link.parse_url`` reads it."""
    from annpd_cli.link import LinkUrlError, parse_url

    try:
        parse_url(url)
    except LinkUrlError as exc:
        raise BadInput(f"--connect: {exc}") from None
    return url


def signing_key(path: Path | None, require_signing: bool) -> bytes | None:
    """The key of ``--signing-key FILE`` (``link.SigningKeyError``: the file's own error), or None
    without one; ``--require-signing`` needs one."""
    if path is None:
        if require_signing:
            raise BadInput("--require-signing needs --signing-key FILE")
        return None
    from annpd_cli.link import load_signing_key

    return load_signing_key(path)


def make_out_dir(path: Path) -> None:
    """Create ``--out`` (and its parents); a folder that cannot be made is bad input."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"--out {path}: cannot make the folder ({exc.strerror or exc})") from None
