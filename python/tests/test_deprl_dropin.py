"""somalab.deprl.DEP, DEP-RL's interface: shapes, batching, resets, live attributes,
snapshots and errors (the comparison with DEP-RL itself is test_deprl_reference.py)."""

import json

import numpy as np
import pytest
from gymnasium import spaces

from somalab.deprl import DEFAULT_PARAMS, DEP, OSTRICH_PARAMS


def observations(t, n_env, n, seed=0):
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, (n_env, n))
    k = np.arange(t)[:, None, None] * 0.05
    return 0.2 * np.sin(k * rng.uniform(1, 3, n) + phase)


def make(n=5, params=None, obs_shape=None):
    dep = DEP()
    dep.initialize(spaces.Box(-1, 1, obs_shape or (n,)), spaces.Box(-1, 1, (n,)))
    dep.set_params(params or OSTRICH_PARAMS)
    return dep


def test_shapes_and_ranges_follow_deprl():
    dep = make()
    assert dep.kappa == 20 and dep.buffer_size == 90 and dep.intervention_length == 4
    O = observations(100, 1, 5)
    a = dep.step(O[0, 0])
    assert a.shape == (1, 5) and dep.n_env == 1
    for o in O[1:, 0]:
        a = dep.step(o)
    assert np.all(np.abs(a) <= 1) and np.any(a != 0)
    assert dep.C.shape == dep.C_norm.shape == dep.M.shape == (1, 5, 5)
    assert np.array_equal(dep.M[0], -np.eye(5)) and dep.Cb.shape == (1, 5)
    assert dep.t == 100


def test_batched_environments_are_stepped_in_one_call_each_with_its_own_matrix():
    O = observations(150, 4, 6)
    batch = make(6)
    singles = [make(6) for _ in range(4)]
    for o in O:
        a = batch.step(o)
        for e, s in enumerate(singles):
            assert np.array_equal(a[e], s.step(o[e])[0])
    assert batch.C.shape == (4, 6, 6) and batch.n_env == 4
    assert not np.allclose(batch.C[0], batch.C[1])


def test_a_new_observation_shape_resets_like_deprl():
    dep = make(3)
    for o in observations(50, 1, 3)[:, 0]:
        dep.step(o)
    assert dep.t == 50
    dep.step(observations(1, 2, 3)[0])
    assert dep.t == 1 and dep.n_env == 2 and np.all(dep.C == 0)


def test_kappa_and_learning_act_live_and_buffers_need_set_params():
    O = observations(120, 1, 4)[:, 0]
    a, b = make(4), make(4)
    for o in O[:100]:
        a.step(o), b.step(o)
    b.kappa = 5
    assert not np.allclose(a.step(O[100]), b.step(O[100]))
    b.with_learning = False
    c = b.C.copy()
    for o in O[101:]:
        b.step(o)
    assert np.array_equal(b.C, c)


def test_save_and_load_continue_bit_for_bit(tmp_path):
    O = observations(300, 2, 5)
    a = make(5, dict(DEFAULT_PARAMS, tau=40, time_dist=20, buffer_size=100))
    for o in O[:150]:
        a.step(o)
    a.save(tmp_path / "dep.json")
    b = make(5)
    b.load(tmp_path / "dep.json")
    assert b.tau == 40 and b.n_env == 2
    for o in O[150:]:
        assert np.array_equal(a.step(o), b.step(o))
    doc = json.loads((tmp_path / "dep.json").read_text())
    doc["state"]["arrays"]["C"]["data"][0] += 1.0
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(Exception, match="checksum"):
        b.load(tmp_path / "bad.json")


def test_errors_name_the_key_and_the_fix(tmp_path):
    with pytest.raises(KeyError, match="did you mean `kappa`"):
        DEP().set_params({"kapa": 3})
    with pytest.raises(Exception, match="buffer_size.*tau \\+ time_dist"):
        make(3, dict(OSTRICH_PARAMS, buffer_size=10))
    with pytest.raises(Exception, match="normalization"):
        make(3, dict(OSTRICH_PARAMS, normalization="independant"))
    dep = make(3)
    with pytest.raises(ValueError, match="one value per motor"):
        dep.step(np.zeros(4))
    with pytest.raises(Exception, match="finite"):
        dep.step(np.array([0.0, np.inf, 0.0]))
    with pytest.raises(RuntimeError, match="initialize"):
        DEP().step(np.zeros(3))
    (tmp_path / "p.json").write_text(json.dumps({"DEP_ostrich": OSTRICH_PARAMS}))
    with pytest.raises(KeyError, match="DEP"):
        DEP(str(tmp_path / "p.json"))


