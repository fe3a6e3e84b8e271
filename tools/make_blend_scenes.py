"""Write the .blend scenes in blender_scenes/ (used by tests/test_addon.py and the README):

    python tools/make_blend_scenes.py [NAME ...]

Each scene is built from scratch with bpy (factory settings, nothing from the user's
preferences), its render engine set to Tracer, and saved compressed.  blender_scenes/README.md
says what each one exercises; SCENES below is the list.
"""
from __future__ import annotations

import math
import os
import sys

import bpy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "blender_scenes")


# ---------------------------------------------------------------- helpers

def reset() -> bpy.types.Scene:
    """Factory settings (which unregister add-ons), then the Tracer engine registered again."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sys.path.insert(0, ROOT)
    import addon
    try:
        addon.unregister()
    except Exception:  # not registered: the normal case after factory settings
        pass
    addon.register()
    bpy.context.preferences.filepaths.save_version = 0      # no .blend1 backups beside the scenes
    return bpy.context.scene


def principled(name, color, metallic=0.0, roughness=0.5, **inputs):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    p = m.node_tree.nodes["Principled BSDF"]
    p.inputs["Base Color"].default_value = (*color, 1.0)
    p.inputs["Metallic"].default_value = metallic
    p.inputs["Roughness"].default_value = roughness
    for k, v in inputs.items():
        p.inputs[k].default_value = v
    return m


def diffuse(name, color):
    """A Diffuse BSDF node (Lambert: the same function in Cycles, Mitsuba and ours)."""
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.remove(nt.nodes["Principled BSDF"])
    d = nt.nodes.new("ShaderNodeBsdfDiffuse")
    d.inputs["Color"].default_value = (*color, 1.0)
    nt.links.new(d.outputs["BSDF"], nt.nodes["Material Output"].inputs["Surface"])
    return m


def assign(obj, mat):
    obj.data.materials.append(mat)
    return obj


def camera(sc, location, look_at, lens=50.0):
    bpy.ops.object.camera_add(location=location)
    cam = bpy.context.object
    d = [look_at[i] - location[i] for i in range(3)]
    # aim -Z at the target, +Y up
    from mathutils import Vector
    cam.rotation_euler = Vector(d).to_track_quat("-Z", "Y").to_euler()
    cam.data.lens = lens
    sc.camera = cam
    return cam


def world_color(sc, rgb, strength=1.0):
    w = bpy.data.worlds.new("world")
    w.use_nodes = True
    bg = w.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (*rgb, 1.0)
    bg.inputs["Strength"].default_value = strength
    sc.world = w


def finish(sc, name, width, height, spp=16):
    sc.render.engine = "TRACER"
    sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = width, height, 100
    if hasattr(sc, "tracer"):
        sc.tracer.spp = spp
    sc.view_settings.view_transform = "Standard"
    path = os.path.join(OUT, f"{name}.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path, compress=True)
    return path


def floor(size=12, mat=None, analytic=False):
    bpy.ops.mesh.primitive_plane_add(size=size)
    f = bpy.context.object
    f.name = "Floor"
    if analytic:
        f["tracer_shape"] = "plane"
    assign(f, mat or principled("floor", (0.6, 0.6, 0.6), roughness=0.8))
    return f


# ---------------------------------------------------------------- the scenes

def spheres():
    """A floor, a red Principled sphere and a metal sphere, a point light, a sun, world colour."""
    sc = reset()
    floor()
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1, location=(-1.2, 0, 1))
    bpy.ops.object.shade_smooth()
    assign(bpy.context.object, principled("red", (0.8, 0.1, 0.1)))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1, location=(1.2, 0, 1))
    bpy.ops.object.shade_smooth()
    assign(bpy.context.object, principled("metal", (0.9, 0.8, 0.6), metallic=1.0, roughness=0.3))
    bpy.ops.object.light_add(type="POINT", location=(3, -3, 5))
    bpy.context.object.data.energy = 800
    bpy.context.object.data.shadow_soft_size = 0
    bpy.ops.object.light_add(type="SUN", location=(0, 0, 8), rotation=(math.radians(40), 0, math.radians(30)))
    bpy.context.object.data.energy = 2.0
    bpy.ops.object.camera_add(location=(0, -8, 3.2), rotation=(math.radians(74), 0, 0))
    sc.camera = bpy.context.object
    world_color(sc, (0.4, 0.5, 0.7))
    return finish(sc, "spheres", 160, 90)


def cornell():
    """The Cornell box: five diffuse walls, two rotated boxes, a rectangular area light under the
    ceiling (one-sided, pointing down), a black world."""
    sc = reset()
    white, red, green = diffuse("white", (0.73, 0.73, 0.73)), diffuse("red", (0.65, 0.05, 0.05)), diffuse("green", (0.12, 0.45, 0.15))
    walls = [("Floor", (0, 0, 0), (0, 0, 0), white), ("Ceiling", (0, 0, 2), (math.pi, 0, 0), white),
             ("Back", (0, 1, 1), (math.radians(90), 0, 0), white),
             ("Left", (-1, 0, 1), (0, math.radians(90), 0), red), ("Right", (1, 0, 1), (0, math.radians(-90), 0), green)]
    for name, loc, rot, mat in walls:
        bpy.ops.mesh.primitive_plane_add(size=2, location=loc, rotation=rot)
        bpy.context.object.name = name
        assign(bpy.context.object, mat)
    for name, loc, dims, angle in (("Tall", (-0.33, 0.3, 0.6), (0.6, 0.6, 1.2), 17), ("Short", (0.35, -0.3, 0.3), (0.6, 0.6, 0.6), -17)):
        bpy.ops.mesh.primitive_cube_add(size=1, location=loc, rotation=(0, 0, math.radians(angle)))
        b = bpy.context.object
        b.name = name
        b.scale = dims
        assign(b, white)
    bpy.ops.object.light_add(type="AREA", location=(0, 0, 1.98))
    light = bpy.context.object
    light.data.shape = "RECTANGLE"
    light.data.size, light.data.size_y = 0.5, 0.4
    light.data.energy = 60
    camera(sc, (0, -3.9, 1), (0, 0, 1), lens=38)
    world_color(sc, (0, 0, 0))
    return finish(sc, "cornell", 96, 96, spp=32)


def card():
    """The lecture's business card: the seed program's spheres (the initials) as analytic spheres
    (tracer_shape = sphere on low-poly UV spheres), an analytic floor plane, a square area light
    and the card's camera with its depth of field."""
    sys.path.insert(0, ROOT)
    import tracer
    src = tracer.builtin("card")
    sc = reset()
    mirror = principled("ball", (0.9, 0.9, 0.9), metallic=1.0, roughness=0.05)
    checker = principled("floor", (0.6, 0.55, 0.5), roughness=0.9)
    for o in src.objects:
        if o.shape.type == "plane":
            floor(200, checker, analytic=True)
        elif o.shape.type == "sphere":
            bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8, radius=o.shape.radius,
                                                 location=o.shape.center)
            bpy.ops.object.shade_smooth()
            bpy.context.object["tracer_shape"] = "sphere"
            assign(bpy.context.object, mirror)
    rl = src.lights[0]
    c = [rl.corner[i] + 0.5 * (rl.edge_u[i] + rl.edge_v[i]) for i in range(3)]
    bpy.ops.object.light_add(type="AREA", location=c)
    bpy.context.object.data.size = 1.0
    bpy.context.object.data.energy = 4000
    cam = camera(sc, src.camera.position, src.camera.look_at)
    cam.data.sensor_fit = "VERTICAL"
    cam.data.angle_y = math.radians(src.camera.fov)
    cam.data.dof.use_dof = True
    cam.data.dof.focus_distance = src.camera.focus_distance
    cam.data.dof.aperture_fstop = cam.data.lens / (2 * 1000 * src.camera.aperture_radius)  # radius in metres, lens in mm
    world_color(sc, (0.7, 0.6, 1.0), 0.6)
    return finish(sc, "card", 96, 96, spp=8)


