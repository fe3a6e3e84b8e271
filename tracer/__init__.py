"""tracer: ray casting and Whitted ray tracing with a C core.

    import tracer
    scene = tracer.load_scene("scene.json")          # or tracer.builtin("cornell")
    result = tracer.render(scene, spp=16, aovs=["depth"])
    tracer.write_image("out.exr", result.image)
"""
from .imageio import read_image, write_exr, write_image, write_png
from .render import (AOVS, CompiledScene, RenderResult, compile_scene, intersect, merge, occluded,
                     render, spawn_origins)
from .scene import *  # noqa: F401,F403
from .scene import load_scene, save_scene
from .scenes import builtin, builtin_names

__version__ = "0.1.0"


def load(path_or_name: str):
    """A scene file, or the name of a built-in scene."""
    import os
    if os.path.exists(path_or_name) or path_or_name.endswith(".json"):
        return load_scene(path_or_name)
    return builtin(path_or_name)
