"""Short, seeded runs of the scene-loader and Mitsuba-importer fuzzers (make fuzz runs them for minutes)."""
import os
import subprocess
import sys

import pytest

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


@pytest.mark.slow
@pytest.mark.parametrize("tool", ["fuzz_scene.py", "fuzz_mitsuba.py"])
def test_a_two_minute_fuzz_run_finds_nothing(tool):
    p = subprocess.run([sys.executable, os.path.join(ROOT, "tools", tool), "-max_total_time=120", "-seed=7",
                        "-max_len=4096", "-timeout=10"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