def materials():
    """A row of Principled spheres: rough diffuse, polished and brushed metal, glass, coated,
    sheen, each a different part of the principled model, under an area light and a grey world."""
    sc = reset()
    floor(14)
    kinds = [("diffuse", principled("diffuse", (0.7, 0.3, 0.2), roughness=1.0)),
             ("gold", principled("gold", (1.0, 0.78, 0.34), metallic=1.0, roughness=0.15)),
             ("brushed", principled("brushed", (0.9, 0.9, 0.9), metallic=1.0, roughness=0.4, Anisotropic=0.8)),
             ("glass", principled("glass", (1, 1, 1), roughness=0.0, **{"Transmission Weight": 1.0, "IOR": 1.5})),
             ("coated", principled("coated", (0.1, 0.2, 0.6), roughness=0.5, **{"Coat Weight": 1.0})),
             ("sheen", principled("sheen", (0.5, 0.1, 0.4), roughness=0.8, **{"Sheen Weight": 1.0}))]
    for i, (name, mat) in enumerate(kinds):
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.45, location=(-2.5 + i, 0, 0.45))
        bpy.ops.object.shade_smooth()
        bpy.context.object.name = name
        assign(bpy.context.object, mat)
    bpy.ops.object.light_add(type="AREA", location=(0, -2, 4), rotation=(math.radians(30), 0, 0))
    bpy.context.object.data.size = 3
    bpy.context.object.data.energy = 600
    camera(sc, (0, -6, 2.2), (0, 0, 0.45), lens=45)
    world_color(sc, (0.5, 0.5, 0.5), 0.5)
    return finish(sc, "materials", 128, 64)


