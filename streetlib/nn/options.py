"""Old name of :mod:`streetlib.profile` (training profiles and their options), kept so that existing imports work."""

import sys

from streetlib import profile

sys.modules[__name__] = profile
