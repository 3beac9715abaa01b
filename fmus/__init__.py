"""rotorcosim components as FMI 2.0 co-simulation FMUs (DESIGN.md §3, issue 6).

- :func:`fmus.build.build_fmu` / :func:`fmus.build.build_fmus`: build FMUs (pythonfmu) with a
  complete model description (units, ModelStructure) that ``fmpy.validation`` accepts;
- ``fmus/slave/rotorcosim_slave.py``: the slave inside every FMU;
- :mod:`fmus.cli`: the ``cosim build-fmus`` and ``cosim export-ssp`` sub-commands.
Loading any FMU as a component is :class:`cosim.fmu.FmuComponent`; SSP is :mod:`cosim.ssp`.
"""
