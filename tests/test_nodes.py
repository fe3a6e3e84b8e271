"""Shader node programs (tracer/csrc/nodes.c, the scene format's NodeTexture): each op against
Cycles' formula written here in numpy, evaluated by the C core at hit points given directly
(_core.surface_texture_probe), the inputs the program reads from the hit, the file round trip, and
bad programs refused by the loader and by the core.  Blender's graphs through the exporter,
against Cycles: tests/test_addon.py."""
import math

import numpy as np
import pytest

import tracer
from tracer import _core
from tracer.scene import load_scene, save_scene
from tracer.scene import types as T
from tracer.scene.errors import SceneError
from tracer.scene.loader import validate_scene
from tracer.scene.pack import pack_scene

RNG = np.random.default_rng(7)
N = 400


def op(name, inputs=(), variant="", params=(), texture=None, table=()):
    return T.NodeOp(op=name, variant=variant, inputs=list(inputs), params=list(params), texture=texture,
                    table=list(table))


def probe(tex, p, n=None, uv=None, transform=T.IDENTITY):
    """The texture on a sphere's material at hit points p (normals n, texture coordinates uv)."""
    sc = T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=tex),
                                   transform=transform)], render=T.RenderSettings(integrator="path"))
    c = tracer.compile_scene(sc)
    p = np.ascontiguousarray(p, float).reshape(-1, 3)
    n = np.ascontiguousarray(np.zeros_like(p) if n is None else n, float).reshape(-1, 3)
    uv = np.ascontiguousarray(np.zeros((len(p), 2)) if uv is None else uv, float).reshape(-1, 2)
    out = np.empty((len(p), 3))
    _core.surface_texture_probe(c.handle, 0, p, n, uv, out)
    return out


def abc_program(*rows):
    """rows read a = p.x (row 1), b = p.y (row 2), c = p.z (row 3) of the hit's position (row 0)."""
    head = [op("input", variant="position"), op("separate", [0], "x"), op("separate", [0], "y"),
            op("separate", [0], "z")]
    return T.NodeTexture(ops=head + list(rows))


def safe_div(a, b):
    return np.where(b != 0, a / np.where(b != 0, b, 1), 0.0)


def smoothmin(a, b, c):
    h = np.where(c != 0, np.maximum(c - np.abs(a - b), 0) / np.where(c != 0, c, 1), 0.0)
    return np.minimum(a, b) - h ** 3 * c / 6


def wrap(a, b, c):
    r = b - c
    return np.where(r != 0, a - r * np.floor((a - c) / np.where(r != 0, r, 1)), c)


def fract(a):
    return a - np.floor(a)


# Cycles' svm_math (kernel/svm/math_util.h), a, b, c the node's three values
MATH = {
    "add": lambda a, b, c: a + b, "subtract": lambda a, b, c: a - b, "multiply": lambda a, b, c: a * b,
    "divide": lambda a, b, c: safe_div(a, b), "multiply_add": lambda a, b, c: a * b + c,
    "power": lambda a, b, c: np.where((a < 0) & (b != np.floor(b)), 0.0, np.power(np.abs(a), b) *
                                      np.where((a < 0) & (np.mod(b, 2) == 1), -1.0, 1.0)),
    "logarithm": lambda a, b, c: np.where((a > 0) & (b > 0), safe_div(np.log(np.abs(a) + (a <= 0)),
                                                                      np.log(np.abs(b) + (b <= 0))), 0.0),
    "sqrt": lambda a, b, c: np.sqrt(np.maximum(a, 0)),
    "inverse_sqrt": lambda a, b, c: np.where(a > 0, 1 / np.sqrt(np.where(a > 0, a, 1)), 0.0),
    "absolute": lambda a, b, c: np.abs(a), "exponent": lambda a, b, c: np.exp(a),
    "minimum": lambda a, b, c: np.minimum(a, b), "maximum": lambda a, b, c: np.maximum(a, b),
    "less_than": lambda a, b, c: (a < b) * 1.0, "greater_than": lambda a, b, c: (a > b) * 1.0,
    "sign": lambda a, b, c: np.sign(a), "compare": lambda a, b, c: (np.abs(a - b) <= np.maximum(c, 1e-5)) * 1.0,
    "smooth_min": smoothmin, "smooth_max": lambda a, b, c: -smoothmin(-a, -b, c),
    "round": lambda a, b, c: np.floor(a + 0.5), "floor": lambda a, b, c: np.floor(a),
    "ceil": lambda a, b, c: np.ceil(a), "trunc": lambda a, b, c: np.trunc(a), "fract": lambda a, b, c: fract(a),
    "modulo": lambda a, b, c: np.where(b != 0, np.fmod(a, np.where(b != 0, b, 1)), 0.0),
    "floored_modulo": lambda a, b, c: np.where(b != 0, a - np.floor(safe_div(a, b)) * b, 0.0),
    "wrap": wrap, "snap": lambda a, b, c: np.floor(safe_div(a, b)) * b,
    "pingpong": lambda a, b, c: np.where(b != 0, np.abs(fract(safe_div(a - b, 2 * b)) * 2 * b - b), 0.0),
    "sine": lambda a, b, c: np.sin(a), "cosine": lambda a, b, c: np.cos(a), "tangent": lambda a, b, c: np.tan(a),
    "arcsine": lambda a, b, c: np.arcsin(np.clip(a, -1, 1)), "arccosine": lambda a, b, c: np.arccos(np.clip(a, -1, 1)),
    "arctangent": lambda a, b, c: np.arctan(a), "arctan2": lambda a, b, c: np.arctan2(a, b),
    "sinh": lambda a, b, c: np.sinh(a), "cosh": lambda a, b, c: np.cosh(a), "tanh": lambda a, b, c: np.tanh(a),
    "radians": lambda a, b, c: a * math.pi / 180, "degrees": lambda a, b, c: a * 180 / math.pi,
}


