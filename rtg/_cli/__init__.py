"""One module per ``rtg`` subcommand: ``add_arguments(parser)`` and ``run(args) -> int`` (see :mod:`rtg.cli`)."""
