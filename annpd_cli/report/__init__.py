"""Reports of logged flights: the metrics of Table 1, a rich table and Figs 6-10 (+ α).

``report(log_dirs, out_dir)`` is ``annpd report LOGDIR...``; ``write_figures`` and
``summary_table`` are the parts ``annpd compare`` reuses. ``tracking_metrics`` is the flight log's
own (``annpd_cli.flightlog.metrics``), re-exported: reports depend on logs, never the reverse.
"""

from typing import TYPE_CHECKING

from annpd_cli.flightlog.metrics import tracking_metrics
from annpd_cli.lazy_imports import import_on_first_use
from annpd_cli.report.flights import LoadedFlight, flight_label, load_flights
from annpd_cli.report.tables import default_report_dir, report, summary_table

if TYPE_CHECKING:
    from annpd_cli.report.figures import FIGURE_FILES, write_figures

# The figures pull in matplotlib (about a second to import): loaded on first use only, so that
# ``annpd fly`` printing its table does not pay for plots it does not draw.
__getattr__ = import_on_first_use(__name__, {"FIGURE_FILES": "figures", "write_figures": "figures"})


__all__ = [
    "FIGURE_FILES",
    "LoadedFlight",
    "default_report_dir",
    "flight_label",
    "load_flights",
    "report",
    "summary_table",
    "tracking_metrics",
    "write_figures",
]
