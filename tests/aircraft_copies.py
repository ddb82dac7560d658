"""Copies of the F-16's folder the tests change: valid files, with something the flight will find."""

import shutil
from pathlib import Path


def untrimmable(f16, where: Path) -> Path:
    """The F-16 with a flight condition it cannot trim at (M25: Mach 2.5 at sea level): valid
    input that raises only as it flies."""
    d = where / "f16-m25"
    shutil.copytree(f16.directory, d)
    with open(d / "aircraft.toml", "a") as f:
        f.write("\n[flight_condition.M25]\nmach = 2.5\naltitude_ft = 0.0\nterrain_elevation_ft = -2000.0\n")
    return d
