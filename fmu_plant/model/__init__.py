"""The plant models: each its equations in C (no FMI in them) and its definition in Python beside them."""

from .params import PlantModel
from .scara import SCARA
from .scara4 import SCARA4

__all__ = ["MODELS", "SCARA", "SCARA4", "PlantModel", "model_named"]

MODELS = {SCARA.name: SCARA, SCARA4.name: SCARA4}


def model_named(name: str) -> PlantModel:
    """The plant model called ``name`` (``scara``: the two-axis arm; ``scara4``: with the lift and the wrist)."""
    try:
        return MODELS[name]
    except KeyError:
        raise ValueError(f"unknown plant model {name!r}; expected one of {sorted(MODELS)}") from None