def test_the_formats_variants_are_the_cores_enums():
    """The scene format lists each op's variants (textures.py); the C core numbers them (nodes.h):
    the same names in the same order, and the same ops."""
    names = {"input": "node_input", "math": "math", "vector_math": "vector_math", "mix": "blend",
             "map_range": "map_range", "transform": "node_transform", "gradient": "gradient"}
    for op_name, enum in names.items():
        assert _core.ENUMS[enum] == {v: i for i, v in enumerate(T.NODE_VARIANTS[op_name])}, op_name
    assert set(_core.ENUMS["node_op"]) == set(T.NODE_OPS) | {"data"}
    assert set(MATH) == set(T.NODE_VARIANTS["math"])


def _abc():
    p = RNG.uniform(-3, 3, (N, 3))
    p[::7, 1] = 0.0                       # the divisions', logarithms' and modulos' zero cases
    p[::11, 0] = -p[::11, 0]
    p[::13, 1] = np.round(p[::13, 1])     # powers of negative numbers to whole exponents
    return p


@pytest.mark.parametrize("name", sorted(MATH))
def test_each_math_operation_is_cycles(name):
    p = _abc()
    a, b, c = p.T
    got = probe(abc_program(op("math", [1, 2, 3], name)), p)
    with np.errstate(all="ignore"):
        want = MATH[name](a, b, c)
    ok = np.isfinite(want) & (np.abs(want) < 1e6)
    np.testing.assert_allclose(got[ok, 0], want[ok], rtol=1e-9, atol=1e-9)
    assert (got[:, 0] == got[:, 1]).all() and (got[:, 0] == got[:, 2]).all()     # a float: (f, f, f)
    clamped = probe(abc_program(op("math", [1, 2, 3], name, params=[1.0])), p)
    np.testing.assert_allclose(clamped[ok, 0], np.clip(want[ok], 0, 1), rtol=1e-9, atol=1e-9)


VMATH = {
    "add": lambda a, b, s: a + b, "subtract": lambda a, b, s: a - b, "multiply": lambda a, b, s: a * b,
    "divide": lambda a, b, s: safe_div(a, b), "cross_product": lambda a, b, s: np.cross(a, b),
    "project": lambda a, b, s: b * safe_div((a * b).sum(1), (b * b).sum(1))[:, None],
    "reflect": lambda a, b, s: a - 2 * (a * (bn := b / np.linalg.norm(b, axis=1, keepdims=True))).sum(1)[:, None] * bn,
    "dot_product": lambda a, b, s: np.repeat((a * b).sum(1)[:, None], 3, 1),
    "distance": lambda a, b, s: np.repeat(np.linalg.norm(a - b, axis=1)[:, None], 3, 1),
    "length": lambda a, b, s: np.repeat(np.linalg.norm(a, axis=1)[:, None], 3, 1),
    "scale": lambda a, b, s: a * s[:, None], "normalize": lambda a, b, s: a / np.linalg.norm(a, axis=1, keepdims=True),
    "snap": lambda a, b, s: np.floor(safe_div(a, b)) * b, "floor": lambda a, b, s: np.floor(a),
    "ceil": lambda a, b, s: np.ceil(a), "fraction": lambda a, b, s: fract(a), "absolute": lambda a, b, s: np.abs(a),
    "minimum": lambda a, b, s: np.minimum(a, b), "maximum": lambda a, b, s: np.maximum(a, b),
    "modulo": lambda a, b, s: np.where(b != 0, np.fmod(a, np.where(b != 0, b, 1)), 0.0),
    "sine": lambda a, b, s: np.sin(a), "cosine": lambda a, b, s: np.cos(a), "tangent": lambda a, b, s: np.tan(a),
}


@pytest.mark.parametrize("name", sorted(VMATH))
def test_each_vector_math_operation_is_cycles(name):
    """Vectors from the hit: a = the position, b = the normal (its raw value), the scale = u."""
    p, n = RNG.uniform(-3, 3, (N, 3)), RNG.uniform(-2, 2, (N, 3))
    uv = RNG.uniform(-2, 2, (N, 2))
    prog = T.NodeTexture(ops=[op("input", variant="position"), op("input", variant="normal"), op("input", variant="uv"),
                              op("vector_math", [0, 1, 2], name)])
    got = probe(prog, p, n, uv)
    np.testing.assert_allclose(got, VMATH[name](p, n, uv[:, 0]), rtol=1e-9, atol=1e-9)


