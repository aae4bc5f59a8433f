"""The errors the commands raise themselves, one class per exit status (``annpd_cli.cli.main``
maps every error class to its status); the packages' own errors are raised as they are."""

from __future__ import annotations


class BadInput(ValueError):
    """An option, argument or file that cannot be used as given (exit 2); the message names it."""


class CommandFailed(RuntimeError):
    """The command ran and did not succeed (exit 1); the message says why."""


class LinkDown(RuntimeError):
    """The link to the vehicle was lost or never came up (exit 3); the message says which."""
