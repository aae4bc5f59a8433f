"""The link's errors, importable without pymavlink (the command line catches them before any link exists)."""

from __future__ import annotations


class LinkError(RuntimeError):
    """A link-level failure; the message is one line fit for the user."""


class LinkTimeout(LinkError):
    """Something we waited for did not arrive in time."""


class HeartbeatLost(LinkError):
    """The vehicle's heartbeat stopped for longer than the allowed gap."""
