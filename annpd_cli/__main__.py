"""``python -m annpd_cli`` = the ``annpd`` command."""

from .cli import main

main()
