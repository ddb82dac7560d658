"""Exceptions the command line turns into one line on stderr, and the TOML reader that raises them."""

import tomllib
from pathlib import Path


class InputError(ValueError):
    """Bad input: a malformed or inconsistent file, an unknown name, an impossible option.

    The command line reports it in one line and exits with code 2.
    """


class TrimError(InputError):
    """The aircraft cannot be trimmed at the requested flight condition."""


def read_toml(path, what: str) -> dict:
    """A TOML file as a dict; a missing or malformed one is an :class:`InputError` naming ``what`` it is."""
    try:
        return tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: {exc}") from None
