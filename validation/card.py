"""The lecture's business-card program: extract it from the seed, fix its transcription,
compile it with g++ -O2, run it, and compare its image with `tracer render card`.

The seed document is a transcription of Andrew Kensler's business-card ray tracer with
OCR damage.  The fixes (named in the tracer-core issue) are applied as exact textual
replacements, each of which must match exactly once, so a changed seed fails loudly
instead of compiling something else:
  - operator! divides by sqrt(*this % *this) (the dot product), not *this * this;
  - the camera basis is a = !(v(0,0,1)^g)*.002, b = !(g^a)*.002 (normalised, then scaled);
  - the sphere normal and the light direction are normalised with !;
  - the highlight is pow(l % r * (b > 0), 99);
  - the floor term is (b*.2+.1);
  - the lens ray is !(t*-1 + (a*(R()+x) + b*(y+R()) + c)*16);
  - (found when compiling) R() reads `RAND_MAX };` where the program has `RAND_MAX;}`.

Usage:  python -m validation.card [--out DIR]   (writes card_seed.ppm and a comparison)
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from typing import Optional

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
# the shared lecture beside the checkout first, then the program's block kept in the repository
# (validation/seed/card_program.md: the block alone, unchanged, with its provenance)
SEED_CANDIDATES = [
    os.path.join(HERE, "..", "..", "shared", "seed", "advanced-image-synthesis-lecture.md"),
    os.path.join(HERE, "seed", "card_program.md"),
]

FIXES = [
    ("operator!(){return*this*(1/sqrt(*this* this));}",
     "operator!(){return*this*(1/sqrt(*this%*this));}"),
    ("a=(v(0,0, 1)^g)*.002,b=(g^a)*.002", "a=!(v(0,0,1)^g)*.002,b=!(g^a)*.002"),
    ("n=(p+d*t)", "n=!(p+d*t)"),
    ("l=(v(9+R(),9+R(),16)+h*-1)", "l=!(v(9+R(),9+R(),16)+h*-1)"),
    ("pow(1&l*(b>0),99)", "pow(l%r*(b>0),99)"),
    ("*(b*.2+1)", "*(b*.2+.1)"),
    ("! (t* -1+(a*(R()+x)+b*(y+R()+c)*16))", "!(t*-1+(a*(R()+x)+b*(y+R())+c)*16))"),
    # not in the list: the transcription also swapped ';' and '}' in R()
    ("f R(){return(f)rand()/RAND_MAX };", "f R(){return(f)rand()/RAND_MAX;}"),
]


def seed_path() -> str:
    env = os.environ.get("TRACER_SEED")
    for p in ([env] if env else []) + SEED_CANDIDATES:
        if p and os.path.exists(p):
            return os.path.abspath(p)
    raise FileNotFoundError("the seed lecture (shared/seed/advanced-image-synthesis-lecture.md) was not found; "
                            "set TRACER_SEED to its path")


def extract_program(markdown: str) -> str:
    """The card's C++ source from the seed, transcription fixed."""
    m = re.search(r"```\n(#include <stdlib.h>.*?)```", markdown, re.S)
    if not m:
        raise ValueError("no business-card program (a code block starting with #include <stdlib.h>) in the seed")
    lines = m.group(1).strip().splitlines()
    includes = [l for l in lines if l.startswith("#include")]
    body = " ".join(l for l in lines if not l.startswith("#include"))
    for old, new in FIXES:
        n = body.count(old)
        if n != 1:
            raise ValueError(f"seed fix {old!r} matched {n} times (expected exactly once)")
        body = body.replace(old, new)
    return "\n".join(includes) + "\n" + body + "\n"


def build_program(workdir: str) -> str:
    """Compile the fixed program with g++ -O2; returns the executable's path."""
    with open(seed_path(), encoding="utf-8") as f:
        src = extract_program(f.read())
    os.makedirs(workdir, exist_ok=True)
    cpp = os.path.join(workdir, "card.cpp")
    exe = os.path.join(workdir, "card")
    with open(cpp, "w") as f:
        f.write(src)
    gxx = shutil.which("g++")
    if not gxx:
        raise FileNotFoundError("g++ not found (tools/install-system-deps.sh installs it)")
    subprocess.run([gxx, "-O2", "-w", "-o", exe, cpp, "-lm"], check=True)
    return exe


