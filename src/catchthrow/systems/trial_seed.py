"""The trial's seed as a numeric parameter of a system (in the Context, not
the system), so that one diagram, built once per worker, runs trial after
trial: `sim/trial.py` resets the context and sets each seeded system's
parameter (`sim.diagram.CatchThrowDiagram.start_trial`). A seed is a
non-negative int32 (the CLI's range), exact as a double."""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, LeafSystem


class TrialSeedParameter:
    """One system's trial-seed parameter; `seed` is its default value."""

    def __init__(self, system: LeafSystem, seed: int):
        self._index = system.DeclareNumericParameter(BasicVector([float(seed)]))

    def get(self, context) -> int:
        """The seed in `context` (the system's own)."""
        return int(context.get_numeric_parameter(self._index).GetAtIndex(0))

    def set(self, context, seed: int) -> None:
        context.get_mutable_numeric_parameter(self._index).SetAtIndex(0, float(seed))
