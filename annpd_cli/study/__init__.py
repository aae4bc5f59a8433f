"""Studies: many flights over a grid of mission fields × controllers × seeds, and tuning on top.

- ``spec``: the study file (``load_study``), validated with file:line: field errors, every grid
  cell checked by the mission validator before any flight.
- ``bundle``: a mission as plain data after overrides (its TOML, its CSVs, a digest), written
  back with ``toml_text``; ``files``: every study file written atomically.
- ``engine``: where flights run, one interface (``Engine``) and two engines: ``LocalEngine``
  (child processes here) and ``ray_engine.RayEngine`` (one Ray task per flight), of which
  ``engine_choice.make_engine`` picks one; each flight is one ``annpd fly --speed max`` with its
  own vehicle (``annpd_cli.flight.job``), as ``compare``'s.
- ``results``: results.csv (appended as flights end, the key for resuming) and summary.json.
- ``ctrl_c``: Ctrl-C as a flag a study's loop reads between flights, so that none that ended is lost.
- ``sweep``: ``annpd sweep``; ``figures``: its box plots and heat map; ``annpd report`` redraws.
- ``space`` and ``tune``: ``annpd tune``, Optuna over a controller's gains on the same engines.
"""
