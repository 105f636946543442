"""``python -m boxpush``: the command line of `boxpush.cli.app`."""

import os
import sys

from .cli.app import main

if __name__ == "__main__":  # not on import (the API reference imports every module)
    try:
        status = main()
        sys.stdout.flush()  # here, so that a reader gone away (`| head -1`) is seen below, not at exit
    except KeyboardInterrupt:  # a Ctrl-C in the last instants, after main's own handler
        status = 130
    except BrokenPipeError:  # the reader closed the pipe: as Unix tools do, end quietly with status 0;
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # stdout to /dev/null, so that
        status = 0  # the flush at exit, with what is still buffered, cannot fail
    if status in (130, 143):  # stopped: exit now, so that a KeyboardInterrupt that once crossed a
        sys.stdout.flush()    # library's eval/exec does not make CPython kill us with SIGINT (-2)
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)