def blend_ref(mode, t, a, b):
    tm = 1 - t
    with np.errstate(all="ignore"):
        return {
            "mix": tm * a + t * b, "add": a + t * b, "multiply": a * (tm + t * b), "subtract": a - t * b,
            "screen": 1 - (tm + t * (1 - b)) * (1 - a), "divide": np.where(b != 0, tm * a + t * a / np.where(b != 0, b, 1), a),
            "difference": tm * a + t * np.abs(a - b), "exclusion": np.maximum(tm * a + t * (a + b - 2 * a * b), 0),
            "darken": tm * a + t * np.minimum(a, b), "lighten": tm * a + t * np.maximum(a, b),
            "overlay": np.where(a < 0.5, a * (tm + 2 * t * b), 1 - (tm + 2 * t * (1 - b)) * (1 - a)),
            "dodge": np.where(a == 0, a, np.where(1 - t * b <= 0, 1.0, np.minimum(a / (1 - t * b), 1.0))),
            "burn": np.where(tm + t * b <= 0, 0.0, np.clip(1 - (1 - a) / (tm + t * b), 0, 1)),
            "soft_light": tm * a + t * ((1 - a) * b * a + a * (1 - (1 - b) * (1 - a))),
            "linear_light": a + t * (2 * b - 1)}.get(mode)


def _hsv_blend(mode, t, a, b):
    """Cycles' svm_mix_hue / _saturation / _value / _color, row by row with colorsys."""
    import colorsys
    out = []
    for tt, x, y in zip(np.broadcast_to(t, (len(a), 1))[:, 0], a, b):
        h1, h2 = colorsys.rgb_to_hsv(*x), colorsys.rgb_to_hsv(*y)
        if mode == "hue":
            c = x if h2[1] == 0 else (1 - tt) * x + tt * np.array(colorsys.hsv_to_rgb(h2[0], h1[1], h1[2]))
        elif mode == "saturation":
            c = x if h1[1] == 0 else colorsys.hsv_to_rgb(h1[0], (1 - tt) * h1[1] + tt * h2[1], h1[2])
        elif mode == "value":
            c = colorsys.hsv_to_rgb(h1[0], h1[1], (1 - tt) * h1[2] + tt * h2[2])
        else:
            c = x if h2[1] == 0 else (1 - tt) * x + tt * np.array(colorsys.hsv_to_rgb(h2[0], h2[1], h1[2]))
        out.append(c)
    return np.array(out, float)


@pytest.mark.parametrize("mode", T.NODE_VARIANTS["mix"])
def test_each_blend_mode_is_cycles(mode):
    """Mix: the factor u (clamped, or not), colour A the position, B the normal; the result clamped."""
    p, n = RNG.uniform(-0.2, 1.2, (N, 3)), RNG.uniform(-0.2, 1.2, (N, 3))
    if mode in ("hue", "saturation", "value", "color"):    # (colours: HSV of positive values)
        p, n = np.abs(p), np.abs(n)
        p[::7], n[::5] = p[::7, :1], n[::5, :1]         # greys: no saturation
    uv = RNG.uniform(-0.3, 1.3, (N, 2))
    for clamp_fac in (0.0, 1.0):
        for clamp_res in (0.0, 1.0):
            prog = T.NodeTexture(ops=[op("input", variant="uv"), op("input", variant="position"),
                                      op("input", variant="normal"),
                                      op("mix", [0, 1, 2], mode, params=[clamp_fac, clamp_res])])
            got = probe(prog, p, n, uv)
            t = uv[:, :1] if not clamp_fac else np.clip(uv[:, :1], 0, 1)
            want = blend_ref(mode, t, p, n)
            if want is None:
                want = _hsv_blend(mode, t, p, n)
            want = np.clip(want, 0, 1) if clamp_res else want
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9, err_msg=f"{mode} {clamp_fac} {clamp_res}")


def smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0, 1)
    return np.where(x <= e0, 0.0, np.where(x >= e1, 1.0, t * t * (3 - 2 * t)))


def test_map_range_clamp_combine_invert_and_rgb_to_bw_are_cycles():
    p = _abc()
    a, b, c = p.T
    lo, hi = np.full(N, -1.0), np.full(N, 2.0)
    head = abc_program().ops + [op("value", params=[-1.0] * 3), op("value", params=[2.0] * 3),
                                op("value", params=[0.5] * 3), op("value", params=[4.0] * 3)]   # rows 4-7
    for variant, clamp in (("linear", 0.0), ("linear", 1.0), ("stepped", 1.0), ("smoothstep", 0.0),
                           ("smootherstep", 0.0)):
        got = probe(T.NodeTexture(ops=head + [op("map_range", [1, 4, 5, 6, 7], variant, params=[clamp, 3.0])]), p)[:, 0]
        f = (a - lo) / (hi - lo)
        if variant == "stepped":
            f = np.floor(f * 4) / 3
        elif variant == "smoothstep":
            f = smoothstep(lo, hi, a)
        elif variant == "smootherstep":
            t = np.clip(f, 0, 1)
            f = t ** 3 * (t * (6 * t - 15) + 10)
        want = 0.5 + f * 3.5
        if clamp and variant in ("linear", "stepped"):
            want = np.clip(want, 0.5, 4.0)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9, err_msg=variant)
    got = probe(T.NodeTexture(ops=head + [op("clamp", [1, 2, 3], "minmax")]), p)[:, 0]
    np.testing.assert_allclose(got, np.minimum(np.maximum(a, b), c))
    got = probe(T.NodeTexture(ops=head + [op("clamp", [1, 2, 3], "range")]), p)[:, 0]
    np.testing.assert_allclose(got, np.minimum(np.maximum(a, np.minimum(b, c)), np.maximum(b, c)))
    got = probe(T.NodeTexture(ops=head + [op("combine", [3, 1, 2])]), p)
    np.testing.assert_allclose(got, np.c_[c, a, b])
    got = probe(T.NodeTexture(ops=head + [op("input", variant="normal"), op("invert", [1, 8])]), p, p[::-1])
    np.testing.assert_allclose(got, p[::-1] + a[:, None] * (1 - 2 * p[::-1]))
    got = probe(T.NodeTexture(ops=[op("input", variant="position"), op("rgb_to_bw", [0])]), p)
    np.testing.assert_allclose(got[:, 0], p @ [0.2126, 0.7152, 0.0722])


