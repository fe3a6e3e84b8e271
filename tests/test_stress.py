"""The numerical stability stress suite runs in make test (quick mode)."""
import pytest

from validation import stress


def test_stress_suite_passes(tmp_path, capsys):
    rc = stress.run(quick=True, out_dir=str(tmp_path))
    out = capsys.readouterr().out
    assert rc == 0, out
    assert (tmp_path / "summary.json").exists() and (tmp_path / "summary.md").exists()
    assert "FAIL" not in out


@pytest.mark.slow
def test_full_stress_suite_passes(tmp_path, capsys):
    # the full suite (make test runs it quick): ten times the rays, 1e6 of them at shared edges
    rc = stress.run(quick=False, out_dir=str(tmp_path))
    out = capsys.readouterr().out
    assert rc == 0, out


@pytest.mark.slow
def test_the_mutation_pass_kills_every_mutant_but_the_known_survivor(tmp_path):
    # tools/mutants.py: each wrong edit of the C core's numeric hot spots must fail the fast numeric
    # tests; the one known survivor is the offset's floor relative to |p|, which every shape's own
    # error bound covers today (a belt: no test can see it go)
    import json
    import os
    import subprocess
    import sys
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = tmp_path / "mutants.json"
    p = subprocess.run([sys.executable, os.path.join(root, "tools", "mutants.py"), "--json", str(out)],
                       capture_output=True, text=True, timeout=3600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    results = json.loads(out.read_text())["mutants"]
    survivors = {r["mutant"] for r in results if r["verdict"] != "killed"}
    assert survivors == {"offset without its floor relative to |p|"}, survivors
