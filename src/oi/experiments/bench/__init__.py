"""Benchmarks (``oi bench ...``): speed figures with their yardsticks measured in the same run."""