def test_the_inputs_are_the_hits():
    """uv, position, normal as given; object: the position through the object's inverse transform."""
    p, n, uv = RNG.uniform(-3, 3, (N, 3)), RNG.uniform(-1, 1, (N, 3)), RNG.uniform(0, 1, (N, 2))
    M = np.array([[0, -2, 0, 1], [2, 0, 0, 2], [0, 0, 2, 3], [0, 0, 0, 1.0]])
    for variant, want in (("uv", np.c_[uv, np.zeros(N)]), ("position", p), ("normal", n),
                          ("object", (p - M[:3, 3]) @ np.linalg.inv(M[:3, :3]).T)):
        got = probe(T.NodeTexture(ops=[op("input", variant=variant)]), p, n, uv, transform=tuple(M.ravel()))
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12, err_msg=variant)


def test_transform_gradient_checker_and_ramp_are_cycles():
    p = RNG.uniform(-1.5, 1.5, (N, 3))
    A = RNG.normal(size=(3, 4))
    for variant in ("point", "vector", "normal"):
        got = probe(T.NodeTexture(ops=[op("input", variant="position"),
                                       op("transform", [0], variant, params=A.ravel())]), p)
        want = p @ A[:, :3].T + (A[:, 3] if variant == "point" else 0)
        if variant == "normal":
            want = want / np.linalg.norm(want, axis=1, keepdims=True)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    x, y = p[:, 0], p[:, 1]
    r = np.linalg.norm(p, axis=1)
    grads = {"linear": x, "quadratic": np.maximum(x, 0) ** 2,
             "easing": 3 * np.clip(x, 0, 1) ** 2 - 2 * np.clip(x, 0, 1) ** 3, "diagonal": (x + y) / 2,
             "radial": np.arctan2(y, x) / (2 * np.pi) + 0.5, "quadratic_sphere": np.maximum(0.999999 - r, 0) ** 2,
             "spherical": np.maximum(0.999999 - r, 0)}
    for kind, want in grads.items():
        got = probe(T.NodeTexture(ops=[op("input", variant="position"), op("gradient", [0], kind)]), p)
        np.testing.assert_allclose(got[:, 0], np.clip(want, 0, 1), rtol=1e-12, atol=1e-12, err_msg=kind)
    # checker: scale 3, colours (1, 0, 0) and (0, 0, 1); Cycles nudges the point off the cells' faces
    chk = [op("input", variant="position"), op("value", params=[1, 0, 0]), op("value", params=[0, 0, 1]),
           op("value", params=[3, 3, 3])]
    q = (p * 3 + 1e-6) * 0.999999
    xi, yi, zi = (np.abs(np.floor(q[:, k])).astype(int) for k in range(3))
    fac = np.where(((xi % 2) == (yi % 2)) == (zi % 2), 1.0, 0.0)
    got = probe(T.NodeTexture(ops=chk + [op("checker", [0, 1, 2, 3], "fac")]), p)
    np.testing.assert_array_equal(got[:, 0], fac)
    got = probe(T.NodeTexture(ops=chk + [op("checker", [0, 1, 2, 3])]), p)
    np.testing.assert_array_equal(got, np.where(fac[:, None] == 1, [1, 0, 0], [0, 0, 1]))
    assert 0.3 < fac.mean() < 0.7
    # ramp: Cycles' table lookup, interpolated or constant, the colour or the alpha
    table = RNG.uniform(0, 1, (256, 4))
    for variant in ("linear", "constant"):
        for alpha in (0.0, 1.0):
            got = probe(T.NodeTexture(ops=[op("input", variant="position"),
                                           op("ramp", [0], variant, params=[alpha], table=table.ravel())]), p)
            f = np.clip(p[:, 0], 0, 1) * 255
            i = f.astype(int)
            t = (f - i)[:, None]
            want = table[i] if variant == "constant" else table[i] * (1 - t) + table[np.minimum(i + 1, 255)] * t
            want = np.where(t > 0, want, table[i]) if variant == "linear" else want
            want = np.repeat(want[:, 3:], 3, 1) if alpha else want[:, :3]
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_image_lookups_at_computed_coordinates_and_textures_at_the_hit():
    px = RNG.uniform(0, 1, (8, 16, 3)).astype(np.float32)
    img = T.ImageTexture(pixels=px, filter="nearest")
    uv = RNG.uniform(0, 1, (N, 2))
    p = np.c_[uv[:, ::-1], np.zeros(N)]                  # the image looked up at (p.y, p.x): uv swapped
    prog = T.NodeTexture(ops=[op("input", variant="position"), op("separate", [0], "y"), op("separate", [0], "x"),
                              op("value"), op("combine", [1, 2, 3]), op("image", [4], texture=img)])
    got = probe(prog, p)
    np.testing.assert_allclose(got, probe(img, p, uv=uv), rtol=1e-7)
    chk = T.CheckerTexture(scale=(4.0, 4.0))
    got = probe(T.NodeTexture(ops=[op("texture", texture=chk), op("invert", [0, 0])]), p, uv=uv)
    base = probe(chk, p, uv=uv)
    np.testing.assert_allclose(got, base + base[:, :1] * (1 - 2 * base))


