"""``python -m galerkin_rod``: the ``galerkin-rod`` command (:mod:`galerkin_rod.cli`)."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
