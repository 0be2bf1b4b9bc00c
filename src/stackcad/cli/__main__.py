"""``python -m stackcad.cli``: the same as the ``stackcad`` command."""

from . import main

main()
