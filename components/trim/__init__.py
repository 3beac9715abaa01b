"""Vehicle trim controller (DESIGN.md §5.4): targets (targets.py) and the component."""
