"""make addon: the installable Blender extension zip, with the tracer bundled as a wheel.

    python tools/build_addon.py            # -> dist/tracer_render-<version>.zip

The tracer wheel is built from this checkout (cp311-abi3: one binary for Blender 5.0's
Python 3.11 and 5.1's 3.13) and listed in the manifest's `wheels`, so Blender installs it
into the extension's private site-packages; so is Intel Open Image Denoise's binding (pyoidn, the
version requirements.txt pins, downloaded from the package index for the wheel's platform), which
the engine's Denoise option needs in Blender's Python (without it, F12 warns and is not denoised), and
tqdm (pure Python, the CLI's progress bar).
Nothing else is needed: any Python 3.11 with pip runs this (`make addon` runs it without the
set-up; the build isolates itself where the running Python's setuptools is older than the
project's).  Install: Edit > Preferences > Get Extensions > Install from Disk..., pick the zip.
"""
from __future__ import annotations

import glob
import os
import re
import subprocess
import sys
import tempfile
import zipfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# wheel platform tags and Blender's names for the platforms (its extension manifest's `platforms`)
PLATFORMS = {"linux_x86_64": "linux-x64", "manylinux": "linux-x64", "linux_aarch64": "linux-arm64",
             "macosx_11_0_arm64": "macos-arm64", "macosx_10_9_x86_64": "macos-x64", "win_amd64": "windows-x64"}


def _setuptools_new_enough() -> bool:
    """The project's build needs setuptools >= 77; an older one in this Python: an isolated build."""
    try:
        import setuptools
        return int(setuptools.__version__.split(".")[0]) >= 77
    except (ImportError, ValueError):
        return False


def _pyoidn_wheel(tmp: str, tracer_wheel: str) -> list[str]:
    """pyoidn's wheel for the tracer wheel's platform (Linux x86-64 here), as requirements.txt
    pins it; none (with a note) where the index cannot give one."""
    pin = next((l.strip() for l in open(os.path.join(ROOT, "requirements.txt")) if l.startswith("pyoidn==")), "pyoidn")
    plat = {"linux_x86_64": "manylinux2014_x86_64", "win_amd64": "win_amd64",
            "macosx_11_0_arm64": "macosx_11_0_arm64"}
    tag = next((p for t, p in plat.items() if t in os.path.basename(tracer_wheel)), None)
    if tag is None:
        print("note: no pyoidn wheel for this platform; Denoise needs pyoidn installed in Blender's Python")
        return []
    out = os.path.join(tmp, "pyoidn")
    r = subprocess.run([sys.executable, "-m", "pip", "download", "-q", "--no-deps", "--only-binary", ":all:",
                        "--platform", tag, "-d", out, pin], capture_output=True, text=True)
    found = glob.glob(os.path.join(out, "pyoidn-*.whl"))
    if r.returncode != 0 or not found:
        print(f"note: {pin} could not be downloaded ({r.stderr.strip().splitlines()[-1] if r.stderr.strip() else 'no wheel'});"
              " Denoise needs pyoidn installed in Blender's Python")
        return []
    return found


def _pure_wheel(tmp: str, name: str) -> list[str]:
    """A pure-Python dependency of the tracer that Blender's Python lacks (tqdm: the CLI's progress bar), as
    requirements.txt pins it; the build fails without it (the CLI backend would not start in Blender)."""
    pin = next((l.strip() for l in open(os.path.join(ROOT, "requirements.txt")) if l.startswith(f"{name}==")), name)
    out = os.path.join(tmp, name)
    subprocess.run([sys.executable, "-m", "pip", "download", "-q", "--no-deps", "--only-binary", ":all:", "-d", out,
                    pin], check=True)
    found = glob.glob(os.path.join(out, f"{name}-*-py3-none-any.whl"))
    if not found:
        raise SystemExit(f"build_addon: no pure-Python wheel of {pin} on the index")
    return found


def main() -> int:
    dist = os.path.join(ROOT, "dist")
    os.makedirs(dist, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", tmp, ROOT]
                       + (["--no-build-isolation"] if _setuptools_new_enough() else []), check=True)
        wheel = glob.glob(os.path.join(tmp, "tracer-*.whl"))[0]
        extra = _pure_wheel(tmp, "tqdm") + _pyoidn_wheel(tmp, wheel)
        manifest = open(os.path.join(ROOT, "addon", "blender_manifest.toml")).read()
        version = re.search(r'^version = "([^"]+)"', manifest, re.M).group(1)
        # a wheel with a compiled core runs on its platform only: Blender's validator wants it named
        platforms = sorted({name for tag, name in PLATFORMS.items() if tag in os.path.basename(wheel)})
        listed = "wheels = [" + ", ".join(f'"./wheels/{os.path.basename(w)}"' for w in [wheel] + extra) + "]"
        if platforms:
            listed += "\nplatforms = [" + ", ".join(f'"{p}"' for p in platforms) + "]"
        manifest = re.sub(r"^wheels = \[\]", listed, manifest, flags=re.M)
        out = os.path.join(dist, f"tracer_render-{version}.zip")
        tmp_zip = out + ".tmp"
        with zipfile.ZipFile(tmp_zip, "w", zipfile.ZIP_DEFLATED) as z:
            for f in sorted(os.listdir(os.path.join(ROOT, "addon"))):
                if f.endswith(".py"):
                    z.write(os.path.join(ROOT, "addon", f), f)
            z.writestr("blender_manifest.toml", manifest)
            for w in [wheel] + extra:
                z.write(w, f"wheels/{os.path.basename(w)}")
        os.replace(tmp_zip, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
