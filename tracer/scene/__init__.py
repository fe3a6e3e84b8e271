"""The scene format: plain Python, knows neither Blender nor C.

types.py (dataclasses, the source of truth), loader.py (JSON -> Scene with
located errors), writer.py (Scene -> JSON + PLY), ply.py, schema.py (JSON
Schema and reference page generated from types.py), pack.py (flat arrays for
the C core).
"""
from .loader import SceneError, load_scene, scene_from_dict, validate_scene
from .ply import PlyError, read_ply, write_ply
from .types import *  # noqa: F401,F403
from .writer import save_scene, scene_to_dict
