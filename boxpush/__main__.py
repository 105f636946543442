"""``python -m boxpush``: the command line of `boxpush.cli`."""

import sys

from .cli import main

sys.exit(main())
