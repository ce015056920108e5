"""Option-Interruption: hand-designed options inside a reinforcement learner that learns when to
interrupt them (Li, Pan, Zhu, Meng, "Learning to Interrupt", 2018)."""

__version__ = "0.1.0"

from oi.options.option import Option, OptionSet, OptionTables

__all__ = ["Option", "OptionSet", "OptionTables", "__version__"]
