"""Errors that the CLI reports as one line and exit code 2."""


class UsageError(Exception):
    """A mistake of the user's: a bad flag value, a missing file, a malformed world."""
