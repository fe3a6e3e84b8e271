"""Add-on preferences: where renders run (in Blender's Python, through the tracer CLI, or on
a Dask cluster), and which of those this Blender can use right now."""
from __future__ import annotations

import os
import shlex
import shutil
from dataclasses import dataclass
from typing import Optional

import bpy
from bpy.props import EnumProperty, IntProperty, StringProperty

BACKENDS = [("AUTO", "Automatic", "In Blender's Python when the tracer's C core loads there, else the tracer CLI"),
            ("INPROCESS", "In Blender", "The C core inside Blender's Python (fastest start, live passes)"),
            ("CLI", "Tracer CLI", "Export the scene to a temporary folder and run the `tracer` command")]


class TracerPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    backend: EnumProperty(name="Render With", items=BACKENDS, default="AUTO")
    cli_command: StringProperty(
        name="Tracer CLI", default="", subtype="FILE_PATH",
        description="The tracer command (a path, or a command line such as `/opt/py/bin/python -m tracer`); "
                    "empty: `tracer` on the PATH")
    cluster_address: StringProperty(
        name="Dask Scheduler", default="",
        description="Render on a Dask cluster: tcp://host:8786, or local:N for N local worker processes; "
                    "empty renders on this machine")
    cluster_passes: IntProperty(name="Cluster Passes", default=8, min=1, max=4096,
                                description="Sample passes (tasks) a cluster render is split into")
    cluster_tiles: IntProperty(name="Cluster Tiles", default=1, min=1, max=4096,
                               description="Image tiles per pass (tasks = passes x tiles)")

    def draw(self, context):
        col = self.layout.column()
        col.prop(self, "backend")
        col.prop(self, "cli_command")
        col.prop(self, "cluster_address")
        row = col.row()
        row.prop(self, "cluster_passes")
        row.prop(self, "cluster_tiles")
        try:
            col.label(text=f"Renders: {choose(self).describe()}")
        except BackendError as e:
            col.label(text=str(e), icon="ERROR")


@dataclass
class _Defaults:
    """The preferences' defaults, where the add-on is registered without being enabled as an
    add-on (a script calling register() directly)."""
    backend: str = "AUTO"
    cli_command: str = ""
    cluster_address: str = ""
    cluster_passes: int = 8
    cluster_tiles: int = 1


def preferences():
    addon = bpy.context.preferences.addons.get(__package__)
    return addon.preferences if addon is not None and addon.preferences is not None else _Defaults()


class BackendError(RuntimeError):
    pass


@dataclass
class Backend:
    kind: str                         # "inprocess", "cli" or "cluster"
    command: Optional[list] = None    # cli: argv prefix
    address: str = ""                 # cluster
    passes: int = 8
    tiles: int = 1
    why_not_inprocess: str = ""

    def describe(self) -> str:
        if self.kind == "cluster":
            return f"on the Dask cluster {self.address} ({self.passes} passes x {self.tiles} tiles)"
        if self.kind == "cli":
            why = f"; the C core does not load in Blender's Python: {self.why_not_inprocess}" if self.why_not_inprocess else ""
            return f"through the tracer CLI ({' '.join(self.command)}){why}"
        return "in Blender's Python (the tracer's C core)"


def core_error() -> str:
    """Why the C core cannot be used in this Python ('' when it can)."""
    try:
        import tracer
    except ImportError as e:
        return f"tracer is not importable ({e})"
    return "" if tracer.CORE_ERROR is None else str(tracer.CORE_ERROR)


def cli_command(prefs) -> Optional[list]:
    text = prefs.cli_command.strip()
    if text:
        argv = shlex.split(text)
        exe = shutil.which(argv[0]) or (argv[0] if os.path.isfile(argv[0]) else None)
        return [exe] + argv[1:] if exe else None
    exe = shutil.which("tracer")
    return [exe] if exe else None


def choose(prefs) -> Backend:
    """The backend a render uses with these preferences, or BackendError saying what is missing."""
    if prefs.cluster_address.strip():
        # the client merges results with numpy only; the workers need the tracer with its core
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise BackendError("Tracer: a Dask scheduler is set, but the `distributed` package is not installed in "
                               "Blender's Python (pip install distributed there, or clear the address)") from None
        return Backend("cluster", address=prefs.cluster_address.strip(), passes=prefs.cluster_passes,
                       tiles=prefs.cluster_tiles)
    why = core_error()
    if prefs.backend == "INPROCESS" or (prefs.backend == "AUTO" and not why):
        if why:
            raise BackendError(f"Tracer: the C core does not load in Blender's Python: {why}")
        return Backend("inprocess")
    cmd = cli_command(prefs)
    if cmd is None:
        where = f"`{prefs.cli_command}` was not found" if prefs.cli_command.strip() else "no `tracer` on the PATH"
        raise BackendError(f"Tracer: {where}; set the tracer CLI in the add-on preferences"
                           + (f" (the C core does not load here: {why})" if why else ""))
    return Backend("cli", command=cmd, why_not_inprocess=why)
