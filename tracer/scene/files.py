"""load_scene: a scene file of either kind the tracer reads, by its extension: our JSON format
(loader.py) or a Mitsuba 3 XML scene (mitsuba_xml.py, which checks what it builds with the JSON
loader's rules).  The one place that knows both, so neither importer imports the other."""
from __future__ import annotations

import os

from . import types as T
from .loader import load_json
from .mitsuba_xml import load_mitsuba


def load_scene(path: str, defines: dict[str, str] | None = None) -> T.Scene:
    """Read a scene file (our JSON format, or a Mitsuba 3 .xml scene, whose <default> values
    `defines` overrides).  Raises SceneError naming the file and the field (or line) on bad input."""
    file = os.fspath(path)
    if file.lower().endswith(".xml"):
        return load_mitsuba(file, defines)
    if defines:
        raise ValueError("-D applies to Mitsuba XML scenes only")
    return load_json(file)
