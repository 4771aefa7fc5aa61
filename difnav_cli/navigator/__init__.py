"""The navigator above the paper's architecture (issue 10): map -> route -> sub-goal, learned obstacles, recovery."""
