"""docs/scripts/clumping.py: the clumping statistics and the compression-source
experiment of docs/performance.md (session 5)."""
import importlib.util
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def load():
    spec = importlib.util.spec_from_file_location("clumping", ROOT / "docs" / "scripts" / "clumping.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_clump_statistics_of_a_lattice_and_of_a_compressed_patch():
    clumps = load().clumps
    dx = 0.01
    i, j = np.meshgrid(np.arange(30), np.arange(30))
    pos = dx * np.column_stack([i.ravel(), j.ravel()]).astype(float)
    fluid = np.ones(len(pos), dtype=bool)
    # interior of a square lattice: the 20 sites with i^2 + j^2 < 2.5^2, none above 30
    top, many, closest = clumps(pos, fluid, dx)
    assert (top, many) == (20, 0) and np.isclose(closest, 1.0)
    centre = np.array([0.15, 0.15])
    patch = np.linalg.norm(pos - centre, axis=1) < 0.05
    squeezed = pos.copy()
    squeezed[patch] = centre + 0.6 * (pos[patch] - centre)  # 1/0.36 times the density
    top, many, closest = clumps(squeezed, fluid, dx)
    assert top > 30 and many > 0 and np.isclose(closest, 0.6)


def test_the_experiment_with_no_source_is_the_plain_run(tmp_path):
    from sph.scene import load_scene
    from sph.simulation import run

    sets = ["numerics.dx=0.05", "numerics.end_time=0.03", "numerics.scheme=explicit"]
    script = load()
    script.main(["run", str(tmp_path / "experiment"), "--alpha", "0", *[f"--set={s}" for s in sets]])
    run(load_scene(ROOT / "cases" / "zhou_1999.toml", overrides=sets), tmp_path / "plain", quiet=True)
    a, b = (tmp_path / "experiment" / "probes.csv").read_text(), (tmp_path / "plain" / "probes.csv").read_text()
    assert a == b and len(a.splitlines()) > 10
    import sph.stepping
    from sph.pressure import pressure_rhs

    assert sph.stepping.pressure_rhs is pressure_rhs  # the patch is undone
