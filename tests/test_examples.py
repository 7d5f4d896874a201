"""The scripts of docs/examples/ run, each on its coarse setting (--quick), and draw their figure."""
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"
NAMES = ("dam_break", "frames", "wall_pressure", "sweep", "fem")


def test_every_example_is_run_here_and_shown_in_the_gallery():
    assert sorted(p.stem for p in EXAMPLES.glob("*.py")) == sorted(NAMES)
    gallery = (EXAMPLES.parent / "examples.md").read_text()
    for name in NAMES:
        assert f"examples/{name}.py" in gallery and f"examples/figures/{name}.png" in gallery
        assert (EXAMPLES / "figures" / f"{name}.png").exists()


@pytest.mark.parametrize("name", NAMES)
def test_the_example_runs_and_draws_its_figure(tmp_path, name):
    done = subprocess.run([sys.executable, str(EXAMPLES / f"{name}.py"), "--quick", "--out", str(tmp_path)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (tmp_path / f"{name}.png").stat().st_size > 5000
