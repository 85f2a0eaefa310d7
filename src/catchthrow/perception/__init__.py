"""Pure perception: ball segmentation, sphere fit and the ballistic estimator (no Drake systems)."""
