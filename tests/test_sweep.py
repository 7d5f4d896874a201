"""``sph sweep``: grid parsing, run names, resume, the Pareto front, and one small
sweep through a real local Dask cluster."""
import csv
import math
import os
import re
from pathlib import Path

import pytest

from sph import sweep as S
from sph.cli import main
from sph.scene import load_scene
from sph.simulation import run

CASES = Path(__file__).resolve().parents[1] / "cases"
SCENE = str(CASES / "martin_moyce_square.toml")


def test_parse_grid_values_quoting_and_bare_words():
    grid = S.parse_grid(["numerics.dx=0.01, 0.02", 'numerics.scheme="implicit",explicit',
                         "water[0].x=[0, 0.05],[0, 0.057]", "probes[0].name='a,b',c",
                         "numerics.relaxation={ pressure = 0.3, velocity = 0.4 }"])
    assert grid == [("numerics.dx", ["0.01", "0.02"]),
                    ("numerics.scheme", ['"implicit"', "explicit"]),
                    ("water[0].x", ["[0, 0.05]", "[0, 0.057]"]),
                    ("probes[0].name", ["'a,b'", "c"]),
                    ("numerics.relaxation", ["{ pressure = 0.3, velocity = 0.4 }"])]
    assert [S.value_label(v) for v in ("0.0100", '"implicit"', "explicit", "[0, 0.05]", "true", "1e-3")] == \
        ["0.01", "implicit", "explicit", "[0, 0.05]", "true", "0.001"]


@pytest.mark.parametrize("texts, words", [
    (["numerics.dx"], "expected KEY=V1,V2"),
    (["=0.1,0.2"], "expected KEY=V1,V2"),
    (["numerics.dx="], "empty value"),
    (["numerics.dx=0.1,,0.2"], "empty value"),
    (["numerics.dx=0.1,"], "empty value"),
    (["numerics.dx=0.1", "numerics.dx=0.2"], "given twice"),
    (["numerics.scheme=explicit,\"explicit\""], "are the same"),
    ([], "at least one"),
])
def test_parse_grid_errors_name_the_flag(texts, words):
    with pytest.raises(S.SweepError, match="--grid") as info:
        S.parse_grid(texts)
    assert words in str(info.value)


def test_combinations_and_names():
    grid = S.parse_grid(["numerics.dx=0.01,0.02,0.03", 'numerics.scheme="implicit",explicit',
                         "water[0].x=[0, 0.05]"])
    combos = S.combinations(grid)
    assert len(combos) == 6
    assert S.overrides(combos[1]) == ["numerics.dx=0.01", "numerics.scheme=explicit", "water[0].x=[0, 0.05]"]
    names = [S.run_name(c) for c in combos]
    assert len(set(names)) == 6
    assert names[0] == "numerics.dx=0.01__numerics.scheme=implicit__water_0_.x=0_0.05"
    assert all(re.fullmatch(r"[A-Za-z0-9._+=-]+", n) for n in names)
    long = S.run_name((("description", "x" * 500),))
    assert len(long) <= S.MAX_NAME and long != S.run_name((("description", "x" * 499),))


def test_resume_skips_the_runs_with_a_final_status(tmp_path):
    names = [S.run_name(c) for c in S.combinations(S.parse_grid(["numerics.dx=1,2,3,4,5,6"]))]
    path = tmp_path / S.CSV_NAME
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "numerics.dx", "status", "message"])
        w.writerows([[names[0], "1", "completed", ""], [names[1], "2", "diverged: NaN or infinite value", "..."],
                     [names[2], "3", "failed", "boom"], [names[3], "4", "interrupted", ""],
                     ["some_other_run", "9", "completed", ""]])
    recorded = S.read_rows(path)
    assert S.runs_to_do(names, recorded) == [names[3], names[4], names[5]]
    assert S.runs_to_do(names, {}) == names


def test_pareto_front_of_a_hand_made_set():
    cost = [1.0, 2.0, 3.0, 4.0, 2.0, 5.0, math.nan, 0.5, 3.0]
    err = [0.5, 0.3, 0.35, 0.1, 0.3, 0.1, 0.01, math.inf, 0.2]
    # 4 equals 1 (only one is kept), 2 is beaten by 8, 5 by 3; 6 and 7 are not finite
    assert S.pareto_front(cost, err) == [0, 1, 8, 3]
    assert S.pareto_front([], []) == []


def test_the_plotted_error_is_one_over_the_whole_clock_range():
    """A Zhou sweep's first columns are a measure at the ends of the clock range and its
    best over it: the plot takes the one without "@"; without it, the first finite one."""
    rows = [{"run": "a", "exp_H1_rms@3.37": 0.1, "exp_H1_rms": 0.05, "fem_velocity_l2": 0.2},
            {"run": "b", "exp_H1_rms@3.37": 0.2, "exp_H1_rms": 0.07}]
    assert S.error_column(rows) == "exp_H1_rms"
    assert S.error_column([{"run": "a", "exp_x@1": math.nan, "exp_y@2": 0.3}]) == "exp_y@2"
    assert S.error_column([{"run": "a", "status": "failed"}]) is None


def test_a_failing_run_is_a_row_not_an_exception(tmp_path):
    scene = load_scene(SCENE, overrides=["numerics.dx=0.0114"])
    (tmp_path / "file").write_text("not a folder")
    row = S.run_one(scene, tmp_path / "file")
    assert row["status"] == "failed" and "Error" in row["message"]


