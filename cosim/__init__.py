"""rotorcosim orchestrator: component interface, system, master algorithms, logs, CLI.

Knows nothing about rotors (STYLE.md): components plug in through :class:`Component`.
"""
import os as _os

# The components' linear algebra is many small matrices (a few hundred states): a BLAS thread
# pool costs far more than it gains there (matrix exponentials ran ~250x slower with it on a
# 2-core machine), and parallel work is done by processes (cosim sweep) and numba kernels.
# Set before numpy loads BLAS; a value the user exported wins.
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")
from .component import Component, ComponentError, Variable
from .units import UnitError, convert, parse_unit, units_compatible

__version__ = "0.1.0"

__all__ = ["Component", "ComponentError", "Variable", "UnitError", "convert", "parse_unit",
           "units_compatible", "__version__"]
