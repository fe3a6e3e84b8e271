"""Write the .blend scenes in blender_scenes/ (used by tests/test_addon.py):

    python tools/make_blend_scenes.py

spheres.blend: a floor, a red Principled sphere and a metal sphere, a point light, a sun,
a camera with depth of field off, world colour, engine set to Tracer.
"""
from __future__ import annotations

import math
import os
import sys

import bpy

OUT = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "blender_scenes")


def principled(name, color, metallic=0.0, roughness=0.5):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    p = m.node_tree.nodes["Principled BSDF"]
    p.inputs["Base Color"].default_value = (*color, 1.0)
    p.inputs["Metallic"].default_value = metallic
    p.inputs["Roughness"].default_value = roughness
    return m


def spheres() -> None:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=12)
    bpy.context.object.data.materials.append(principled("floor", (0.6, 0.6, 0.6)))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1, location=(-1.2, 0, 1))
    bpy.ops.object.shade_smooth()
    bpy.context.object.data.materials.append(principled("red", (0.8, 0.1, 0.1)))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1, location=(1.2, 0, 1))
    bpy.ops.object.shade_smooth()
    bpy.context.object.data.materials.append(principled("metal", (0.9, 0.8, 0.6), metallic=1.0, roughness=0.3))
    bpy.ops.object.light_add(type="POINT", location=(3, -3, 5))
    bpy.context.object.data.energy = 800
    bpy.context.object.data.shadow_soft_size = 0
    bpy.ops.object.light_add(type="SUN", location=(0, 0, 8), rotation=(math.radians(40), 0, math.radians(30)))
    bpy.context.object.data.energy = 2.0
    bpy.ops.object.camera_add(location=(0, -8, 3.2), rotation=(math.radians(74), 0, 0))
    sc.camera = bpy.context.object
    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.4, 0.5, 0.7, 1)
    sc.world = world
    sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = 160, 90, 100
    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(OUT, "spheres.blend"), compress=True)


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    spheres()
    print("wrote", os.path.join(OUT, "spheres.blend"))
    sys.exit(0)
