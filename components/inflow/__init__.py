"""Finite-state inflow (DESIGN.md §5.3): Peters-He on the disk, Morillo above it, Fei's adjoint
below it, an actuator-disk rotor, the `cosim field` command and plots."""
