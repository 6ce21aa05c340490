"""Errors the command line turns into a one-line message and exit status 2.

The library names its own arguments (``sentences_per_emotion=0 must be >= 1``); it knows nothing of
flags. ``ArgumentError`` carries the argument's name, so that the command line can say the same
thing in its own terms (``--sentences-per-emotion 0 must be >= 1``).
"""


class UsageError(ValueError):
    """Bad input from the user: a value, a path or a file. The message names it and says what to do."""


class ModelFileError(UsageError):
    """A model or corpus file that is corrupt, of another format version, or of the wrong kind."""


class ArgumentError(UsageError):
    """A bad value of one named argument of a library function.

    Parameters
    ----------
    argument : str
        The parameter's name, as the function's signature spells it.
    value : object
        The value given (shown with ``repr``).
    requirement : str
        What is wrong and what would do, e.g. ``"must be >= 1"``.
    """

    def __init__(self, argument: str, value, requirement: str):
        self.argument, self.value, self.requirement = argument, value, requirement
        super().__init__(f"{argument}={value!r} {requirement}")

    def named(self, name: str) -> str:
        """The message with the argument called ``name`` (a command-line flag, say); an empty
        string is not shown (``--transcript is empty``)."""
        value = "" if self.value == "" else f" {self.value!r}"
        return f"{name}{value} {self.requirement}"
