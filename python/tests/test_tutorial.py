"""The tutorial runs to its end (and writes its plot when matplotlib is installed)."""

import subprocess
import sys

from conftest import ROOT


def test_the_tutorial_runs(tmp_path):
    p = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / "tutorial.py"), "--out", str(tmp_path)],
        capture_output=True, text=True, check=True,
    )
    assert "mean tip error (mm):" in p.stdout
    assert "frame 3: column `f1.aa1`" in p.stdout
    assert "live: connected to interrogator" in p.stdout
    assert p.stdout.count("live frame rejected: channel 1") == 1  # the 4th of 5 frames
    assert p.stdout.count("live frame ") == 5
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "no plot" in p.stdout
    else:
        assert (tmp_path / "tutorial.png").stat().st_size > 1000
