"""Exceptions the command line turns into one line on stderr."""


class InputError(ValueError):
    """Bad input: a malformed or inconsistent file, an unknown name, an impossible option.

    The command line reports it in one line and exits with code 2.
    """


class TrimError(InputError):
    """The aircraft cannot be trimmed at the requested flight condition."""
