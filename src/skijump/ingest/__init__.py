"""skijump.ingest."""
