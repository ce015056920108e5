"""Options: the existing methods a user brings, as (initiation set, intra-option policy, natural
end), and their execution inside the environment (:class:`OptionsWrapper`) or over a batch of
environments (:class:`OptionBatch`)."""

from oi.options.batched import OptionBatch, VectorisedOptions
from oi.options.option import Option, OptionError, OptionSet, OptionTables
from oi.options.wrapper import OptionFeaturesObservation, OptionsWrapper

__all__ = ["Option", "OptionBatch", "OptionError", "OptionFeaturesObservation", "OptionSet", "OptionTables",
           "OptionsWrapper", "VectorisedOptions"]
