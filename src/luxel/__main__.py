"""``python -m luxel``: the command line (:mod:`luxel.cli`)."""

import os
import sys

from luxel.cli import main

code = main()
# The status luxel chose is final: a Ctrl-C is handled inside main() (one line, 130),
# and one that CPython notes on a worker thread and raises only while the interpreter
# shuts down would otherwise end the process by SIGINT (-2) after the message.
sys.stdout.flush()
sys.stderr.flush()
os._exit(code)
