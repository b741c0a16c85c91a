"""What every command writes beside its own files: the one HTML report of a run (:mod:`~hepsopt.reports.html`) and
the solve's figures drawn on the second core while it solves (:mod:`~hepsopt.reports.figure_pool`). Each domain
writes its own files and figures (``egress.report``, ``sizing.report``, ``hybrid.report``, ``doe.report``,
``paper.report``); this package reads what they wrote and imports none of them at load time."""
