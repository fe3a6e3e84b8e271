# The README's commands:
#   make demo   set everything up, render the built-in default scene, print where the image is
#   make test   set everything up, run the test suite
# Other targets: setup (idempotent), build (the C core), test-all (slow tests too), sanitize
# (ASan + UBSan build running the core tests), fuzz (atheris on the loader), stress (the full
# stress suite), bench (the marching benchmark), clean.

PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.setup-stamp
CORE   := tracer/_core.abi3.so
CSRC   := $(shell find tracer/csrc -name '*.c' -o -name '*.h')
DEMO_SCENE ?= cornell

FUZZ_SECONDS ?= 300

.PHONY: setup build demo test test-all sanitize fuzz stress bench addon clean

setup: $(STAMP)

$(STAMP): requirements.txt pyproject.toml setup.py
	@command -v $(PYTHON) >/dev/null || { echo "need $(PYTHON) (bpy 5.0.1 is cp311-only)"; exit 1; }
	@sh tools/install-system-deps.sh
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip setuptools wheel
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-build-isolation -e .
	@touch $(STAMP)

build: setup $(CORE)

$(CORE): $(CSRC) setup.py $(STAMP)
	$(PY) setup.py -q build_ext --inplace
	@touch $(CORE)

demo: build
	$(VENV)/bin/tracer render $(DEMO_SCENE)

test: build
	$(PY) -m pytest -q -m "not slow"

test-all: build
	$(PY) -m pytest -q

# the C core under AddressSanitizer + UndefinedBehaviorSanitizer, running the core tests
sanitize: setup
	sh tools/sanitize.sh

# the scene loader (JSON, PLY) and the Mitsuba XML importer under atheris for FUZZ_SECONDS each (make test
# runs a short, seeded run of both)
fuzz: build
	$(PY) tools/fuzz_scene.py -max_total_time=$(FUZZ_SECONDS) -max_len=4096 -timeout=10
	$(PY) tools/fuzz_mitsuba.py -max_total_time=$(FUZZ_SECONDS) -max_len=4096 -timeout=10

# the full stress suite (make test runs the quick one) and the marching benchmark
stress: build
	$(PY) -m validation stress

# every performance benchmark side by side and the targets' table (docs/benchmarks.md; about 25 minutes
# here), then the marching benchmark
bench: build
	$(PY) -m validation bench perf
	$(PY) -m validation bench marching

# the installable Blender extension, with the tracer bundled as a wheel: dist/tracer_render-*.zip
# the Blender extension zip: needs only a Python 3.11 with pip (not the set-up)
addon:
	$(PYTHON) tools/build_addon.py

clean:
	rm -rf build dist tracer/*.so tracer.egg-info .pytest_cache renders out
