"""The numerical stability stress suite runs in make test (quick mode)."""
from validation import stress


def test_stress_suite_passes(tmp_path, capsys):
    rc = stress.run(quick=True, out_dir=str(tmp_path))
    out = capsys.readouterr().out
    assert rc == 0, out
    assert (tmp_path / "summary.json").exists() and (tmp_path / "summary.md").exists()
    assert "FAIL" not in out