def test_an_interrupted_run_continues_from_its_checkpoint(tmp_path):
    scene = load_scene(SCENE, overrides=["numerics.dx=0.0114", "numerics.end_time=0.03", "numerics.threads=1"])
    whole = S.run_one(scene, tmp_path / "whole")
    run(scene, tmp_path / "split", quiet=True, max_steps=10)  # as if the sweep had been killed
    split = S.run_one(scene, tmp_path / "split")
    assert whole["status"] == split["status"] == "completed"
    assert split["steps"] == whole["steps"] > 10
    assert (tmp_path / "split" / "probes.csv").read_text() == (tmp_path / "whole" / "probes.csv").read_text()


@pytest.mark.parametrize("grid, key", [
    ("numerics.dx=0.0114,-0.01", "numerics.dx"),
    ("physics.colour=1,2", "physics.colour"),
    ("numerics.scheme=implicit,implcit", "numerics.scheme"),
    ("numerics.dx", "--grid"),
    ("numerics.dx=", "--grid"),
])
def test_a_bad_grid_exits_2_before_any_work(tmp_path, capsys, grid, key):
    out = tmp_path / "sweep"
    assert main(["sweep", SCENE, "--grid", grid, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert key in err and "--grid" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_more_threads_at_once_than_cores_exits_2_before_any_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    out = tmp_path / "sweep"
    assert main(["sweep", SCENE, "--grid", "numerics.threads=1,2", "--workers", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--grid numerics.threads=2" in err and "more threads than the 2 cores" in err
    assert not out.exists()


def test_a_small_sweep_on_a_local_dask_cluster(tmp_path, capsys):
    text = Path(SCENE).read_text()
    text = text.replace("end_time = 0.23 ", "end_time = 0.07 ").replace("interval = 0.01", "interval = 0.07")
    scene = tmp_path / "short.toml"
    scene.write_text(text)
    assert load_scene(scene).numerics.end_time == 0.07  # t sqrt(g/a) = 0.92: three front points
    out = tmp_path / "sweep"
    args = ["sweep", str(scene), "--grid", "numerics.dx=0.0095,0.0114", "--grid", "numerics.scheme=implicit,explicit",
            "--workers", "2", "--out", str(out)]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "[4/4]" in printed
    rows = list(S.read_rows(out / S.CSV_NAME).values())
    assert len(rows) == 4 and all(r["status"] == "completed" for r in rows)
    assert {(r["numerics.dx"], r["numerics.scheme"]) for r in rows} == \
        {(dx, s) for dx in ("0.0095", "0.0114") for s in ("implicit", "explicit")}
    errors = [c for c in rows[0] if c.startswith("exp_")]
    assert "exp_front_max_relative" in errors
    for r in rows:
        assert (out / r["run"] / "summary.json").exists()
        assert float(r["steps"]) > 0 and float(r["wall_clock_s"]) > 0 and float(r["final_time"]) == pytest.approx(0.07)
        assert all(math.isfinite(float(r[c])) for c in errors)
    assert (out / S.PARETO_NAME).stat().st_size > 0
    assert main(args) == 0  # everything recorded: nothing runs again
    assert "0 to run" in capsys.readouterr().out


def test_pareto_png_plots_each_error_measure_and_the_runs_no_run_beats_in_all(tmp_path):
    """A coarse run is on the front of one measure but not of the others: the joint
    front keeps every run that no run beats in every plotted measure; the plot has a
    panel per error measure (not the model's own values, not the clock's ends)."""
    rows = [{"run": "coarse", "wall_clock_s": 1.0, "exp_H1_rms": 0.30, "exp_P1_rise": 2.9, "exp_P1_rise_error": 0.20,
             "exp_P1_rise_error@3.37": 0.3, "status": "completed"},
            {"run": "fine", "wall_clock_s": 5.0, "exp_H1_rms": 0.10, "exp_P1_rise": 2.8, "exp_P1_rise_error": 0.05,
             "status": "completed"},
            {"run": "waste", "wall_clock_s": 6.0, "exp_H1_rms": 0.20, "exp_P1_rise": 2.7, "exp_P1_rise_error": 0.10,
             "status": "completed"}]
    assert S.error_columns(rows) == ["exp_H1_rms", "exp_P1_rise_error"]
    costs = [r["wall_clock_s"] for r in rows]
    assert S.joint_front(costs, [[r["exp_H1_rms"] for r in rows], [r["exp_P1_rise_error"] for r in rows]]) == [0, 1]
    assert S.joint_front([1.0, 2.0], [[0.1, 0.2], [0.3, 0.1]]) == [0, 1]  # each better in one
    assert S.joint_front([1.0, 2.0, math.nan], [[0.1, 0.05, 0.0]]) == [0, 1]
    assert S.error_columns([{"run": "a", "exp_P1_rise": 2.8}]) == ["exp_P1_rise"]  # no error: the first measure
    import matplotlib.image
    S.write_pareto(rows, tmp_path / "pareto.png", ["run"], title="zhou")
    height, width = matplotlib.image.imread(tmp_path / "pareto.png").shape[:2]
    assert height == 900 and width == 900  # two panels of 4.5 x 9 inches at 100 dpi
