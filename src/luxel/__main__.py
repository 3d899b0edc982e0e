"""``python -m luxel``: the command line (:func:`luxel.cli.entry`)."""

from luxel.cli import entry

entry()
