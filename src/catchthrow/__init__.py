"""catchthrow: catch a flying ball and throw it on to a target without stopping (UCT, in Drake)."""
