"""The scene format's shared vocabulary: its name and version, the vector and matrix
types, and param/required, which put each field's default, unit and bounds beside its
declaration (types.py says what the format is and lists the families)."""
from __future__ import annotations

import copy
from dataclasses import field, is_dataclass
from typing import Any

FORMAT_NAME = "tracer-scene"
FORMAT_VERSION = 1

Vec3 = tuple[float, float, float]
Vec2 = tuple[float, float]
Color = tuple[float, float, float]
Matrix4 = tuple[float, ...]  # 16 floats, row-major, object -> world

IDENTITY: Matrix4 = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
MAX_INSTANCES = 2**24  # placements of one object (Object.instances): 1.5 GiB of JSON numbers at most


def param(default: Any, doc: str, *, unit: str | None = None, ge: float | None = None,
          gt: float | None = None, le: float | None = None, lt: float | None = None,
          nonzero: bool = False, kind: str | None = None) -> Any:
    """A documented field: default, unit and bounds live beside the declaration."""
    meta = {"doc": doc, "unit": unit, "ge": ge, "gt": gt, "le": le, "lt": lt,
            "nonzero": nonzero, "kind": kind}
    if isinstance(default, (list, dict)) or is_dataclass(default):
        return field(default_factory=lambda d=default: copy.deepcopy(d), metadata=meta)
    return field(default=default, metadata=meta)


def required(doc: str, **kw: Any) -> Any:
    meta = {"doc": doc, "unit": kw.get("unit"), "ge": kw.get("ge"), "gt": kw.get("gt"),
            "le": kw.get("le"), "lt": kw.get("lt"), "nonzero": kw.get("nonzero", False),
            "kind": kw.get("kind"), "required": True}
    # default None keeps dataclass field order free; the loader and validate_scene insist
    return field(default=None, metadata=meta)
