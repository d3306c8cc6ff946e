"""``python -m avsc.cli``: the same as the ``avsc`` command."""
import sys

from .main import main

sys.exit(main())