def lights():
    """The light zoo: a point light, a spot with a soft edge, a sun, and area lights of every
    shape (square, rectangle, disk, ellipse), each over its own patch of a diffuse floor."""
    sc = reset()
    floor(16, diffuse("floor", (0.7, 0.7, 0.7)))
    setups = [("POINT", (-4.5, 0, 2), {}), ("SPOT", (-1.5, 0, 3), {"spot_size": math.radians(40), "spot_blend": 0.3}),
              ("AREA", (1.5, 0, 2), {"shape": "SQUARE", "size": 0.8}),
              ("AREA", (4.5, 0, 2), {"shape": "RECTANGLE", "size": 1.2, "size_y": 0.4}),
              ("AREA", (1.5, 3, 2), {"shape": "DISK", "size": 0.8}),
              ("AREA", (4.5, 3, 2), {"shape": "ELLIPSE", "size": 1.2, "size_y": 0.5})]
    for kind, loc, props in setups:
        bpy.ops.object.light_add(type=kind, location=loc)
        data = bpy.context.object.data
        data.energy = 30
        if kind in ("POINT", "SPOT"):
            data.shadow_soft_size = 0
        for k, v in props.items():
            setattr(data, k, v)
    bpy.ops.object.light_add(type="SUN", rotation=(math.radians(60), 0, math.radians(-30)))
    bpy.context.object.data.energy = 0.3
    for x in (-4.5, -1.5, 1.5, 4.5):
        bpy.ops.mesh.primitive_cube_add(size=0.5, location=(x, -0.8, 0.25))
        assign(bpy.context.object, diffuse("box", (0.8, 0.8, 0.8)))
    camera(sc, (0, -9, 7), (0, 1, 0), lens=30)
    world_color(sc, (0, 0, 0))
    return finish(sc, "lights", 128, 80)


def dof():
    """Depth of field: a row of spheres receding from the camera, focused on the third by a
    focus object, f/1.4."""
    sc = reset()
    floor(30)
    for i in range(7):
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.4, location=(-1.5 + 0.5 * i, -2 + 2.2 * i, 0.4))
        bpy.ops.object.shade_smooth()
        bpy.context.object.name = f"Ball{i}"
        assign(bpy.context.object, principled(f"ball{i}", (0.2 + 0.1 * i, 0.6, 0.9 - 0.1 * i)))
    bpy.ops.object.light_add(type="SUN", rotation=(math.radians(45), 0, math.radians(20)))
    bpy.context.object.data.energy = 3
    cam = camera(sc, (-2.5, -6, 1.2), (0, 4, 0.4), lens=50)
    cam.data.dof.use_dof = True
    cam.data.dof.focus_object = bpy.data.objects["Ball2"]
    cam.data.dof.aperture_fstop = 1.4
    world_color(sc, (0.5, 0.6, 0.8))
    return finish(sc, "dof", 128, 72)


