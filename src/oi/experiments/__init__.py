"""Experiments of the paper: runners, statistics, figures and diagnostics."""
