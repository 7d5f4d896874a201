"""benchmarks/solve_replay.py: a run's pressure systems captured, then replayed under
several solve policies."""

from benchmark_modules import ROOT, load


def load_replay_benchmark():
    return load("solve_replay.py", "solve_replay")


def test_capture_then_replay_policies_on_the_same_systems(tmp_path, capsys):
    """The captured systems replayed: the default policy twice gives the same
    solutions (no difference), a looser tolerance another one within it, and a policy
    with an unknown key is refused. The solver's constants are restored after."""
    bench = load_replay_benchmark()
    import sph.pressure as pressure

    out = tmp_path / "systems.npz"
    bench.main(["capture", "--scene", str(ROOT / "cases" / "martin_moyce_square.toml"), "--set", "numerics.dx=0.0057",
                "--set", "numerics.scheme=explicit", "--warmup", "3", "--steps", "4", "--out", str(out)])
    systems, t0, t1 = bench.load_systems(out)
    assert len(systems) == 4 and t1 > t0
    saved = (pressure.REBUILD_APPLICATIONS, pressure._preconditioner)
    capsys.readouterr()
    bench.main(["replay", str(out), "--repeats", "1", "--policy", "default:", "--policy", "again:",
                "--policy", "loose: rtol=1e-4 rebuild=5 preconditioner=ilu drop_tol=1e-3"])
    assert (pressure.REBUILD_APPLICATIONS, pressure._preconditioner) == saved
    rows = {r[0]: r for r in ([c.strip() for c in line.strip("|").split("|")]
                              for line in capsys.readouterr().out.splitlines() if line.startswith("| "))}
    assert float(rows["again"][6]) == 0.0 and int(rows["again"][5]) == 0
    assert 0.0 < float(rows["loose"][6]) < 1e-2
    # the changed-row selection reaches the solve: no rows (changed_tol above any change)
    # is the kept factor alone (correct=0), every row corrects it
    capsys.readouterr()
    bench.main(["replay", str(out), "--repeats", "1", "--policy", "plain: correct=0", "--policy", "none: correct=1 changed_tol=1e9",
                "--policy", "rows: correct=1 changed_tol=0 changed_max=100000"])
    rows = {r[0]: r for r in ([c.strip() for c in line.strip("|").split("|")]
                              for line in capsys.readouterr().out.splitlines() if line.startswith("| "))}
    assert rows["none"][3] == rows["plain"][3] and float(rows["none"][6]) == 0.0
    assert float(rows["rows"][3]) < float(rows["plain"][3])  # every row exact: fewer applications
    assert pressure.changed_rows.__defaults__ == (pressure.CHANGED_ROW_TOLERANCE, pressure.CHANGED_ROWS_MAX)
    # the preconditioner key reaches the solve: the complete factor takes fewer
    # applications than the incomplete one, for the same solutions within the tolerance
    capsys.readouterr()
    bench.main(["replay", str(out), "--repeats", "1", "--policy", "ilu: preconditioner=ilu",
                "--policy", "lu: preconditioner=lu"])
    rows = {r[0]: r for r in ([c.strip() for c in line.strip("|").split("|")]
                              for line in capsys.readouterr().out.splitlines() if line.startswith("| "))}
    assert 1.0 <= float(rows["lu"][3]) < float(rows["ilu"][3])
    assert 0.0 < float(rows["lu"][6]) < 1e-6
    # one system, one fresh factor of each kind: the complete one solves it in one
    # application and holds more nonzeros than the incomplete one
    capsys.readouterr()
    bench.main(["factor", str(out), "--index", "2", "--repeats", "1", "--preconditioner", "ilu", "lu"])
    rows = {r[0]: r for r in ([c.strip() for c in line.strip("|").split("|")]
                              for line in capsys.readouterr().out.splitlines() if line.startswith("| "))}
    assert int(rows["lu"][4]) == 1 and int(rows["ilu"][4]) >= 1
    assert float(rows["lu"][2]) >= float(rows["ilu"][2]) >= 1.0
    for bad in (["--index", "4"], ["--preconditioner", "cholesky"]):
        try:
            bench.main(["factor", str(out), *bad])
        except SystemExit as e:
            assert bad[0] in str(e), str(e)
        else:
            raise AssertionError(f"factor {bad} was accepted")
    for bad, words in (("nothing=1", ("nothing=1", "rebuild")), ("rebuild=x", ("rebuild", "int")),
                       ("permc=RANDOM", ("permc", "COLAMD")), ("preconditioner=cholesky", ("preconditioner", "lu"))):
        try:
            bench.main(["replay", str(out), "--policy", f"bad: {bad}"])
        except SystemExit as e:
            assert all(w in str(e) for w in words), str(e)
        else:
            raise AssertionError(f"policy {bad!r} was accepted")