def metaballs():
    """A metaball family (three balls and an ellipsoid), exported as a smooth union of implicit
    spheres and ellipsoids and sphere traced (no tessellation)."""
    sc = reset()
    floor()
    bpy.ops.object.metaball_add(type="BALL", radius=1.0, location=(0, 0, 1))
    mother = bpy.context.object
    mother.name = "Mball"
    mb = mother.data
    for loc, r in (((0.9, 0, 1.2), 0.7), ((-0.8, 0.3, 0.9), 0.6)):
        e = mb.elements.new()
        e.co, e.radius = loc, r
        e.co = (loc[0], loc[1], loc[2] - 1)
    e = mb.elements.new(type="ELLIPSOID")
    e.co, e.radius, e.size_x, e.size_y, e.size_z = (0, -0.6, 0.6), 0.8, 1.0, 0.5, 0.4
    assign(mother, principled("blob", (0.3, 0.7, 0.4), roughness=0.3))
    bpy.ops.object.light_add(type="POINT", location=(3, -3, 5))
    bpy.context.object.data.energy = 900
    camera(sc, (0, -6, 3), (0, 0, 1))
    world_color(sc, (0.5, 0.5, 0.6))
    return finish(sc, "metaballs", 96, 72)


def implicit():
    """Implicit surfaces from Blender: Empties tagged tracer_sdf (sphere, box, torus) as exact
    SDF primitives, and a displaced Grid tagged tracer_heightfield as a ray-marched height field."""
    sc = reset()
    floor(20)
    for kind, loc, size in (("sphere", (-2, 0, 0.8), 0.8), ("box", (0, 0, 0.6), 0.6), ("torus", (2, 0, 0.9), 0.7)):
        bpy.ops.object.empty_add(type="PLAIN_AXES", location=loc)
        e = bpy.context.object
        e.name = f"sdf_{kind}"
        e.empty_display_size = size
        e["tracer_sdf"] = kind
        e["tracer_material"] = "clay"
    principled("clay", (0.8, 0.5, 0.3), roughness=0.6).use_fake_user = True   # only named by the Empties
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=48, y_subdivisions=32, size=6, location=(0, 4, 0.05))
    g = bpy.context.object
    g.name = "Terrain"
    for v in g.data.vertices:
        v.co.z = 0.4 * math.sin(1.3 * v.co.x) * math.cos(1.7 * v.co.y) + 0.25
    mod = g.modifiers.new("lift", "DISPLACE")
    mod.direction, mod.strength = "Z", 0.2
    g["tracer_heightfield"] = True
    assign(g, principled("grass", (0.3, 0.5, 0.2), roughness=0.9))
    bpy.ops.object.light_add(type="SUN", rotation=(math.radians(50), 0, math.radians(-25)))
    bpy.context.object.data.energy = 3
    camera(sc, (0, -7, 4), (0, 1.5, 0.5), lens=35)
    world_color(sc, (0.5, 0.6, 0.8))
    return finish(sc, "implicit", 128, 72)


def mesh_heavy():
    """A mesh-heavy scene: Suzanne under a level-3 subdivision modifier, a subdivided torus knot
    stand-in (a twisted torus) and a dense sphere, about 200k triangles after modifiers."""
    sc = reset()
    floor()
    bpy.ops.mesh.primitive_monkey_add(location=(-1.6, 0, 1))
    m = bpy.context.object
    m.modifiers.new("subsurf", "SUBSURF").levels = 3
    m.modifiers["subsurf"].render_levels = 3
    bpy.ops.object.shade_smooth()
    assign(m, principled("monkey", (0.8, 0.6, 0.2), metallic=1.0, roughness=0.25))
    bpy.ops.mesh.primitive_torus_add(major_segments=192, minor_segments=48, location=(1.4, 0, 1))
    t = bpy.context.object
    t.modifiers.new("twist", "SIMPLE_DEFORM").deform_method = "TWIST"
    bpy.ops.object.shade_smooth()
    assign(t, principled("torus", (0.2, 0.4, 0.8), roughness=0.4))
    bpy.ops.mesh.primitive_uv_sphere_add(segments=256, ring_count=128, radius=0.6, location=(0, 1.8, 0.6))
    bpy.ops.object.shade_smooth()
    assign(bpy.context.object, principled("dense", (0.7, 0.7, 0.7), roughness=0.2))
    bpy.ops.object.light_add(type="AREA", location=(0, -3, 5), rotation=(math.radians(30), 0, 0))
    bpy.context.object.data.size = 2
    bpy.context.object.data.energy = 800
    camera(sc, (0, -6, 3), (0, 0.3, 0.9), lens=40)
    world_color(sc, (0.4, 0.45, 0.5))
    return finish(sc, "mesh_heavy", 128, 72, spp=8)


