"""tracer: ray casting and Whitted ray tracing with a C core.

    import tracer
    scene = tracer.load_scene("scene.json")          # or tracer.builtin("cornell")
    result = tracer.render(scene, spp=16, aovs=["depth"])
    tracer.write_image("out.exr", result.image)
"""
from .imageio import read_image, write_exr, write_image, write_png
from .result import RenderResult, assemble, merge

try:
    from .render import (AOVS, RAY_LIMIT, CompiledScene, compile_materials, compile_scene, intersect, occluded, render,
                         spawn_origins)
    from .adaptive import render_adaptive
    CORE_ERROR = None
except ImportError as _e:
    # The C core is not built for (or does not load in) this Python.  The scene format, the
    # built-in scenes and the image I/O still work (the Blender add-on then exports the scene
    # and runs the `tracer` CLI of a Python where the core is built); rendering says why not.
    CORE_ERROR = _e
    try:                          # the loader's own reason (not found, wrong ABI, missing symbol)
        import importlib
        importlib.import_module(f"{__name__}._core")
    except ImportError as _why:
        CORE_ERROR = _why

    def _core_missing(*args, **kwargs):
        raise ImportError(f"tracer's C core cannot be imported in this Python ({CORE_ERROR}); build it with "
                          "`make build` (or `pip install .`) for this interpreter, or run the `tracer` CLI") from CORE_ERROR
    compile_scene = compile_materials = render = render_adaptive = intersect = occluded = spawn_origins = _core_missing
from .scene import *  # noqa: F401,F403
from .scene import load_scene, save_scene
from .builtin_scenes import builtin, builtin_names

__version__ = "0.1.0"


def load(path_or_name: str):
    """A scene file, or the name of a built-in scene."""
    import os
    if os.path.exists(path_or_name) or path_or_name.endswith(".json"):
        return load_scene(path_or_name)
    return builtin(path_or_name)
