"""The one exception type users see.

Every failure that a user can fix (a bad recipe, a missing file, an unreadable
checkpoint) is raised as :class:`StreetlibError` with a message that names the
problem and what to do. The CLI prints it as one line and exits with status 2;
anything else is a bug and keeps its traceback.
"""


class StreetlibError(Exception):
    """A problem with the user's input, stated in one line."""
