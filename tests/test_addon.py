"""The Blender add-on, headless through pip bpy 5.0.1: F12 through the engine, the exporter's
unit conversions, instancing, passes, animation, the export operator."""
from __future__ import annotations

import json
import math
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
pytestmark = pytest.mark.blender

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
import addon  # noqa: E402
from addon.exporter import export_scene  # noqa: E402

import tracer  # noqa: E402
from tracer.scene import types as T  # noqa: E402
from tracer.builtin_scenes import geometry as G  # noqa: E402


@pytest.fixture
def scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=10)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1, location=(0, 0, 1))
    bpy.ops.object.shade_smooth()
    mat = bpy.data.materials.new("red")
    mat.use_nodes = True
    mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.8, 0.1, 0.1, 1)
    bpy.context.object.data.materials.append(mat)
    bpy.ops.object.light_add(type="POINT", location=(3, -3, 5))
    bpy.context.object.data.energy = 1000
    bpy.context.object.data.shadow_soft_size = 0
    bpy.ops.object.camera_add(location=(0, -8, 3))
    cam = bpy.context.object
    cam.rotation_euler = (math.radians(75), 0, 0)
    sc.camera = cam
    sc.render.engine = "TRACER"
    sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = 40, 30, 100
    sc.tracer.spp = 4
    sc.tracer.use_denoising = False      # F12 compared with tracer.render's own images
    sc.view_settings.view_transform = "Standard"
    yield sc
    addon.unregister()


def render_to_exr(sc, path):
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"
    sc.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return tracer.read_image(str(path), "linear")


def test_f12_renders_what_the_tracer_renders(scene, tmp_path):
    img = render_to_exr(scene, tmp_path / "f12.exr")
    exported, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    direct = tracer.render(exported).image
    assert img.shape == (30, 40, 3)
    assert img.max() > 0.05
    assert np.allclose(img, direct, atol=1e-6)   # same samples, merged over the progressive passes


def test_exporter_converts_units(scene):
    bpy.ops.object.light_add(type="SUN", location=(0, 0, 5))
    bpy.context.object.data.energy = 3.0
    bpy.ops.object.light_add(type="SPOT", location=(0, 0, 5))
    bpy.context.object.data.spot_size = math.radians(60)
    bpy.context.object.data.spot_blend = 0.25
    bpy.ops.object.light_add(type="AREA", location=(0, 0, 4))
    bpy.context.object.data.size = 2.0
    bpy.context.object.data.energy = 100.0
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    cam = s.camera
    assert cam.fov == pytest.approx(math.degrees(2 * math.atan(36 / 100)))   # 50 mm lens, 36 mm sensor
    assert cam.fov_axis == "larger"
    point = [l for l in s.lights if l.type == "point"][0]
    assert point.intensity == pytest.approx(1000 / (4 * math.pi))
    sun = [l for l in s.lights if l.type == "directional"][0]
    assert np.allclose(sun.direction, (0, 0, -1)) and sun.irradiance == 3.0
    spot = [l for l in s.lights if l.type == "spot"][0]
    assert spot.cutoff_angle == pytest.approx(30.0) and spot.beam_width == pytest.approx(22.5)
    area = [o for o in s.objects if o.emitter is not None][0]
    assert area.emitter.radiance[0] == pytest.approx(100 / (math.pi * 4.0))
    mats = {type(o.material).__name__ for o in s.objects}
    assert "DiffuseMaterial" in mats


@pytest.mark.parametrize("shape, sx, sy", [("DISK", 1.2, 1.2), ("ELLIPSE", 1.6, 0.6)])
def test_disk_and_ellipse_area_lights_export_as_emitting_disks(shape, sx, sy):
    """Radiance power / (pi area) on a one-sided disk (an ellipse: the disk scaled) facing the
    light's -Z.  Proven on a diffuse floor straight under the light's centre: for a disk of
    radius r at height h the irradiance there is L pi r^2 / (r^2 + h^2); for an ellipse,
    the integral of L cos^2 / d^2 over it, computed here by quadrature."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    addon.register()
    try:
        sc = bpy.context.scene
        h, power = 1.5, 50.0
        bpy.ops.object.light_add(type="AREA", location=(0.3, -0.2, h))
        light = bpy.context.object
        light.data.shape, light.data.size, light.data.size_y, light.data.energy = shape, sx, sy, power
        bpy.ops.object.camera_add(location=(0.3, -0.2, 10.0))
        sc.camera = bpy.context.object
        s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    finally:
        addon.unregister()
    assert not ctx.warnings
    disk = [o for o in s.objects if o.emitter is not None][0]
    assert isinstance(disk.shape, T.Disk)
    a, b = sx / 2, sy / 2
    L = power / (math.pi * math.pi * a * b)
    assert disk.emitter.radiance[0] == pytest.approx(L, rel=1e-6)
    # irradiance on the axis: quadrature over the ellipse in polar coordinates
    r, phi = np.meshgrid((np.arange(400) + 0.5) / 400, (np.arange(400) + 0.5) / 400 * 2 * math.pi)
    x, y = a * r * np.cos(phi), b * r * np.sin(phi)
    E = float(np.sum(L * h * h / (x * x + y * y + h * h) ** 2 * a * b * r) * (1 / 400) * (2 * math.pi / 400))
    if shape == "DISK":
        assert E == pytest.approx(L * math.pi * a * a / (a * a + h * h), rel=1e-4)
    rho = 0.5
    floor = G.quads([[(-5, -5, 0), (5, -5, 0), (5, 5, 0), (-5, 5, 0)]])
    probe = T.Scene(camera=T.OrthographicCamera(position=(0.3, -0.2, 1.0), look_at=(0.3, -0.2, 0.0), up=(0, 1, 0), size=1e-6),
                    objects=[T.Object(shape=T.Mesh(data=floor, smooth=False), material=T.DiffuseMaterial(reflectance=(rho,) * 3)),
                             disk],
                    render=T.RenderSettings(width=1, height=1, spp=20000, integrator="path", max_depth=2, seed=1))
    v = tracer.render(probe).image[0, 0, 0]
    assert v == pytest.approx(rho / math.pi * E, rel=0.02)                  # 20000 light samples


LIGHT_SETUPS = {
    "point": dict(type="POINT", location=(0.3, 0.2, 1.5), energy=60.0),
    "sphere": dict(type="POINT", location=(0.3, 0.2, 1.2), energy=60.0, radius=0.3, use_soft_falloff=False),
    "sphere-near": dict(type="POINT", location=(0.3, 0.2, 0.5), energy=20.0, radius=0.4, use_soft_falloff=False),
    "soft-falloff": dict(type="POINT", location=(0.3, 0.2, 0.5), energy=20.0, radius=0.4, use_soft_falloff=True),
    "soft-falloff-touching": dict(type="POINT", location=(0.3, 0.2, 0.25), energy=20.0, radius=0.5,
                                  use_soft_falloff=True),
    "sun": dict(type="SUN", rotation=(math.radians(30), 0, math.radians(20)), energy=2.0),
    "sun-angle": dict(type="SUN", rotation=(math.radians(30), 0, math.radians(20)), energy=2.0,
                      angle=math.radians(20)),
    "spot": dict(type="SPOT", location=(-0.2, 0.1, 2.0), energy=150.0, spot_size=math.radians(70), spot_blend=0.0),
    "spot-blend": dict(type="SPOT", location=(-0.2, 0.1, 2.0), energy=150.0, spot_size=math.radians(70),
                       spot_blend=0.6),
    "spot-radius": dict(type="SPOT", location=(-0.2, 0.1, 1.0), energy=60.0, spot_size=math.radians(80),
                        spot_blend=0.3, radius=0.4, use_soft_falloff=False),
    "spot-radius-soft": dict(type="SPOT", location=(-0.2, 0.1, 1.0), energy=60.0, spot_size=math.radians(80),
                             spot_blend=0.3, radius=0.4, use_soft_falloff=True),
    "square": dict(type="AREA", location=(2.6, 0.0, 1.2), rotation=(0, math.radians(-60), 0), energy=80.0,
                   shape="SQUARE", size=0.8),
    "disk": dict(type="AREA", location=(-2.6, 0.3, 1.2), rotation=(0, math.radians(60), 0), energy=80.0,
                 shape="DISK", size=0.8),
}


@pytest.mark.parametrize("kind", sorted(LIGHT_SETUPS))
def test_exported_lights_light_the_floor_as_cycles_does(kind):
    """Blender's own renderer is the judge of the exporter's unit conversions: a Diffuse BSDF floor
    (Lambert in both) seen from straight above, lit by one light of each kind (point and spot
    with radius 0, the spot with a hard edge and a soft one, the sun with angle 0; area lights off to the side, out of
    view; a point light with a radius, a sphere light, far and near the floor; with Soft Falloff, Cycles' disk
    turned to each shading point, near the floor (64 % dimmer under it than the sphere) and crossing it;
    a spot with a soft edge, Cycles' smoothstep), rendered by Cycles (CPU, direct light
    only, 512 samples) and by us from the exported scene (512 samples): the means agree to 2 %
    and every 6 x 6 block to 6 %."""
    from validation import cycles
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=8)
    floor = bpy.context.object
    mat = bpy.data.materials.new("floor")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.remove(nt.nodes["Principled BSDF"])
    d = nt.nodes.new("ShaderNodeBsdfDiffuse")
    d.inputs["Color"].default_value = (0.6, 0.6, 0.6, 1)
    nt.links.new(d.outputs["BSDF"], nt.nodes["Material Output"].inputs["Surface"])
    floor.data.materials.append(mat)
    cfg = dict(LIGHT_SETUPS[kind])
    bpy.ops.object.light_add(type=cfg.pop("type"), location=cfg.pop("location", (0, 0, 3)),
                             rotation=cfg.pop("rotation", (0, 0, 0)))
    light = bpy.context.object.data
    radius = cfg.pop("radius", 0.0)
    for k, v in cfg.items():
        setattr(light, k, v)
    if light.type in ("POINT", "SPOT"):
        light.shadow_soft_size = radius
    if light.type == "SUN" and "angle" not in LIGHT_SETUPS[kind]:
        light.angle = 0.0
    bpy.ops.object.camera_add(location=(0, 0, 8))
    cam = bpy.context.object
    cam.data.type, cam.data.ortho_scale = "ORTHO", 4.0
    sc.camera = cam
    world = bpy.data.worlds.new("black")
    world.color = (0, 0, 0)
    sc.world = world
    w, h = 24, 24
    cycles.configure(sc, w, h, max_depth=2)
    ref, _ = cycles.render(sc, 512)
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    s.render.integrator, s.render.max_depth = "path", 2
    ours = tracer.render(s, width=w, height=h, spp=512, sampler="independent").image.astype(float)
    ref = ref.astype(float)
    assert ref.mean() > 0.02 and not ctx.warnings
    blocks = lambda a: a.reshape(4, 6, 4, 6, 3).mean((1, 3))
    assert abs(ours.mean() / ref.mean() - 1) < 0.02, (ours.mean(), ref.mean())
    lit = blocks(ref) > 0.1 * blocks(ref).max()
    assert np.abs(blocks(ours)[lit] / blocks(ref)[lit] - 1).max() < 0.06


def test_instances_share_one_mesh_and_modifiers_apply(scene):
    sphere = bpy.data.objects["Sphere"]
    for i in range(3):
        dup = sphere.copy()          # linked duplicate: same mesh data
        dup.location = (3 * (i + 1), 0, 1)
        bpy.context.collection.objects.link(dup)
    plane = bpy.data.objects["Plane"]
    mod = plane.modifiers.new("sub", "SUBSURF")
    mod.levels = 2
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    spheres = [o for o in s.objects if o.name.startswith("Sphere")]
    assert len(spheres) == 4 and len({id(o.shape.data) for o in spheres}) == 1
    planes = [o for o in s.objects if o.name == "Plane"]
    assert len(planes[0].shape.data.faces) == 2 * 16    # 1 quad -> 16 quads -> 32 triangles


def test_depth_and_normal_passes(scene, tmp_path):
    layer = scene.view_layers[0]
    layer.use_pass_z = True
    layer.use_pass_normal = True
    bpy.ops.render.render()
    res = bpy.data.images["Render Result"]
    assert res is not None
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    r = tracer.render(s, aovs=["depth", "normal"])
    assert np.isfinite(r.aovs["depth"]).any()


def test_animation_renders_every_frame(scene, tmp_path):
    scene.frame_start, scene.frame_end = 1, 3
    sphere = bpy.data.objects["Sphere"]
    sphere.location = (0, 0, 1)
    sphere.keyframe_insert("location", frame=1)
    sphere.location = (2, 0, 1)
    sphere.keyframe_insert("location", frame=3)
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(tmp_path / "frame_")
    bpy.ops.render.render(animation=True)
    files = sorted(os.listdir(tmp_path))
    assert files == ["frame_0001.png", "frame_0002.png", "frame_0003.png"]


def test_export_operator_writes_a_loadable_scene_and_leaves_the_blend_alone(scene, tmp_path):
    out = tmp_path / "exported.json"
    assert bpy.ops.export_scene.tracer(filepath=str(out)) == {"FINISHED"}
    s = tracer.load_scene(str(out))
    assert len(s.objects) == 2 and len(s.lights) == 1
    doc = json.load(open(out))
    assert doc["format"] == "tracer-scene"
    assert not bpy.data.filepath          # nothing was saved as a .blend
    r = tracer.render(s, width=20, height=15, spp=1)
    assert np.isfinite(r.image).all()
    with pytest.raises(RuntimeError, match="file not found"):
        bpy.ops.import_image.tracer_render(filepath=str(tmp_path / "missing.exr"))
    tracer.write_exr(str(tmp_path / "r.exr"), r.image)
    ra = tracer.render(s, width=20, height=15, spp=1, aovs=["depth", "albedo"])
    tracer.write_exr(str(tmp_path / "r.depth.exr"), ra.aovs["depth"])
    tracer.write_exr(str(tmp_path / "r.albedo.exr"), ra.aovs["albedo"])
    assert bpy.ops.import_image.tracer_render(filepath=str(tmp_path / "r.exr")) == {"FINISHED"}
    byfile = {os.path.basename(img.filepath): img for img in bpy.data.images}
    assert byfile["r.exr"].colorspace_settings.name == "Linear Rec.709"
    assert byfile["r.depth.exr"].colorspace_settings.name == "Non-Color"      # data, not a colour
    assert byfile["r.albedo.exr"].colorspace_settings.name == "Linear Rec.709"
    assert byfile["r.depth.exr"].size[:] == (20, 15)


def test_extension_zip_installs_and_registers_the_engine(tmp_path):
    """make addon's zip installs as a Blender extension (in a throw-away user directory)."""
    import subprocess
    subprocess.run([sys.executable, os.path.join(ROOT, "tools", "build_addon.py")], check=True, capture_output=True)
    zips = [f for f in os.listdir(os.path.join(ROOT, "dist")) if f.startswith("tracer_render-") and f.endswith(".zip")]
    assert zips
    import zipfile
    with zipfile.ZipFile(os.path.join(ROOT, "dist", zips[0])) as z:  # the tracer's own dependency Blender lacks
        assert any(n.startswith("wheels/tqdm-") for n in z.namelist()), "tqdm's wheel is not bundled"
    code = ("import bpy\n"
            "bpy.ops.wm.read_factory_settings(use_empty=True)\n"
            f"r = bpy.ops.extensions.package_install_files(filepath={os.path.join(ROOT, 'dist', zips[0])!r}, "
            "repo='user_default', enable_on_install=True)\n"
            "import addon_utils\n"
            "assert r == {'FINISHED'}, r\n"
            "assert addon_utils.check('bl_ext.user_default.tracer_render')[1], 'not enabled'\n"
            "sc = bpy.context.scene\n"
            "sc.render.engine = 'TRACER'\n"   # raises TypeError unless the extension registered it
            "bpy.ops.mesh.primitive_cube_add()\n"
            "bpy.ops.object.camera_add(location=(0, -6, 0), rotation=(1.5708, 0, 0))\n"
            "sc.camera = bpy.context.object\n"
            "sc.render.resolution_x = sc.render.resolution_y = 8\n"
            "bpy.ops.render.render()\n"
            "print('ok')\n")
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0 and "ok" in p.stdout, p.stdout + p.stderr
    wheels = [f for _, _, fs in os.walk(tmp_path) for f in fs if f.startswith("_core")]
    assert wheels, "the bundled tracer wheel was not installed"
    # and Blender's own extension validator accepts the zip (its manifest: lengths, permissions,
    # the platforms a compiled wheel needs)
    v = subprocess.run([sys.executable, BLENDER_EXT, "validate", os.path.join(ROOT, "dist", zips[0])],
                       capture_output=True, text=True, timeout=120)
    assert v.returncode == 0 and "Success" in v.stdout, v.stdout + v.stderr


# Blender's extension tool, beside its bpy module: scripts/modules/bpy -> scripts/addons_core/...
BLENDER_EXT = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(bpy.__file__))),
                           "addons_core", "bl_pkg", "cli", "blender_ext.py")


