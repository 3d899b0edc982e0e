"""The subcommands of ``luxel``, one module each with ``add_parser(subparsers)`` and
``run(args)``; :mod:`luxel.cli` only routes to them. :mod:`~luxel.commands.argtypes`
holds the argument types they share, :mod:`~luxel.commands.common` the one-line usage
errors."""
