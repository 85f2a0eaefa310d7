"""Pure planning math, free of Drake systems: Hermite, ballistics, prediction types, catch, release, throw, offline design, FSM."""