def test_the_manifest_passes_blenders_extension_validator(tmp_path):
    """The add-on folder's manifest as Blender's `blender_ext validate` reads it: it refused the
    80-character tagline and the 65-character permission."""
    import shutil
    import subprocess
    for f in os.listdir(os.path.join(ROOT, "addon")):
        if f.endswith((".py", ".toml")):
            shutil.copy(os.path.join(ROOT, "addon", f), tmp_path)
    v = subprocess.run([sys.executable, BLENDER_EXT, "validate", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert v.returncode == 0 and "Success" in v.stdout, v.stdout + v.stderr


def _kinds(s):
    k = {}
    for o in s.objects:
        k[o.shape.type] = k.get(o.shape.type, 0) + 1
    return k


def _check_spheres(s):
    assert len(s.objects) == 3 and {l.type for l in s.lights} == {"point", "directional"}
    assert isinstance(s.background, T.ConstantBackground) and s.background.color[2] > 0.5
    metal = [o for o in s.objects if o.name == "Sphere.001"][0]
    assert isinstance(metal.material, T.BlenderPrincipledMaterial) and metal.material.metallic > 0.5


def _check_cornell(s):
    assert _kinds(s) == {"mesh": 8} and sum(o.emitter is not None for o in s.objects) == 1
    assert all(isinstance(o.material, T.DiffuseMaterial) for o in s.objects)
    # the area light is hidden from the camera, as Blender's lights are; the walls are not
    assert [(o.camera_visible, o.emitter.transparent) for o in s.objects if o.emitter is not None] == [(False, True)]
    assert all(o.camera_visible for o in s.objects if o.emitter is None)


def _check_card(s):
    assert _kinds(s) == {"plane": 1, "sphere": 50, "mesh": 1}         # the mesh: the area light
    assert s.camera.aperture_radius == pytest.approx(tracer.builtin("card").camera.aperture_radius, rel=1e-3)
    assert s.camera.focus_distance == pytest.approx(16.0, rel=1e-4)


def _check_materials(s):
    by = {o.name: o.material for o in s.objects}
    assert by["gold"].metallic == 1.0 and by["glass"].transmission == pytest.approx(1.0)
    assert by["coated"].coat == pytest.approx(1.0) and by["brushed"].anisotropic == pytest.approx(0.8)


def _check_lights(s):
    assert sorted(l.type for l in s.lights) == ["directional", "point", "spot"]
    assert _kinds(s)["disk"] == 2 and sum(o.emitter is not None for o in s.objects) == 4


def _check_dof(s):
    assert s.camera.aperture_radius > 0 and s.camera.focus_distance == pytest.approx(
        float(np.linalg.norm(np.array([-0.5, 2.4, 0.4]) - np.array([-2.5, -6, 1.2]))), rel=1e-3)


def _check_metaballs(s):
    assert _kinds(s) == {"mesh": 1, "sdf": 1}


def _check_implicit(s):
    assert _kinds(s) == {"mesh": 1, "sdf": 3, "heightfield": 1}
    assert all(isinstance(o.material, T.BlenderPrincipledMaterial) for o in s.objects if o.shape.type == "sdf")


def _check_mesh_heavy(s):
    assert sum(len(o.shape.data.faces) for o in s.objects if o.shape.type == "mesh") > 100_000


def _check_many_lights(s):
    assert len(s.lights) == 24 and _kinds(s)["facing_disk"] == 160
    assert tracer.compile_scene(s).stats()["light_choice"] == 2         # more lights than weighed one by one: the tree


def _check_instances(s):
    mine = [o for o in s.objects if o.shape.type == "mesh"]
    placed = sum(1 if o.instances is None else len(o.instances) for o in mine)
    assert placed == 51 and len({id(o.shape.data) for o in mine}) == 3     # floor, icosphere, cone
    assert len(mine) == 3                                                  # the instances: arrays of matrices


BLEND_SCENES = {name[len("_check_"):]: fn for name, fn in list(globals().items()) if name.startswith("_check_")}


def test_every_scene_script_scene_is_committed():
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    import make_blend_scenes
    assert set(make_blend_scenes.SCENES) == set(BLEND_SCENES)
    have = {f[:-len(".blend")] for f in os.listdir(os.path.join(ROOT, "blender_scenes")) if f.endswith(".blend")}
    assert have == set(BLEND_SCENES)
    readme = open(os.path.join(ROOT, "blender_scenes", "README.md")).read()
    assert all(f"`{n}.blend`" in readme for n in BLEND_SCENES)


@pytest.mark.parametrize("name", sorted(BLEND_SCENES))
def test_the_committed_blend_scenes_export_render_and_are_not_modified(name, tmp_path):
    """Open each committed scene, check what the exporter makes of it, press F12 (the engine,
    at a quarter of the resolution, 2 spp) and confirm the file on disk is untouched."""
    path = os.path.join(ROOT, "blender_scenes", f"{name}.blend")
    before = open(path, "rb").read()
    bpy.ops.wm.open_mainfile(filepath=path)
    addon.register()
    try:
        sc = bpy.context.scene
        assert sc.render.engine == "TRACER"
        sc.tracer.spp = 2
        sc.render.resolution_percentage = 25
        s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
        BLEND_SCENES[name](s)
        # the sheen sphere's microfiber sheen is the one thing these scenes hold that is not modelled
        expected = ["material 'sheen': Principled sheen not converted"] if name == "materials" else []
        assert [w for w in ctx.warnings if "not converted" in w or "skipped" in w] == expected, ctx.warnings
        img = render_to_exr(sc, tmp_path / f"{name}.exr")
        w, h = sc.render.resolution_x // 4, sc.render.resolution_y // 4
        assert img.shape == (h, w, 3) and np.isfinite(img).all() and img.mean() > 0.01
    finally:
        addon.unregister()
    assert open(path, "rb").read() == before


@pytest.fixture
def prefs():
    """The add-on enabled as Blender enables it, so its preferences exist."""
    entry = bpy.context.preferences.addons.new()
    entry.module = "addon"
    yield entry.preferences
    bpy.context.preferences.addons.remove(entry)


def test_f12_through_the_cli_equals_the_in_process_render(scene, prefs, tmp_path):
    """The fallback where the C core does not load in Blender's Python: the engine saves the
    scene, runs `tracer render` and reads the EXR back; same samples, same pixels."""
    scene.view_layers[0].use_pass_z = True
    scene.tracer.passes = 1            # one pass: no merging, so the pixels are the same bits
    inproc = render_to_exr(scene, tmp_path / "inproc.exr")
    prefs.backend = "CLI"
    prefs.cli_command = f"{sys.executable} -m tracer"
    from addon.preferences import choose
    assert choose(prefs).kind == "cli"
    cli = render_to_exr(scene, tmp_path / "cli.exr")
    assert cli.max() > 0.05 and np.array_equal(cli, inproc)
    prefs.cli_command = str(tmp_path / "no-such-tracer")
    with pytest.raises(Exception, match="was not found"):
        choose(prefs)


def test_auto_falls_back_to_the_cli_where_the_core_does_not_load(scene, prefs, monkeypatch):
    import addon.preferences as P
    monkeypatch.setattr(tracer, "CORE_ERROR", ImportError("undefined symbol: for the test"))
    prefs.backend = "AUTO"
    prefs.cli_command = f"{sys.executable} -m tracer"
    b = P.choose(prefs)
    assert b.kind == "cli" and "undefined symbol: for the test" in b.describe()
    prefs.backend = "INPROCESS"
    with pytest.raises(P.BackendError, match="does not load"):
        P.choose(prefs)


def test_f12_on_a_local_cluster(scene, prefs, tmp_path):
    pytest.importorskip("distributed")
    inproc = render_to_exr(scene, tmp_path / "inproc.exr")
    prefs.cluster_address = "local:1"
    prefs.cluster_passes, prefs.cluster_tiles = 2, 2
    from addon import engine
    try:
        img = render_to_exr(scene, tmp_path / "cluster.exr")
    finally:
        engine.close_clients()
    assert np.allclose(img, inproc, rtol=1e-5, atol=1e-6)    # passes merge up to float summation order


def test_export_animation_writes_a_scene_per_frame_and_keeps_the_current_frame(scene, tmp_path):
    scene.frame_start, scene.frame_end = 1, 3
    scene.frame_set(2)
    sphere = bpy.data.objects["Sphere"]
    sphere.location = (0, 0, 1)
    sphere.keyframe_insert("location", frame=1)
    sphere.location = (2, 0, 1)
    sphere.keyframe_insert("location", frame=3)
    scene.frame_set(2)
    assert bpy.ops.export_scene.tracer(filepath=str(tmp_path / "shot.json"), animation=True) == {"FINISHED"}
    assert scene.frame_current == 2
    xs = []
    for f in (1, 2, 3):
        s = tracer.load_scene(str(tmp_path / f"shot_{f:04d}.json"))
        xs.append(np.asarray([o for o in s.objects if o.name == "Sphere"][0].transform, float).reshape(4, 4)[0, 3])
    assert xs[0] == pytest.approx(0) and xs[2] == pytest.approx(2) and 0 < xs[1] < 2
    import subprocess
    p = subprocess.run([sys.executable, "-m", "tracer", "render", str(tmp_path / "shot_####.json"), "--frames", "1..3",
                        "--spp", "1", "-o", str(tmp_path / "out.png"), "-q"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert sorted(f for f in os.listdir(tmp_path) if f.startswith("out_")) == ["out_0001.png", "out_0002.png", "out_0003.png"]


def _image(name, w, h, rgba, tmp_path, ext="exr", data=False):
    img = bpy.data.images.new(name, w, h, float_buffer=(ext == "exr"), is_data=data)
    img.pixels.foreach_set(np.asarray(rgba, np.float32).ravel())
    img.filepath_raw = str(tmp_path / f"{name}.{ext}")
    img.file_format = "OPEN_EXR" if ext == "exr" else "PNG"
    img.save()
    return img


def _ortho_beside_cycles(scene, location, rotation, ortho_scale, size, max_depth, spp):
    """The fixture's camera made orthographic at `location`, `rotation`: Cycles' size x size render
    at spp, and the scene exported for the tracer (ref, scene, export context)."""
    from validation import cycles
    cam = bpy.data.objects["Camera"]
    cam.location, cam.rotation_euler = location, rotation
    cam.data.type, cam.data.ortho_scale = "ORTHO", ortho_scale
    cycles.configure(scene, size, size, max_depth=max_depth)
    ref = cycles.render(scene, spp, seed=1)[0][..., :3]
    scene.render.engine = "TRACER"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    return ref, s, ctx


def test_a_udim_image_renders_each_tile_where_cycles_does(scene, tmp_path):
    """An Image Texture of a UDIM image (tiles 1001 red, 1002 blue and 1011 green from their files,
    1012 missing, sRGB PNGs) on a plane whose UVs span [0, 2]^2, lighting it as an emission, seen from
    above: each quarter of the plane shows its tile as Cycles shows it (its mean within 0.02; the
    missing tile Cycles' missing-texture magenta).  Before, only tile 1001 was read and repeated over the four quarters."""
    import OpenImageIO as oiio
    colours = {1001: (1.0, 0.0, 0.0), 1002: (0.0, 0.0, 1.0), 1011: (0.0, 1.0, 0.0)}
    for n, c in colours.items():
        f = str(tmp_path / f"tiles.{n}.png")
        out = oiio.ImageOutput.create(f)
        out.open(f, oiio.ImageSpec(8, 8, 3, oiio.UINT8))
        out.write_image(np.full((8, 8, 3), np.array(c) * 204, np.uint8))    # 0.8 in sRGB bytes
        out.close()
    img = bpy.data.images.load(str(tmp_path / "tiles.1001.png"))
    img.source = "TILED"
    assert sorted(t.number for t in img.tiles) == [1001, 1002, 1011]
    for name in ("Sphere", "Point"):
        bpy.data.objects.remove(bpy.data.objects[name])
    plane = bpy.data.objects["Plane"]
    uv = np.empty(2 * len(plane.data.loops), np.float32)
    plane.data.uv_layers.active.data.foreach_get("uv", uv)
    plane.data.uv_layers.active.data.foreach_set("uv", uv * 2)
    mat = bpy.data.materials.new("udim")
    mat.use_nodes = True
    nt = mat.node_tree
    tex, em = nt.nodes.new("ShaderNodeTexImage"), nt.nodes.new("ShaderNodeEmission")
    tex.image, tex.interpolation = img, "Closest"
    nt.links.new(tex.outputs["Color"], em.inputs["Color"])
    nt.links.new(em.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
    plane.data.materials.append(mat)
    w = h = 32
    ref, s, ctx = _ortho_beside_cycles(scene, (0, 0, 10), (0, 0, 0), 10, w, max_depth=2, spp=16)
    assert not [x for x in ctx.warnings if "tile" in x], ctx.warnings
    ours = tracer.render(s, width=w, height=h, spp=16).image[..., :3]
    srgb08 = tracer.imageio.srgb_decode(np.full(3, 0.8, np.float32))[0]
    quarters = {1011: (slice(2, 14), slice(2, 14)), 1012: (slice(2, 14), slice(18, 30)),
                1001: (slice(18, 30), slice(2, 14)), 1002: (slice(18, 30), slice(18, 30))}   # top rows: v >= 1
    for n, q in quarters.items():
        want = np.array(colours[n]) * srgb08 if n in colours else np.array((1.0, 0.0, 1.0))
        assert np.allclose(ref[q].mean(axis=(0, 1)), want, atol=0.02), (n, ref[q].mean(axis=(0, 1)))
        assert np.allclose(ours[q].mean(axis=(0, 1)), ref[q].mean(axis=(0, 1)), atol=0.02), (n, ours[q].mean(axis=(0, 1)))


@pytest.mark.parametrize("surface", ["none", "glass"])
def test_volume_absorption_fills_its_object_as_in_cycles(scene, surface):
    """A 2 m cube whose material's Volume output is a Volume Absorption (Color (0.2, 0.5, 0.9),
    Density 0.6), with no surface shader or a Glass BSDF of IOR 1.45, before a white emitting wall,
    seen straight through: Cycles and the tracer (the cube's interior, sigma_a = density (1 -
    colour)) render it alike (the cube's inner pixels' mean within 2 % + 0.005 per channel); with no
    surface, each channel is the wall's light times exp(-2 sigma_a).  Before, the volume was dropped
    with a warning and the cube was clear."""
    for name in ("Sphere", "Point", "Plane"):
        bpy.data.objects.remove(bpy.data.objects[name])
    bpy.ops.mesh.primitive_cube_add(size=2, location=(0, 0, 0))
    cube = bpy.context.object
    mat = bpy.data.materials.new("tinted")
    mat.use_nodes = True
    nt = mat.node_tree
    out = nt.nodes["Material Output"]
    nt.nodes.remove(nt.nodes["Principled BSDF"])
    vol = nt.nodes.new("ShaderNodeVolumeAbsorption")
    vol.inputs["Color"].default_value = (0.2, 0.5, 0.9, 1)
    vol.inputs["Density"].default_value = 0.6
    nt.links.new(vol.outputs[0], out.inputs["Volume"])
    if surface == "glass":
        glass = nt.nodes.new("ShaderNodeBsdfGlass")
        glass.inputs["IOR"].default_value, glass.inputs["Roughness"].default_value = 1.45, 0.0
        nt.links.new(glass.outputs[0], out.inputs["Surface"])
    cube.data.materials.append(mat)
    bpy.ops.mesh.primitive_plane_add(size=20, location=(0, 4, 0), rotation=(math.radians(90), 0, 0))
    wall = bpy.data.materials.new("wall")
    wall.use_nodes = True
    wt = wall.node_tree
    em = wt.nodes.new("ShaderNodeEmission")
    wt.links.new(em.outputs[0], wt.nodes["Material Output"].inputs["Surface"])
    bpy.context.object.data.materials.append(wall)
    w = h = 24
    ref, s, ctx = _ortho_beside_cycles(scene, (0, -8, 0), (math.radians(90), 0, 0), 4, w, max_depth=16, spp=64)
    assert not [x for x in ctx.warnings if "Volume" in x], ctx.warnings
    (box,) = [o for o in s.objects if o.name == "Cube"]
    np.testing.assert_allclose(box.interior.sigma_a, (0.48, 0.3, 0.06), rtol=1e-6)
    ours = tracer.render(s, width=w, height=h, spp=64, max_depth=16).image[..., :3]
    inner = (slice(8, 16), slice(8, 16))               # the cube spans the middle half of the frame
    got, want = ours[inner].mean(axis=(0, 1)), ref[inner].mean(axis=(0, 1))
    assert np.all(np.abs(got - want) <= 0.02 * want + 0.005), (got, want)
    if surface == "none":
        np.testing.assert_allclose(want, np.exp(-2 * np.array((0.48, 0.3, 0.06))), rtol=0.01)


def test_hdri_world_exports_as_an_importance_sampled_envmap(scene, tmp_path):
    w, h = 16, 8
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., :3] = 0.2
    rgba[6, 3, :3] = (40.0, 30.0, 20.0)          # a sun, in Blender's bottom-up row order
    img = _image("sky", w, h, rgba, tmp_path)
    world = bpy.data.worlds.new("w")
    scene.world = world
    world.use_nodes = True
    nt = world.node_tree
    bg = nt.nodes["Background"]
    env = nt.nodes.new("ShaderNodeTexEnvironment")
    env.image = img
    mapping = nt.nodes.new("ShaderNodeMapping")
    coord = nt.nodes.new("ShaderNodeTexCoord")
    mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(40.0))
    nt.links.new(coord.outputs["Generated"], mapping.inputs["Vector"])
    nt.links.new(mapping.outputs["Vector"], env.inputs["Vector"])
    nt.links.new(env.outputs["Color"], bg.inputs["Color"])
    bg.inputs["Strength"].default_value = 1.5
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    b = s.background
    assert isinstance(b, T.EnvmapBackground) and b.layout == "blender" and b.strength == 1.5
    assert b.rotation == pytest.approx(-40.0)
    assert b.pixels.shape == (h, w, 3) and np.allclose(b.pixels[h - 1 - 6, 3], (40, 30, 20), rtol=1e-3)   # top row first
    s.render.integrator = "path"
    r = tracer.render(s, width=20, height=15, spp=8)
    assert np.isfinite(r.image).all() and r.image.mean() > 0.05


def test_image_texture_on_base_color_exports_with_uvs(scene, tmp_path):
    w, h = 4, 2
    rgba = np.ones((h, w, 4), np.float32)
    rgba[0, :, :3] = (1.0, 0.0, 0.0)     # bottom row red
    rgba[1, :, :3] = (0.0, 0.0, 1.0)     # top row blue
    img = _image("checker", w, h, rgba, tmp_path, ext="png")
    mat = bpy.data.materials["red"]
    tree = mat.node_tree
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = img
    tex.interpolation = "Closest"
    tree.links.new(tex.outputs["Color"], tree.nodes["Principled BSDF"].inputs["Base Color"])
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    sphere = [o for o in s.objects if o.name == "Sphere"][0]
    t = sphere.material.base_color
    assert isinstance(t, T.ImageTexture) and t.filter == "nearest" and t.wrap == "repeat"
    assert np.allclose(t.pixels[0, 0], (0, 0, 1), atol=1e-3) and np.allclose(t.pixels[-1, 0], (1, 0, 0), atol=1e-3)
    data = sphere.shape.data
    assert data.uvs is not None and len(data.uvs) == len(data.positions) == 3 * len(data.faces)
    # the top of the sphere (v near 1) samples the top row: blue dominates there
    r = tracer.render(s, width=40, height=30, spp=4, aovs=["albedo"])
    alb = r.aovs["albedo"]
    top = alb[8:11, 18:22].reshape(-1, 3).mean(0)
    assert top[2] > top[0], top


def test_mix_shader_exports_as_a_blend(scene):
    mat = bpy.data.materials["red"]
    tree = mat.node_tree
    out = next(n for n in tree.nodes if n.type == "OUTPUT_MATERIAL")
    mix = tree.nodes.new("ShaderNodeMixShader")
    glossy = tree.nodes.new("ShaderNodeBsdfPrincipled")
    glossy.inputs["Metallic"].default_value = 1.0
    glossy.inputs["Roughness"].default_value = 0.4
    mix.inputs["Fac"].default_value = 0.3
    tree.links.new(tree.nodes["Principled BSDF"].outputs["BSDF"], mix.inputs[1])
    tree.links.new(glossy.outputs["BSDF"], mix.inputs[2])
    tree.links.new(mix.outputs["Shader"], out.inputs["Surface"])
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    m = [o for o in s.objects if o.name == "Sphere"][0].material
    assert isinstance(m, T.BlendMaterial) and m.weight == pytest.approx(0.3)
    assert isinstance(m.a, T.BlenderPrincipledMaterial) and isinstance(m.b, T.BlenderPrincipledMaterial)
    assert m.a.metallic == 0.0 and m.b.metallic == 1.0 and m.b.roughness == pytest.approx(0.4)
    s.render.integrator = "path"
    assert np.isfinite(tracer.render(s, width=20, height=15, spp=4).image).all()


def test_normal_map_node_exports_as_a_normal_map_material(scene, tmp_path):
    w, h = 4, 4
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., :3] = (0.5, 0.5, 1.0)           # the identity map
    img = _image("flat_normals", w, h, rgba, tmp_path, ext="exr", data=True)
    assert img.colorspace_settings.name == "Non-Color"
    mat = bpy.data.materials["red"]
    tree = mat.node_tree
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = img
    nmap = tree.nodes.new("ShaderNodeNormalMap")
    tree.links.new(tex.outputs["Color"], nmap.inputs["Color"])
    tree.links.new(nmap.outputs["Normal"], tree.nodes["Principled BSDF"].inputs["Normal"])
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    m = [o for o in s.objects if o.name == "Sphere"][0].material
    assert isinstance(m, T.NormalMapMaterial) and isinstance(m.material, T.BlenderPrincipledMaterial)
    assert np.allclose(m.normal_map.pixels, (0.5, 0.5, 1.0), atol=1e-3)
    tm = [o for o in s.objects if o.name == "Sphere"][0].shape.data
    assert tm.uvs is not None
    # Blender's MikkTSpace frame rides along: per face corner, tangent and bitangent sign
    tan = tm.attributes["vertex_tangent"]
    assert tan.shape == (len(tm.positions), 4)
    obj = bpy.data.objects["Sphere"].evaluated_get(bpy.context.evaluated_depsgraph_get())
    me = obj.to_mesh()
    try:
        me.calc_loop_triangles()
        me.calc_tangents(uvmap=me.uv_layers.active.name)
        loops = np.empty(len(me.loop_triangles) * 3, np.int32)
        me.loop_triangles.foreach_get("loops", loops)
        want = np.array([(*me.loops[i].tangent, me.loops[i].bitangent_sign) for i in loops], np.float32)
    finally:
        obj.to_mesh_clear()
    np.testing.assert_allclose(tan, want, atol=1e-6)
    assert set(np.unique(tan[:, 3])) <= {-1.0, 1.0}
    # ... and it is not the per-triangle dp/du the tracer would use without it
    P, UV = tm.positions.reshape(-1, 3, 3).astype(float), tm.uvs.reshape(-1, 3, 2).astype(float)
    e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
    d1, d2 = UV[:, 1] - UV[:, 0], UV[:, 2] - UV[:, 0]
    det = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    ok = np.abs(det) > 1e-12
    dpdu = (e1[ok] * d2[ok, 1:2] - e2[ok] * d1[ok, 1:2]) / det[ok, None]
    dpdu /= np.linalg.norm(dpdu, axis=1, keepdims=True)
    cosang = np.einsum("ij,ij->i", dpdu, tan[:, :3].reshape(-1, 3, 3)[ok, 0])
    assert np.quantile(np.abs(cosang), 0.1) < 0.9999
    # the identity map shades as the plain material does
    s.render.integrator = "path"
    a = tracer.render(s, width=24, height=18, spp=64, seed=3)
    plain = [o for o in s.objects if o.name == "Sphere"][0]
    plain.material = m.material
    b = tracer.render(s, width=24, height=18, spp=64, seed=3)
    assert abs(a.image.mean() / b.image.mean() - 1) < 0.01


def test_metaballs_export_as_sphere_traced_implicit_surfaces(scene):
    """A lone ball's implicit sphere has exactly the radius of the surface Blender tessellates;
    a family of two becomes one smooth union on the mother object."""
    bpy.ops.object.metaball_add(type="BALL", radius=1.5, location=(0, 0, 1))
    ball = bpy.context.object
    ball.data.elements[0].stiffness = 3.0
    ball.data.threshold = 0.3
    ball.data.resolution = 0.02
    dg = bpy.context.evaluated_depsgraph_get()
    me = ball.evaluated_get(dg).to_mesh()
    blender_r = float(np.mean([np.linalg.norm(v.co[:]) for v in me.vertices]))
    ball.evaluated_get(dg).to_mesh_clear()
    s, ctx = export_scene(dg)
    o = [o for o in s.objects if o.name == ball.name][0]
    assert isinstance(o.shape, T.Sdf)
    sphere = o.shape.root.child
    assert isinstance(sphere, T.SdSphere) and sphere.radius == pytest.approx(blender_r, rel=2e-3)
    el = ball.data.elements.new()
    el.co = (1.2, 0, 0)
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    o = [o for o in s.objects if o.name == ball.name][0]
    assert isinstance(o.shape.root, T.SdSmoothUnion) and len(o.shape.root.children) == 2
    # once: not also as the tessellated mesh the depsgraph lists beside the metaball
    assert [x.name for x in s.objects].count(ball.name) == 1
    assert any("smooth union" in w for w in ctx.warnings)
    r = tracer.render(s, width=30, height=22, spp=2)
    assert np.isfinite(r.image).all()


def test_tagged_empties_export_as_exact_sdf_primitives(scene):
    bpy.ops.object.empty_add(type="PLAIN_AXES", location=(1, 0, 1))
    e = bpy.context.object
    e.empty_display_size = 0.7
    e["tracer_sdf"] = "torus"
    e["tracer_material"] = "red"
    e.rotation_euler = (math.radians(90), 0, 0)
    bpy.ops.object.empty_add(type="PLAIN_AXES")
    bad = bpy.context.object
    bad["tracer_sdf"] = "teapot"
    bad.update_tag()                 # custom properties set from Python do not tag the depsgraph
    bpy.context.view_layer.update()
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    o = [o for o in s.objects if o.name == e.name][0]
    assert isinstance(o.shape, T.Sdf) and isinstance(o.shape.root, T.SdTorus)
    assert o.shape.root.major_radius == pytest.approx(0.7) and o.shape.root.minor_radius == pytest.approx(0.175)
    assert np.allclose(np.array(o.transform).reshape(4, 4)[:3, 3], (1, 0, 1))
    assert isinstance(o.material, T.BlenderPrincipledMaterial) and o.material.base_color[0] == pytest.approx(0.8, rel=1e-3)
    assert not any(x.name == bad.name for x in s.objects) and any("teapot" in w for w in ctx.warnings)
    assert np.isfinite(tracer.render(s, width=24, height=18, spp=2).image).all()


def test_tagged_meshes_export_as_analytic_spheres_and_planes(scene):
    sphere = bpy.data.objects["Sphere"]
    sphere["tracer_shape"] = "sphere"
    sphere.scale = (0.5, 0.5, 0.5)
    sphere.location = (0.3, 0.2, 1.0)
    plane = bpy.data.objects["Plane"]
    plane["tracer_shape"] = "plane"
    plane.rotation_euler = (math.radians(10), 0, 0)
    plane.location = (0, 0, -0.2)
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1, location=(3, 0, 1))
    egg = bpy.context.object
    egg.scale = (1, 1, 1.5)
    egg["tracer_shape"] = "sphere"
    bpy.context.view_layer.update()
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    by = {o.name: o for o in s.objects}
    assert isinstance(by["Sphere"].shape, T.Sphere) and by["Sphere"].shape.radius == pytest.approx(0.5, rel=1e-6)
    assert by["Sphere"].shape.center == pytest.approx((0.3, 0.2, 1.0), abs=1e-6)
    p = by["Plane"].shape
    assert isinstance(p, T.Plane) and p.point == pytest.approx((0, 0, -0.2), abs=1e-7)
    assert p.normal == pytest.approx((0, -math.sin(math.radians(10)), math.cos(math.radians(10))), abs=1e-6)
    assert isinstance(by[egg.name].shape, T.Mesh) and any("uniform scale" in w for w in ctx.warnings)
    assert isinstance(by["Sphere"].material, T.BlenderPrincipledMaterial)
    h = tracer.intersect(tracer.compile_scene(s), np.array([[0.3, 0.2, 5.0]]), np.array([[0.0, 0, -1]]))
    assert h["t"][0] == pytest.approx(5.0 - 1.5, abs=1e-9)            # the exact sphere's top


def test_tagged_grid_exports_as_a_ray_marched_height_field(scene):
    """A Grid whose vertices were moved in z, plus a Displace modifier (evaluated: all of z
    shifted by strength x (1 - midlevel)), tagged tracer_heightfield: a height field whose
    surface passes through every evaluated vertex, bilinear between them; a tagged mesh that is
    not a grid is exported as a mesh, with a warning."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=9, y_subdivisions=7, size=2, location=(0.5, -0.3, 0.2))
    g = bpy.context.object
    g.rotation_euler = (0, 0, math.radians(20))
    for v in g.data.vertices:
        v.co.z = 0.15 * math.sin(3 * v.co.x) * math.cos(2 * v.co.y)
    mod = g.modifiers.new("lift", "DISPLACE")
    mod.direction = "Z"
    mod.strength = 0.2                                  # no texture: z + 0.2 x 0.5
    g["tracer_heightfield"] = True
    g.data.materials.append(bpy.data.materials["red"])
    bpy.ops.mesh.primitive_monkey_add(location=(3, 0, 1))
    bpy.context.object["tracer_heightfield"] = True
    bpy.context.view_layer.update()
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    o = [o for o in s.objects if o.name == g.name][0]
    assert isinstance(o.shape, T.Heightfield) and o.shape.data.shape == (8, 10)     # subdivisions + 1
    assert o.shape.size == pytest.approx((2.0, 2.0))
    assert isinstance([x for x in s.objects if x.name == "Suzanne"][0].shape, T.Mesh)
    assert any("Suzanne" in w and "not a regular" in w for w in ctx.warnings)
    # vertical rays through the evaluated vertices (world space) and through cell centres
    ev = g.evaluated_get(bpy.context.evaluated_depsgraph_get())
    me = ev.to_mesh()
    co = np.array([ev.matrix_world @ v.co for v in me.vertices])
    local = np.array([tuple(v.co) for v in me.vertices])
    ev.to_mesh_clear()
    assert np.allclose(local[:, 2] - 0.1, [0.15 * math.sin(3 * x) * math.cos(2 * y) for x, y in local[:, :2]], atol=1e-6)
    c = tracer.compile_scene(T.Scene(objects=[o]))
    top = 5.0
    h = tracer.intersect(c, co * (1, 1, 0) + (0, 0, top), np.tile([0.0, 0, -1], (len(co), 1)))
    np.testing.assert_allclose(top - h["t"], co[:, 2], atol=2e-4)
    # the centre of a cell: the mean of its four corners (bilinear)
    M = np.array(g.matrix_world)
    xs, ys = np.unique(np.round(local[:, 0], 6)), np.unique(np.round(local[:, 1], 6))
    k = lambda x, y: local[np.argmin(np.abs(local[:, 0] - x) + np.abs(local[:, 1] - y)), 2]
    cx, cy = (xs[3] + xs[4]) / 2, (ys[2] + ys[3]) / 2
    want = np.mean([k(xs[3], ys[2]), k(xs[4], ys[2]), k(xs[3], ys[3]), k(xs[4], ys[3])])
    w = M @ np.array([cx, cy, want, 1.0])
    h = tracer.intersect(c, np.array([[w[0], w[1], top]]), np.array([[0.0, 0, -1]]))
    assert top - h["t"][0] == pytest.approx(w[2], abs=2e-4)
    assert np.isfinite(tracer.render(s, width=24, height=18, spp=2).image).all()


def test_empty_naming_an_image_exports_as_an_image_height_field(scene, tmp_path):
    w, h = 8, 6
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., :3] = np.linspace(0, 1, w)[None, :, None]          # a ramp along x
    img = _image("terrain", w, h, rgba, tmp_path, ext="exr", data=True)
    bpy.ops.object.empty_add(type="PLAIN_AXES", location=(0, 0, 0.5))
    e = bpy.context.object
    e.empty_display_size = 1.5
    e["tracer_heightfield"] = img.name
    e["tracer_height"] = 0.4
    bpy.ops.object.empty_add(type="PLAIN_AXES")
    bad = bpy.context.object
    bad["tracer_heightfield"] = "no such image"
    bpy.context.view_layer.update()
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    o = [o for o in s.objects if o.name == e.name][0]
    assert isinstance(o.shape, T.Heightfield) and o.shape.size == pytest.approx((3.0, 3.0))
    assert o.shape.height == pytest.approx(0.4) and o.shape.data.shape == (h, w)
    np.testing.assert_allclose(o.shape.data[0], np.linspace(0, 1, w), atol=1e-6)
    assert any("no such image" in m for m in ctx.warnings) and not any(x.name == bad.name for x in s.objects)
    c = tracer.compile_scene(T.Scene(objects=[o]))
    r = tracer.intersect(c, np.array([[-1.5, 0, 5.0], [1.5, 0, 5.0], [0.0, 0.3, 5.0]]), np.tile([0.0, 0, -1], (3, 1)))
    np.testing.assert_allclose(5.0 - r["t"], [0.5, 0.9, 0.7], atol=2e-4)


def test_principled_inputs_map_to_the_principled_material(scene, tmp_path):
    """Blender's Principled BSDF as the tracer's model of it: inputs by name (the specular tint
    a colour), an image on Roughness as a texture, the image's Alpha output as a mask; what it
    does not model (subsurface, sheen) is reported, never dropped silently."""
    w, h = 4, 2
    rgba = np.ones((h, w, 4), np.float32)
    rgba[..., 3] = 0.25
    img = _image("rough_alpha", w, h, rgba, tmp_path, ext="png", data=True)
    mat = bpy.data.materials["red"]
    tree = mat.node_tree
    p = tree.nodes["Principled BSDF"]
    for name, v in (("Metallic", 0.3), ("Transmission Weight", 0.2), ("IOR", 1.33), ("Sheen Weight", 0.4),
                    ("Coat Weight", 0.6), ("Coat Roughness", 0.1), ("Anisotropic", 0.5), ("Subsurface Weight", 0.2)):
        p.inputs[name].default_value = v
    p.inputs["Specular Tint"].default_value = (1.0, 0.5, 0.5, 1.0)
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = img
    tree.links.new(tex.outputs["Color"], p.inputs["Roughness"])
    tree.links.new(tex.outputs["Alpha"], p.inputs["Alpha"])
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    m = [o for o in s.objects if o.name == "Sphere"][0].material
    assert isinstance(m, T.MaskMaterial) and isinstance(m.opacity, T.ImageTexture)
    assert np.allclose(m.opacity.pixels, 0.25, atol=1e-3)
    pm = m.material
    assert isinstance(pm, T.BlenderPrincipledMaterial) and isinstance(pm.roughness, T.ImageTexture)
    assert (pm.metallic, pm.transmission, pm.ior, pm.coat, pm.coat_roughness, pm.anisotropic) == pytest.approx(
        (0.3, 0.2, 1.33, 0.6, 0.1, 0.5))
    assert pm.specular_tint == pytest.approx((1.0, 0.5, 0.5))
    assert any("subsurface" in w and "sheen" in w for w in ctx.warnings)
    s.render.integrator = "path"
    assert np.isfinite(tracer.render(s, width=20, height=15, spp=4).image).all()


@pytest.mark.parametrize("fit", ["AUTO", "VERTICAL"])
def test_lens_shift_lands_objects_where_blender_projects_them(scene, fit):
    """Camera shift exported: the sphere's centre lands, in our render, where Blender's own
    projection (world_to_camera_view, shift included) puts it."""
    from bpy_extras.object_utils import world_to_camera_view
    cam = scene.camera
    cam.data.sensor_fit = fit
    cam.data.shift_x, cam.data.shift_y = 0.15, -0.08
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert s.camera.shift == pytest.approx((0.15, -0.08)) and not any("shift" in w for w in ctx.warnings)
    p = world_to_camera_view(scene, cam, bpy.data.objects["Sphere"].matrix_world.translation)
    w, h = 80, 60
    r = tracer.render(s, width=w, height=h, spp=4, aovs=["object"])
    sphere = [i for i, o in enumerate(s.objects) if o.name == "Sphere"][0]
    ys, xs = np.nonzero(r.aovs["object"] == sphere)
    # the projected centre of a sphere lies inside its disk, near its middle
    cx, cy = (xs.mean() + 0.5) / w, 1.0 - (ys.mean() + 0.5) / h
    assert abs(cx - p.x) < 0.02 and abs(cy - p.y) < 0.03, (cx, cy, tuple(p))
    cam.data.shift_x = cam.data.shift_y = 0.0
    s0, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    r0 = tracer.render(s0, width=w, height=h, spp=4, aovs=["object"])
    ys0, xs0 = np.nonzero(r0.aovs["object"] == sphere)
    assert abs((xs.mean() - xs0.mean()) / w + 0.15 * (1 if fit == "AUTO" else h / w)) < 0.01


def test_classic_phong_panel_exports_the_lectures_material(scene, tmp_path):
    """The material panel Tracer: Classic (Phong) shows for this engine only; enabled, it exports
    the lecture's PhongMaterial with exactly its values, and F12 (Whitted) renders it."""
    import types
    mat = bpy.data.materials["red"]
    assert addon.TRACER_PT_material_classic.poll(types.SimpleNamespace(engine="TRACER", material=mat))
    assert not addon.TRACER_PT_material_classic.poll(types.SimpleNamespace(engine="CYCLES", material=mat))
    c = mat.tracer
    c.use_classic, c.model, c.color, c.ambient, c.diffuse = True, "blinn_phong", (0.2, 0.4, 0.9), 0.15, 0.7
    c.specular, c.shininess, c.reflectivity, c.transmissivity, c.ior, c.fresnel = (0.5,) * 3, 64.0, (0.1,) * 3, (0.3,) * 3, 1.33, "schlick"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    m = [o for o in s.objects if o.name == "Sphere"][0].material
    assert isinstance(m, T.PhongMaterial) and m.type == "blinn_phong" and m.fresnel == "schlick"
    assert m.color == pytest.approx((0.2, 0.4, 0.9)) and m.ambient == pytest.approx(0.15) and m.diffuse == pytest.approx(0.7)
    assert m.specular == pytest.approx((0.5,) * 3) and m.shininess == 64.0 and m.ior == pytest.approx(1.33)
    assert m.reflectivity == pytest.approx((0.1,) * 3) and m.transmissivity == pytest.approx((0.3,) * 3)
    img = render_to_exr(scene, tmp_path / "phong.exr")
    assert np.isfinite(img).all() and img.mean() > 0.01
    c.use_classic = False
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    assert isinstance([o for o in s.objects if o.name == "Sphere"][0].material, T.BlenderPrincipledMaterial)


def test_f12_on_the_committed_cornell_box_matches_cycles():
    """blender_scenes/cornell.blend itself, rendered by Cycles (CPU, no denoising, Mitsuba's
    max_depth 8 as 6 bounces) and by us through the exporter, four seeds of 1024 samples each:
    the light hidden from the camera and transparent (no shadow from its back) in both.  The
    means agree within 2 %, and every 6 x 6 block within 5 standard errors (estimated from the
    seeds' spread: the dark corners, lit by rare paths, vary 10 % from seed to seed) plus 2 %."""
    from validation import cycles
    bpy.ops.wm.open_mainfile(filepath=os.path.join(ROOT, "blender_scenes", "cornell.blend"))
    addon.register()
    try:
        sc = bpy.context.scene
        cycles.configure(sc, 24, 24, max_depth=8)
        sc.cycles.light_sampling_threshold = 0.0
        ref = np.array([cycles.render(sc, 1024, seed=k)[0] for k in range(4)], float)
        sc.render.engine = "TRACER"      # the same Light Paths settings as Cycles just used (6 bounces of each kind)
        s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    finally:
        addon.unregister()
    s.render.integrator, s.render.max_depth = "path", 8
    ours = np.array([tracer.render(s, width=24, height=24, spp=1024, sampler="independent", seed=k).image
                     for k in range(4)], float)
    assert abs(ours.mean() / ref.mean() - 1) < 0.02, (ours.mean(), ref.mean())
    _assert_blocks_agree(ours, ref, (6, 6), 0.02)


def _assert_blocks_agree(ours, ref, block, rel):
    """Every block (rows x columns) of two sets of seeds' renders (seed, h, w, 3) agrees: the means
    within 5 standard errors (from the seeds' spread) plus `rel` of the reference's."""
    bh, bw = block
    n, h, w = ours.shape[:3]
    blocks = lambda a: a.reshape(len(a), h // bh, bh, w // bw, bw, 3).mean((2, 4))
    bo, br = blocks(ours), blocks(ref)
    se = np.sqrt(bo.var(0, ddof=1) / len(bo) + br.var(0, ddof=1) / len(br))
    diff = np.abs(bo.mean(0) - br.mean(0))
    assert (diff <= 5 * se + rel * br.mean(0)).all(), (diff / np.maximum(br.mean(0), 1e-6)).max()


def test_f12_on_the_committed_plaza_of_many_lights_matches_cycles():
    """blender_scenes/many_lights.blend (200 lights: the light tree chooses, as Cycles' own does),
    rendered by Cycles (CPU, no denoising, its light tree on) and by us through the exporter, four
    seeds of 256 samples each with the same pixel filter: the means agree within 2 %, and every
    8 x 6 block within 5 standard errors plus 3 % (measured at 320 x 180, 1024 spp: means within
    3e-5)."""
    from validation import cycles
    bpy.ops.wm.open_mainfile(filepath=os.path.join(ROOT, "blender_scenes", "many_lights.blend"))
    addon.register()
    try:
        sc = bpy.context.scene
        cycles.configure(sc, 64, 36, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
        assert sc.cycles.use_light_tree
        ref = np.array([cycles.render(sc, 256, seed=k)[0][..., :3] for k in range(4)], float)
        sc.render.engine = "TRACER"
        s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    finally:
        addon.unregister()
    ours = np.array([tracer.render(s, width=64, height=36, spp=256, max_depth=8, seed=k).image[..., :3]
                     for k in range(4)], float)
    assert abs(ours.mean() / ref.mean() - 1) < 0.02, (ours.mean(), ref.mean())
    _assert_blocks_agree(ours, ref, (6, 8), 0.03)


@pytest.mark.parametrize("kind", ["default", "metal", "glass"])
def test_factory_scene_and_its_metal_and_glass_cubes_match_cycles(kind):
    """Blender's factory scene (its cube, point light and grey world) as it is, and with the
    cube's Principled BSDF made metal (Metallic 1) or glass (Transmission 1), exported with the
    engine's defaults: the Automatic integrator picks the path tracer (Whitted, the old default,
    renders the rough glass cube at under half of Cycles' mean), the Principled BSDF exports as
    Blender's own model, and the cube's mean and the image's are Cycles' (same pixel filter,
    512 spp each): within 1 % for the factory scene, 3 % for metal and glass (measured at 2048
    spp: cube 0.992, 0.999, 0.995 of Cycles'; with Mitsuba's principled model it was 1.11, 0.89
    and 0.66)."""
    from validation import cycles
    bpy.ops.wm.read_factory_settings(use_empty=False)
    addon.register()
    try:
        sc = bpy.context.scene
        bsdf = bpy.data.materials["Material"].node_tree.nodes["Principled BSDF"]
        if kind != "default":
            bsdf.inputs["Metallic" if kind == "metal" else "Transmission Weight"].default_value = 1.0
        cycles.configure(sc, 64, 36, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
        ref = cycles.render(sc, 512, seed=1)[0][..., :3]
        sc.render.engine = "TRACER"      # the light paths as Cycles' (configure's), the rest the engine's defaults
        s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
        assert s.render.integrator == "path" and isinstance(s.objects[0].material, T.BlenderPrincipledMaterial)
        assert (s.render.pixel_filter, s.render.filter_radius) == ("blackman_harris", 1.5)
        assert (s.render.max_depth, s.render.diffuse_bounces, s.render.clamp_indirect) == (8, 6, 0.0)
    finally:
        addon.unregister()
    r = tracer.render(s, width=64, height=36, spp=512, max_depth=8, aovs=("object",))
    cube = r.aovs["object"] == [i for i, o in enumerate(s.objects) if o.name == "Cube"][0]
    assert cube.mean() > 0.1
    ours, theirs = r.image[cube].mean(), ref[cube].mean()
    assert theirs > 0.02
    bound = 0.01 if kind == "default" else 0.03
    assert abs(ours / theirs - 1) < bound, (kind, ours / theirs)
    assert abs(r.image.mean() / ref.mean() - 1) < bound, (kind, r.image.mean() / ref.mean())
    if kind == "glass":
        whitted = tracer.render(s, width=64, height=36, spp=16, integrator="whitted").image[cube].mean()
        assert whitted / theirs < 0.5, (kind, whitted, theirs)


def test_the_principled_spheres_of_materials_blend_match_cycles():
    """blender_scenes/materials.blend, the row of Principled spheres (rough diffuse, polished and
    brushed metal, glass, coated, sheen) and its floor, each object's mean against Cycles' (same
    filter, 256 spp, half resolution): within 3 %, but the sheen sphere, whose microfiber sheen
    is not modelled (the exporter warns), renders darker."""
    from validation import cycles
    bpy.ops.wm.open_mainfile(filepath=os.path.join(ROOT, "blender_scenes", "materials.blend"))
    addon.register()
    try:
        sc = bpy.context.scene
        w, h = sc.render.resolution_x // 2, sc.render.resolution_y // 2
        cycles.configure(sc, w, h, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
        ref = cycles.render(sc, 256, seed=1)[0][..., :3]
        sc.render.engine = "TRACER"
        s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    finally:
        addon.unregister()
    r = tracer.render(s, width=w, height=h, spp=256, max_depth=8, integrator="path", aovs=("object",))
    ratios = {o.name: r.image[r.aovs["object"] == i].mean() / ref[r.aovs["object"] == i].mean()
              for i, o in enumerate(s.objects) if (r.aovs["object"] == i).sum() > 40}
    assert {"Floor", "diffuse", "gold", "brushed", "glass", "coated", "sheen"} <= set(ratios)
    assert all(abs(v - 1) < 0.03 for k, v in ratios.items() if k != "sheen"), ratios
    assert ratios["sheen"] < 0.97, ratios


@pytest.mark.parametrize("crop", [False, True])
def test_render_region_renders_the_same_pixels_as_the_full_render(scene, tmp_path, crop):
    """Render Region (border), cropped or not: F12 renders the window Blender converts the
    border to (it failed: 'expected sequence size ...'), and its pixels are the full render's."""
    sc = scene
    sc.tracer.passes = 1
    sc.render.use_border, sc.render.use_crop_to_border = True, crop
    sc.render.border_min_x, sc.render.border_max_x = 0.25, 0.75     # columns 10..30 of 40
    sc.render.border_min_y, sc.render.border_max_y = 0.5, 1.0       # the upper half: rows 0..15 of 30
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    full = tracer.render(s).image
    img = render_to_exr(sc, tmp_path / "border.exr")
    if crop:
        assert img.shape == (15, 20, 3)
        np.testing.assert_allclose(img, full[:15, 10:30], atol=1e-6)
    else:
        assert img.shape == (30, 40, 3)
        np.testing.assert_allclose(img[:15, 10:30], full[:15, 10:30], atol=1e-6)
        assert img[15:].max() == 0 and img[:, :10].max() == 0


def test_an_export_failure_is_reported_not_raised_into_blender(scene, monkeypatch):
    """Whatever the exporter raises is caught at the engine's boundary and reported (an
    exception out of the RenderEngine callback can take Blender down): headless, the report
    surfaces as the operator's error, naming the exception."""
    from addon import exporter

    def broken(depsgraph, ctx=None):
        raise KeyError("no such socket")
    monkeypatch.setattr(exporter, "export_scene", broken)
    with pytest.raises(RuntimeError, match="Tracer: KeyError: 'no such socket'"):
        bpy.ops.render.render()


def test_classic_phong_is_lit_by_lights_with_a_radius(scene, tmp_path):
    """A Blender light with a radius exports as an emitting sphere, which the lecture's Phong
    shading ignored (the classic sphere rendered unlit, its ambient term alone): one sample of
    each area emitter now lights it like a point light of the same power, with soft shadows.
    The lit sphere's mean under a 0.3 m light is within 3 % of that under the 0 m one."""
    mat = bpy.data.materials["red"]
    mat.tracer.use_classic = True
    light = bpy.data.objects["Point"].data
    means = {}
    for radius in (0.0, 0.3):
        light.shadow_soft_size = radius
        s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
        assert s.render.integrator == "whitted"
        r = tracer.render(s, spp=64, aovs=("object",))
        ball = r.aovs["object"] == [i for i, o in enumerate(s.objects) if o.name == "Sphere"][0]
        means[radius] = r.image[ball].mean()
    assert means[0.0] > 0.1               # (unlit, the sized light gave 0.0015)
    assert means[0.3] == pytest.approx(means[0.0], rel=0.03)


@pytest.mark.parametrize("what", ["colour", "alpha"])
def test_a_saved_export_renders_as_f12_with_srgb_and_alpha_textures(scene, tmp_path, what):
    """An sRGB PNG on the base colour (or its Alpha output on the alpha), exported and saved for
    the CLI: the scene file keeps the PNG, labelled sRGB as Blender reads it (it said linear, and
    the CLI render differed from F12 by up to 0.079), and an alpha texture's pixels are written
    out rather than pointing at the PNG's colours.  Loaded back, it renders as the in-memory
    export does."""
    rgba = np.ones((8, 8, 4), np.float32)
    rgba[..., :3] = np.linspace(0.1, 0.9, 8)[None, :, None]
    if what == "alpha":      # (an RGB PNG of an image with alpha holds its colours times alpha)
        rgba[..., 3] = np.linspace(0.0, 1.0, 8)[:, None]
    img = _image("grad", 8, 8, rgba, tmp_path, ext="png")
    mat = bpy.data.materials["red"]
    nt = mat.node_tree
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image = img
    bsdf = nt.nodes["Principled BSDF"]
    if what == "colour":
        nt.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    else:
        nt.links.new(tex.outputs["Alpha"], bsdf.inputs["Alpha"])
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    m = [o for o in s.objects if o.name == "Sphere"][0].material
    t = m.base_color if what == "colour" else m.opacity
    assert t.colorspace == ("srgb" if what == "colour" else "linear")
    assert (t.file == img.filepath) if what == "colour" else t.file == ""
    tracer.save_scene(s, str(tmp_path / "s.json"))
    back = tracer.load_scene(str(tmp_path / "s.json"))
    a = tracer.render(s, spp=4).image
    b = tracer.render(back, spp=4).image
    assert np.abs(a - b).max() < 1e-3


def test_the_properties_editor_shows_blenders_panels_under_the_engine(scene):
    """Under the Tracer engine the Properties editor shows what a user edits: light power, colour
    and radius, material slots and surface, the world, camera, output, frame range, colour
    management, custom properties (Blender's template adds an engine to every BLENDER_RENDER
    panel; before, 11 panels knew it).  Each panel's own poll passes for the engine where its
    data is in context."""
    import types
    names = {p.__name__ for p in bpy.types.Panel.__subclasses__()
             if "TRACER" in getattr(p, "COMPAT_ENGINES", ())}
    for must in ("DATA_PT_EEVEE_light", "EEVEE_MATERIAL_PT_context_material", "EEVEE_MATERIAL_PT_surface",
                 "EEVEE_WORLD_PT_surface", "DATA_PT_lens", "RENDER_PT_format", "RENDER_PT_frame_range",
                 "RENDER_PT_color_management", "OBJECT_PT_custom_props", "DATA_PT_camera_dof"):
        assert must in names, must
    assert len(names) > 250
    # Cycles' Light Paths bounces and clamping (the path tracer reads them), and no other Cycles
    # panel: they share their base class's COMPAT_ENGINES, which must not gain the engine
    assert {"CYCLES_RENDER_PT_light_paths", "CYCLES_RENDER_PT_light_paths_max_bounces",
            "CYCLES_RENDER_PT_light_paths_clamping"} <= names
    assert "CYCLES_RENDER_PT_sampling" not in names and "CYCLES_RENDER_PT_light_paths_caustics" not in names
    assert "TRACER" not in bpy.types.CYCLES_RENDER_PT_sampling.COMPAT_ENGINES
    light = bpy.data.objects["Point"]
    ctx = types.SimpleNamespace(engine="TRACER", light=light.data, object=light, scene=scene)
    assert bpy.types.DATA_PT_EEVEE_light.poll(ctx)
    addon.unregister()
    try:
        assert not [p.__name__ for p in bpy.types.Panel.__subclasses__()
                    if "TRACER" in getattr(p, "COMPAT_ENGINES", ()) and not p.__name__.startswith("TRACER_")]
    finally:
        addon.register()


def test_what_is_not_converted_gives_one_warning_each(scene):
    """Nothing is dropped silently: motion blur, a hair system, a Curves
    (hair) object, a volume object and a material's Volume output (a Volume Scatter: Volume Absorption is
    converted) each give exactly one
    warning naming it; the scene itself exports and renders."""
    scene.render.use_motion_blur = True
    sphere = bpy.data.objects["Sphere"]
    bpy.context.view_layer.objects.active = sphere
    bpy.ops.object.particle_system_add()
    sphere.particle_systems[0].settings.type = "HAIR"
    bpy.ops.object.volume_add(location=(3, 0, 0))
    bpy.context.view_layer.objects.active = sphere
    sphere.select_set(True)
    bpy.ops.object.curves_empty_hair_add()
    mat = bpy.data.materials["red"]
    vol = mat.node_tree.nodes.new("ShaderNodeVolumeScatter")
    mat.node_tree.links.new(vol.outputs[0], mat.node_tree.nodes["Material Output"].inputs["Volume"])
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    expect = ["Motion Blur", "hair (", "volume objects", "curves objects", "Volume output"]
    for what in expect:
        hits = [w for w in ctx.warnings if what in w]
        assert len(hits) == 1, (what, ctx.warnings)
    assert np.isfinite(tracer.render(s, spp=1).image).all()


def _instancing_modifier(obj, count, join_self=True):
    """A Geometry Nodes modifier on obj: `count` UV spheres instanced on a line's points,
    joined with the object's own geometry (or alone)."""
    ng = bpy.data.node_groups.new("inst", "GeometryNodeTree")
    ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    n = ng.nodes
    gin, gout = n.new("NodeGroupInput"), n.new("NodeGroupOutput")
    line = n.new("GeometryNodeMeshLine")
    line.inputs["Count"].default_value = count
    sph = n.new("GeometryNodeMeshUVSphere")
    sph.inputs["Radius"].default_value = 0.2
    iop = n.new("GeometryNodeInstanceOnPoints")
    ng.links.new(line.outputs["Mesh"], iop.inputs["Points"])
    ng.links.new(sph.outputs["Mesh"], iop.inputs["Instance"])
    if join_self:
        join = n.new("GeometryNodeJoinGeometry")
        ng.links.new(iop.outputs["Instances"], join.inputs["Geometry"])
        ng.links.new(gin.outputs[0], join.inputs["Geometry"])
        ng.links.new(join.outputs["Geometry"], gout.inputs[0])
    else:
        ng.links.new(iop.outputs["Instances"], gout.inputs[0])
    obj.modifiers.new("GN", "NODES").node_group = ng


@pytest.mark.parametrize("join_self, count", [(True, 5), (False, 243), (False, 10_000)])
def test_geometry_nodes_instances_export_their_own_geometry(scene, join_self, count):
    """A Geometry Nodes modifier instancing spheres (joined with the object's own mesh, or alone):
    every instance is exported with the sphere's mesh, shared among them, at its own place, and
    the object's own mesh once (keyed by the object, every instance took the object's mesh, and
    an object that outputs only instances rendered nothing)."""
    from tracer.scene.affine import placements
    plane = bpy.data.objects["Plane"]
    _instancing_modifier(plane, count, join_self)
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    mine = [o for o in s.objects if o.name == "Plane"]
    spheres = [o for o in mine if len(o.shape.data.faces) > 2]
    assert len(spheres) == 1 and spheres[0].instances is not None   # one object, an array of placements
    assert len(mine) == 1 + (1 if join_self else 0)
    W = placements(spheres[0].transform, spheres[0].instances)
    assert len(W) == count
    xs = {tuple(np.round(M[:3, 3], 6)) for M in W}
    assert len(xs) == count                                        # each at its own point
    if count <= 243:
        r = tracer.render(s, spp=1, aovs=("object",))
        index = next(i for i, o in enumerate(s.objects) if o is spheres[0])
        assert index in set(np.unique(r.aovs["object"]).astype(int))


def test_a_scatter_of_two_meshes_exports_each_mesh(scene):
    """Geometry Nodes instancing spheres on one line and cubes on another: Blender lends the
    instances two temporary objects, whatever their geometry, so keyed by the object's address
    the spheres were exported as cubes; keyed by the original object and the geometry each
    mesh keeps its own placements."""
    from tracer.scene.affine import placements
    plane = bpy.data.objects["Plane"]
    ng = bpy.data.node_groups.new("two", "GeometryNodeTree")
    ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    n = ng.nodes
    join = n.new("GeometryNodeJoinGeometry")
    for k, prim in enumerate(("GeometryNodeMeshUVSphere", "GeometryNodeMeshCube")):
        line = n.new("GeometryNodeMeshLine")
        line.inputs["Count"].default_value = 4
        line.inputs["Offset"].default_value = (0.5, 0.0, 0.0)
        line.inputs["Start Location"].default_value = (0.0, 2.0 * k, 1.0)
        geo = n.new(prim)
        iop = n.new("GeometryNodeInstanceOnPoints")
        ng.links.new(line.outputs["Mesh"], iop.inputs["Points"])
        ng.links.new(geo.outputs["Mesh"], iop.inputs["Instance"])
        ng.links.new(iop.outputs["Instances"], join.inputs["Geometry"])
    ng.links.new(join.outputs["Geometry"], n.new("NodeGroupOutput").inputs[0])
    plane.modifiers.new("GN", "NODES").node_group = ng
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    mine = {len(o.shape.data.positions): o for o in s.objects if o.name == "Plane"}
    assert set(mine) == {8, 482}, sorted(mine)         # the default cube's and UV sphere's vertices
    for verts, y in ((482, 0.0), (8, 2.0)):
        W = placements(mine[verts].transform, mine[verts].instances)
        np.testing.assert_allclose(W[:, :3, 3], [(0.5 * i, y, 1.0) for i in range(4)], atol=1e-6)


def test_film_transparent_gives_the_combined_pass_its_alpha(scene, tmp_path):
    """Film > Transparent: F12's Combined pass has alpha 0 where camera rays see the world, 1 on
    the objects, the background black behind them; the world still lights the sphere."""
    import OpenImageIO as oiio
    scene.render.film_transparent = True
    scene.tracer.passes = 1
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert s.render.film_transparent and not [w for w in ctx.warnings if "Transparent" in w]
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_mode = "RGBA"
    scene.render.filepath = str(tmp_path / "t.exr")
    bpy.ops.render.render(write_still=True)
    inp = oiio.ImageInput.open(str(tmp_path / "t.exr"))
    px = inp.read_image(format="float")
    inp.close()
    alpha = px[..., 3]
    ours = tracer.render(s, aovs=("alpha",))
    np.testing.assert_allclose(alpha, ours.aovs["alpha"], atol=1e-6)
    assert alpha.min() == 0 and alpha.max() == 1
    assert (px[..., :3][alpha == 0] == 0).all()


def test_an_alpha_masked_normal_mapped_material_exports_and_renders(scene, tmp_path):
    """A Principled BSDF with both an Alpha texture and a Normal Map: the export is a mask over a
    normal-mapped material, which the scene validator refused (F12 failed); it now renders, saves
    and loads back."""
    rgba = np.ones((4, 4, 4), np.float32)
    rgba[..., :3] = (0.5, 0.5, 1.0)
    nimg = _image("flat_normals", 4, 4, rgba, tmp_path, ext="exr", data=True)
    rgba = np.ones((4, 4, 4), np.float32)
    rgba[..., 3] = 0.5
    aimg = _image("half", 4, 4, rgba, tmp_path, ext="exr")
    mat = bpy.data.materials["red"]
    tree = mat.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    ntex, atex = tree.nodes.new("ShaderNodeTexImage"), tree.nodes.new("ShaderNodeTexImage")
    ntex.image, atex.image = nimg, aimg
    nmap = tree.nodes.new("ShaderNodeNormalMap")
    tree.links.new(ntex.outputs["Color"], nmap.inputs["Color"])
    tree.links.new(nmap.outputs["Normal"], bsdf.inputs["Normal"])
    tree.links.new(atex.outputs["Alpha"], bsdf.inputs["Alpha"])
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    m = [o for o in s.objects if o.name == "Sphere"][0].material
    assert isinstance(m, T.MaskMaterial) and isinstance(m.material, T.NormalMapMaterial)
    s.render.integrator = "path"
    img = tracer.render(s, spp=4).image
    assert np.isfinite(img).all() and img.max() > 0
    tracer.save_scene(s, str(tmp_path / "m.json"))
    back = tracer.load_scene(str(tmp_path / "m.json"))
    np.testing.assert_allclose(tracer.render(back, spp=4).image, img, atol=1e-3)


def test_a_mesh_with_several_material_slots_renders_each_face_with_its_own(scene):
    """A cube whose faces use two material slots (red and blue) exports as one part per slot
    used, each with its faces, over the same vertices; instances of it share the parts; F12
    shows both colours where Blender puts them (the top face blue, the sides red)."""
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(-1.5, -3, 1.5))
    cube = bpy.context.object
    red, blue = bpy.data.materials["red"], bpy.data.materials.new("blue")
    blue.use_nodes = True
    blue.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.1, 0.1, 0.8, 1)
    cube.data.materials.append(red)
    cube.data.materials.append(blue)
    for poly in cube.data.polygons:
        poly.material_index = 1 if poly.normal.z > 0.5 else 0
    bpy.ops.object.duplicate_move_linked(TRANSFORM_OT_translate={"value": (2.5, 0, 0)})
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    parts = [o for o in s.objects if o.name.startswith("Cube")]
    assert sorted(o.name for o in parts) == ["Cube.001/blue", "Cube.001/red", "Cube/blue", "Cube/red"]
    by = {o.name: o for o in parts}
    assert len(by["Cube/red"].shape.data.faces) == 10 and len(by["Cube/blue"].shape.data.faces) == 2
    assert by["Cube/blue"].shape.data is by["Cube.001/blue"].shape.data
    assert by["Cube/blue"].material.base_color == pytest.approx((0.1, 0.1, 0.8))
    assert by["Cube/red"].material.base_color == pytest.approx((0.8, 0.1, 0.1))
    assert not [w for w in ctx.warnings if "not converted" in w]
    r = tracer.render(s, width=80, height=60, spp=16, integrator="path", aovs=("object",))
    for name, channel in (("Cube/red", 0), ("Cube/blue", 2)):
        px = r.image[r.aovs["object"] == s.objects.index(by[name])]
        assert len(px) > 10 and (px.mean(0).argmax() == channel), (name, px.mean(0))


@pytest.mark.parametrize("domain", ["CORNER", "POINT"])
def test_a_color_attribute_on_the_base_color_renders_as_in_cycles(scene, domain):
    """A Color Attribute node (vertex colours, on face corners or on points) feeding the Principled
    Base Color exports as the mesh attribute it names: the sphere, blue below its equator and red
    above, renders so in F12 as in Cycles (same filter, 128 spp: each half's mean within 5 %;
    before, the socket's default colour was used and both halves rendered white)."""
    from validation import cycles
    sph = bpy.data.objects["Sphere"]
    mesh = sph.data
    attr = mesh.color_attributes.new("paint", "BYTE_COLOR" if domain == "CORNER" else "FLOAT_COLOR", domain)
    if domain == "CORNER":
        z = [mesh.vertices[l.vertex_index].co.z for l in mesh.loops]
    else:
        z = [v.co.z for v in mesh.vertices]
    for d, zz in zip(attr.data, z):
        d.color = (0.8, 0.05, 0.05, 1.0) if zz > 0 else (0.05, 0.05, 0.8, 1.0)
    tree = bpy.data.materials["red"].node_tree
    node = tree.nodes.new("ShaderNodeVertexColor")
    node.layer_name = "paint"
    tree.links.new(node.outputs["Color"], tree.nodes["Principled BSDF"].inputs["Base Color"])
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert not [w for w in ctx.warnings if "not converted" in w or "black" in w], ctx.warnings
    o = [o for o in s.objects if o.name == "Sphere"][0]
    assert isinstance(o.material.base_color, T.AttributeTexture) and "vertex_paint" in o.shape.data.attributes
    w, h = 40, 30
    cycles.configure(scene, w, h, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
    ref = cycles.render(scene, 128, seed=1)[0][..., :3]
    r = tracer.render(s, width=w, height=h, spp=128, max_depth=8, integrator="path", aovs=("object",))
    on = r.aovs["object"] == s.objects.index(o)
    rows = np.arange(h)[:, None] * np.ones((1, w))
    top = on & (rows < np.median(rows[on]) - 2)
    bottom = on & (rows > np.median(rows[on]) + 2)
    assert r.image[top].mean(0).argmax() == 0 and r.image[bottom].mean(0).argmax() == 2
    for part in (top, bottom):
        assert r.image[part].mean() == pytest.approx(ref[part].mean(), rel=0.05)


def test_f12_denoises_by_default_as_cycles_does(scene, prefs, tmp_path):
    """Render > Tracer > Denoise (on by default, as Cycles' F12): the 2-spp F12 image is the
    render (in the film the denoiser wants) denoised by tracer.denoise with its albedo and normal
    (whose quality test_denoise.py measures), nearer the converged render than the noisy one, and through the CLI (which reads
    the albedo and normal itself) the same image."""
    assert addon.TracerSceneSettings.bl_rna.properties["use_denoising"].default is True
    scene.tracer.passes = 1
    scene.tracer.integrator = "path"
    scene.tracer.spp = 2
    scene.render.resolution_x, scene.render.resolution_y = 120, 90
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    ref = tracer.render(s, spp=512, seed=3).image
    noisy = render_to_exr(scene, tmp_path / "noisy.exr")
    scene.tracer.use_denoising = True
    clean = render_to_exr(scene, tmp_path / "clean.exr")
    err = lambda a: float(np.mean((a - ref) ** 2 / (ref ** 2 + 1e-2)))
    assert err(clean) < err(noisy), (err(clean), err(noisy))
    from tracer.denoise import AOVS, FILM, denoise
    assert np.allclose(clean, denoise(tracer.render(s, aovs=AOVS, film=FILM)).image, atol=1e-4)
    assert not np.allclose(clean, noisy, atol=1e-3)
    prefs.backend = "CLI"
    prefs.cli_command = f"{sys.executable} -m tracer"
    cli = render_to_exr(scene, tmp_path / "cli.exr")
    assert np.allclose(cli, clean, atol=1e-4)


def test_the_path_tracer_takes_cycles_light_paths_settings(scene):
    """Render > Light Paths (Cycles' panel, shown under the engine): Max Bounces Total, Diffuse,
    Glossy, Transmission and Transparent, and Clamping, with Cycles' defaults (12, 4, 4, 12, 8;
    clamps 0 and 10); Total n is max_depth n + 2 (Mitsuba's meaning).  A diffuse limit of 0 gives
    direct light only, as a Total of 0 does; a clamp darkens the bright indirect light."""
    scene.tracer.integrator = "path"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    rs = s.render
    assert (rs.max_depth, rs.diffuse_bounces, rs.glossy_bounces, rs.transmission_bounces, rs.transparent_bounces,
            rs.clamp_direct, rs.clamp_indirect) == (14, 4, 4, 12, 8, 0.0, 10.0)
    c = scene.cycles
    c.max_bounces, c.diffuse_bounces, c.sample_clamp_indirect = 5, 0, 0.0
    c.caustics_refractive = False
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert (s.render.max_depth, s.render.diffuse_bounces) == (7, 0)
    assert any("Caustics" in w for w in ctx.warnings)
    s.render.diffuse_bounces = -1
    full = tracer.render(s, spp=64, seed=1).image
    s.render.diffuse_bounces = 0
    direct = tracer.render(s, spp=64, seed=1).image
    s.render.diffuse_bounces, s.render.max_depth = -1, 2
    total0 = tracer.render(s, spp=64, seed=1).image
    assert direct.mean() < 0.97 * full.mean()
    assert direct.mean() == pytest.approx(total0.mean(), rel=0.01)
    s.render.max_depth, s.render.clamp_indirect = 7, 0.01
    assert tracer.render(s, spp=64, seed=1).image.mean() < 0.99 * full.mean()


def _floor_material():
    """A new default Principled material on the scene fixture's floor: (its node tree, its BSDF)."""
    mat = bpy.data.materials.new("floor")
    mat.use_nodes = True
    bpy.data.objects["Plane"].data.materials.append(mat)
    return mat.node_tree, mat.node_tree.nodes["Principled BSDF"]


def _blocks_agree(ours, ref, block, rel, absolute):
    """Every block x block mean of our image within rel of Cycles' plus absolute."""
    h, w = ref.shape[:2]
    blocks = lambda a: a.reshape(h // block[0], block[0], w // block[1], block[1], 3).mean((1, 3))
    bo, br = blocks(ours), blocks(ref)
    assert (np.abs(bo - br) <= rel * br + absolute).all(), np.abs(bo - br).max()


@pytest.mark.parametrize("setup", ["checker", "mapped_image", "texture_mapping", "rotated_point", "rotated_texture",
                                   "rotated_checker"])
def test_checker_and_mapped_image_textures_render_as_in_cycles(scene, tmp_path, setup):
    """A Checker Texture on the UV map, and an Image Texture whose coordinates pass through a
    Mapping node (Point: scaled 2 x 3 and moved; Texture: its inverse), on the floor's Principled
    Base Color: the exported texture is the checker or the image with that uv transform, and the
    floor renders as Cycles renders it (8 x 6 blocks of 10 x 10 pixels, each within 5 % + 0.01;
    before, a checker was one flat colour and a Mapping node was ignored).  The rotated set-ups turn the
    Mapping node about Z (Point: 30 degrees after a 2 x 3 scale; Texture: 25 degrees of a uniform 2;
    the checker's: 40 degrees), which the export used to drop with a warning."""
    from validation import cycles
    tree, bsdf = _floor_material()
    uv = tree.nodes.new("ShaderNodeUVMap")
    if setup in ("checker", "rotated_checker"):
        tex = tree.nodes.new("ShaderNodeTexChecker")
        tex.inputs["Scale"].default_value = 3.0
        tex.inputs["Color1"].default_value = (0.9, 0.2, 0.1, 1)
        tex.inputs["Color2"].default_value = (0.1, 0.2, 0.9, 1)
        if setup == "rotated_checker":
            mapping = tree.nodes.new("ShaderNodeMapping")
            mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(40))
            mapping.inputs["Location"].default_value = (0.1, -0.2, 0.0)
            tree.links.new(uv.outputs["UV"], mapping.inputs["Vector"])
            tree.links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
        else:
            tree.links.new(uv.outputs["UV"], tex.inputs["Vector"])
    else:
        rgba = np.zeros((8, 8, 4), np.float32)
        rgba[..., 3] = 1
        rgba[:4, :4, 0] = rgba[4:, 4:, 1] = rgba[:4, 4:, 2] = 0.9      # three coloured quadrants
        tex = tree.nodes.new("ShaderNodeTexImage")
        tex.image = _image("quads", 8, 8, rgba, tmp_path)
        tex.interpolation = "Closest"
        mapping = tree.nodes.new("ShaderNodeMapping")
        mapping.vector_type = "POINT" if setup in ("mapped_image", "rotated_point") else "TEXTURE"
        mapping.inputs["Scale"].default_value = (2.0, 2.0, 1.0) if setup == "rotated_texture" else (2.0, 3.0, 1.0)
        mapping.inputs["Location"].default_value = (0.25, 0.1, 0.0)
        if setup.startswith("rotated"):
            mapping.inputs["Rotation"].default_value = (0.0, 0.0, math.radians(30 if setup == "rotated_point" else 25))
        tree.links.new(uv.outputs["UV"], mapping.inputs["Vector"])
        tree.links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
    tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    w, h = 80, 60
    cycles.configure(scene, w, h, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
    ref = cycles.render(scene, 64, seed=1)[0][..., :3]
    scene.render.engine = "TRACER"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert not [x for x in ctx.warnings if "not converted" in x or "exported on" in x], ctx.warnings
    m = [o for o in s.objects if o.name == "Plane"][0].material
    t = m.base_color
    if setup.startswith("rotated"):
        assert t.rotation != 0
    elif setup == "checker":
        assert isinstance(t, T.CheckerTexture) and t.scale == pytest.approx((3, 3)) and t.color1[0] > 0.8
    else:
        assert isinstance(t, T.ImageTexture)
        assert (t.scale, t.offset) == (pytest.approx((2, 3)), pytest.approx((0.25, 0.1))) if setup == "mapped_image" \
            else (pytest.approx((0.5, 1 / 3)), pytest.approx((-0.125, -0.1 / 3)))
    r = tracer.render(s, width=w, height=h, spp=64, seed=1)
    _blocks_agree(r.image, ref, (10, 10), 0.05, 0.01)


@pytest.mark.parametrize("kind", ["glossy", "glossy_ggx", "glass", "transparent_mix", "principled_ggx"])
def test_glossy_glass_and_transparent_nodes_render_as_in_cycles(scene, kind):
    """The Glossy BSDF (Multiscatter GGX, or plain GGX), the Glass BSDF, a Mix Shader of a
    Transparent BSDF and a Diffuse one, and a Principled BSDF on the GGX distribution, on the
    sphere: exported as Blender's model with the Fresnel set-up Cycles gives each (not the grey
    diffuse they fell back to), the sphere's mean within 3 % of Cycles' (same filter, 512 spp;
    measured at 2048 spp: the glass 0.984 of Cycles')."""
    from validation import cycles
    tree = bpy.data.materials["red"].node_tree
    bsdf = tree.nodes["Principled BSDF"]
    out = tree.nodes["Material Output"]
    if kind.startswith("glossy"):
        node = tree.nodes.new("ShaderNodeBsdfGlossy")
        node.inputs["Color"].default_value = (0.9, 0.5, 0.2, 1)
        node.inputs["Roughness"].default_value = 0.45
        node.distribution = "GGX" if kind == "glossy_ggx" else "MULTI_GGX"
    elif kind == "glass":
        node = tree.nodes.new("ShaderNodeBsdfGlass")
        node.inputs["Color"].default_value = (0.7, 0.9, 0.8, 1)
        node.inputs["Roughness"].default_value = 0.5    # smoother glass shows the point light as rare, bright paths
        node.inputs["IOR"].default_value = 1.45
    elif kind == "transparent_mix":
        node = tree.nodes.new("ShaderNodeMixShader")
        node.inputs["Fac"].default_value = 0.7
        clear = tree.nodes.new("ShaderNodeBsdfTransparent")
        diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
        diffuse.inputs["Color"].default_value = (0.2, 0.6, 0.3, 1)
        tree.links.new(clear.outputs[0], node.inputs[1])
        tree.links.new(diffuse.outputs[0], node.inputs[2])
    else:
        node = bsdf
        bsdf.distribution = "GGX"
        bsdf.inputs["Metallic"].default_value = 1.0
        bsdf.inputs["Roughness"].default_value = 0.7
    tree.links.new(node.outputs[0], out.inputs["Surface"])
    w, h = 40, 30
    cycles.configure(scene, w, h, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
    scene.world = bpy.data.worlds.new("grey")
    scene.world.color = (0.3, 0.3, 0.3)
    ref = cycles.render(scene, 512, seed=1)[0][..., :3]
    scene.render.engine = "TRACER"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert not [x for x in ctx.warnings if "not converted" in x], ctx.warnings
    o = [o for o in s.objects if o.name == "Sphere"][0]
    m = o.material
    if kind == "transparent_mix":
        # the light reaches the sphere's inside and the floor through it, as Cycles' transparent shadows
        assert isinstance(m, T.MaskMaterial) and m.opacity == pytest.approx(0.7) and s.render.transparent_shadows
    else:
        assert isinstance(m, T.BlenderPrincipledMaterial)
        assert m.multiscatter == (kind in ("glossy", "glass"))
    r = tracer.render(s, width=w, height=h, spp=512, seed=1, aovs=("object",))
    on = r.aovs["object"] == s.objects.index(o)
    assert on.sum() > 50
    assert r.image[on].mean() == pytest.approx(ref[on].mean(), rel=0.03)


@pytest.mark.parametrize("setup", ["generated_checker", "object_gradient_ramp", "position_math", "image_at_object",
                                   "procedural_roughness", "noise", "layer_weight", "fresnel", "voronoi",
                                   "wave_bands", "wave_rings", "magic", "curves", "brick", "hue_saturation",
                                   "mix_color"])
def test_node_programs_render_as_in_cycles(scene, tmp_path, setup):
    """Graphs node_chain.py cannot bake, compiled into node programs the core runs per shading
    point (addon/node_program.py, tracer/csrc/nodes.c), on the floor: a Checker Texture on its
    default Generated coordinates; Object coordinates through a Mapping node rotated about X into
    a radial Gradient and a three-stop ColorRamp; the Geometry node's Position through Separate XYZ,
    Math (sine, multiply) and Map Range into a Mix of two colours; an Image Texture looked up at
    scaled Object coordinates; a Gradient through Map Range into the Roughness (a float input); a
    Noise Texture's colour (fBM of detail 3.5, distorted) on its Generated coordinates; on the sphere,
    a MixRGB of two colours by a Layer Weight's Facing and by a Fresnel (they read the viewer's
    direction).
    Exported without a warning as a NodeTexture, the floor renders as Cycles renders it (8 x 6
    blocks each within 5 % + 0.01; before, each was the socket's default with a warning)."""
    tree, bsdf = _floor_material()
    n, link = tree.nodes, tree.links.new
    field, target = "base_color", bsdf.inputs["Base Color"]
    if setup == "generated_checker":
        tex = n.new("ShaderNodeTexChecker")
        tex.inputs["Scale"].default_value = 4.0
        tex.inputs["Color1"].default_value = (0.9, 0.2, 0.1, 1)
        tex.inputs["Color2"].default_value = (0.1, 0.2, 0.9, 1)
        out = tex.outputs["Color"]
    elif setup == "object_gradient_ramp":
        co, mapping, grad, ramp = (n.new(t) for t in ("ShaderNodeTexCoord", "ShaderNodeMapping",
                                                      "ShaderNodeTexGradient", "ShaderNodeValToRGB"))
        mapping.inputs["Rotation"].default_value = (math.radians(30), 0.0, math.radians(10))
        mapping.inputs["Scale"].default_value = (0.4, 0.5, 1.0)
        grad.gradient_type = "RADIAL"
        ramp.color_ramp.elements[0].color = (0.9, 0.1, 0.1, 1)
        ramp.color_ramp.elements[1].color = (0.1, 0.1, 0.9, 1)
        mid = ramp.color_ramp.elements.new(0.45)
        mid.color = (0.1, 0.9, 0.2, 1)
        link(co.outputs["Object"], mapping.inputs["Vector"])
        link(mapping.outputs["Vector"], grad.inputs["Vector"])
        link(grad.outputs["Fac"], ramp.inputs["Fac"])
        out = ramp.outputs["Color"]
    elif setup == "position_math":
        geo, sep, sine, mul, rng, mix = (n.new(t) for t in ("ShaderNodeNewGeometry", "ShaderNodeSeparateXYZ",
                                                            "ShaderNodeMath", "ShaderNodeMath", "ShaderNodeMapRange",
                                                            "ShaderNodeMix"))
        mul.operation, sine.operation = "MULTIPLY", "SINE"
        mul.inputs[1].default_value = 2.5
        rng.inputs["From Min"].default_value, rng.inputs["From Max"].default_value = -1.0, 1.0
        mix.data_type = "RGBA"
        sock = {i.identifier: i for i in mix.inputs}
        sock["A_Color"].default_value = (0.9, 0.8, 0.1, 1)
        sock["B_Color"].default_value = (0.1, 0.3, 0.8, 1)
        link(geo.outputs["Position"], sep.inputs["Vector"])
        link(sep.outputs["X"], mul.inputs[0])
        link(mul.outputs[0], sine.inputs[0])
        link(sine.outputs[0], rng.inputs["Value"])
        link(rng.outputs["Result"], sock["Factor_Float"])
        out = next(o for o in mix.outputs if o.identifier == "Result_Color")
    elif setup == "image_at_object":
        rgba = np.zeros((8, 8, 4), np.float32)
        rgba[..., 3] = 1
        rgba[:4, :4, 0] = rgba[4:, 4:, 1] = rgba[:4, 4:, 2] = 0.9
        co, vm, tex = n.new("ShaderNodeTexCoord"), n.new("ShaderNodeVectorMath"), n.new("ShaderNodeTexImage")
        vm.operation = "SCALE"
        vm.inputs["Scale"].default_value = 0.3
        tex.image = _image("quads", 8, 8, rgba, tmp_path)
        tex.interpolation = "Closest"
        link(co.outputs["Object"], vm.inputs[0])
        link(vm.outputs["Vector"], tex.inputs["Vector"])
        out = tex.outputs["Color"]
    elif setup in ("layer_weight", "fresnel"):
        # on the sphere, where the view's angle to the surface varies: a Mix of two colours by
        # the Layer Weight's Facing (blend 0.3), or by a Fresnel of IOR 1.8
        tree = bpy.data.materials["red"].node_tree
        bsdf = tree.nodes["Principled BSDF"]
        n, link = tree.nodes, tree.links.new
        target = bsdf.inputs["Base Color"]
        mix = n.new("ShaderNodeMixRGB")
        mix.inputs["Color1"].default_value = (0.9, 0.6, 0.1, 1)
        mix.inputs["Color2"].default_value = (0.1, 0.3, 0.9, 1)
        if setup == "layer_weight":
            lw = n.new("ShaderNodeLayerWeight")
            lw.inputs["Blend"].default_value = 0.3
            link(lw.outputs["Facing"], mix.inputs["Fac"])
        else:
            fr = n.new("ShaderNodeFresnel")
            fr.inputs["IOR"].default_value = 1.8
            link(fr.outputs["Fac"], mix.inputs["Fac"])
        out = mix.outputs["Color"]
    elif setup == "voronoi":
        # its cells' colours, mixed with its distance (Manhattan, randomness 0.8)
        tex, mix = n.new("ShaderNodeTexVoronoi"), n.new("ShaderNodeMixRGB")
        tex.inputs["Scale"].default_value = 4.0
        tex.inputs["Randomness"].default_value = 0.8
        tex.distance = "MANHATTAN"
        link(tex.outputs["Distance"], mix.inputs["Fac"])
        link(tex.outputs["Color"], mix.inputs["Color1"])
        mix.inputs["Color2"].default_value = (0.0, 0.0, 0.0, 1)
        out = mix.outputs["Color"]
    elif setup.startswith("wave"):
        # diagonal sine bands distorted by noise; spherical saw rings with a phase, into a ColorRamp
        tex, ramp = n.new("ShaderNodeTexWave"), n.new("ShaderNodeValToRGB")
        tex.inputs["Scale"].default_value = 1.5
        if setup == "wave_bands":
            tex.wave_type, tex.bands_direction, tex.wave_profile = "BANDS", "DIAGONAL", "SIN"
            tex.inputs["Distortion"].default_value = 3.0
            tex.inputs["Detail"].default_value = 2.0
        else:
            tex.wave_type, tex.rings_direction, tex.wave_profile = "RINGS", "SPHERICAL", "SAW"
            tex.inputs["Phase Offset"].default_value = 1.0
        ramp.color_ramp.elements[0].color = (0.9, 0.3, 0.1, 1)
        ramp.color_ramp.elements[1].color = (0.1, 0.4, 0.9, 1)
        link(tex.outputs["Fac"], ramp.inputs["Fac"])
        out = ramp.outputs["Color"]
    elif setup == "curves":
        # a ramped gradient's colour through RGB Curves: the combined curve lifted, red pulled down,
        # blue's end moved in to (0.8, 0.9)
        grad, ramp, curves = n.new("ShaderNodeTexGradient"), n.new("ShaderNodeValToRGB"), n.new("ShaderNodeRGBCurve")
        grad.inputs["Vector"].default_value = (0.0, 0.0, 0.0)
        ramp.color_ramp.elements[0].color = (0.1, 0.2, 0.6, 1)
        ramp.color_ramp.elements[1].color = (0.9, 0.7, 0.2, 1)
        m = curves.mapping
        m.curves[3].points.new(0.4, 0.6)
        m.curves[0].points.new(0.5, 0.25)
        m.curves[2].points[1].location = (0.8, 0.9)
        m.extend = "EXTRAPOLATED"
        m.update()
        co = n.new("ShaderNodeTexCoord")
        link(co.outputs["Generated"], grad.inputs["Vector"])
        link(grad.outputs["Fac"], ramp.inputs["Fac"])
        link(ramp.outputs["Color"], curves.inputs["Color"])
        out = curves.outputs["Color"]
    elif setup == "hue_saturation":
        # a Noise Texture's colour turned by Hue/Saturation (hue 0.3, saturation 1.6, value 0.8)
        tex, hs = n.new("ShaderNodeTexNoise"), n.new("ShaderNodeHueSaturation")
        tex.inputs["Scale"].default_value = 2.0
        hs.inputs["Hue"].default_value, hs.inputs["Saturation"].default_value = 0.3, 1.6
        hs.inputs["Value"].default_value, hs.inputs["Fac"].default_value = 0.8, 0.9
        link(tex.outputs["Color"], hs.inputs["Color"])
        out = hs.outputs["Color"]
    elif setup == "mix_color":
        # a Noise Texture's colour given a constant's hue and saturation (the Mix node's Color blend)
        tex, mix = n.new("ShaderNodeTexNoise"), n.new("ShaderNodeMix")
        mix.data_type, mix.blend_type = "RGBA", "COLOR"
        sock = {i.identifier: i for i in mix.inputs}
        sock["Factor_Float"].default_value = 0.8
        sock["B_Color"].default_value = (0.2, 0.5, 0.9, 1)
        link(tex.outputs["Color"], sock["A_Color"])
        out = next(o for o in mix.outputs if o.identifier == "Result_Color")
    elif setup == "brick":
        tex = n.new("ShaderNodeTexBrick")
        tex.inputs["Scale"].default_value = 1.5
        tex.inputs["Mortar Smooth"].default_value = 0.3
        tex.inputs["Bias"].default_value = 0.2
        tex.inputs["Color1"].default_value = (0.8, 0.3, 0.1, 1)
        tex.inputs["Color2"].default_value = (0.3, 0.6, 0.2, 1)
        tex.offset, tex.squash, tex.squash_frequency = 0.4, 0.7, 3
        out = tex.outputs["Color"]
    elif setup == "magic":
        tex = n.new("ShaderNodeTexMagic")
        tex.turbulence_depth = 4
        tex.inputs["Scale"].default_value = 2.0
        tex.inputs["Distortion"].default_value = 1.5
        out = tex.outputs["Color"]
    elif setup == "noise":
        tex = n.new("ShaderNodeTexNoise")
        tex.inputs["Scale"].default_value = 3.0
        tex.inputs["Detail"].default_value = 3.5
        tex.inputs["Distortion"].default_value = 0.4
        out = tex.outputs["Color"]
    else:
        grad, rng = n.new("ShaderNodeTexGradient"), n.new("ShaderNodeMapRange")
        rng.inputs["To Min"].default_value, rng.inputs["To Max"].default_value = 0.05, 0.9
        bsdf.inputs["Metallic"].default_value = 1.0
        link(grad.outputs["Fac"], rng.inputs["Value"])
        out, field, target = rng.outputs["Result"], "roughness", bsdf.inputs["Roughness"]
    link(out, target)
    s, ref = _exported_beside_cycles(scene)
    m = [o for o in s.objects if o.name == ("Sphere" if setup in ("layer_weight", "fresnel") else "Plane")][0].material
    assert isinstance(getattr(m, field), T.NodeTexture)
    r = tracer.render(s, width=80, height=60, spp=64, seed=1)
    _blocks_agree(r.image, ref, (10, 10), 0.05, 0.01)


def _exported_beside_cycles(scene, w=80, h=60):
    """Cycles' 64-spp render of the scene at w x h (Blackman-Harris 1.5, 8 bounces), then the
    scene exported for the tracer (no warning of anything not converted): (scene, Cycles' RGB)."""
    from validation import cycles
    cycles.configure(scene, w, h, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
    ref = cycles.render(scene, 64, seed=1)[0][..., :3]
    scene.render.engine = "TRACER"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert not [x for x in ctx.warnings if "not converted" in x], ctx.warnings
    return s, ref


@pytest.mark.parametrize("chain", ["multiply", "ramp", "separate_math", "group_invert", "constants"])
def test_node_chains_on_an_image_render_as_in_cycles(scene, tmp_path, chain):
    """Colour and value nodes between an Image Texture (or constants) and the floor's Principled
    Base Color, evaluated at export (addon/node_chain.py: the image baked through the chain, a
    constant chain folded): a Mix multiply, RGB to BW into a ColorRamp, Separate Color into a Math
    node, an Invert inside a node group, and RGB into Hue/Saturation.  The floor renders as Cycles
    renders it (blocks within 5 % + 0.01; before, the image was dropped and the material became its
    viewport colour)."""
    tree, bsdf = _floor_material()
    rgba = np.zeros((8, 8, 4), np.float32)
    rgba[..., 3] = 1
    rgba[:4, :4, 0] = rgba[4:, 4:, 1] = rgba[:4, 4:, 2] = 0.9
    rgba[4:, :4, :3] = 0.3
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = _image("quads", 8, 8, rgba, tmp_path)
    tex.interpolation = "Closest"
    uv = tree.nodes.new("ShaderNodeUVMap")
    mapping = tree.nodes.new("ShaderNodeMapping")
    mapping.inputs["Scale"].default_value = (3.0, 3.0, 1.0)
    tree.links.new(uv.outputs["UV"], mapping.inputs["Vector"])
    tree.links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
    link = lambda a, b: tree.links.new(a, b)
    if chain == "multiply":
        mix = tree.nodes.new("ShaderNodeMix")
        mix.data_type, mix.blend_type = "RGBA", "MULTIPLY"
        next(i for i in mix.inputs if i.identifier == "Factor_Float").default_value = 0.8
        next(i for i in mix.inputs if i.identifier == "B_Color").default_value = (0.4, 1.0, 0.6, 1)
        link(tex.outputs["Color"], next(i for i in mix.inputs if i.identifier == "A_Color"))
        link(next(o for o in mix.outputs if o.identifier == "Result_Color"), bsdf.inputs["Base Color"])
    elif chain == "ramp":
        bw = tree.nodes.new("ShaderNodeRGBToBW")
        ramp = tree.nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.elements[0].color = (0.05, 0.05, 0.3, 1)
        ramp.color_ramp.elements[1].color = (1.0, 0.5, 0.1, 1)
        ramp.color_ramp.elements[1].position = 0.5
        link(tex.outputs["Color"], bw.inputs["Color"])
        link(bw.outputs["Val"], ramp.inputs["Fac"])
        link(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    elif chain == "separate_math":
        sep = tree.nodes.new("ShaderNodeSeparateColor")
        math_ = tree.nodes.new("ShaderNodeMath")
        math_.operation, math_.use_clamp = "MULTIPLY_ADD", True
        math_.inputs[1].default_value, math_.inputs[2].default_value = 0.8, 0.1
        comb = tree.nodes.new("ShaderNodeCombineColor")
        comb.inputs["Green"].default_value, comb.inputs["Blue"].default_value = 0.2, 0.3
        link(tex.outputs["Color"], sep.inputs["Color"])
        link(sep.outputs["Red"], math_.inputs[0])
        link(math_.outputs[0], comb.inputs["Red"])
        link(comb.outputs["Color"], bsdf.inputs["Base Color"])
    elif chain == "group_invert":
        group = bpy.data.node_groups.new("inverter", "ShaderNodeTree")
        group.interface.new_socket("Color", in_out="INPUT", socket_type="NodeSocketColor")
        group.interface.new_socket("Color", in_out="OUTPUT", socket_type="NodeSocketColor")
        gi, go = group.nodes.new("NodeGroupInput"), group.nodes.new("NodeGroupOutput")
        inv = group.nodes.new("ShaderNodeInvert")
        inv.inputs["Fac"].default_value = 0.75
        group.links.new(gi.outputs[0], inv.inputs["Color"])
        group.links.new(inv.outputs["Color"], go.inputs[0])
        gnode = tree.nodes.new("ShaderNodeGroup")
        gnode.node_tree = group
        link(tex.outputs["Color"], gnode.inputs[0])
        link(gnode.outputs[0], bsdf.inputs["Base Color"])
    else:
        rgb = tree.nodes.new("ShaderNodeRGB")
        rgb.outputs[0].default_value = (0.8, 0.3, 0.1, 1)
        hs = tree.nodes.new("ShaderNodeHueSaturation")
        hs.inputs["Hue"].default_value, hs.inputs["Saturation"].default_value = 0.7, 0.8
        link(rgb.outputs[0], hs.inputs["Color"])
        link(hs.outputs["Color"], bsdf.inputs["Base Color"])
    w, h = 80, 60
    s, ref = _exported_beside_cycles(scene, w, h)
    base = [o for o in s.objects if o.name == "Plane"][0].material.base_color
    assert isinstance(base, tuple) if chain == "constants" else isinstance(base, T.ImageTexture)
    r = tracer.render(s, width=w, height=h, spp=64, seed=1)
    _blocks_agree(r.image, ref, (10, 10), 0.05, 0.01)


def _f12_passes(monkeypatch) -> dict:
    """The passes of F12's render result as the engine writes them (name -> (h, w, channels), top row
    first), filled in once bpy.ops.render.render() runs."""
    from addon import engine as eng
    seen = {}
    write = eng.TracerRenderEngine._write

    def spy(self, result, r, w, h):
        write(self, result, r, w, h)
        for p in result.layers[0].passes:
            a = np.empty(len(p.rect) * p.channels, np.float32)
            p.rect.foreach_get(a)
            seen[p.name] = a.reshape(h, w, p.channels)[::-1]
    monkeypatch.setattr(eng.TracerRenderEngine, "_write", spy)
    return seen


def test_depth_normal_and_denoising_data_passes_are_filled(scene, monkeypatch):
    """Depth, Normal and Cycles' Denoising Data passes (Denoising Normal and Albedo, what the
    compositor's Denoise node takes beside the image) are registered, in the render result and
    filled with the tracer's own AOVs of the same render (read back from the result's passes as
    F12 writes them: a multilayer EXR written by headless bpy 5.0 holds only Combined, so the file
    is not the check, and the compositor's Denoise node is not wired here)."""
    seen = _f12_passes(monkeypatch)
    layer = scene.view_layers[0]
    layer.use_pass_z = layer.use_pass_normal = True
    layer.cycles.denoising_store_passes = True
    scene.tracer.passes = 1
    bpy.ops.render.render()
    assert {"Combined", "Depth", "Normal", "Denoising Normal", "Denoising Albedo"} <= set(seen), sorted(seen)
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    r = tracer.render(s, aovs=("depth", "normal", "albedo"))
    assert np.allclose(seen["Denoising Albedo"], r.aovs["albedo"], atol=1e-5) and seen["Denoising Albedo"].max() > 0.5
    assert np.allclose(seen["Denoising Normal"], r.aovs["normal"], atol=1e-5)
    assert np.allclose(seen["Normal"], r.aovs["normal"], atol=1e-5)
    d = np.where(np.isfinite(r.aovs["depth"]), r.aovs["depth"], 1e10)
    assert np.allclose(seen["Depth"][..., 0], d, rtol=1e-5)


@pytest.mark.parametrize("node", ["principled", "emission"])
def test_a_textured_emission_renders_as_in_cycles(scene, tmp_path, node):
    """An Image Texture on the Principled BSDF's Emission Color (strength 3), or on an Emission
    shader's Color: the sphere emits the image (the area emitter's radiance times the texture; before,
    a linked emission colour was dropped without a word and the sphere emitted nothing), and
    renders as Cycles renders it (its mean within 3 %, blocks of the image within 5 % + 0.02).  With
    Closest interpolation: with Linear, on this 8 x 8 image the red-blue transition differs from
    Cycles' (the sphere's blue edge twice Cycles', the floor's blue light +33 %): an open finding
    about bilinear lookups of tiny images, not about emission."""
    from validation import cycles
    bpy.data.objects.remove(bpy.data.objects["Point"])       # the sphere lights the scene itself
    tree = bpy.data.materials["red"].node_tree
    bsdf = tree.nodes["Principled BSDF"]
    rgba = np.zeros((8, 8, 4), np.float32)
    rgba[..., 3] = 1
    rgba[:, :4, 0] = rgba[:, 4:, 2] = 1.0
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = _image("halves", 8, 8, rgba, tmp_path)
    tex.interpolation = "Closest"
    if node == "principled":
        tree.links.new(tex.outputs["Color"], bsdf.inputs["Emission Color"])
        bsdf.inputs["Emission Strength"].default_value = 3.0
    else:
        em = tree.nodes.new("ShaderNodeEmission")
        em.inputs["Strength"].default_value = 3.0
        tree.links.new(tex.outputs["Color"], em.inputs["Color"])
        tree.links.new(em.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    w, h = 40, 30
    cycles.configure(scene, w, h, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
    ref = cycles.render(scene, 256, seed=1)[0][..., :3]
    scene.render.engine = "TRACER"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert not [x for x in ctx.warnings if "not converted" in x], ctx.warnings
    o = [o for o in s.objects if o.name == "Sphere"][0]
    assert o.emitter is not None and isinstance(o.emitter.texture, T.ImageTexture)
    r = tracer.render(s, width=w, height=h, spp=256, seed=1, aovs=("object",))
    on = r.aovs["object"] == s.objects.index(o)
    assert r.image[on].mean() == pytest.approx(ref[on].mean(), rel=0.03)
    _blocks_agree(r.image, ref, (5, 5), 0.05, 0.02)


PANORAMAS = {
    "EQUIRECTANGULAR": dict(longitude_min=-1.0, longitude_max=2.0, latitude_min=-0.5, latitude_max=1.2),
    "EQUIANGULAR_CUBEMAP_FACE": {},
    "MIRRORBALL": {},
    "FISHEYE_EQUIDISTANT": dict(fisheye_fov=4.5),
    "FISHEYE_EQUISOLID": dict(fisheye_lens=6.0, fisheye_fov=4.0, sensor_fit="VERTICAL", sensor_height=20.0),
    "FISHEYE_LENS_POLYNOMIAL": dict(fisheye_polynomial_k1=-0.06, fisheye_fov=3.0),
    "CENTRAL_CYLINDRICAL": dict(central_cylindrical_range_u_min=-2.0, central_cylindrical_range_u_max=1.0,
                                central_cylindrical_range_v_min=-0.5, central_cylindrical_range_v_max=2.0,
                                central_cylindrical_radius=1.5),
}


@pytest.mark.parametrize("kind", sorted(PANORAMAS))
def test_panoramic_cameras_see_what_cycles_sees(scene, kind):
    """Each of Blender's panorama types (with other than default settings where it has any) exported
    as the scene format's panoramic camera: eight emitting cubes around a turned camera land where
    Cycles puts them (mean |ours - Cycles| < 0.01 of a 0.1-mean image, under 2 % of the pixels off by
    more than 0.1: the cubes' edges at 16 spp; a mirrored or turned projection is 0.1 and 20 %), and the
    pixels outside a fisheye's image stay black in both.  Before, every panorama was a perspective view."""
    from validation import cycles
    for o in list(bpy.data.objects):
        if o.type != "CAMERA":
            bpy.data.objects.remove(o)
    cubes = {(3, 0, 0): (1, 0, 0), (-3, 0, 0): (0, 1, 0), (0, 3, 0): (0, 0, 1), (0, -3, 0): (1, 1, 0),
             (0, 0, 3): (1, 1, 1), (0, 0, -3): (0, 1, 1), (2, 2, 1): (1, 0, 1), (-2, 1, -1): (0.5, 0.2, 0.1)}
    for loc, c in cubes.items():
        bpy.ops.mesh.primitive_cube_add(size=1.2, location=loc)
        m = bpy.data.materials.new(f"glow{loc}")
        m.use_nodes = True
        nt = m.node_tree
        nt.nodes.clear()
        e = nt.nodes.new("ShaderNodeEmission")
        e.inputs["Color"].default_value = (*c, 1)
        nt.links.new(e.outputs[0], nt.nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
        bpy.context.object.data.materials.append(m)
    scene.world = bpy.data.worlds.new("grey")
    scene.world.use_nodes = True
    scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.05, 0.05, 0.05, 1)
    cam = scene.camera
    cam.location = (0.2, 0.1, 0.3)
    cam.rotation_euler = (math.radians(80), math.radians(10), math.radians(30))
    cam.data.type, cam.data.panorama_type = "PANO", kind
    for k, v in PANORAMAS[kind].items():
        setattr(cam.data, k, v)
    w, h = 80, 60
    cycles.configure(scene, w, h, max_depth=2, pixel_filter=("BLACKMAN_HARRIS", 1.5))   # the engine's default
    ref = cycles.render(scene, 16, seed=1)[0][..., :3]
    scene.render.engine = "TRACER"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert isinstance(s.camera, T.PanoramicCamera) and s.camera.projection == kind.lower()
    assert not [x for x in ctx.warnings if "camera" in x], ctx.warnings
    r = tracer.render(s, width=w, height=h, spp=16, seed=1)
    d = np.abs(r.image - ref).mean(-1)
    assert d.mean() < 0.01 and (d > 0.1).mean() < 0.02, (d.mean(), (d > 0.1).mean())
    if kind in ("FISHEYE_EQUIDISTANT", "FISHEYE_EQUISOLID", "MIRRORBALL"):
        # outside the image circle, less the two pixels along its edge which the filter's 1.5-pixel
        # reach spreads our samples to (Cycles draws each sample's place from the filter instead)
        outside = ref.max(-1) == 0
        for _ in range(2):
            o = np.pad(outside, 1, constant_values=True)
            outside = o[1:-1, 1:-1] & o[:-2, 1:-1] & o[2:, 1:-1] & o[1:-1, :-2] & o[1:-1, 2:]
        assert outside.any() and np.all(r.image[outside] == 0)


@pytest.mark.parametrize("view, look, exposure, gamma", [
    ("AgX", "None", 0.0, 1.0), ("Filmic", "High Contrast", 0.7, 1.0), ("AgX", "AgX - Punchy", -0.5, 1.3),
    ("Standard", "None", 1.2, 0.8), ("Khronos PBR Neutral", "None", 0.0, 1.0)])
def test_the_clis_png_of_an_export_is_encoded_as_blender_saves_f12(scene, tmp_path, view, look, exposure, gamma):
    """Blender's Color Management (view transform, look, exposure, gamma) is exported, and the CLI's
    PNG of the saved scene is encoded as Blender encodes the F12 render it saves: within one 8-bit
    level everywhere (F12 and the CLI render the same linear pixels to 1e-3).  Before, the CLI wrote
    every PNG with the sRGB curve: AgX's differ by tens of levels."""
    from tracer.cli import main
    vs = scene.view_settings
    vs.view_transform, vs.look, vs.exposure, vs.gamma = view, look, exposure, gamma
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_depth = "8"
    scene.render.filepath = str(tmp_path / "f12.png")
    bpy.ops.render.render(write_still=True)
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    cm = s.render.color_management
    assert (cm.view, cm.look, cm.exposure, cm.gamma) == (view, look, pytest.approx(exposure), pytest.approx(gamma))
    tracer.save_scene(s, str(tmp_path / "s.json"))
    assert main(["render", str(tmp_path / "s.json"), "-o", str(tmp_path / "cli.png"), "--quiet"]) == 0
    f12, cli = _png(tmp_path / "f12.png"), _png(tmp_path / "cli.png")
    assert np.abs(f12 - cli).max() <= 1, np.abs(f12 - cli).max()
    if view != "Standard":      # the test can tell: the sRGB curve is far off
        srgb = tracer.imageio.to_srgb8(tracer.render(s).image * 2.0 ** exposure)
        assert np.abs(srgb.astype(int) - cli).max() > 10


def _png(path) -> np.ndarray:
    import OpenImageIO as oiio
    return oiio.ImageBuf(str(path)).get_pixels(oiio.UINT8)[..., :3].astype(int)


@pytest.mark.parametrize("ext, space", [("png", "sRGB"), ("png", "Linear Rec.2020"), ("png", "ACEScg"),
                                        ("png", "Display P3"), ("png", "Non-Color"), ("exr", "Linear Rec.709"),
                                        ("exr", "Linear Rec.2020"), ("exr", "sRGB")])
def test_an_image_in_any_colour_space_emits_as_in_cycles_in_f12_and_from_the_saved_scene(scene, tmp_path, ext, space):
    """An Image Texture in a colour space of Blender's configuration (byte or float file), on an Emission
    shader of a plane seen from above: our pixels equal Cycles' texel for texel (1 %), from the
    in-memory export and from the saved scene the CLI reads (which keeps the file where it decodes as
    Blender does and otherwise writes the converted pixels).  Before, a byte image in any space but
    sRGB was read as linear Rec.709 and a float file was kept whatever its space: Rec.2020 and ACEScg
    images rendered with the wrong primaries, silently."""
    from validation import cycles
    for o in list(bpy.data.objects):
        if o.type != "CAMERA":
            bpy.data.objects.remove(o)
    rgba = np.ones((4, 4, 4), np.float32)
    rgba[..., :3] = np.random.default_rng(7).random((4, 4, 3)) * 0.9 + 0.05
    img = _image("tex", 4, 4, rgba, tmp_path, ext=ext)
    img.colorspace_settings.name = space
    bpy.ops.mesh.primitive_plane_add(size=2)
    plane = bpy.context.object
    mat = bpy.data.materials.new("glow")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation = img, "Closest"
    e = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(tex.outputs["Color"], e.inputs["Color"])
    nt.links.new(e.outputs[0], nt.nodes.new("ShaderNodeOutputMaterial").inputs["Surface"])
    plane.data.materials.append(mat)
    cam = scene.camera
    cam.location, cam.rotation_euler = (0, 0, 5), (0, 0, 0)
    cam.data.type, cam.data.ortho_scale = "ORTHO", 2.0
    scene.world = bpy.data.worlds.new("black")
    scene.world.color = (0, 0, 0)
    w = h = 32
    cycles.configure(scene, w, h, max_depth=1)
    ref = cycles.render(scene, 4, seed=1)[0][..., :3]
    scene.render.engine = "TRACER"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert not [x for x in ctx.warnings if "colour space" in x], ctx.warnings
    tracer.save_scene(s, str(tmp_path / "s.json"))
    centres = lambda a: a[4::8, 4::8]           # one pixel inside each texel
    for sc in (s, tracer.load_scene(str(tmp_path / "s.json"))):
        ours = tracer.render(sc, width=w, height=h, spp=4, max_depth=1).image
        np.testing.assert_allclose(centres(ours), centres(ref), rtol=0.01, atol=2e-3)


def test_a_volume_only_material_renders_no_surface_as_in_cycles(scene):
    """A cube whose material has a Principled Volume and no Surface shader: Cycles renders its boundary
    as nothing (only the fog, which we do not convert, with one warning); so do we, the floor and
    sphere behind it unchanged, where the export used to be a solid grey cube."""
    from validation import cycles
    bpy.ops.mesh.primitive_cube_add(size=1.5, location=(0, -3, 1))
    mat = bpy.data.materials.new("fog")
    mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.remove(nt.nodes["Principled BSDF"])
    vol = nt.nodes.new("ShaderNodeVolumePrincipled")
    vol.inputs["Density"].default_value = 0.0            # an empty volume: Cycles' image is the scene behind
    nt.links.new(vol.outputs[0], nt.nodes["Material Output"].inputs["Volume"])
    bpy.context.object.data.materials.append(mat)
    w, h = 40, 30
    cycles.configure(scene, w, h, max_depth=8, pixel_filter=("BLACKMAN_HARRIS", 1.5))
    ref = cycles.render(scene, 64, seed=1)[0][..., :3]
    scene.render.engine = "TRACER"
    s, ctx = export_scene(bpy.context.evaluated_depsgraph_get())
    assert len([x for x in ctx.warnings if "Volume output" in x and "renders as nothing" in x]) == 1, ctx.warnings
    r = tracer.render(s, width=w, height=h, spp=64, seed=1)
    blocks = lambda a: a.reshape(6, 5, 8, 5, 3).mean((1, 3))
    assert np.abs(blocks(r.image) - blocks(ref)).max() < 0.05 * blocks(ref).max()


def test_the_cameras_clip_end_clips_as_in_cycles(scene):
    """Clip End was not exported: Cycles shows the world beyond it, we showed the scene.  With the
    camera's Clip End at 8 m the sphere (8.5 m away) and the floor's far half are clipped in both."""
    from validation import cycles
    scene.camera.data.clip_end = 8.0
    scene.world = bpy.data.worlds.new("sky")
    scene.world.color = (0.1, 0.2, 0.6)
    w, h = 40, 30
    cycles.configure(scene, w, h, max_depth=4, pixel_filter=("BLACKMAN_HARRIS", 1.5))
    ref = cycles.render(scene, 64, seed=1)[0][..., :3]
    scene.render.engine = "TRACER"
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    assert s.camera.far_clip == pytest.approx(8.0)
    r = tracer.render(s, width=w, height=h, spp=64, seed=1)
    blocks = lambda a: a.reshape(6, 5, 8, 5, 3).mean((1, 3))
    assert np.abs(blocks(r.image) - blocks(ref)).max() < 0.05 * blocks(ref).max() + 0.01
    unclipped = tracer.render(replace_camera(s, far_clip=0.0), width=w, height=h, spp=64, seed=1).image
    assert np.abs(blocks(unclipped) - blocks(ref)).max() > 0.1 * blocks(ref).max()


def replace_camera(s, **kw):
    from dataclasses import replace
    return replace(s, camera=replace(s.camera, **kw))


def _render_layers_outputs(scene) -> set:
    """The outputs a compositor's Render Layers node shows for the scene's engine and passes: a pass
    registered under Cycles' name is the node's built-in socket (a name of our own would be an extra
    socket that compositing set-ups made for Cycles do not use)."""
    ng = bpy.data.node_groups.new("passes", "CompositorNodeTree")
    try:
        return {o.name for o in ng.nodes.new("CompositorNodeRLayers").outputs if o.enabled}
    finally:
        bpy.data.node_groups.remove(ng)


def test_the_object_index_pass_holds_each_objects_pass_index(scene, monkeypatch):
    """View Layer > Passes > Object Index: registered under the engine and filled with the Pass Index
    (Object > Relations) of the object each pixel sees, 0 where none: the sphere's pixels 5, the
    floor's 2, from the tracer's own object AOV of the same render."""
    seen = _f12_passes(monkeypatch)
    bpy.data.objects["Sphere"].pass_index, bpy.data.objects["Plane"].pass_index = 5, 2
    scene.view_layers[0].use_pass_object_index = True
    scene.tracer.passes = 1
    bpy.ops.render.render()
    assert "Object Index" in seen, sorted(seen)
    assert "Object Index" in _render_layers_outputs(scene)      # the compositor's own socket, as with Cycles
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    assert {o.name: o.pass_index for o in s.objects if o.name in ("Sphere", "Plane")} == {"Sphere": 5, "Plane": 2}
    obj = tracer.render(s, aovs=("object",)).aovs["object"]
    obj = np.asarray(obj).astype(np.int64)
    want = np.array([o.pass_index for o in s.objects] + [0])[np.where(obj >= 0, obj, len(s.objects))]
    assert np.array_equal(seen["Object Index"][..., 0], want) and {0, 2, 5} <= set(np.unique(want))


def test_the_emit_and_env_passes_hold_the_emission_and_world_the_camera_sees(scene, monkeypatch):
    """View Layer > Passes > Light > Emission and Environment: registered under the engine and filled
    with the tracer's emission and environment AOVs of the same render (the sphere made emissive shows
    its emission there, the world its colour where the camera sees it, the floor neither)."""
    seen = _f12_passes(monkeypatch)
    bsdf = bpy.data.materials["red"].node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Emission Color"].default_value = (1.0, 0.5, 0.25, 1)
    bsdf.inputs["Emission Strength"].default_value = 2.0
    scene.world = bpy.data.worlds.new("sky")
    scene.world.use_nodes = True
    scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.1, 0.2, 0.4, 1)
    layer = scene.view_layers[0]
    layer.use_pass_emit = layer.use_pass_environment = True
    scene.tracer.passes = 1
    bpy.ops.render.render()
    assert {"Emission", "Environment"} <= set(seen), sorted(seen)
    assert {"Emission", "Environment"} <= _render_layers_outputs(scene)
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    r = tracer.render(s, aovs=("emission", "environment", "object"))
    assert np.allclose(seen["Emission"], r.aovs["emission"], atol=1e-5) and np.allclose(seen["Environment"], r.aovs["environment"], atol=1e-5)
    sphere = [i for i, o in enumerate(s.objects) if o.name == "Sphere"][0]
    assert np.allclose(seen["Emission"][r.aovs["object"] == sphere].max(0), (2.0, 1.0, 0.5), rtol=1e-3)
    assert np.allclose(seen["Environment"][r.aovs["object"] == -1].max(0), (0.1, 0.2, 0.4), rtol=1e-3)


def _cycles_pass(scene, name, spp):
    """One of Cycles' passes of the scene, read through the compositor (Render Layers' socket `name`
    to the group output): headless bpy writes only Combined to a file."""
    from validation import cycles
    ng = bpy.data.node_groups.new("pass", "CompositorNodeTree")
    ng.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
    rl, out = ng.nodes.new("CompositorNodeRLayers"), ng.nodes.new("NodeGroupOutput")
    ng.links.new(rl.outputs[name], out.inputs[0])
    scene.compositing_node_group, scene.render.use_compositing = ng, True
    try:
        return cycles.render(scene, spp, seed=1)[0][..., :3]
    finally:
        scene.compositing_node_group, scene.render.use_compositing = None, False
        bpy.data.node_groups.remove(ng)


@pytest.mark.parametrize("glass", [False, True])
def test_the_light_passes_are_cycles(scene, monkeypatch, glass):
    """View Layer > Passes > Light: Diffuse, Glossy and Transmission Direct, Indirect and Color,
    registered under Cycles' names (the compositor's own Render Layers sockets) and filled as Cycles
    fills them: the light divided by its colour.  The red Principled ball (or glass: Transmission 1,
    Roughness 0.2) and the floor, each renderer at 512 spp: every pass's mean over each object's inner
    pixels within 6 % + 0.003 of Cycles' (measured: within 4 %, the glossy colour 2-4 % below
    Cycles').  Under the glass ball the floor's indirect light is a caustic, estimated differently by
    the two (ours 0.010, Cycles 0.016 at 512 spp): not compared.  Both renderers use the one-pixel
    box here (validation.cycles.configure's): with a wider filter every pass is filtered as the image
    is, so an inner pixel of the glass ball takes a little of the floor's diffuse light and colour,
    whose quotient is the floor's.  The passes' sum, and their filtering, are
    tests/test_light_passes.py's."""
    from addon.engine import light_passes
    from tracer.result import divided_light_pass
    from validation import cycles
    passes = light_passes()
    bsdf = bpy.data.materials["red"].node_tree.nodes["Principled BSDF"]
    if glass:
        bsdf.inputs["Transmission Weight"].default_value, bsdf.inputs["Roughness"].default_value = 1.0, 0.2
    layer = scene.view_layers[0]
    for _, switch, _ in passes:
        setattr(layer, switch, True)
    w, h = 40, 30
    seen = _f12_passes(monkeypatch)
    scene.tracer.spp, scene.tracer.passes, scene.tracer.pixel_filter = 512, 1, "BOX"
    bpy.ops.render.render()
    assert {name for _, _, name in passes} <= set(seen) & _render_layers_outputs(scene), sorted(seen)
    s, _ = export_scene(bpy.context.evaluated_depsgraph_get())
    r = tracer.render(s, spp=512, aovs=tuple(a for a, _, _ in passes) + ("object",))
    for aov, _, name in passes:      # F12 wrote the tracer's own passes, divided as Cycles divides them
        want = r.aovs[aov] if aov.endswith("color") else divided_light_pass(r.aovs, aov)
        assert np.allclose(seen[name], want, rtol=1e-5, atol=1e-6), name
    obj = r.aovs["object"]
    names = [o.name for o in s.objects]
    cycles.configure(scene, w, h, max_depth=s.render.max_depth)
    for aov, _, name in passes:
        ref = _cycles_pass(scene, name, 512)
        for o in ("Sphere", "Plane"):
            if glass and o == "Plane" and aov == "diffuse_indirect":
                continue
            m = obj == names.index(o)
            m &= np.roll(m, 1, 0) & np.roll(m, -1, 0) & np.roll(m, 1, 1) & np.roll(m, -1, 1)
            ours, theirs = float(seen[name][m].mean()), float(ref[m].mean())
            assert abs(ours - theirs) <= 0.06 * abs(theirs) + 0.003, (name, o, ours, theirs)


def test_the_compositors_denoise_node_takes_our_image_albedo_and_normal_passes(tmp_path):
    """Blender 5.0's compositor (a node group, Render Layers -> Denoise -> Group Output) wired to
    our Image, Denoising Albedo and Denoising Normal passes: the passes are Render Layers outputs,
    the guided denoise differs from the unguided one (the guides arrive) and is the closer of the
    two to a 256-spp render, both closer than the noisy 2-spp image."""
    bpy.ops.wm.read_factory_settings(use_empty=False)
    addon.register()
    try:
        sc = bpy.context.scene
        sc.render.engine = "TRACER"
        sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = 160, 90, 100
        sc.tracer.spp, sc.tracer.use_denoising = 2, False
        sc.view_settings.view_transform = "Standard"
        sc.view_layers[0].cycles.denoising_store_passes = True
        ng = bpy.data.node_groups.new("comp", "CompositorNodeTree")
        ng.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
        sc.compositing_node_group = ng
        rl, dn, out = (ng.nodes.new(t) for t in ("CompositorNodeRLayers", "CompositorNodeDenoise", "NodeGroupOutput"))
        assert {"Denoising Albedo", "Denoising Normal"} <= {o.name for o in rl.outputs if o.enabled}
        ng.links.new(rl.outputs["Image"], dn.inputs["Image"])
        guides = [ng.links.new(rl.outputs["Denoising Albedo"], dn.inputs["Albedo"]),
                  ng.links.new(rl.outputs["Denoising Normal"], dn.inputs["Normal"])]
        ng.links.new(dn.outputs["Image"], out.inputs[0])

        def f12(name, compositing=True):
            sc.render.use_compositing = compositing
            return render_to_exr(sc, tmp_path / f"{name}.exr")
        guided = f12("guided")
        for link in guides:
            ng.links.remove(link)
        unguided = f12("unguided")
        noisy = f12("noisy", False)
        sc.tracer.spp = 256
        ref = f12("reference", False)
    finally:
        addon.unregister()
    rel = lambda x: float(np.mean((x - ref) ** 2 / (ref ** 2 + 1e-2)))
    assert np.abs(guided - unguided).max() > 1e-3
    assert rel(guided) < rel(unguided) < rel(noisy), (rel(guided), rel(unguided), rel(noisy))
