"""Errors the command line turns into a one-line message and exit status 2."""


class UsageError(ValueError):
    """Bad input from the user: a value, a path or a file. The message names it and says what to do."""


class ModelFileError(UsageError):
    """A model or corpus file that is corrupt, of another format version, or of the wrong kind."""
