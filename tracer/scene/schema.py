"""JSON Schema and the reference page of the scene format, generated from types.py.

    python -m tracer.scene.schema --write     # regenerate schema.json and docs/scene-format.md
    python -m tracer.scene.schema --check     # exit 1 if the committed files are stale

tests/test_schema.py runs the check, so the documentation cannot drift from the code.
"""
from __future__ import annotations

import argparse
import inspect
import json
import os
import sys
from dataclasses import MISSING, fields, is_dataclass
from typing import Any, Literal, Union, get_args, get_origin

from . import types as T
from .loader import hints, type_tag

HERE = os.path.dirname(os.path.abspath(__file__))
SCHEMA_PATH = os.path.join(HERE, "schema.json")
DOCS_PATH = os.path.join(HERE, "..", "..", "docs", "scene-format.md")

ROOT = T.Scene


def _default(f) -> Any:
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return MISSING


def _jsonable(v: Any) -> Any:
    from .writer import _plain
    return _plain(v)


def _schema_of(tp: Any, meta: dict, defs: dict) -> dict:
    origin = get_origin(tp)
    if meta.get("kind") == "matrices":
        matrix = {"type": "array", "items": {"type": "number"}, "minItems": 16, "maxItems": 16}
        return {"anyOf": [{"type": "array", "items": matrix, "minItems": 1, "maxItems": meta["le"]},
                          {"type": "null"}]}
    if tp is float:
        s: dict = {"type": "number"}
    elif tp is int:
        s = {"type": "integer"}
    elif tp is bool:
        return {"type": "boolean"}
    elif tp is str:
        return {"type": "string"}
    elif origin is Literal:
        return {"enum": list(get_args(tp))}
    elif origin is tuple:
        n = 16 if meta.get("kind") == "matrix" else len(get_args(tp))
        item: dict = {"type": "number"}
        if meta.get("kind") == "color":
            item["minimum"] = 0
        return {"type": "array", "items": item, "minItems": n, "maxItems": n}
    elif origin is list:
        return {"type": "array", "items": _schema_of(get_args(tp)[0], {}, defs)}
    elif origin is dict:
        return {"type": "object", "additionalProperties": _schema_of(get_args(tp)[1], {}, defs)}
    elif origin is Union:
        opts = [o for o in get_args(tp) if o is not type(None)]
        out = {"anyOf": [_schema_of(o, meta, defs) for o in opts]}
        if type(None) in get_args(tp):
            out["anyOf"].append({"type": "null"})
        return out
    elif is_dataclass(tp):
        _define(tp, defs)
        return {"$ref": f"#/$defs/{tp.__name__}"}
    else:  # pragma: no cover
        raise TypeError(tp)
    for key, js in (("ge", "minimum"), ("gt", "exclusiveMinimum"), ("le", "maximum"), ("lt", "exclusiveMaximum")):
        if meta.get(key) is not None:
            s[js] = meta[key]
    return s


def _define(cls: type, defs: dict) -> None:
    if cls.__name__ in defs:
        return
    defs[cls.__name__] = {}  # placeholder against recursion
    h = hints(cls)
    props, required = {}, []
    for f in fields(cls):
        if f.metadata.get("api_only"):
            continue
        p = _schema_of(h[f.name], dict(f.metadata), defs)
        p = {"description": f.metadata.get("doc", ""), **p}
        d = _default(f)
        if d is not MISSING and not is_dataclass(d):
            p["default"] = _jsonable(d)
        if f.metadata.get("required"):
            required.append(f.name)
        props[f.name] = p
    out = {"type": "object", "description": inspect.cleandoc(cls.__doc__ or ""), "properties": props,
           "additionalProperties": False}
    if required:
        out["required"] = required
    defs[cls.__name__] = out


def json_schema() -> dict:
    defs: dict = {}
    _define(ROOT, defs)
    root = defs.pop(ROOT.__name__)
    root["required"] = ["format", "version"]
    return {"$schema": "https://json-schema.org/draft/2020-12/schema",
            "$id": "https://example.invalid/tracer/scene-format-v1.json",
            "title": f"{T.FORMAT_NAME} version {T.FORMAT_VERSION}", **root, "$defs": defs}


# --------------------------------------------------------------------------- Markdown

def _type_name(tp: Any, meta: dict) -> str:
    origin = get_origin(tp)
    if meta.get("kind") == "matrices":
        return "list of 16 numbers (a matrix each) or null"
    if tp in (float, int, bool, str):
        return {"float": "number", "int": "integer", "bool": "boolean", "str": "string"}[tp.__name__]
    if origin is Literal:
        return " \\| ".join(f'`"{a}"`' for a in get_args(tp))
    if origin is tuple:
        if meta.get("kind") == "matrix":
            return "16 numbers"
        return f"{len(get_args(tp))} numbers" + (" (RGB)" if meta.get("kind") == "color" else "")
    if origin is list:
        return f"list of {_type_name(get_args(tp)[0], {})}"
    if origin is dict:
        return f"object of name → {_type_name(get_args(tp)[1], {})}"
    if origin is Union:
        opts = [o for o in get_args(tp) if o is not type(None)]
        return " or ".join(_type_name(o, meta) for o in opts) + (" or null" if type(None) in get_args(tp) else "")
    if is_dataclass(tp):
        return f"[{tp.__name__}](#{tp.__name__.lower()})"
    return str(tp)


