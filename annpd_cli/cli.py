"""The ``annpd`` command line: a thin typer shell over the packages of ``annpd_cli``."""

from __future__ import annotations

import os
import sys

import typer

app = typer.Typer(
    name="annpd",
    help="ANN-assisted PD position control for multirotors over MAVLink offboard.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _root() -> None:
    """ANN-assisted PD position control for multirotors over MAVLink offboard."""


@app.command(
    "sim",
    context_settings={"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": []},
    add_help_option=False,
)
def sim_command(ctx: typer.Context) -> None:
    """Run the built-in Y6 vehicle in the foreground (all options: annpd sim --help).

    The vehicle is a separate program (``python -m sim``); this command replaces the current
    process with it, so that annpd_cli never imports ``sim``.
    """
    os.execv(sys.executable, [sys.executable, "-m", "sim", *ctx.args])


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
