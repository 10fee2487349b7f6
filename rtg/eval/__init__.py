"""Evaluation helpers: success rates with confidence intervals, tables and reports."""

from rtg.eval.stats import RateSummary, summarize_rate, wilson_interval

__all__ = ["wilson_interval", "summarize_rate", "RateSummary"]
