"""skijump.viz."""
