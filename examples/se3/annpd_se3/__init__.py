"""annpd-se3: a geometric tracking controller on SE(3) (Lee, Leok, McClamroch 2010) for annpd.

Installed (``pip install -e examples/se3``), it registers ``se3`` in annpd's ``annpd.controllers``
entry-point group: ``annpd fly MISSION --controller se3``. Uninstalled, annpd loads it from its
file: ``--controller examples/se3/annpd_se3/controller.py:Se3Controller``.
"""

from annpd_se3.controller import Se3Controller, Se3Gains

__all__ = ["Se3Controller", "Se3Gains"]
