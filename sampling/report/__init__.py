"""Filter-comparison reports: every filter against a supersampled ground truth, time against error."""

from sampling.report.configs import FilterConfig, available_configs, select_configs
from sampling.report.runner import Comparison, run_comparison
from sampling.report.writer import write_report

__all__ = ["Comparison", "FilterConfig", "available_configs", "run_comparison", "select_configs", "write_report"]
