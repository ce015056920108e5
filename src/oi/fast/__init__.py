"""Compiled experiment loops: the Four-Rooms dynamics and the agents' kernels in one numba loop."""