def test_assignments_mid_run_act_as_in_deprl_from_the_next_step():
    # DEP-RL reads tau, time_dist, s4avg, bias_rate, normalization and regularization on every
    # step: an assignment changes the next action and keeps the buffer; buffer_size waits for
    # a reset. A controller given the new value through set_params (a reset) differs from both.
    O = observations(200, 2, 4)
    for key, value in (("tau", 4), ("time_dist", 2), ("s4avg", 3), ("bias_rate", 0.2),
                       ("normalization", "global"), ("regularization", 2),
                       ("q_norm_selector", "max")):
        a, b = make(4), make(4)
        for o in O[:120]:
            a.step(o), b.step(o)
        buffered = b.buffer
        setattr(b, key, value)
        assert b.params[key] == value and b.t == 120
        assert all(np.array_equal(x[0], y[0]) for x, y in zip(b.buffer, buffered))
        assert not np.allclose(a.step(O[120]), b.step(O[120])), key
    b.buffer_size = 300
    assert b.buffer.maxlen == 90  # until a reset, as DEP-RL's deque
    b.set_params({})
    assert b.buffer.maxlen == 300 and b.t == 0
    tau = b.tau
    with pytest.raises(Exception, match="buffer_size"):
        b.tau = 400  # the window would reach past the buffer
    assert b.tau == tau and b.params["tau"] == tau


def test_deprl_s_attributes_and_float32_actions():
    dep = make(4)
    assert dep.act_scale.dtype == np.float32 and np.array_equal(dep.act_high, np.ones(4))
    assert dep.action_space.shape == (4,) and float(dep.action_space.low[0]) == -1.0
    y = dep.step(np.zeros(4))
    assert y.dtype == np.float32 and y.shape == (1, 4)
    dep.dtype = np.float64
    assert dep.step(np.zeros(4)).dtype == np.float64
    assert len(dep.buffer) == 2 and dep.buffer[0][0].shape == (1, 4)


def test_defaults_are_deprl_0_4_s_and_0_3_2_s_are_selectable():
    assert DEP().kappa == 100.0 and DEP().tau == 20 and DEP().buffer_size == 200
    old = DEP("deprl-0.3.2")
    assert old.kappa == 10000 and old.tau == 80 and old.time_dist == 60


# The DEP entries and section names of every parameter file in DEP-RL's experiments/
# (data/deprl_experiments.json, read off its repository at 0.4.0), written back as files of
# the same form and format, the other sections holding placeholders.
def test_every_deprl_experiment_file_loads_as_it_is_and_steps(tmp_path):
    import pathlib

    fixture = json.loads((pathlib.Path(__file__).parent / "data" / "deprl_experiments.json").read_text())
    assert len(fixture["files"]) == 13
    for name, entry in fixture["files"].items():
        doc = {section: {} for section in entry["layout"]}
        doc["DEP"] = entry["DEP"]
        path = tmp_path / name.replace("/", "_")
        if name.endswith(".json"):
            path.write_text(json.dumps(doc))
        else:
            yaml = pytest.importorskip("yaml", reason="SKIPPED LOUDLY: PyYAML is not installed (pip install pyyaml)")
            path.write_text(yaml.safe_dump(doc))
        dep = DEP(str(path))
        dep.initialize(spaces.Box(-1, 1, (6,)), spaces.Box(-1, 1, (6,)))
        for o in observations(80, 1, 6)[:, 0]:
            y = dep.step(o)
        assert np.all(np.isfinite(y)), name
        for key, value in entry["DEP"].items():
            assert getattr(dep, key) == value, (name, key)


def test_agent_keys_are_kept_and_reported_once_and_misspellings_refused():
    import somalab.deprl as mod

    mod._REPORTED.discard("rl_length")
    with pytest.warns(UserWarning, match="rl_length"):
        DEP().set_params({"rl_length": 100})
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dep = DEP()
        dep.set_params({"rl_length": 50})
    assert dep.rl_length == 50
    with pytest.raises(KeyError, match="did you mean `time_dist`"):
        DEP().set_params({"time_dsit": 5})
