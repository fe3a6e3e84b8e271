"""SceneError: a problem in a scene file or a Scene, located by file and path (a JSON path, or a
Mitsuba XML plugin's line).  Its own module, so that the JSON loader (loader.py) and the Mitsuba
importer (mitsuba_xml.py), which each read the other's kind of file, both raise it without
importing each other."""
from __future__ import annotations


class SceneError(ValueError):
    """A problem in a scene, located by file and JSON path."""

    def __init__(self, file: str, path: str, message: str):
        self.file, self.path, self.message = file, path, message
        where = f"{file}: " if file else ""
        super().__init__(f"{where}{path + ': ' if path else ''}{message}")
