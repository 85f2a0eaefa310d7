"""Many trials: the run directory, the JSONL store, the worker pool, the experiment."""
