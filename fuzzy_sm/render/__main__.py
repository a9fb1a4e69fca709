"""The OSMesa fallback child: ``python -m fuzzy_sm.render`` (:func:`fuzzy_sm.render._anywhere`)."""

import sys

from . import _main

sys.exit(_main(sys.argv[1:]))
