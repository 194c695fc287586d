"""``python -m mtlib``: the same as the ``mtlib`` command."""
import sys

from .interfaces.cli import main

sys.exit(main())
