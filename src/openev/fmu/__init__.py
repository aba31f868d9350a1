"""The independent FMU plant (FMI 2.0 co-simulation, C): build (:mod:`.build`) and step (:mod:`.plant`).

``python -m openev.fmu build`` compiles ``fmu/src/model.c`` and validates it with FMPy.
"""

from .build import FMU_PATH, sha256, validate, variables
from .plant import FMUPlant

__all__ = ["FMUPlant", "FMU_PATH", "sha256", "validate", "variables"]
