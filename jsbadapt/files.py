"""What the commands read and write: TOML in, output folders checked before any flight and written
whole, strict JSON out."""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import tomllib
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import InputError


def read_toml(path, what: str) -> dict:
    """A TOML file as a dict; a missing or malformed one is an :class:`InputError` naming ``what`` it is."""
    try:
        return tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not a text file: {exc.reason}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: malformed TOML: {exc}") from None


def check_output_dir(path, what: str = "output folder") -> Path:
    """``path`` as a folder a command may write into, or an :class:`InputError` now, before any flight."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(f"{what} {out} is a file, not a folder")
    existing = out
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(f"{what} {out}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise InputError(f"{what} {out}: {existing} is not writable")
    return out


@contextmanager
def written_whole(out: Path, replaces: tuple[str, ...] = ()):
    """A new temporary folder beside ``out`` to write into. When the block succeeds its entries replace
    those of the same names in ``out`` (a new ``out`` appears whole, by one rename), and the entries
    named in ``replaces`` that this run did not write are removed, so that no file of an older run
    stands beside the new ones; when it fails, ``out`` is as it was."""
    out = check_output_dir(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
        # mkdtemp's folder is its owner's alone; the run it becomes is as readable as any folder here
        os.chmod(tmp, 0o777 & ~_umask())
    except OSError as exc:
        raise InputError(f"cannot write {out}: {exc.strerror}") from None
    try:
        yield tmp
        if not out.exists():
            os.replace(tmp, out)
            return
        written = {entry.name for entry in tmp.iterdir()}
        for name in written:
            target = out / name
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)
            os.replace(tmp / name, target)
        for name in set(replaces) - written:
            stale = out / name
            if stale.is_dir():
                shutil.rmtree(stale)
            elif stale.exists():
                stale.unlink()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _umask() -> int:
    """The process's umask (reading it means setting it: set back at once)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _strict(value):
    """``value`` with every non-finite float as None and numpy scalars and arrays as Python's."""
    if isinstance(value, dict):
        return {k: _strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_strict(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_text(value, indent: int | None = 1) -> str:
    """Strict JSON (RFC 8259): a NaN or infinity is ``null``, never a bare ``NaN``."""
    return json.dumps(_strict(value), indent=indent, allow_nan=False) + "\n"
