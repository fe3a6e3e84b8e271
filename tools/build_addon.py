"""make addon: the installable Blender extension zip, with the tracer bundled as a wheel.

    python tools/build_addon.py            # -> dist/tracer_render-<version>.zip

The tracer wheel is built from this checkout (cp311-abi3: one binary for Blender 5.0's
Python 3.11 and 5.1's 3.13) and listed in the manifest's `wheels`, so Blender installs it
into the extension's private site-packages.  Install: Edit > Preferences > Get Extensions >
Install from Disk..., pick the zip.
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


def main() -> int:
    dist = os.path.join(ROOT, "dist")
    os.makedirs(dist, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                        tmp, ROOT], check=True)
        wheel = glob.glob(os.path.join(tmp, "tracer-*.whl"))[0]
        manifest = open(os.path.join(ROOT, "addon", "blender_manifest.toml")).read()
        version = re.search(r'^version = "([^"]+)"', manifest, re.M).group(1)
        # a wheel with a compiled core runs on its platform only: Blender's validator wants it named
        platforms = sorted({name for tag, name in PLATFORMS.items() if tag in os.path.basename(wheel)})
        listed = f'wheels = ["./wheels/{os.path.basename(wheel)}"]'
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
            z.write(wheel, f"wheels/{os.path.basename(wheel)}")
        os.replace(tmp_zip, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
