"""somalab.DEP and somalab.Brain: the paper rule against the CLI's `brain run`, bit for bit;
live parameters, freezing, snapshots and errors."""

import subprocess

import numpy as np
import pytest

import somalab

# Four parameter sets that together use every option of the paper rule's tick
# (docs/model/dep.md §2–§6): normalisations, velocity norms, delay copies with extra channels,
# smoothing, the bias integrator, LpzRobots' spellings, DHL and DEP-RL's mode.
PARAM_SETS = [
    {"kappa": 0.9, "tau": 0.5, "time_dist": 0.03},
    {"kappa": 1.2, "tau": 0.3, "time_dist": 0.02, "delay": 0.05, "motors": 2,
     "normalization": "per_neuron_lpz", "velocity_norm": "paper", "r": 0.001,
     "bias_rate": 0.01, "extra_gain": 3.0, "m_sign": -1.0},
    {"synboost": 2.0, "urate": 0.05, "timedist": 0.01, "indnorm": 0, "s4avg": 3.0,
     "velocity_norm": "chi", "chi_c": 0.01, "regularization": 10, "c0": 0.2},
    {"mode": "deprl", "kappa": 3.0, "tau": 0.2, "time_dist": 0.04, "rule": "dep"},
    {"kappa": 0.8, "tau": 0.4, "time_dist": 0.02, "rule": "dhl", "normalization": "none",
     "learning": True, "eigen_every": 7},
]


def sensors(n=4, t=600, seed=0):
    rng = np.random.default_rng(seed)
    k = np.arange(t)[:, None] * 0.01
    phases = rng.uniform(0, 2 * np.pi, n)
    freqs = rng.uniform(0.5, 2.0, n)
    return 0.5 * np.sin(2 * np.pi * freqs * k + phases) + 0.01 * rng.standard_normal((t, n))


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v)


@pytest.mark.parametrize("params", PARAM_SETS)
def test_paper_rule_equals_the_cli_brain_run_bit_for_bit(params, tmp_path, somalab_bin):
    X = sensors()
    with open(tmp_path / "sensors.csv", "w") as f:
        f.write(",".join(f"s{i}" for i in range(X.shape[1])) + "\n")
        for row in X:
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    brain = "[run]\ncontrol_hz = 100\n[brain]\nkind = \"dep\"\n" + "".join(
        f"{k} = {toml_value(v)}\n" for k, v in params.items())
    (tmp_path / "brain.toml").write_text(brain)
    subprocess.run([somalab_bin, "brain", "run", "--brain", str(tmp_path / "brain.toml"),
                    "--sensors", str(tmp_path / "sensors.csv"), "--out", str(tmp_path / "y.csv")],
                   check=True, capture_output=True)
    cli = np.loadtxt(tmp_path / "y.csv", delimiter=",", skiprows=1, ndmin=2)
    dep = somalab.DEP(X.shape[1], dt=0.01, **params)
    ours = dep.run(X)
    assert ours.shape == cli.shape
    # Bit for bit: the same rule, the same operation order, CSV numbers round-trip exactly.
    assert np.array_equal(ours, cli), np.abs(ours - cli).max()
    # Stepping tick by tick gives the same as run().
    dep2 = somalab.DEP(X.shape[1], dt=0.01, **params)
    stepped = np.array([dep2.step(x) for x in X])
    assert np.array_equal(stepped, ours)


def test_the_paper_rule_learns_a_rotation_from_two_oscillating_channels():
    # Two channels in quadrature: DEP's C picks up their rotation, R = Ĉ Mᵀ gets a complex pair.
    t = np.arange(3000) * 0.01
    X = np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)], 1)
    dep = somalab.DEP(2, kappa=1.0, tau=1.0, time_dist=0.05)
    dep.run(X)
    ev = dep.eigenvalues()
    # χ_t and v_t = χ_{t−θ} of a 1 Hz rotation differ by the angle ωθ = 2π·1·0.05 rad, so R is
    # a rotation by about that angle (the EMA's finite memory and the normalisation of rows
    # that are not exactly orthogonal leave a few per cent).
    assert abs(abs(np.angle(ev[0])) - 2 * np.pi * 0.05) < 0.1 * 2 * np.pi * 0.05
    assert ev[0].imag != 0 and np.isclose(ev[0], np.conj(ev[1]))
    # Per-neuron normalisation: every row of Ĉ has norm κ (docs/model/dep.md §4.1).
    assert np.allclose(np.linalg.norm(dep.C_hat, axis=1), 1.0, rtol=1e-9)


