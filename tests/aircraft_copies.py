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


def low_level_turbulence(f16, where: Path) -> Path:
    """The F-16 whose FC2 (sea-level air 2000 ft above the ground) meets the turbulence of the
    ground, without the ground near: JSBSim's at the altitude above sea level, 0 ft and what the
    maneuver climbs or sinks, clipped at 10 ft. It is the low-level turbulence JSBSim gave FC2
    before its air was raised, which the law's hedge and the identifier's priors were measured in."""
    d = where / "f16-low-level"
    shutil.copytree(f16.directory, d)
    text = (d / "aircraft.toml").read_text()
    fc2 = "[flight_condition.FC2]\n"
    assert fc2 in text
    (d / "aircraft.toml").write_text(text.replace(fc2, fc2 + "turbulence_height_ft = 0.0\n"))
    return d


def with_condition_key(f16, where: Path, fc: str, line: str, name: str) -> Path:
    """The F-16 with ``line`` (a TOML key) added to its flight condition ``fc``."""
    d = where / name
    shutil.copytree(f16.directory, d)
    text = (d / "aircraft.toml").read_text()
    head = f"[flight_condition.{fc}]\n"
    assert head in text
    (d / "aircraft.toml").write_text(text.replace(head, head + line + "\n"))
    return d


def reading_altitude(f16, where: Path) -> Path:
    """The F-16 whose JSBSim model (a copy of the stock one) reads position/h-sl-ft in a channel of
    its own that moves nothing."""
    from jsbadapt.passthrough import stock_root
    d = where / "f16-altitude"
    shutil.copytree(f16.directory, d)
    shutil.copytree(stock_root() / "aircraft" / "f16", d / "f16")
    model = d / "f16" / "f16.xml"
    text = model.read_text()
    channel = ('<channel name="Height"><fcs_function name="fcs/height-read-ft"><function>'
               '<property>position/h-sl-ft</property></function></fcs_function></channel>\n </flight_control>')
    assert text.count("</flight_control>") == 1
    model.write_text(text.replace("</flight_control>", channel))
    (d / "aircraft.toml").write_text('jsbsim_model_dir = "f16"\n' + (d / "aircraft.toml").read_text())
    return d
