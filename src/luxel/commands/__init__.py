"""The subcommands of ``luxel``, one module each (``add_parser`` and ``run``);
:mod:`luxel.cli` only routes to them."""
