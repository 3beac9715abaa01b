"""Small, exactly solvable components: the demo scenario and the orchestrator's own tests."""