def test_kappa_changes_live_and_freezing_keeps_c():
    X = sensors(3, 400)
    dep = somalab.DEP(3, kappa=0.5, tau=0.5, time_dist=0.02)
    dep.run(X[:300])
    dep.kappa = 1.5
    assert dep.kappa == 1.5
    dep.step(X[300])
    assert np.allclose(np.linalg.norm(dep.C_hat, axis=1), 1.5, rtol=1e-9)
    dep.learning = False
    c = dep.C.copy()
    dep.run(X[301:])
    assert np.array_equal(dep.C, c)
    assert dep.learning is False


def test_a_snapshot_restores_the_learned_state_exactly(tmp_path):
    X = sensors(3, 500)
    a = somalab.DEP(3, kappa=0.7, tau=0.4, time_dist=0.03)
    a.run(X[:250])
    a.save(tmp_path / "a.json")
    b = somalab.DEP(3, kappa=0.7, tau=0.4, time_dist=0.03)
    b.load(tmp_path / "a.json")
    for name in ("C", "C_hat", "h"):
        assert np.array_equal(a.inspect(name), b.inspect(name)), name
    # Frozen, the restored brain acts exactly as the stored one (the velocity history is not
    # part of the learned state, so with learning on the two agree only after θ ticks).
    a.learning = b.learning = False
    assert np.array_equal(a.run(X[250:]), b.run(X[250:]))
    text = (tmp_path / "a.json").read_text().replace('"brain": "dep"', '"brain": "dap"')
    with pytest.raises(somalab.SomalabError, match="checksum|brain"):
        b.restore(text)


def test_bad_input_names_the_key_the_value_and_the_fix():
    with pytest.raises(somalab.SomalabError, match=r"unknown key `kapa`.*did you mean `kappa`"):
        somalab.DEP(3, kapa=0.5)
    with pytest.raises(somalab.SomalabError, match=r"brain.kappa.*-1.*\[0, 10000\]"):
        somalab.DEP(3, kappa=-1.0)
    with pytest.raises(somalab.SomalabError, match=r"brain.kind.*did you mean \"dep\""):
        somalab.Brain("dap", 3)
    dep = somalab.DEP(3)
    with pytest.raises(somalab.SomalabError, match="expected 3 values, found 2"):
        dep.step(np.zeros(2))
    with pytest.raises(somalab.SomalabError, match="sensor x1 is NaN"):
        dep.step(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(somalab.SomalabError, match="expected 3 columns"):
        dep.run(np.zeros((5, 4)))
    with pytest.raises(somalab.SomalabError, match="unknown inspectable `Q`.*C_hat"):
        dep.inspect("Q")


def test_step_writes_into_out_without_a_new_array():
    dep = somalab.DEP(2, kappa=0.5)
    out = np.empty(2)
    got = dep.step(np.array([0.1, 0.2]), out=out)
    assert got is out


def test_every_brain_kind_is_reachable_and_listed():
    kinds = somalab.kinds("brain")
    assert {"dep", "readout", "dev_agent", "llm_reach"} <= set(kinds)
    names = {p["name"] for p in somalab.params("brain", "dep")}
    assert {"kappa", "tau", "time_dist", "delay", "normalization", "synboost"} <= names
    kappa = next(p for p in somalab.params("brain", "dep") if p["name"] == "kappa")
    assert (kappa["min"], kappa["max"], kappa["type"]) == (0.0, 1e4, "float")
    b = somalab.Brain.from_scenario("dep-pendulum")
    assert (b.kind, b.n_inputs, b.n_outputs) == ("dep", 9, 9)
    assert b.get_param("kappa") == 0.225 and b.get_param("delay") == 0.45
