"""FW-H acoustics: Farassat Formulation 1A, thickness and loading (DESIGN.md §5.5).

Modules: ``f1a`` (numba kernels, advanced-time algorithm), ``reference`` (numpy F1A, retarded
time, frequency-domain exact series), ``sources`` (rigid-rotor source elements and panels),
``case`` (the neutral case.json format), ``observers``, ``metrics``, ``component``, ``cli``,
``plots``.
"""
