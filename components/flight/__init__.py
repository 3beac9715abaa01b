"""Prescribed vehicle motion (DESIGN.md §5.1): wind-tunnel trim point or straight path."""
