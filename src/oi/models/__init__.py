"""Models shipped inside the package: a pretrained explorer (``oi explore --policy learned``).

* :func:`load_explorer`: the shipped explorer as ``(network, agent config, run config)``, what
  :func:`oi.experiments.evaluate.load_policy` returns for a run folder (weights read with
  ``weights_only=True``; built-in options only, no ``trust_code``);
* :func:`ship`: make it from a trained run folder (``oi ship RUN_DIR``), atomically, with its
  provenance;
* :func:`evaluate_against_classic`: its figures on the evaluation houses, paired with the
  strongest classic rule.
"""

from oi.models.figures import REFERENCE, evaluate_against_classic
from oi.models.make import check_shippable, ship
from oi.models.shipped import (
    EXPLORER_DIR,
    MAX_MODEL_BYTES,
    deployed_agent,
    load_explorer,
    load_state_dict,
    read_deployment,
    read_provenance,
)

__all__ = [
    "EXPLORER_DIR",
    "MAX_MODEL_BYTES",
    "REFERENCE",
    "check_shippable",
    "deployed_agent",
    "evaluate_against_classic",
    "load_explorer",
    "load_state_dict",
    "read_deployment",
    "read_provenance",
    "ship",
]
