"""Named scenarios shipped with catchthrow (scenarios.yaml)."""
