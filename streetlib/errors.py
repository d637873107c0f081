"""The one exception type users see, and the one warning a statistic gives when it is undefined.

Every failure that a user can fix (a bad recipe, a missing file, an unreadable
checkpoint) is raised as :class:`StreetlibError` with a message that names the
problem and what to do. The CLI prints it as one line and exits with status 2;
anything else is a bug and keeps its traceback.
"""


class StreetlibError(Exception):
    """A problem with the user's input, stated in one line."""


class MetricWarning(UserWarning):
    """A statistic is undefined for this input and was returned as NaN."""


def warn_undefined(message: str) -> None:
    """Warn (:class:`MetricWarning`) that a statistic is NaN, pointing at the caller of the statistic."""
    import warnings

    warnings.warn(message, MetricWarning, stacklevel=3)
