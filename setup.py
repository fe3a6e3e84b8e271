"""Build of the C core (tracer._core) with setuptools.

One extension module against CPython's stable ABI (Py_LIMITED_API 3.11,
tagged abi3), so the same binary imports in Python 3.11 (Blender 5.0) and
3.13 (Blender 5.1+).  Warnings on, -O3, symbols hidden except the module init.
"""
import glob
import os
import sys

from setuptools import Extension, setup

here = os.path.dirname(os.path.abspath(__file__))
sources = sorted(
    os.path.relpath(p, here) for p in glob.glob(os.path.join(here, "tracer", "csrc", "**", "*.c"), recursive=True)
)

extra = ["-O3", "-std=c11", "-Wall", "-Wextra", "-Wshadow", "-Wno-unused-parameter",
         "-fvisibility=hidden", "-fno-math-errno", "-D_DEFAULT_SOURCE", "-pthread"]
if os.environ.get("TRACER_WERROR"):
    extra.append("-Werror")
link = ["-lm", "-pthread"]
if os.environ.get("TRACER_SANITIZE"):
    # make sanitize: AddressSanitizer + UndefinedBehaviorSanitizer, stop at the first report
    san = ["-fsanitize=address,undefined", "-fno-sanitize-recover=undefined", "-fno-omit-frame-pointer", "-g"]
    extra += san
    link += san
if sys.platform == "win32":
    extra = ["/O2"]

headers = sorted(
    os.path.relpath(p, here) for p in glob.glob(os.path.join(here, "tracer", "csrc", "**", "*.h"), recursive=True)
)

core = Extension(
    "tracer._core",
    sources=sources,
    depends=headers,  # without it a changed header leaves stale objects in the build
    include_dirs=[os.path.join("tracer", "csrc")],
    extra_compile_args=extra,
    extra_link_args=link if sys.platform != "win32" else [],
    define_macros=[("Py_LIMITED_API", "0x030B0000")],
    py_limited_api=True,
)

setup(ext_modules=[core], options={"bdist_wheel": {"py_limited_api": "cp311"}})
