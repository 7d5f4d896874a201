"""The Python entry point (sph.load_scene, sph.run, sph.open_run; docs/python.md)."""
import numpy as np
import pandas as pd
import pytest

import sph
from sph.cli import main
from sph import validation as V

COARSE = ["numerics.dx=0.0057", "numerics.end_time=0.05", "output.interval=0.025"]


def test_a_run_from_python_gives_its_probes_frames_summary_and_comparison(tmp_path):
    """The probes as a DataFrame equal to probes.csv, the frames at their times through
    pyvista, the summary, and the case's comparison equal to sph.validation's."""
    scene = sph.load_scene("martin_moyce_square", overrides=COARSE)
    result = sph.run(scene, out=tmp_path, progress=False)
    assert result.status == "completed" and result.summary["fluid_particles"] == 100
    probes = result.probes
    assert isinstance(probes, pd.DataFrame) and list(probes.columns) == ["time", "front", "residual_height",
                                                                         "divergence"]
    raw = V.read_probes(tmp_path / "probes.csv")
    assert np.array_equal(probes["front"].to_numpy(), raw["front"])
    t, front = result.probe("front")
    assert np.array_equal(t, raw["time"]) and np.array_equal(front, raw["front"])
    assert result.times == pytest.approx([0.0, 0.025, 0.05])
    for time in result.times:
        mesh = result.frame(time)
        assert {"pressure", "velocity", "kind"} <= set(mesh.point_data.keys())
    with pytest.raises(KeyError, match="the frames' times: 0, 0.025, 0.05"):
        result.frame(0.01)
    with pytest.raises(KeyError, match="its columns: front"):
        result.probe("P1")
    errors, expected = result.comparison()["errors"], V.scene_errors(scene, raw)
    assert errors.keys() == expected.keys()
    assert all(np.array_equal(errors[k], expected[k], equal_nan=True) for k in errors)
    assert sph.open_run(tmp_path).summary == result.summary
    assert result.diagnostics["dt"].gt(0).all()


def test_sph_run_and_the_api_write_the_same_run(tmp_path):
    """`sph run` goes through sph.run: the same probes, bit for bit."""
    assert main(["run", "martin_moyce_square", "--out", str(tmp_path / "cli"), "--quiet",
                 *[a for o in COARSE for a in ("--set", o)]]) == 0
    cli = (tmp_path / "cli" / "probes.csv").read_text()
    api = sph.run(sph.load_scene("martin_moyce_square", COARSE), out=tmp_path / "api2", progress=False)
    assert (api.folder / "probes.csv").read_text() == cli


def test_open_run_refuses_a_folder_without_a_run(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a run folder"):
        sph.open_run(tmp_path)
