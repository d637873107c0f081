"""Old name of :mod:`streetlib.regions` (regions computed tile by tile), kept so that existing imports work."""

import sys

from streetlib import regions

sys.modules[__name__] = regions
