"""Errors a user can cause.  The CLI prints their message and exits with status 2."""


class VbiError(Exception):
    """Base class: a problem with the user's input, not a bug."""


class ParameterError(VbiError, ValueError):
    """A parameter value is missing, of the wrong type or out of range."""


class InputFileError(VbiError, ValueError):
    """A traffic, profile or record file is unreadable or malformed."""
