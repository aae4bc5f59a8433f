"""The ``annpd`` command's entry point (and ``python -m annpd_cli``'s).

A flight on the built-in vehicle starts the vehicle's process before anything else
(:func:`annpd_cli.flight.builtin_vehicle.preload`): its start-up (Python, numpy, pymavlink, about
0.25 s) then runs while annpd loads its own modules and reads the mission, instead of after. Such a
process also runs without the cyclic garbage collector: it lives for one flight, and what it would
collect is a few hundred objects of its start-up (933 after a paper flight, none made by the
flight loop), while its 100 or so collections cost 45-70 ms of CPU. Then, if the core runs from
its Python source, annpd says so once (:mod:`annpd_cli.core`), and the CLI (:mod:`annpd_cli.cli`)
runs the command as usual.
"""

from __future__ import annotations

import gc
import sys


def main() -> None:
    """Console-script entry point: preload the built-in vehicle if the command will fly it, then run the CLI."""
    if flies_builtin_vehicle(sys.argv[1:]):
        gc.disable()
        from .flight.builtin_vehicle import preload

        preload()
    from .core import warn_if_slow

    warn_if_slow()
    from .cli import main as cli_main

    cli_main()


def flies_builtin_vehicle(args: list[str]) -> bool:
    """True for ``annpd fly ...`` without ``--connect`` or ``--help``: a command that will start the
    built-in vehicle, unless its input turns out bad (the preloaded process then exits unused)."""
    if not args or args[0] != "fly":
        return False
    return not any(arg in ("--connect", "--help") or arg.startswith("--connect=") for arg in args[1:])
