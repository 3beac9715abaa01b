"""rotorcosim orchestrator: component interface, system, master algorithms, logs, CLI.

Knows nothing about rotors (STYLE.md): components plug in through :class:`Component`.
"""
from .component import Component, ComponentError, Variable
from .units import UnitError, convert, parse_unit, units_compatible

__version__ = "0.1.0"

__all__ = ["Component", "ComponentError", "Variable", "UnitError", "convert", "parse_unit",
           "units_compatible", "__version__"]
