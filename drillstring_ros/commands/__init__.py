"""Subcommands of the drillstring command line, one module each."""
