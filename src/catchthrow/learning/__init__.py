"""Throws that learn from where their balls land: `catchthrow learn` (commands.py)."""
