"""Pieces every law shares: autothrottle, speed protection, guidance (commands from a flight plan)."""
