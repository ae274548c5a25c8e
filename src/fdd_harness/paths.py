"""Where the project's data folders are, wherever the tool is run from."""

from __future__ import annotations

import os
from pathlib import Path

_PROJECT_ROOT = Path(__file__).resolve().parents[2]


def aircraft_dir() -> Path:
    """The folder holding one sub-folder per aircraft.

    ``FDD_HARNESS_AIRCRAFT_DIR`` overrides it; otherwise the project's ``aircraft/``
    (the package is installed in editable mode from its checkout).
    """
    env = os.environ.get("FDD_HARNESS_AIRCRAFT_DIR")
    folder = Path(env).resolve() if env else _PROJECT_ROOT / "aircraft"
    if not folder.is_dir():
        raise FileNotFoundError(
            f"aircraft folder {folder} not found: set FDD_HARNESS_AIRCRAFT_DIR to the folder "
            "that holds <name>/<name>.xml, or install fdd-harness from its checkout (pip -e)")
    return folder


def known_aircraft() -> list[str]:
    root = aircraft_dir()
    return sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file())


def aircraft_problems(name: str) -> list[str]:
    """What an aircraft folder lacks for JSBSim to load it: its XML and the engine and
    thruster files the XML names (empty when complete)."""
    import re

    folder = aircraft_dir() / name
    xml = folder / f"{name}.xml"
    if not xml.is_file():
        return [f"{xml} is missing"]
    text = xml.read_text(errors="replace")
    missing = []
    for kind, ref in re.findall(r"<(engine|thruster)\s+file=\"([^\"]+)\"", text):
        if not (folder / "Engines" / f"{ref}.xml").is_file():
            missing.append(f"Engines/{ref}.xml ({kind}) is missing in {folder}")
    return missing
