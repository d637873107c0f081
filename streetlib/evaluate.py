"""Old name of :mod:`streetlib.fidelity` (scoring a graph against a reference graph), kept so that existing imports work."""

import sys

from streetlib import fidelity

sys.modules[__name__] = fidelity
