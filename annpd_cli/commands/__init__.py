"""What each command of ``annpd`` checks and builds between parsing (``annpd_cli.cli``) and the
packages that do the work, one module per command family.

- ``options``: the checks several commands share (a controller, found by ``plugin.registry``,
  ``--speed``, ``--jobs``, ``--connect``, ``--signing-key``); every bad value is one line naming its option.
- ``fly``: ``annpd fly``'s options (``FlyOptions``) and the flight's errors whose meaning depends on
  the vehicle; ``vehicle``: ``annpd fail motor`` and ``annpd mission check --connect``.
- ``compare``: ``annpd compare``'s; ``study``: ``annpd sweep``'s and ``annpd tune``'s, and their engine;
  ``report``: ``annpd report``'s folders; ``controllers``: ``annpd controllers``' listing.
- ``errors``: the errors these raise themselves, by exit status (the table is ``cli.main``'s).
"""
