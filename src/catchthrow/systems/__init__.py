"""Drake LeafSystems of the catch-to-throw diagram, one concern per file."""
