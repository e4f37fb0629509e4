"""One module per ``skijump`` subcommand."""
