"""Options: the existing methods a user brings, as (initiation set, intra-option policy, natural end)."""

from oi.options.option import Option, OptionSet, OptionTables

__all__ = ["Option", "OptionSet", "OptionTables"]