def instances():
    """Instancing: a collection (an icosphere and a cone) instanced 25 times by Empties, every
    instance sharing one exported mesh per datablock."""
    sc = reset()
    floor(16)
    coll = bpy.data.collections.new("Piece")
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=0.3, location=(0, 0, 0.3))
    ico = bpy.context.object
    bpy.ops.object.shade_smooth()
    assign(ico, principled("ico", (0.8, 0.2, 0.2)))
    bpy.ops.mesh.primitive_cone_add(radius1=0.25, depth=0.6, location=(0, 0, 0.9))
    cone = bpy.context.object
    assign(cone, principled("cone", (0.2, 0.3, 0.8)))
    for o in (ico, cone):
        for c in o.users_collection:
            c.objects.unlink(o)
        coll.objects.link(o)
    for i in range(5):
        for j in range(5):
            e = bpy.data.objects.new(f"Inst{i}{j}", None)
            e.instance_type = "COLLECTION"
            e.instance_collection = coll
            e.location = (-3 + 1.5 * i, -3 + 1.5 * j, 0)
            e.rotation_euler = (0, 0, 0.3 * (i + j))
            sc.collection.objects.link(e)
    bpy.ops.object.light_add(type="SUN", rotation=(math.radians(40), 0, math.radians(30)))
    bpy.context.object.data.energy = 3
    camera(sc, (0, -10, 6), (0, 0, 0.3), lens=40)
    world_color(sc, (0.5, 0.55, 0.6))
    return finish(sc, "instances", 128, 72)


def many_lights():
    """A plaza at night: 160 point lamps (radii 5-15 cm, Blender's default Soft Falloff) on a
    jittered grid, 24 spot lights along a wall and 16 small emitting spheres among boxes, a dark world:
    more lights than the choice weighs one by one, so the light tree chooses (as Cycles' does)."""
    import random
    rnd = random.Random(7)
    sc = reset()
    floor(30, diffuse("paving", (0.5, 0.5, 0.5)))
    for i in range(16):
        for j in range(10):
            x, y = -12 + 1.6 * i + rnd.uniform(-0.4, 0.4), -6 + 2.0 * j + rnd.uniform(-0.5, 0.5)
            bpy.ops.object.light_add(type="POINT", location=(x, y, rnd.uniform(0.6, 2.5)))
            data = bpy.context.object.data
            data.energy = rnd.uniform(5, 60)
            data.shadow_soft_size = rnd.uniform(0.05, 0.15)
            data.color = (1.0, rnd.uniform(0.6, 0.95), rnd.uniform(0.3, 0.8))
    for i in range(24):
        x = -11.5 + i
        bpy.ops.object.light_add(type="SPOT", location=(x, 14.0, 4.0), rotation=(math.radians(-35), 0, 0))
        data = bpy.context.object.data
        data.energy = 300
        data.spot_size = math.radians(rnd.uniform(25, 50))
        data.spot_blend = 0.2
        data.color = (0.6, 0.8, 1.0)
    glow = principled("glow", (0.0, 0.0, 0.0), **{"Emission Color": (1.0, 0.5, 0.2, 1.0), "Emission Strength": 20.0})
    for i in range(16):
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.12, location=(rnd.uniform(-12, 12), rnd.uniform(-8, 12), 0.12))
        bpy.ops.object.shade_smooth()
        assign(bpy.context.object, glow)
    for i in range(12):
        h = rnd.uniform(0.5, 2.5)
        bpy.ops.mesh.primitive_cube_add(size=1.0, location=(rnd.uniform(-12, 12), rnd.uniform(-8, 12), h / 2))
        bpy.context.object.scale = (rnd.uniform(0.5, 1.5), rnd.uniform(0.5, 1.5), h)
        assign(bpy.context.object, diffuse("stone", (0.7, 0.65, 0.6)))
    camera(sc, (0, -17, 8), (0, 2, 0), lens=28)
    world_color(sc, (0.01, 0.015, 0.03))
    return finish(sc, "many_lights", 160, 90)


SCENES = {f.__name__: f for f in (spheres, cornell, card, materials, lights, dof, metaballs, implicit, mesh_heavy,
                                  instances, many_lights)}


def main(names) -> int:
    os.makedirs(OUT, exist_ok=True)
    for name in names or SCENES:
        if name not in SCENES:
            print(f"unknown scene {name!r} (known: {', '.join(SCENES)})", file=sys.stderr)
            return 2
        print("wrote", SCENES[name]())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
