"""Learned parts: the update rules, one function per equation, compiled with numba."""