def test_a_program_survives_the_file_and_renders_the_same(tmp_path):
    prog = T.NodeTexture(ops=[op("input", variant="object"), op("value", params=[2, 2, 2]),
                              op("value", params=[0.2, 0.2, 0.2]), op("checker", [0, 1, 2, 1], "fac"),
                              op("ramp", [3], "linear", table=np.linspace(0, 1, 1024))])
    sc = T.Scene(camera=T.PerspectiveCamera(position=(0, -4, 0), look_at=(0, 0, 0)),
                 objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=prog))],
                 lights=[T.PointLight(position=(2, -3, 2), intensity=20.0)], render=T.RenderSettings(integrator="path"))
    save_scene(sc, str(tmp_path / "n.json"))
    back = load_scene(str(tmp_path / "n.json"))
    a = tracer.render(sc, width=24, height=24, spp=2).image
    b = tracer.render(back, width=24, height=24, spp=2).image
    assert np.array_equal(a, b) and a.std() > 0.01


@pytest.mark.parametrize("ops, where, says", [
    ([op("math", [0, 1, 2])], "ops[0].inputs[0]", "must name an earlier row"),
    ([op("value"), op("math", [0, 0])], "ops[1].inputs", "math reads 3 rows, got 2"),
    ([op("value"), op("math", [0, 0, 0], "plus")], "ops[1].variant", "math has the variants"),
    ([op("value", variant="x")], "ops[0].variant", "value has no variants"),
    ([op("value", params=[1, 2, 3, 4])], "ops[0].params", "value takes at most 3 numbers"),
    ([op("image", [])], "ops[0].inputs", "image reads 1 rows"),
    ([op("value"), op("image", [0])], "ops[1].texture", "image needs a texture"),
    ([op("value"), op("image", [0], texture=T.CheckerTexture())], "ops[1].texture", "image looks up an image texture"),
    ([op("value"), op("ramp", [0])], "ops[1].table", "a ramp needs its table"),
    ([op("value"), op("ramp", [0], table=[0.5] * 12)], "ops[1].table", "must hold 1024 numbers"),
    ([op("value", texture=T.CheckerTexture())], "ops[0].texture", "value takes no texture"),
    ([], "ops", "must hold at least one row"),
    ([op("value")] + [op("ramp", [0], table=[0.0] * 1024)] * 16, "ops", "a program holds at most 1024"),
])
def test_bad_programs_are_refused_by_row(ops, where, says):
    sc = T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=T.NodeTexture(ops=ops)))])
    with pytest.raises(SceneError) as e:
        validate_scene(sc)
    msg = str(e.value)
    assert f"objects[0].material.reflectance.{where}" in msg and says in msg, msg


def test_the_core_refuses_a_malformed_program():
    """Rows that bypass the loader (a later row read, a ramp's table cut short, a lookup of a node
    program) are refused where they enter the C core, naming the texture and the row."""
    sc = T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=T.NodeTexture(
        ops=[op("value"), op("ramp", [0], table=[0.0] * 1024), op("math", [0, 0, 0])]))),
        T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=T.CheckerTexture()))])
    packed = pack_scene(sc)
    from tracer.scene.records import NODE as N_
    tex = [i for i, r in enumerate(packed.textures) if r[0] == _core.ENUMS["texture"]["nodes"]][0]
    _core.scene(*packed.args())                                  # as packed: fine
    for row, col, value in ((66, N_.inputs.start, 66.0),        # the math row reads itself
                            (30, N_.op, float(_core.ENUMS["node_op"]["value"])),   # the table broken
                            (65, N_.op, float(_core.ENUMS["node_op"]["math"])),
                            (0, N_.op, 99.0), (66, N_.sub, 99.0), (0, N_.params.start, float("nan"))):
        bad = packed.nodes.copy()
        bad[row, col] = value
        args = list(packed.args())
        args[-1] = bad
        with pytest.raises(ValueError, match=rf"textures\[{tex}\]: node program row \d+ is malformed"):
            _core.scene(*args)
    bad = packed.nodes.copy()
    bad[66, N_.op], bad[66, N_.texture] = _core.ENUMS["node_op"]["texture"], tex    # a lookup of itself
    bad[66, N_.inputs] = -1
    args = list(packed.args())
    args[-1] = bad
    with pytest.raises(ValueError, match="is malformed"):
        _core.scene(*args)


