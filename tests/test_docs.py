"""The user documentation agrees with the code, and the project stands alone."""
import subprocess
import sys
from pathlib import Path

import numpy as np

from sph import scene

ROOT = Path(__file__).resolve().parents[1]


def test_the_scene_reference_is_generated_from_the_schema():
    check = subprocess.run([sys.executable, str(ROOT / "docs" / "scripts" / "scene_reference.py"), "--check"],
                           capture_output=True, text=True)
    assert check.returncode == 0, check.stderr
    page = (ROOT / "docs" / "scenes.md").read_text()
    for section, keys in scene._KNOWN_KEYS.items():
        for key in keys:
            assert f"{key} =" in page or f"[{key}]" in page or f"[[{key}]]" in page, (section, key)


def test_no_file_of_the_project_refers_outside_it():
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True).stdout.split()
    if not tracked:  # not a git checkout: every file below the root
        tracked = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file() and ".git" not in p.parts]
    outside = "../" + "shared"
    offenders = [name for name in tracked if (ROOT / name).is_file() and name.endswith((".py", ".md", ".toml", ".sh"))
                 and outside in (ROOT / name).read_text(errors="ignore")]
    assert not offenders


def test_every_data_file_names_its_source():
    files = sorted((ROOT / "data").rglob("*.csv"))
    assert len(files) >= 8
    for path in files:
        first = path.read_text().splitlines()[0]
        assert first.startswith("# source:") and "original:" in first, path


def test_the_getting_started_scenes_run(tmp_path):
    from sph.scene import parse_scene
    from sph.simulation import run
    import tomllib

    text = (ROOT / "docs" / "getting_started.md").read_text()
    scenes = [block.split("```", 1)[0] for block in text.split("```toml\n")[1:]]
    assert len(scenes) == 2
    for k, toml in enumerate(scenes):
        raw = tomllib.loads(toml)
        raw["numerics"]["end_time"] = 0.01
        result = run(parse_scene(raw), tmp_path / str(k), quiet=True)
        assert result["status"] == "completed"


def test_user_files_carry_no_development_history():
    word = "sess" + "ion"  # not spelled out, so that this file passes its own test
    pattern = __import__("re").compile(rf"\b{word}s?\b", __import__("re").IGNORECASE)
    offenders = []
    for folder in ("docs", "sph", "fem_reference", "cases", "tests"):
        for path in (ROOT / folder).rglob("*"):
            if path.is_file() and path.suffix in (".md", ".py", ".toml", ".sh") and pattern.search(path.read_text()):
                offenders.append(str(path.relative_to(ROOT)))
    readme = (ROOT / "README.md").read_text()
    assert not pattern.search(readme) and not offenders, offenders
    assert len(readme.splitlines()) < 150


def test_every_bundled_case_says_what_it_reproduces(capsys):
    from sph.cli import main

    for path in sorted((ROOT / "cases").glob("*.toml")):
        head = "\n".join(path.read_text().splitlines()[:12])
        assert "# Reproduces:" in head and "Run time" in head and "Expected:" in head, path.name
    assert main(["list"]) == 0
    listed = capsys.readouterr().out
    assert all(path.stem in listed for path in (ROOT / "cases").glob("*.toml"))


def test_the_getting_started_comparison_runs_against_a_users_data(tmp_path, monkeypatch):
    """The page's [[validation]] snippet, added to its first scene, with a data file of
    the user's in $SPH_DATA: the run's summary keeps the comparison's measures."""
    import json
    import tomllib

    from sph.scene import parse_scene
    from sph.simulation import run

    text = (ROOT / "docs" / "getting_started.md").read_text()
    scene = text.split("```toml\n")[1].split("```", 1)[0]
    snippet = text.split("## Compare a probe with your measurements")[1].split("```\n")[1]
    raw = tomllib.loads(scene + "\n" + snippet)
    raw["numerics"]["end_time"] = 0.01
    data = tmp_path / "data" / raw["validation"][0]["data"]["file"]
    data.parent.mkdir(parents=True)
    t = np.linspace(0.0, 1.0, 51)
    data.write_text("# source: a test\nt_s,depth_m\n" + "".join(f"{a},{0.02 * a}\n" for a in t))
    monkeypatch.setenv("SPH_DATA", str(tmp_path / "data"))
    result = run(parse_scene(raw), tmp_path / "run", quiet=True)
    assert result["status"] == "completed"
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    errors = summary["validation"]["errors"]
    assert {"gauge_rms", "gauge_rms@0.1", "gauge_arrival_record@0.14", "gauge_peak_time_error"} <= set(errors)
    assert summary["validation"]["tables"][0]["title"].startswith("against my flume")


def test_the_python_page_runs(tmp_path, monkeypatch):
    """docs/python.md's code blocks, in order, in a fresh folder."""
    text = (ROOT / "docs" / "python.md").read_text()
    blocks = [block.split("```", 1)[0] for block in text.split("```python\n")[1:]]
    assert len(blocks) == 2
    monkeypatch.chdir(tmp_path)
    namespace = {}
    for block in blocks:
        exec(compile(block, "docs/python.md", "exec"), namespace)
    assert namespace["result"].status == "completed" and len(namespace["grid"]) > 10
    assert namespace["again"].summary == namespace["result"].summary
