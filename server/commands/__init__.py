"""One module per ``cablelink`` command."""
