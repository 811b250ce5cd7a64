"""Typed exceptions for invalid arguments.

Each derives from :class:`ValueError`, so callers that only care about "bad input"
can catch that, while the runner can turn any :class:`ManipError` into a one-line
message naming the offending key.
"""


class ManipError(ValueError):
    """Base class of every error manip raises for invalid input."""


class InvalidArmError(ManipError):
    """The joint string, link lengths or joint limits do not describe an arm."""


class UnreachableError(ManipError):
    """A target (point or path) lies outside the arm's reachable workspace."""


class IncompatibleControllerError(ManipError):
    """The controller cannot be used with this arm (wrong number of joints, ...)."""
