"""Render the README's images (docs/images/): python tools/readme_images.py

The SDF gallery is labelled with each node's name, placed by projecting the object's
centre through the camera."""
from __future__ import annotations

import os
import sys

import numpy as np

import tracer
from tracer.scene import types as T

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "images")

PLAIN = {"card": {}, "cornell": {"spp": 128}, "knot": {"spp": 4}, "glass": {}, "envmap": {},
         "blend": {}, "terrain": {}, "twist": {}}


def labelled_gallery(path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    scene = tracer.builtin("sdf_gallery")
    r = tracer.render(scene)
    img = tracer.imageio.srgb_encode(r.image)
    h, w = img.shape[:2]
    cam = scene.camera
    u, v, wv = T.camera_basis(cam.position, cam.look_at, cam.up)
    hx, hy = T.half_extents(cam.fov_axis, w, h, T.tan_half(cam.fov))
    fig = plt.figure(figsize=(w / 100, h / 100), dpi=100)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.imshow(img)
    ax.axis("off")
    for o in scene.objects[1:]:
        c = np.array(o.transform).reshape(4, 4)[:3, 3] + (0, 0, 0.5)   # just above the object
        dvec = c - np.array(cam.position)
        x = (dvec @ u) / (dvec @ wv) / hx
        y = (dvec @ v) / (dvec @ wv) / hy
        ax.text((x + 1) / 2 * w, (1 - y) / 2 * h, o.name, ha="center", va="bottom", fontsize=7.5,
                color="black", bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.75))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> int:
    os.makedirs(OUT, exist_ok=True)
    names = sys.argv[1:] or list(PLAIN) + ["sdf_gallery"]
    for name in names:
        path = os.path.join(OUT, f"{name}.png")
        if name == "sdf_gallery":
            labelled_gallery(path)
        else:
            r = tracer.render(tracer.builtin(name), **PLAIN.get(name, {}))
            tracer.write_png(path, r.image)
        print("wrote", os.path.normpath(path))
    return 0


if __name__ == "__main__":
    sys.exit(main())
