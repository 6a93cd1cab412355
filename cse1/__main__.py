"""``python -m cse1``: the command line of :mod:`cse1.cli`."""

import sys

from cse1.cli import main

if __name__ == "__main__":
    sys.exit(main())