def test_noise_is_perlin_fbm_on_its_lattice():
    """Blender's Noise Texture: Perlin noise is 0 on its integer lattice, so detail 0 there gives
    the normalised 0.5 (and 0 unnormalised); off it the factor stays in [0, 1] and varies; the
    colour's first channel is the factor (its other two at offset points); detail, roughness and
    distortion change it; the same point gives the same value."""
    lattice = RNG.integers(-50, 50, (N, 3)).astype(float)
    def noise(p, scale=1.0, detail=0.0, rough=0.5, dist=0.0, variant="fac", lac=2.0, normalize=1.0):
        prog = T.NodeTexture(ops=[op("input", variant="position")] +
                             [op("value", params=[x] * 3) for x in (scale, detail, rough, dist)] +
                             [op("noise", [0, 1, 2, 3, 4], variant, params=[lac, normalize])])
        return probe(prog, p)
    np.testing.assert_allclose(noise(lattice), 0.5, atol=1e-12)
    np.testing.assert_allclose(noise(lattice, normalize=0.0), 0.0, atol=1e-12)
    p = RNG.uniform(-20, 20, (N, 3))
    f = noise(p, detail=3.5, dist=0.3)[:, 0]
    assert f.min() >= 0 and f.max() <= 1 and f.std() > 0.03
    c = noise(p, detail=3.5, dist=0.3, variant="color")
    np.testing.assert_array_equal(c[:, 0], f)
    assert np.abs(c[:, 1] - f).mean() > 0.02 and np.abs(c[:, 2] - c[:, 1]).mean() > 0.02
    assert np.abs(noise(p, detail=1.0)[:, 0] - noise(p, detail=2.0)[:, 0]).mean() > 1e-3
    assert np.abs(noise(p, detail=2.0, rough=0.9)[:, 0] - noise(p, detail=2.0)[:, 0]).mean() > 1e-3
    np.testing.assert_array_equal(noise(p, detail=3.5, dist=0.3)[:, 0], f)


def test_fresnel_and_layer_weight_seen_head_on():
    """The probe looks at each point along its normal: Fresnel is the normal-incidence reflectance
    ((n - 1) / (n + 1))^2, Layer Weight's Fresnel that of n = 1 / (1 - blend), its Facing 0; the
    incoming direction is the normal.  (At grazing angles, against Cycles: tests/test_addon.py.)"""
    p, n = RNG.uniform(-1, 1, (N, 3)), RNG.normal(size=(N, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    uv = RNG.uniform(1.05, 3.0, (N, 2))                 # u: the IOR; v - 2: the blend
    ior = uv[:, 0]
    fres = T.NodeTexture(ops=[op("input", variant="uv"), op("separate", [0], "x"), op("value"),
                              op("fresnel", [1, 2], params=[0.0])])
    np.testing.assert_allclose(probe(fres, p, n, uv)[:, 0], ((ior - 1) / (ior + 1)) ** 2, rtol=1e-12)
    blend = np.clip(uv[:, 1] - 2.0, 0.05, 0.95)
    uv2 = np.c_[blend, blend]
    for variant, want in (("fresnel", ((1 / (1 - blend) - 1) / (1 / (1 - blend) + 1)) ** 2), ("facing", 0.0 * blend)):
        lw = T.NodeTexture(ops=[op("input", variant="uv"), op("separate", [0], "x"), op("value"),
                                op("layer_weight", [1, 2], variant, params=[0.0])])
        np.testing.assert_allclose(probe(lw, p, n, uv2)[:, 0], want, rtol=1e-12, atol=1e-12, err_msg=variant)
    np.testing.assert_allclose(probe(T.NodeTexture(ops=[op("input", variant="incoming")]), p, n), n, rtol=1e-12)


def test_voronoi_without_randomness_is_the_lattice():
    """Randomness 0 puts every cell's point at its corner: F1 is the distance to the nearest
    integer point of p x scale (in each metric), its position that point over the scale, and its
    colour that cell's hash (a colour in [0, 1] shared by the points of one cell); a metric index
    past the four is refused."""
    p = RNG.uniform(-3, 3, (N, 3))
    scale = 2.5
    q = p * scale
    nearest = np.round(q)
    d = q - nearest
    dists = {0: np.linalg.norm(d, axis=1), 1: np.abs(d).sum(1), 2: np.abs(d).max(1),
             3: (np.abs(d) ** 1.5).sum(1) ** (1 / 1.5)}
    def voronoi(variant, metric):
        prog = T.NodeTexture(ops=[op("input", variant="position"), op("value", params=[scale] * 3),
                                  op("value"), op("value", params=[1.5] * 3),
                                  op("voronoi", [0, 1, 2, 3], variant, params=[metric])])
        return probe(prog, p)
    for metric, want in dists.items():
        got = voronoi("distance", metric)[:, 0]
        ok = np.abs(d).max(1) < 0.49                  # (ties between two corners: either is nearest)
        np.testing.assert_allclose(got[ok], want[ok], rtol=1e-9, atol=1e-12, err_msg=str(metric))
    pos = voronoi("position", 0)
    ok = np.abs(d).max(1) < 0.49
    np.testing.assert_allclose(pos[ok], nearest[ok] / scale, rtol=1e-12, atol=1e-12)
    col = voronoi("color", 0)
    assert col.min() >= 0 and col.max() <= 1 and col.std() > 0.1
    cell = np.floor(q + 0.5)                          # the nearest corner is the cell (i, j, k) whose point it is
    same = (cell[:, None] == cell[None]).all(-1)
    i, j = np.nonzero(np.triu(same, 1))
    np.testing.assert_array_equal(col[i[ok[i] & ok[j]]], col[j[ok[i] & ok[j]]])
    sc = T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=T.NodeTexture(
        ops=[op("input", variant="position")] + [op("value")] * 3 + [op("voronoi", [0, 1, 2, 3], params=[4.0])])))])
    with pytest.raises(SceneError, match=r"ops\[4\]\.params\[0\]: the metric's index"):
        validate_scene(sc)


