"""``python -m boxpush``: the command line of `boxpush.cli.app`."""

import os
import sys

from .cli.app import main

if __name__ == "__main__":  # not on import (the API reference imports every module)
    try:
        status = main()
    except KeyboardInterrupt:  # a Ctrl-C in the last instants, after main's own handler
        status = 130
    if status in (130, 143):  # stopped: exit now, so that a KeyboardInterrupt that once crossed a
        sys.stdout.flush()    # library's eval/exec does not make CPython kill us with SIGINT (-2)
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)