def _bounds(meta: dict) -> str:
    if meta.get("kind") == "matrices":
        return f"1 to {meta['le']} matrices, each affine and invertible with `transform`"
    parts = []
    for key, sym in (("ge", "≥"), ("gt", ">"), ("le", "≤"), ("lt", "<")):
        if meta.get(key) is not None:
            parts.append(f"{sym} {meta[key]:g}")
    if meta.get("kind") == "color":
        parts.append("components ≥ 0")
    if meta.get("nonzero"):
        parts.append("not zero")
    return ", ".join(parts)


def _all_classes() -> list[type]:
    seen: list[type] = []

    def walk(tp: Any) -> None:
        origin = get_origin(tp)
        if is_dataclass(tp) and isinstance(tp, type):
            if tp in seen:
                return
            seen.append(tp)
            for f in fields(tp):
                if not f.metadata.get("api_only"):
                    walk(hints(tp)[f.name])
        elif origin in (list, dict, tuple, Union):
            for a in get_args(tp):
                walk(a)
    walk(ROOT)
    return seen


def markdown() -> str:
    lines = [
        "# Scene format reference (version 1)",
        "",
        "<!-- generated by `python -m tracer.scene.schema --write` from tracer/scene/types.py; do not edit -->",
        "",
        "A scene is a JSON document (UTF-8) with `\"format\": \"tracer-scene\"` and `\"version\": 1`; meshes",
        "are binary or ASCII PLY files beside it. World units are metres, right-handed, **Z up** (as in",
        "Blender); colours are linear RGB; angles are in degrees. Every field is optional unless marked",
        "required, and shows its default. Unknown keys, wrong types, NaN/Infinity and out-of-range values",
        "are errors that name the file and the JSON path (`objects[3].material.ior: must be >= 1, got 0.2`).",
        "The machine-readable version is [`tracer/scene/schema.json`](../tracer/scene/schema.json)",
        "(JSON Schema 2020-12).",
        "",
        "Objects of a union type (camera, shape, material, texture, light, background) say which kind",
        "they are with `\"type\"`.",
        "",
    ]
    for cls in _all_classes():
        tag = type_tag(cls)
        title = f"{cls.__name__}" + (f' (`"type": "{tag}"`)' if tag else "")
        lines += [f"## {cls.__name__}", "", f"**{title}**", "", inspect.cleandoc(cls.__doc__ or ""), "",
                  "| field | type | default | unit | constraint | meaning |", "|---|---|---|---|---|---|"]
        h = hints(cls)
        for f in fields(cls):
            if f.metadata.get("api_only"):
                continue
            meta = dict(f.metadata)
            d = _default(f)
            if meta.get("required"):
                ds = "**required**"
            elif is_dataclass(d):
                ds = f"a default {type(d).__name__}"
            else:
                ds = "`" + json.dumps(_jsonable(d)) + "`"
                if len(ds) > 40:
                    ds = "identity" if meta.get("kind") == "matrix" else ds
            lines.append(f"| `{f.name}` | {_type_name(h[f.name], meta)} | {ds} | {meta.get('unit') or ''} | "
                         f"{_bounds(meta)} | {meta.get('doc', '')} |")
        lines.append("")
    lines += ["## Example", "", "```json", json.dumps(_example(), indent=2), "```", ""]
    return "\n".join(lines)


def _example() -> dict:
    return {
        "format": "tracer-scene", "version": 1,
        "camera": {"type": "perspective", "position": [0, -5, 1.5], "look_at": [0, 0, 0.5], "fov": 40},
        "render": {"width": 320, "height": 240, "spp": 16, "integrator": "whitted"},
        "background": {"type": "sky"},
        "ambient": [0.05, 0.05, 0.05],
        "materials": {"red": {"type": "phong", "color": [0.8, 0.1, 0.1], "specular": [0.5, 0.5, 0.5]},
                      "floor": {"color": {"type": "checker", "scale": [2, 2]}, "ambient": 1}},
        "objects": [{"name": "ball", "shape": {"type": "sphere", "center": [0, 0, 0.5], "radius": 0.5},
                     "material": "red"},
                    {"name": "floor", "shape": {"type": "plane"}, "material": "floor"},
                    {"name": "bunny", "shape": {"type": "mesh", "file": "bunny.ply"}, "material": "red",
                     "transform": [1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}],
        "lights": [{"type": "point", "position": [2, -2, 4], "intensity": 20}],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    schema = json.dumps(json_schema(), indent=2) + "\n"
    docs = markdown()
    if args.write:
        from ..atomic import atomic_write_text
        atomic_write_text(SCHEMA_PATH, schema)
        atomic_write_text(DOCS_PATH, docs)
        print(f"wrote {SCHEMA_PATH}\nwrote {os.path.normpath(DOCS_PATH)}")
        return 0
    stale = [p for p, text in ((SCHEMA_PATH, schema), (DOCS_PATH, docs))
             if not os.path.exists(p) or open(p, encoding="utf-8").read() != text]
    for p in stale:
        print(f"stale: {os.path.normpath(p)} (run python -m tracer.scene.schema --write)")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
