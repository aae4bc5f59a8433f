"""Shared fixtures (free loopback ports: ``support_ports``) and SIGINT at its default for the
programs the tests start. Helpers live in the ``support_*`` modules; tests import nothing from here."""

from __future__ import annotations

import signal

import pytest
from support_ports import free_udp_ports


def pytest_configure(config: pytest.Config) -> None:
    # A suite started in the background by a shell without job control (or under a tool that
    # ignores SIGINT) inherits SIGINT ignored, and so would every program it starts: the Ctrl-C
    # tests' SIGINT would then be ignored, and annpd would fly on and exit 0. With a handler here,
    # the programs start with SIGINT at its default (exec resets a handled signal).
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture
def udp_ports():
    """A factory fixture: ``udp_ports(n)`` gives n free UDP ports."""
    return free_udp_ports