def test_wave_bands_and_rings_without_distortion():
    """Cycles' Wave Texture with no distortion: 20 units a period of the (nudged) scaled point's x,
    of the diagonal's half sum, or of its distance from an axis or the origin, plus the phase,
    through the sine, saw or triangle profile; a bad band or ring direction is refused."""
    p = RNG.uniform(-2, 2, (N, 3))
    scale, phase = 1.3, 0.7
    q = (p * scale + 1e-6) * 0.999999
    def wave(profile, rings, direction):
        prog = T.NodeTexture(ops=[op("input", variant="position"), op("value", params=[scale] * 3), op("value"),
                                  op("value"), op("value", params=[1.0] * 3),
                                  op("wave", [0, 1, 2, 3, 4], profile, params=[rings, direction, 0.5, phase])])
        return probe(prog, p)[:, 0]
    n = {(0, 0): q[:, 0] * 20, (0, 3): q.sum(1) * 10, (1, 2): np.linalg.norm(q[:, :2], axis=1) * 20,
         (1, 3): np.linalg.norm(q, axis=1) * 20}
    for (rings, direction), t in n.items():
        t = t + phase
        saw = t / (2 * np.pi) - np.floor(t / (2 * np.pi))
        want = {"sine": 0.5 + 0.5 * np.sin(t - np.pi / 2), "saw": saw,
                "triangle": np.abs(t / (2 * np.pi) - np.floor(t / (2 * np.pi) + 0.5)) * 2}
        for profile, w in want.items():
            np.testing.assert_allclose(wave(profile, float(rings), float(direction)), w, rtol=1e-9, atol=1e-9,
                                       err_msg=f"{profile} {rings} {direction}")
    sc = T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=T.NodeTexture(
        ops=[op("input", variant="position")] + [op("value")] * 4 + [op("wave", [0, 1, 2, 3, 4], params=[0, 5])])))])
    with pytest.raises(SceneError, match=r"ops\[5\]\.params: a wave's first two"):
        validate_scene(sc)


def test_a_programs_edit_recompiles_over_the_same_geometry():
    """The viewport's restart after a material edit (tracer.render.compile_materials) carries the
    node programs too: a program's new constants (and a program made longer) render as a full
    compile of the edited scene does, to the bit, over the base's geometry."""
    from tracer.render import compile_materials

    def scene(k, extra=False):
        ops = [op("input", variant="object"), op("value", params=[k] * 3), op("value"), op("value", params=[0.6] * 3),
               op("noise", [0, 1, 2, 3, 2], "color", params=[2.0, 1.0])]
        if extra:
            ops += [op("invert", [2, 4])]
        return T.Scene(camera=T.PerspectiveCamera(position=(0, -4, 0), look_at=(0, 0, 0)),
                       objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=T.NodeTexture(ops=ops)))],
                       lights=[T.PointLight(position=(2, -3, 2), intensity=20.0)], render=T.RenderSettings(integrator="path"))
    base = tracer.compile_scene(scene(3.0))
    for edited in (scene(5.0), scene(5.0, extra=True)):
        fast = compile_materials(base, edited)
        assert fast is not None
        a = tracer.render(fast, width=20, height=20, spp=2).image
        b = tracer.render(tracer.compile_scene(edited), width=20, height=20, spp=2).image
        assert np.array_equal(a, b)
        assert not np.array_equal(a, tracer.render(base, width=20, height=20, spp=2).image)


def test_magic_of_depth_zero_and_a_bad_depth():
    """Cycles' Magic Texture at depth 0: the point's three sums through sin and cos, divided by
    twice the distortion and mirrored about 1/2 (its factor their mean); a depth past 10 refused."""
    p = RNG.uniform(-2, 2, (N, 3))
    scale, d = 1.7, 0.8
    q = p * scale
    x = np.sin((q[:, 0] + q[:, 1] + q[:, 2]) * 5) / (2 * d)
    y = np.cos((-q[:, 0] + q[:, 1] - q[:, 2]) * 5) / (2 * d)
    z = -np.cos((-q[:, 0] - q[:, 1] + q[:, 2]) * 5) / (2 * d)
    want = np.c_[0.5 - x, 0.5 - y, 0.5 - z]
    for variant in ("color", "fac"):
        got = probe(T.NodeTexture(ops=[op("input", variant="position"), op("value", params=[scale] * 3),
                                       op("value", params=[d] * 3), op("magic", [0, 1, 2], variant, params=[0])]), p)
        np.testing.assert_allclose(got, want if variant == "color" else np.repeat(want.mean(1)[:, None], 3, 1),
                                   rtol=1e-9, atol=1e-12)
    sc = T.Scene(objects=[T.Object(shape=T.Sphere(), material=T.DiffuseMaterial(reflectance=T.NodeTexture(
        ops=[op("input", variant="position")] + [op("value")] * 2 + [op("magic", [0, 1, 2], params=[11])])))])
    with pytest.raises(SceneError, match=r"ops\[3\]\.params\[0\]: a magic texture's depth"):
        validate_scene(sc)


