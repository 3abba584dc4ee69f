"""The plant models: each its equations in C (no FMI in them) and its definition in Python beside them."""

from .scara import SCARA, PlantModel

__all__ = ["MODELS", "SCARA", "PlantModel"]

MODELS = {SCARA.name: SCARA}
