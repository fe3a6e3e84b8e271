"""Write the corpus's user-style Mitsuba 3 scenes (validation/mitsuba/wild/generated/): scenes of the
kinds people write by script or by hand, in their habits, not ours: thousands of spheres placed by
a loop, a point cloud as a sphere per point, emitters placed with `scale` and `lookat`, a rough-plastic
floor, a textured environment map, forward references to BSDFs and emitters defined later at the top
level, `<include>`, `<default>` and `$name`, a thin window pane and a null-BSDF shape.

    python -m validation.mitsuba.wild.generate          # rewrites generated/ (deterministic)

The files are committed; the corpus run (python -m validation mitsuba-wild) reads them unmodified."""
from __future__ import annotations

import math
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "generated")

SENSOR = """    <sensor type="perspective">
        <float name="fov" value="{fov}"/>
        <transform name="to_world">
            <lookat origin="{origin}" target="{target}" up="0, 0, 1"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="{w}"/>
            <integer name="height" value="{h}"/>
            <rfilter type="{rfilter}"/>
        </film>
    </sensor>
"""


def header(max_depth: int = 8, spp: int = 64) -> str:
    return (f'<scene version="3.0.0">\n    <default name="spp" value="{spp}"/>\n'
            f'    <integrator type="path"><integer name="max_depth" value="{max_depth}"/></integrator>\n')


def sensor(origin, target, fov=40, w=96, h=64, rfilter="box") -> str:
    f = lambda v: ", ".join(f"{x:g}" for x in v)
    return SENSOR.format(fov=fov, origin=f(origin), target=f(target), w=w, h=h, rfilter=rfilter)


def spheres_by_a_loop(rng) -> str:
    """2000 spheres on a floor, their colours and materials drawn by a loop, a rectangle light
    placed by scale + lookat, a dim constant sky."""
    s = header(6) + sensor((0, -9, 5), (0, 0, 0.3), fov=45)
    s += '    <bsdf type="diffuse" id="floor"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>\n'
    s += ('    <shape type="rectangle"><transform name="to_world"><scale value="8"/></transform>'
          '<ref id="floor"/></shape>\n')
    for i in range(2000):
        x, y = rng.uniform(-6, 6, 2)
        r = rng.uniform(0.05, 0.18)
        c = ", ".join(f"{v:.3f}" for v in rng.uniform(0.1, 0.9, 3))
        if i % 3 == 0:
            b = f'<bsdf type="roughplastic"><rgb name="diffuse_reflectance" value="{c}"/><float name="alpha" value="0.2"/></bsdf>'
        else:
            b = f'<bsdf type="diffuse"><rgb name="reflectance" value="{c}"/></bsdf>'
        s += (f'    <shape type="sphere"><point name="center" x="{x:.4f}" y="{y:.4f}" z="{r:.4f}"/>'
              f'<float name="radius" value="{r:.4f}"/>{b}</shape>\n')
    s += """    <shape type="rectangle">
        <transform name="to_world">
            <scale x="1.5" y="1.5"/>
            <lookat origin="3, -3, 6" target="0, 0, 0" up="0, 0, 1"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="30"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.15"/></emitter>
</scene>
"""
    return s


def point_cloud(rng) -> str:
    """A point cloud as a point-cloud renderer script writes it: one small sphere per point,
    placed by a translate, coloured by its position, over a big rough-plastic ground plane, lit by
    an area light placed by lookat and scaled, the sensor a 'larger' fov and a gaussian film."""
    s = header(6) + sensor((2.5, -3.0, 2.2), (0, 0, 0.4), fov=25, w=96, h=96, rfilter="gaussian")
    t = rng.uniform(0, 2 * math.pi, 1500)
    z = rng.uniform(-1, 1, 1500)
    pts = np.stack([np.sqrt(1 - z * z) * np.cos(t) * 0.5, np.sqrt(1 - z * z) * np.sin(t) * 0.5, z * 0.5 + 0.55], 1)
    for p in pts:
        c = np.clip(p * [1, 1, 1] + [0.5, 0.5, -0.05], 0.05, 0.95)
        s += (f'    <shape type="sphere"><float name="radius" value="0.02"/><transform name="to_world">'
              f'<translate x="{p[0]:.4f}" y="{p[1]:.4f}" z="{p[2]:.4f}"/></transform>'
              f'<bsdf type="diffuse"><rgb name="reflectance" value="{c[0]:.3f},{c[1]:.3f},{c[2]:.3f}"/></bsdf></shape>\n')
    s += """    <shape type="rectangle">
        <bsdf type="roughplastic">
            <rgb name="diffuse_reflectance" value="1"/>
            <float name="alpha" value="0.05"/>
            <float name="int_ior" value="1.46"/>
        </bsdf>
        <transform name="to_world"><scale x="10" y="10" z="1"/><translate z="0"/></transform>
    </shape>
    <shape type="rectangle">
        <transform name="to_world">
            <scale x="4" y="4" z="1"/>
            <lookat origin="-4, 4, 20" target="0, 0, 0" up="0, 0, 1"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="3"/></emitter>
    </shape>
    <emitter type="constant"><rgb name="radiance" value="0.2"/></emitter>
</scene>
"""
    return s


def roughplastic_floor() -> str:
    """The corpus's rough-plastic case: a GGX floor (alpha 0.05, int_ior 1.46, diffuse 1) under a
    square area light, a sphere standing on it."""
    return header(8) + sensor((0, -5, 2), (0, 0, 0.4), fov=35) + """    <shape type="rectangle">
        <transform name="to_world"><scale value="4"/></transform>
        <bsdf type="roughplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.05"/>
            <float name="int_ior" value="1.46"/>
            <rgb name="diffuse_reflectance" value="1"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0" y="0" z="0.5"/><float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.2"/></bsdf>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.6"/><rotate x="1" angle="180"/><translate z="2.5"/></transform>
        <emitter type="area"><rgb name="radiance" value="12"/></emitter>
    </shape>
</scene>
"""


