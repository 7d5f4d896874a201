"""docs/validation/zhou_resolution.py: one coarse lattice from run to table row."""
import sys

from benchmark_modules import load as load_script
from sph import validation as V


def test_a_coarse_lattice_runs_and_gives_its_row(tmp_path, monkeypatch, capsys):
    script = load_script("zhou_resolution.py", folder="docs/validation")
    monkeypatch.setattr(sys, "argv", ["zhou_resolution.py", "--dx", "0.06", "--runs", str(tmp_path),
                                      "--end-time", "0.8", "--workers", "1"])
    script.main()
    lines = capsys.readouterr().out.splitlines()
    row = next(line for line in lines if line.startswith("| 0.06 |")).split("|")
    assert row[3].strip() == "completed"
    passes, tip, wets, depth, rise = (float(row[k]) for k in (4, 5, 6, 7, 8))
    assert 1.0 < passes < tip and 2.0 < tip < 3.2 and 1.0 < wets < 2.0 and 0.0 < depth < 0.4 and 2.0 < rise < 3.3
    point_rise, point_mean = row[10].strip(), float(row[11])
    assert point_rise.startswith("> ") or 2.0 < float(point_rise) < 3.3  # (the run ends at T = 3.23)
    assert 0.0 <= point_mean < 1.5
    assert all(any(line.startswith(f"| record (t0 = {t0} s) |") for line in lines) for t0 in V.ZHOU_T0_RANGE)
    marrone = next(line for line in lines if "Marrone" in line).split("|")
    assert 2.0 < float(marrone[10]) < 3.0  # it rises with the record, not with the three
    references = [line.split("|") for line in lines if "H/dx = 400" in line]
    assert len(references) == 3
    for ref in references:  # the rise and the impact mean at 0.16 m of each
        assert 3.0 < float(ref[10]) < 4.0 and 0.0 < float(ref[11]) < 0.5
    assert sum(1.0 < float(ref[4]) < float(ref[5]) < 3.0 for ref in references if ref[4].strip()) == 2
