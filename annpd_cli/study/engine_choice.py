"""The engine that ``--jobs`` and ``--ray`` choose: ``engine.LocalEngine`` or ``ray_engine.RayEngine``.

Apart from both, so that the Ray engine builds on ``engine`` and nothing there imports it back.
"""

from __future__ import annotations

import os

from annpd_cli.study.engine import Engine, LocalEngine


def make_engine(jobs: int | None, ray: str | None) -> Engine:
    """The local pool (``jobs`` flights at once, default the number of cores), or Ray with ``ray``
    (``"auto"``: a local Ray instance started here; otherwise the address of a running cluster).

    Raises:
        EngineError: Ray is not installed; ``ray_engine.RayAddressError``: ``ray`` is no address;
            ``ray_engine.ClusterUnreachable``: the cluster cannot be reached or joined.
    """
    if ray is None:
        return LocalEngine(jobs if jobs is not None else os.cpu_count() or 1)
    from annpd_cli.study.ray_engine import RayEngine

    return RayEngine(ray, jobs)
