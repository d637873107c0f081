"""Old name of :mod:`streetlib.recipe` (recipes (data_recipes/*.yaml)), kept so that existing imports work."""

import sys

from streetlib import recipe

sys.modules[__name__] = recipe