def read_ppm(data: bytes) -> np.ndarray:
    m = re.match(rb"P6\s+(\d+)\s+(\d+)\s+(\d+)\s", data)
    if not m:
        raise ValueError("not a binary PPM")
    w, h = int(m.group(1)), int(m.group(2))
    px = np.frombuffer(data, np.uint8, count=w * h * 3, offset=m.end())
    return px.reshape(h, w, 3)


def run_program(exe: str) -> np.ndarray:
    out = subprocess.run([exe], check=True, stdout=subprocess.PIPE).stdout
    return read_ppm(out)


def local_max(v: np.ndarray, k: int = 1) -> np.ndarray:
    """Maximum over the (2k+1)^2 neighbourhood of each pixel (edges wrap; harmless here)."""
    out = v.copy()
    for dy in range(-k, k + 1):
        for dx in range(-k, k + 1):
            out = np.maximum(out, np.roll(np.roll(v, dy, 0), dx, 1))
    return out


def compare(seed8: np.ndarray, mean: np.ndarray, var_sample: np.ndarray, spp_ours: int,
            spp_seed: int = 64) -> dict:
    """Statistical agreement of the seed's 8-bit image with our linear per-pixel mean.

    The seed writes b = floor(9 + 3.5 * spp * m) (no pixel of this scene exceeds 255), so
    its mean is m_seed = (b + 0.5 - 9) / (3.5 spp) up to a uniform quantisation error of
    +-0.5 / (3.5 spp).  Per pixel and channel z = (m_ours - m_seed) / sigma with
    sigma^2 = var / spp_seed + var / spp_ours + q^2 / 12.

    var is the per-sample variance, estimated from our samples and taken as the maximum
    over each pixel's 3x3 neighbourhood: our samples are stratified, so at the edge of an
    umbra 64 of them can all miss a light that the seed's independent samples sometimes
    see, which makes a single pixel's estimate zero where the seed's true variance is not.
    The test keeps its power: a 1 % brightness error drops the 4-sigma pass fraction from
    99.99 % to about 92 % (measured), and the image means must agree within 0.3 %.
    """
    scale = 3.5 * spp_seed
    m_seed = (seed8.astype(np.float64) + 0.5 - 9.0) / scale
    q = 1.0 / scale
    var = local_max(np.asarray(var_sample, np.float64), 1)
    sigma = np.sqrt(var / spp_seed + var / spp_ours + q * q / 12.0)
    z = (mean - m_seed) / sigma
    return {
        "pixels": int(seed8.shape[0] * seed8.shape[1]),
        "fraction_within_4_sigma": float(np.mean(np.abs(z) < 4.0)),
        "fraction_within_3_sigma": float(np.mean(np.abs(z) < 3.0)),
        "mean_z": float(z.mean()),
        "image_mean_seed": float(m_seed.mean()),
        "image_mean_ours": float(mean.mean()),
        "image_mean_relative_difference": float(abs(mean.mean() - m_seed.mean()) / m_seed.mean()),
    }


def main(argv: Optional[list[str]] = None) -> int:
    import tracer
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join("out", "card"))
    ap.add_argument("--spp", type=int, default=64)
    args = ap.parse_args(argv)
    exe = build_program(args.out)
    import time
    t0 = time.perf_counter()
    seed8 = run_program(exe)
    t_seed = time.perf_counter() - t0
    with open(os.path.join(args.out, "card_seed.ppm"), "wb") as f:
        f.write(f"P6 {seed8.shape[1]} {seed8.shape[0]} 255 ".encode() + seed8.tobytes())
    r = tracer.render(tracer.builtin("card"), spp=args.spp)
    stats = compare(seed8, r.image, r.variance, r.samples)
    stats.update({"seed_seconds": t_seed, "tracer_seconds": r.seconds, "spp": r.samples})
    tracer.write_image(os.path.join(args.out, "card_tracer.png"), r.image)
    with open(os.path.join(args.out, "card_compare.json"), "w") as f:
        json.dump(stats, f, indent=2)
    print(json.dumps(stats, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
