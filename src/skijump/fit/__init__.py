"""skijump.fit."""
