"""The packed rows' layouts, read from the C core (tracer/csrc/records.h is their one definition).

pack.py writes every row by field name: ``row[MATERIAL.ior] = 1.5``, ``row[OBJECT.center] = c``.
A field of width one is a column index, a wider one a slice.  The enums (``ENUMS["material"]
["roughplastic"]``) come from the core too, so neither side writes the other's numbers.
"""
from __future__ import annotations

import numpy as np

from .. import _core


class Record:
    """One record's layout: each field an attribute (column index or slice), `width` the row's length."""

    def __init__(self, name: str):
        fields = dict(_core.RECORDS[name])
        self.name = name
        self.width = int(fields.pop("__width__"))
        self.fields = {}
        for field, (col, n) in fields.items():
            self.fields[field] = col if n == 1 else slice(col, col + n)
            setattr(self, field, self.fields[field])

    def row(self) -> np.ndarray:
        return np.zeros(self.width)

    def rows(self, n: int) -> np.ndarray:
        return np.zeros((n, self.width))

    def __repr__(self) -> str:
        return f"Record({self.name!r}, width={self.width})"


OBJECT = Record("object")
MATERIAL = Record("material")
TEXTURE = Record("texture")
LIGHT = Record("light")
BACKGROUND = Record("background")
CAMERA = Record("camera")
SDF = Record("sdf")
HEIGHTFIELD = Record("heightfield")
NODE = Record("node")

ENUMS: dict[str, dict[str, int]] = {k: dict(v) for k, v in _core.ENUMS.items()}
