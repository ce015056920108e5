"""Reference explorers that need no learning: the existing methods of the exploration domain."""
