"""``python -m annpd_cli`` = the ``annpd`` command."""

from .entry import main

main()
