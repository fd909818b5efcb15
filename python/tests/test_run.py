"""somalab.run: a scenario in memory gives the metrics the CLI writes, writes nothing itself,
and RunResult.save writes a run directory atomically without overwriting anything."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import somalab


@pytest.mark.parametrize("name,sets", [
    ("dep-oscillators", {"run.duration": 20, "brain.kappa": 0.6}),
    ("som-path", {}),
    ("dev-spindle", {}),
])
def test_metrics_equal_the_cli_run(name, sets, tmp_path, somalab_bin, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = somalab.run(name, set=sets, seed=3)
    assert os.listdir(tmp_path) == []  # nothing written
    cmd = [somalab_bin, "run", name, "--seed", "3", "--quiet", "--out", str(tmp_path / "cli")]
    for k, v in sets.items():
        cmd += ["--set", f"{k}={v}"]
    subprocess.run(cmd, check=True, capture_output=True)
    with open(tmp_path / "cli" / "metrics.json") as f:
        cli = json.load(f)
    assert r.metrics_tree == cli
    assert r.complete and r.seed == 3
    with open(tmp_path / "cli" / "scenario.toml") as f:
        assert r.scenario_toml == f.read()
    assert set(r.figures) == {p[:-4] for p in os.listdir(tmp_path / "cli" / "figures")}


def test_a_closed_loop_run_returns_the_recording_and_matrices():
    r = somalab.run("dep-oscillators", set=["run.duration=10"])
    assert r.columns[0] == "t"
    assert r.data.shape == (1000, len(r.columns))
    assert np.allclose(np.diff(r.column("t")), 0.01)
    rec = r.recording
    assert np.array_equal(rec["x0"], r.column("x0"))
    times, stack = r.matrices["C_hat"]
    assert stack.shape == (len(times), 2, 2)
    # Per-neuron normalisation: Ĉ's rows have norm κ = 0.5 once learning has begun.
    norms = np.linalg.norm(stack[-1], axis=1)
    assert np.allclose(norms, 0.5, rtol=1e-9)
    assert "final" in r.snapshots
    brain = somalab.Brain.from_scenario("dep-oscillators")
    brain.restore(r.snapshots["final"])
    assert np.allclose(np.linalg.norm(brain.inspect("C_hat"), axis=1), 0.5, rtol=1e-9)
    assert times[-1] == pytest.approx(9.9)  # every `record.matrix_every` = 10 ticks
    assert r.metrics["eigen.dominant_pair_share"] > 0.5  # the circular mode above κ_c


def test_same_seed_same_result_and_bad_keys_are_named():
    a = somalab.run("dep-oscillators", set={"run.duration": 5}, seed=4)
    b = somalab.run("dep-oscillators", set={"run.duration": 5}, seed=4)
    assert np.array_equal(a.data, b.data)
    with pytest.raises(somalab.SomalabError, match=r"kapa.*did you mean `kappa`"):
        somalab.run("dep-oscillators", set={"brain.kapa": 1})
    with pytest.raises(somalab.SomalabError, match="dep-oscillators"):
        somalab.run("dep-oscilators")


def test_save_writes_a_run_directory_atomically_and_never_overwrites(tmp_path):
    r = somalab.run("dep-oscillators", set={"run.duration": 5})
    out = r.save(tmp_path / "run")
    files = set()
    for root, _, names in os.walk(out):
        files |= {os.path.relpath(os.path.join(root, n), out) for n in names}
    manifest = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert set(manifest["files"]) == files
    assert manifest["seed"] == 1 and manifest["complete"] is True
    assert manifest["git_revision"] == somalab.__git_revision__
    assert {"record.csv", "metrics.json", "scenario.toml", "matrices/C_hat.csv"} <= files
    rec = np.loadtxt(tmp_path / "run" / "record.csv", delimiter=",", skiprows=1)
    assert np.array_equal(rec, r.data)  # repr round-trips every float
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    with pytest.raises(FileExistsError):
        r.save(tmp_path / "mine")
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep"
    assert [p for p in os.listdir(tmp_path) if p.startswith(".")] == []
    # A link, even a dangling one, is the user's: refused, left as it was.
    os.symlink("nowhere", tmp_path / "dangling")
    with pytest.raises(FileExistsError):
        r.save(tmp_path / "dangling")
    assert os.readlink(tmp_path / "dangling") == "nowhere"
    with pytest.raises(ValueError):
        r.save(str(tmp_path / "run") + "/..")
    # The manifest lists what was written, so that `somalab run --out` may replace it.
    assert set(manifest["written"]) == files


def test_a_saved_run_is_replaced_by_the_command_line_only_while_it_holds_just_its_files(tmp_path, somalab_bin):
    exe = somalab_bin
    r = somalab.run("dep-oscillators", set={"run.duration": 1})
    out = r.save(tmp_path / "run")
    (tmp_path / "run" / "snapshots" / "mine.json").write_text("{}")
    args = [exe, "run", "dep-oscillators", "--set", "run.duration=1", "--quiet", "--out", out]
    refused = subprocess.run(args, capture_output=True, text=True)
    assert refused.returncode == 2 and "snapshots/mine.json" in refused.stderr, refused.stderr
    assert (tmp_path / "run" / "snapshots" / "mine.json").read_text() == "{}"
    os.remove(tmp_path / "run" / "snapshots" / "mine.json")
    replaced = subprocess.run(args, capture_output=True, text=True)
    assert replaced.returncode == 0, replaced.stderr


def test_a_save_killed_midway_leaves_a_partial_that_somalab_clean_knows_as_its_own(tmp_path, somalab_bin):
    # The process is killed after writing, before the rename: what it leaves must be
    # recognisable as somalab's (owner file with host and PID), so clean removes it and only it.
    code = (
        "import os, signal, somalab\n"
        "from somalab.results import RunResult\n"
        "w = RunResult._write\n"
        "def dying(self, d):\n"
        "    w(self, d)\n"
        "    os.kill(os.getpid(), signal.SIGKILL)\n"
        "RunResult._write = dying\n"
        f"somalab.run('dep-oscillators', set={{'run.duration': 1}}).save({str(tmp_path / 'run')!r})\n"
    )
    killed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert killed.returncode == -9, killed.stderr
    (tmp_path / ".notes.partial-1").mkdir()  # the user's, with no owner file
    partials = sorted(p for p in os.listdir(tmp_path) if p.startswith(".run.partial-"))
    assert len(partials) == 1 and not (tmp_path / "run").exists()
    owner = (tmp_path / partials[0] / ".somalab-partial").read_text().split()
    assert owner[1] == partials[0].split("-")[1]  # the PID in the name is the owner's
    cleaned = subprocess.run([somalab_bin, "clean", str(tmp_path)], capture_output=True, text=True)
    assert cleaned.returncode == 0, cleaned.stderr
    assert partials[0] in cleaned.stdout + cleaned.stderr
    assert sorted(os.listdir(tmp_path)) == [".notes.partial-1"]


def test_the_catalog_and_kinds_are_listed():
    cat = somalab.catalog()
    assert "dep-pendulum" in cat and "soft-circle" in cat
    assert "kind = \"muscle_arm\"" in somalab.scenario_text("dep-pendulum")
    assert {"muscle_arm", "soft_arm", "dev_arm", "oscillators"} <= set(somalab.kinds("body"))
    with pytest.raises(somalab.SomalabError, match="section"):
        somalab.kinds("bodies")


def test_sizes_past_the_resource_bounds_are_refused_naming_the_key_until_allowed():
    with pytest.raises(somalab.SomalabError, match=r"number of sensors.*somalab\.allow_large"):
        somalab.Brain("dep", 20000)  # 20 000² matrices: 19 GiB of buffers
    was = somalab.allow_large()
    try:
        with pytest.raises(somalab.SomalabError, match="raised bound"):
            somalab.Brain("dep", 200000)  # past even 64 × 2 GiB
    finally:
        assert somalab.allow_large(was) is True
