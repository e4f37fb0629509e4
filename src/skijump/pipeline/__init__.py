"""skijump.pipeline."""
