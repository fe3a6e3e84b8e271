"""The scene format: plain Python, knows neither Blender nor C.

types.py (dataclasses, the source of truth; one module per family beside it:
cameras, textures, materials, shapes, lights, backgrounds, render_settings),
errors.py (SceneError), loader.py (JSON -> Scene with located errors),
mitsuba_xml.py (Mitsuba 3 XML -> Scene), files.py (load_scene: either, by
extension), writer.py (Scene -> JSON + PLY), ply.py, schema.py (JSON Schema and
reference page generated from types.py), pack.py (flat arrays for the C core).
"""
from .errors import SceneError
from .files import load_scene
from .loader import load_json, scene_from_dict, validate_scene
from .ply import PlyError, read_ply, write_ply
from .types import *  # noqa: F401,F403
from .writer import save_scene, scene_to_dict
