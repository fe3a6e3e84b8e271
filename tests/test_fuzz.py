"""Short, seeded runs of the scene-loader and Mitsuba-importer fuzzers (make fuzz runs them for minutes)."""
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_loader_fuzz_short_run_finds_nothing():
    p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "fuzz_scene.py"), "-runs=2500", "-seed=1",
                        "-max_len=2048", "-timeout=10"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "Done 2500 runs" in p.stderr


def test_mitsuba_importer_fuzz_short_run_finds_nothing():
    p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "fuzz_mitsuba.py"), "-runs=1500", "-seed=1",
                        "-max_len=2048", "-timeout=10"], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "Done 1500 runs" in p.stderr
