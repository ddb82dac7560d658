"""Where aircraft and maneuvers are found: one search path a user can see (``jsbadapt list``) and extend.

A name is looked up in these folders in order, and the first match wins:

1. the folders of ``$JSBADAPT_AIRCRAFT_PATH`` or ``$JSBADAPT_MANEUVER_PATH`` (separated by ``os.pathsep``);
2. ``./aircraft`` or ``./maneuvers`` of the current directory (a project of one's own);
3. the user data directory, ``$XDG_DATA_HOME/jsbadapt/`` (``~/.local/share/jsbadapt/`` by default), for
   aircraft and maneuvers a user adds once and flies from anywhere;
4. the package's own data (``jsbadapt/data/``), installed with it: the F-16 and the built-in maneuvers.

An aircraft is a folder ``<root>/<name>/`` holding ``aircraft.toml``; a maneuver a file ``<root>/<name>.toml``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

KINDS = {"aircraft": "JSBADAPT_AIRCRAFT_PATH", "maneuvers": "JSBADAPT_MANEUVER_PATH"}


@dataclass(frozen=True)
class Root:
    """One folder of the search path, and where it comes from (``env``, ``cwd``, ``user``, ``package``)."""

    origin: str
    path: Path


@dataclass(frozen=True)
class Entry:
    """An aircraft or maneuver found on the search path; ``shadowed`` when an earlier root has the same name."""

    name: str
    path: Path           # the aircraft folder or the maneuver file
    root: Root
    shadowed: bool


def package_data_dir() -> Path:
    """The package's own data folder (a wheel installs it unzipped, so it is a real folder)."""
    return Path(str(files("jsbadapt") / "data"))


def user_data_dir() -> Path:
    """``$XDG_DATA_HOME/jsbadapt``, or ``~/.local/share/jsbadapt`` (the XDG base directory default)."""
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "jsbadapt"


def search_path(kind: str) -> list[Root]:
    """The folders where ``kind`` ("aircraft" or "maneuvers") is looked up, first match first."""
    env = [Root("env", Path(p)) for p in os.environ.get(KINDS[kind], "").split(os.pathsep) if p]
    return env + [Root("cwd", Path.cwd() / kind), Root("user", user_data_dir() / kind),
                  Root("package", package_data_dir() / kind)]


def _candidate(kind: str, root: Path, name: str) -> Path:
    return root / name if kind == "aircraft" else root / f"{name}.toml"


def _exists(kind: str, path: Path) -> bool:
    return (path / "aircraft.toml").is_file() if kind == "aircraft" else path.is_file()


def find(kind: str, name: str) -> Path | None:
    """The first aircraft folder or maneuver file of that name on the search path, or None."""
    for root in search_path(kind):
        path = _candidate(kind, root.path, name)
        if _exists(kind, path):
            return path.resolve()
    return None


def entries(kind: str) -> list[Entry]:
    """Everything of ``kind`` on the search path, in search order, with the shadowed duplicates marked."""
    seen: set[str] = set()
    out = []
    for root in search_path(kind):
        if not root.path.is_dir():
            continue
        children = sorted(root.path.iterdir()) if kind == "aircraft" else sorted(root.path.glob("*.toml"))
        for path in children:
            name = path.name if kind == "aircraft" else path.stem
            if _exists(kind, path):
                out.append(Entry(name, path, root, name in seen))
                seen.add(name)
    return out


def names(kind: str) -> list[str]:
    """The names that resolve, sorted."""
    return sorted({e.name for e in entries(kind)})