def envmap_image(path: str) -> None:
    """A small equirectangular sky: a blue gradient and a bright sun blob."""
    import tracer
    h, w = 32, 64
    v, u = np.mgrid[0:h, 0:w]
    theta = (v + 0.5) / h * math.pi
    sky = np.stack([0.3 + 0.2 * np.cos(theta), 0.4 + 0.2 * np.cos(theta), 0.8 + 0.1 * np.cos(theta)], -1)
    sky[theta > math.pi / 2] *= 0.3
    d = (u - 20) ** 2 + (v - 9) ** 2
    sky[d < 4] = (40.0, 36.0, 30.0)
    tracer.write_exr(path, sky.astype(np.float32))


def textured_envmap() -> str:
    """Metal, glass and rough spheres under an image environment (scale, a rotation of the map)."""
    return header(8) + sensor((0, -6, 1.5), (0, 0, 0.5), fov=35) + """    <emitter type="envmap">
        <string name="filename" value="sky.exr"/>
        <float name="scale" value="1.5"/>
        <transform name="to_world"><rotate x="1" angle="90"/><rotate z="1" angle="30"/></transform>
    </emitter>
    <shape type="sphere"><point name="center" x="-1.2" y="0" z="0.5"/><float name="radius" value="0.5"/>
        <bsdf type="conductor"><string name="material" value="Au"/></bsdf></shape>
    <shape type="sphere"><point name="center" x="0" y="0" z="0.5"/><float name="radius" value="0.5"/>
        <bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf></shape>
    <shape type="sphere"><point name="center" x="1.2" y="0" z="0.5"/><float name="radius" value="0.5"/>
        <bsdf type="roughconductor"><string name="material" value="Cu"/><float name="alpha" value="0.2"/></bsdf></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf></shape>
</scene>
"""


def forward_references() -> str:
    """Shapes that name BSDFs and an area emitter defined further down at the top level, a BSDF
    from an included file, the sample count and a colour from <default> and $name."""
    return ('<scene version="3.0.0">\n    <default name="spp" value="64"/>\n'
            '    <default name="wall" value="0.7, 0.7, 0.7"/>\n'
            '    <integrator type="path"><integer name="max_depth" value="8"/></integrator>\n'
            + sensor((0, -4.5, 1), (0, 0, 1), fov=45, w=64, h=64) + """    <shape type="rectangle">
        <transform name="to_world"><scale value="2"/></transform>
        <ref id="walls"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="2"/><rotate x="1" angle="90"/><translate y="2" z="1"/></transform>
        <ref id="walls"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.5" y="0.3" z="0.45"/><float name="radius" value="0.45"/>
        <ref id="orange"/>
    </shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="180"/><translate z="2.4"/></transform>
        <ref id="lamp"/>
        <ref id="black"/>
    </shape>
    <include filename="include/materials.xml"/>
    <bsdf type="diffuse" id="walls"><rgb name="reflectance" value="$wall"/></bsdf>
    <bsdf type="diffuse" id="black"><rgb name="reflectance" value="0"/></bsdf>
    <emitter type="area" id="lamp"><rgb name="radiance" value="15"/></emitter>
</scene>
""")


INCLUDED = """<scene version="3.0.0">
    <bsdf type="roughplastic" id="orange">
        <rgb name="diffuse_reflectance" value="0.8, 0.35, 0.1"/>
        <float name="alpha" value="0.15"/>
    </bsdf>
</scene>
"""


def thin_pane_and_null() -> str:
    """A thin window pane (thindielectric) between the camera and a red sphere, and a null-BSDF sphere
    (an invisible surface) in the light's path."""
    return header(8) + sensor((0, -5, 1.2), (0, 0, 0.5), fov=35) + """    <shape type="rectangle">
        <transform name="to_world"><scale x="1.2" y="0.8"/><rotate x="1" angle="80"/><translate y="-1.5" z="0.7"/></transform>
        <bsdf type="thindielectric"><float name="int_ior" value="1.52"/></bsdf>
    </shape>
    <shape type="sphere"><point name="center" x="0" y="0.5" z="0.5"/><float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.1, 0.1"/></bsdf></shape>
    <shape type="sphere"><point name="center" x="1.2" y="0" z="0.6"/><float name="radius" value="0.4"/>
        <bsdf type="null"/></shape>
    <shape type="rectangle"><transform name="to_world"><scale value="4"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf></shape>
    <emitter type="point"><point name="position" x="2" y="-2" z="3"/><rgb name="intensity" value="25"/></emitter>
    <emitter type="constant"><rgb name="radiance" value="0.3"/></emitter>
</scene>
"""


def main() -> int:
    rng = np.random.default_rng(2026)
    os.makedirs(os.path.join(OUT, "include"), exist_ok=True)
    files = {"spheres_by_a_loop.xml": spheres_by_a_loop(rng), "point_cloud.xml": point_cloud(rng),
             "roughplastic_floor.xml": roughplastic_floor(), "textured_envmap.xml": textured_envmap(),
             "forward_references.xml": forward_references(), "include/materials.xml": INCLUDED,
             "thin_pane_and_null.xml": thin_pane_and_null()}
    for name, text in files.items():
        with open(os.path.join(OUT, name), "w") as f:
            f.write(text)
    envmap_image(os.path.join(OUT, "sky.exr"))
    print("wrote", OUT)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
