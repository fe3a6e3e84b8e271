"""Image output: exact sRGB curve, EXR/PNG round trips, atomic writes, texture input."""
from __future__ import annotations

import os

import numpy as np
import pytest

import tracer
from tracer.imageio import ImageError, read_image, srgb_decode, srgb_encode, write_exr, write_png
from tracer.scene import types as T


def test_srgb_transfer_function_is_exact():
    x = np.array([0.0, 0.0031308, 0.01, 0.18, 0.5, 1.0])
    e = srgb_encode(x)
    assert e[0] == 0 and e[-1] == pytest.approx(1.0)
    assert e[1] == pytest.approx(12.92 * 0.0031308)
    assert e[3] == pytest.approx(1.055 * 0.18 ** (1 / 2.4) - 0.055)
    assert np.allclose(srgb_decode(e), x, atol=1e-12)
    assert np.allclose(srgb_encode(np.array([2.0, -1.0, np.nan])), [1.0, 0.0, 0.0])


def test_exr_round_trip_is_lossless(tmp_path):
    img = np.random.default_rng(0).random((5, 7, 3)).astype(np.float32) * 10
    write_exr(str(tmp_path / "a.exr"), img, {"spp": 3})
    assert np.array_equal(read_image(str(tmp_path / "a.exr")), img)


def test_png_is_srgb_8bit(tmp_path):
    img = np.full((2, 2, 3), 0.18, np.float32)
    write_png(str(tmp_path / "a.png"), img)
    import OpenImageIO as oiio
    px = oiio.ImageInput.open(str(tmp_path / "a.png")).read_image(0, 0, 0, 3, oiio.UINT8)
    assert int(np.asarray(px).ravel()[0]) == round(255 * (1.055 * 0.18 ** (1 / 2.4) - 0.055))
    back = read_image(str(tmp_path / "a.png"))       # auto: 8-bit is decoded from sRGB
    assert np.allclose(back, 0.18, atol=0.003)


def test_write_replaces_atomically_and_failed_write_keeps_old(tmp_path):
    path = tmp_path / "x.exr"
    write_exr(str(path), np.zeros((2, 2, 3), np.float32))
    before = path.read_bytes()
    with pytest.raises(ImageError, match="cannot write"):
        write_exr(str(path), np.zeros((0, 2, 3), np.float32))     # cannot be written
    assert path.read_bytes() == before
    assert [f for f in os.listdir(tmp_path)] == ["x.exr"]


def test_unreadable_images_raise_clear_errors(tmp_path):
    with pytest.raises(ImageError, match="file not found"):
        read_image(str(tmp_path / "none.png"))
    (tmp_path / "junk.png").write_bytes(b"not a png at all")
    with pytest.raises(ImageError):
        read_image(str(tmp_path / "junk.png"))


def test_envmap_file_is_used(tmp_path):
    from tracer.scene import types as T
    sky = np.zeros((8, 16, 3), np.float32)
    sky[:4] = (0.0, 0.0, 2.0)    # upper half blue
    sky[4:] = (2.0, 0.0, 0.0)    # lower half red
    write_exr(str(tmp_path / "sky.exr"), sky)
    doc = {"format": "tracer-scene", "version": 1, "background": {"type": "envmap", "file": "sky.exr"},
           "camera": {"type": "orthographic", "position": [0, 0, 0], "look_at": [0, 0, 1], "up": [0, 1, 0]},
           "render": {"width": 2, "height": 2, "spp": 1}}
    import json
    (tmp_path / "s.json").write_text(json.dumps(doc))
    scene = tracer.load_scene(str(tmp_path / "s.json"))
    up = tracer.render(scene).image
    assert np.allclose(up, (0, 0, 2))             # the zenith is the top row (no wrap to the bottom)
    scene.camera = T.OrthographicCamera(position=(0, 0, 0), look_at=(0, 0, -1), up=(0, 1, 0))
    assert np.allclose(tracer.render(scene).image, (2, 0, 0))


def test_the_default_colour_management_is_the_srgb_curve_and_standard_takes_exposure_and_gamma():
    """The default ColorManagement encodes as to_srgb8 (the PNG the CLI always wrote), byte for
    byte; Standard with exposure e and gamma g is sRGB(x 2^e)^(1/g), with no OCIO configuration."""
    from tracer.imageio import display_encode, srgb_encode, to_srgb8
    x = np.random.default_rng(3).random((8, 16, 3)) * 1.5
    assert np.array_equal(display_encode(x, T.ColorManagement()), to_srgb8(x))
    assert np.array_equal(display_encode(x, None), to_srgb8(x))
    cm = T.ColorManagement(exposure=1.0, gamma=2.0)
    want = (np.clip(srgb_encode(2 * x), 0, 1) ** 0.5 * 255 + 0.5).astype(np.uint8)
    assert np.array_equal(display_encode(x, cm), want)


def test_a_view_transform_without_blenders_configuration_warns_and_writes_standard(monkeypatch, tmp_path):
    from tracer import imageio
    monkeypatch.setattr(imageio, "ocio_config", lambda: None)
    x = np.full((4, 4, 3), 0.3)
    with pytest.warns(UserWarning, match=r"out\.png: render\.color_management view 'AgX'.*Standard view"):
        imageio.write_png(str(tmp_path / "out.png"), x, color_management=T.ColorManagement(view="AgX"))
    assert np.allclose(tracer.read_image(str(tmp_path / "out.png")), 0.3, atol=3e-3)


@pytest.mark.skipif(__import__("tracer.imageio").imageio.ocio_config() is None, reason="no OCIO configuration")
@pytest.mark.parametrize("field, value", [("view", "Agx"), ("display", "sRGB2"), ("look", "Punchy")])
def test_a_name_blenders_configuration_lacks_is_an_error_naming_the_field(tmp_path, field, value):
    from tracer.imageio import ImageError
    cm = T.ColorManagement(view="AgX", look="AgX - Punchy")
    setattr(cm, field, value)
    with pytest.raises(ImageError, match=rf"out\.png: render\.color_management\.{field}: '{value}' is not a"):
        tracer.write_png(str(tmp_path / "out.png"), np.zeros((2, 2, 3)), color_management=cm)


@pytest.mark.parametrize("ext", ["hdr", "exr"])
def test_a_float_image_labelled_linear_srgb_reads_linear(tmp_path, ext):
    """OpenImageIO 3 labels a Radiance .hdr 'lin_srgb' (linear, sRGB primaries); read_image took the
    'srgb' in the name for the sRGB curve and decoded it, turning an environment of mean 0.6 into one of
    mean 8e4 (mitsuba-tutorials' lego scene rendered 18x too bright).  A float file reads as written."""
    img = np.random.default_rng(2).random((6, 8, 3)).astype(np.float32) * 4 + 0.1
    path = str(tmp_path / f"sky.{ext}")
    import OpenImageIO as oiio
    out = oiio.ImageOutput.create(path)
    out.open(path, oiio.ImageSpec(8, 6, 3, oiio.FLOAT))
    out.write_image(img)
    out.close()
    if ext == "hdr":        # the header Photoshop writes (the lego scene's map): OpenImageIO then says lin_srgb
        with open(path, "rb") as f:
            data = f.read().replace(b"#?RADIANCE\n", b"#?RADIANCE\nGAMMA=1\n", 1)
        with open(path, "wb") as f:
            f.write(data)
        assert oiio.ImageBuf(path).spec().get_string_attribute("oiio:ColorSpace") == "lin_srgb"
    back = read_image(path)
    assert np.allclose(back, img, rtol=0.01, atol=0.04)   # RGBE: 8 bits of mantissa under a shared exponent