def test_curves_look_each_channel_up_in_its_column_and_extrapolate():
    """RGB Curves: each channel placed in the table's x range, read from its own column (linear
    between entries), mixed with the colour by the factor; past the range the first or last two
    entries' line when extrapolated, else the end entry."""
    ramp = np.linspace(0, 1, 256)
    table = np.c_[ramp ** 2, 1 - ramp, 0.5 * ramp, np.zeros(256)]      # a column a channel
    c = RNG.uniform(-0.3, 1.3, (N, 3))
    fac = RNG.uniform(0, 1, N)
    for ext in (0.0, 1.0):
        prog = T.NodeTexture(ops=[op("input", variant="uv"), op("separate", [0], "x"), op("input", variant="position"),
                                  op("curves", [1, 2], params=[-0.2, 1.2, ext], table=table.ravel())])
        got = probe(prog, c, uv=np.c_[fac, fac])
        x = (c + 0.2) / 1.4
        want = np.empty_like(c)
        for k in range(3):
            inside = np.interp(np.clip(x[:, k], 0, 1), ramp, table[:, k])
            if ext:
                lo = table[0, k] + (table[0, k] - table[1, k]) * (-x[:, k]) * 255
                hi = table[-1, k] + (table[-1, k] - table[-2, k]) * (x[:, k] - 1) * 255
                inside = np.where(x[:, k] < 0, lo, np.where(x[:, k] > 1, hi, inside))
            want[:, k] = (1 - fac) * c[:, k] + fac * inside
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9, err_msg=f"extrapolate {ext}")


def test_brick_mortar_lies_along_the_bricks_edges():
    """Cycles' Brick Texture without offset or squash: its factor (the mortar) is 1 within the
    mortar size of a brick's edge (bricks brick width x row height from the origin), 0 inside; the
    colour there is the mortar's, a brick's colour between the two by its tint."""
    p = np.c_[RNG.uniform(-2, 2, (N, 2)), np.zeros(N)]
    w, h, m = 0.5, 0.25, 0.02
    params = [1.0, m, 0.0, 0.0, w, h, 0.0, 0.0, 1.0, 0.0]
    base = [op("input", variant="position"), op("value", params=[1, 0, 0]), op("value", params=[0, 0, 1]),
            op("value", params=[0, 1, 0])]
    fac = probe(T.NodeTexture(ops=base + [op("brick", [0, 1, 2, 3], "fac", params=params)]), p)[:, 0]
    x, y = np.mod(p[:, 0], w), np.mod(p[:, 1], h)
    edge = np.minimum(np.minimum(x, w - x), np.minimum(y, h - y))
    clear = np.abs(edge - m) > 1e-9
    np.testing.assert_array_equal(fac[clear], (edge < m)[clear] * 1.0)
    col = probe(T.NodeTexture(ops=base + [op("brick", [0, 1, 2, 3], "color", params=params)]), p)
    np.testing.assert_allclose(col[fac == 1], [[0, 1, 0]] * int((fac == 1).sum()))
    inside = col[fac == 0]
    np.testing.assert_allclose(inside[:, 1], 0.0)
    np.testing.assert_allclose(inside[:, 0] + inside[:, 2], 1.0)        # between colour 1 and colour 2
    assert 0.1 < (fac == 1).mean() < 0.5 and inside[:, 0].std() > 0.05


def test_hue_saturation_value_is_colorsys_turned_and_mixed():
    """Cycles' Hue/Saturation/Value: the colour's hue turned by hue - 1/2, its saturation scaled
    (clamped to 1), its value scaled, mixed back by the factor, negatives cut to 0."""
    import colorsys
    c = RNG.uniform(0, 1, (N, 3))
    c[::9] = c[::9, :1]                                # greys: no saturation, no hue
    hue, sat, val, fac = 0.7, 1.4, 0.8, 0.75
    prog = T.NodeTexture(ops=[op("value", params=[x] * 3) for x in (hue, sat, val, fac)] +
                         [op("input", variant="position"), op("hsv", [0, 1, 2, 3, 4])])
    got = probe(prog, c)
    want = []
    for rgb in c:
        h, s, v = colorsys.rgb_to_hsv(*rgb)
        want.append(colorsys.hsv_to_rgb((h + hue + 0.5) % 1.0, min(s * sat, 1.0), v * val))
    want = np.maximum(fac * np.array(want) + (1 - fac) * c, 0)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_non_finite_values_inside_a_program_give_the_textures_defined_values():
    """A program can compute infinities and NaNs (exp(1000), then times 0): the lattice textures
    fed them cast none to an integer (undefined behaviour) and give what their guards define:
    noise 1/2 (no octave), Voronoi and Brick 0, the checker its second colour."""
    p = RNG.uniform(-1, 1, (8, 3))
    head = [op("value", params=[1000.0] * 3), op("math", [0, 0, 0], "exponent"), op("value"),
            op("math", [1, 2, 2], "multiply"), op("combine", [1, 3, 1]), op("value", params=[1.0] * 3)]
    cases = {"noise": (op("noise", [4, 5, 5, 5, 5], "color", params=[2.0, 1.0]), 0.5),
             "voronoi": (op("voronoi", [4, 5, 5, 5], "color", params=[0.0]), 0.0),
             "checker": (op("checker", [4, 2, 5, 5]), 1.0),
             "brick": (op("brick", [4, 5, 5, 5], params=[1.0, 0.02, 0.1, 0.0, 0.5, 0.25, 0.5, 2.0, 1.0, 2.0]), 0.0)}
    for name, (row, want) in cases.items():
        got = probe(T.NodeTexture(ops=head + [row]), p)      # row 4: (inf, nan, inf); row 5: 1
        np.testing.assert_array_equal(got, want, err_msg=name)
