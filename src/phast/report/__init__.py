"""Reports of trials: the task's figures, the path, rendered frames and an HTML page."""

from phast.report.page import write_trial_report

__all__ = ["write_trial_report"]
