#!/bin/sh
# make sanitize: build the C core with AddressSanitizer and UndefinedBehaviorSanitizer into
# build/sanitize (a copy of the package, so the normal build is untouched) and run the core
# test suite against it.  Python itself is not instrumented, so libasan is preloaded and leak
# checking (which would report the interpreter's own allocations) is off.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PY="$ROOT/.venv/bin/python"
OUT="$ROOT/build/sanitize"
rm -rf "$OUT"
mkdir -p "$OUT/pkg"
cp -r "$ROOT/tracer" "$ROOT/validation" "$OUT/pkg/"
rm -f "$OUT/pkg/tracer/"*.so
(cd "$ROOT" && TRACER_SANITIZE=1 "$PY" setup.py -q build_ext -b "$OUT/lib" -t "$OUT/tmp")
cp "$OUT/lib/tracer/"_core*.so "$OUT/pkg/tracer/"
ASAN=$(gcc -print-file-name=libasan.so)
UBSAN=$(gcc -print-file-name=libubsan.so)
cd "$OUT/pkg"
LD_PRELOAD="$ASAN:$UBSAN" \
ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:abort_on_error=1 \
UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
"$PY" -c "import tracer, sys; assert tracer.__file__.startswith('$OUT'), tracer.__file__; print('sanitized core:', tracer._core.__file__)"
LD_PRELOAD="$ASAN:$UBSAN" \
ASAN_OPTIONS=detect_leaks=0:halt_on_error=1:abort_on_error=1 \
UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
"$PY" -m pytest -q -p no:cacheprovider --rootdir "$OUT/pkg" \
    "$ROOT/tests/test_shapes.py" "$ROOT/tests/test_camera.py" "$ROOT/tests/test_optics.py" \
    "$ROOT/tests/test_shading.py" "$ROOT/tests/test_whitted.py" "$ROOT/tests/test_render.py" \
    "$ROOT/tests/test_sdf.py" "$ROOT/tests/test_heightfield.py" "$ROOT/tests/test_scene_io.py" \
    "$ROOT/tests/test_hostile_arrays.py" "$ROOT/tests/test_stress.py" "$ROOT/tests/test_pbr.py" \
    "$ROOT/tests/test_film.py" "$ROOT/tests/test_light_sampling.py" "$ROOT/tests/test_blender_principled.py" \
    "$ROOT/tests/test_acne.py" "$ROOT/tests/test_records.py" "$ROOT/tests/test_light_tree.py" \
    "$ROOT/tests/test_light_passes.py" "$ROOT/tests/test_interior.py" "$ROOT/tests/test_samplers.py" \
    -m "not slow" -k "not committed_schema"
