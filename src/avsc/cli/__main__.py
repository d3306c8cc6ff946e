"""``python -m avsc.cli``: the same as the ``avsc`` command."""
import sys

from .main import main

if __name__ == "__main__":
    sys.exit(main())
