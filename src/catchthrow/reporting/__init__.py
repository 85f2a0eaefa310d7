"""Reads results only: summary statistics, the markdown report, figures, the Meshcat replay."""
