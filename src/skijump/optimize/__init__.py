"""skijump.optimize."""
