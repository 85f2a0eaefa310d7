"""One trial in Drake: the diagram, the simulation monitor, the trial record and its audit."""
