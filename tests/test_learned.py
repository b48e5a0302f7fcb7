"""morphval.learned and ``morphval learn``: a policy learned on the target's balance task,
carried to the originals dimensionlessly and naively, beside the LQR.

The training tests need the ``rl`` extra (stable-baselines3 and torch) and skip without
it; the rest (the numpy policy, its cache file, the carried evaluation, bad input) runs
everywhere, with laws made here rather than trained.
"""
import contextlib
import io
import json
import os
import sys

import numpy as np
import pytest

from morphval import learned
from morphval.cli import main
from morphval.systems import get

#: the contract page's keys of the document
ROW_KEYS = {"system", "family", "parameter", "reference_length", "target_params",
            "training", "on_target", "points"}
WAY_KEYS = {"return", "return_min", "return_max", "stabilized_fraction"}


def rl():
    pytest.importorskip("stable_baselines3")
    pytest.importorskip("torch")


def random_policy(seed=0, hidden=8):
    """An untrained tanh MLP of the learned policy's shape: it should balance nothing."""
    rng = np.random.default_rng(seed)
    shapes = [(hidden, 4), (hidden, hidden), (1, hidden)]
    return learned.Policy([rng.normal(size=s) for s in shapes],
                          [rng.normal(size=s[0]) for s in shapes], learned.ACTION_LIMIT,
                          learned.Settings(target="cart_pole", hidden=(hidden, hidden)))


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


# ---- the policy and its cache --------------------------------------------------------
def test_a_saved_policy_reads_back_the_same(tmp_path):
    policy = random_policy()
    path = str(tmp_path / "p.npz")
    policy.save(path)
    again = learned.load(path, policy.settings)
    x = np.linspace(-1, 1, 4)
    assert np.array_equal(again(x), policy(x))
    assert np.array_equal(policy({"position": x[:2], "velocity": x[2:]}), policy(x))
    assert np.all(np.abs(policy(10 * x)) <= learned.ACTION_LIMIT)
    with pytest.raises(ValueError, match="other settings"):
        learned.load(path, learned.Settings(target="cart_pole", seed=1))


@pytest.mark.parametrize("content", [b"", b"not a policy", b"PK\x03\x04 broken zip"])
def test_a_corrupt_cache_file_is_not_a_policy(tmp_path, content):
    path = tmp_path / "p.npz"
    path.write_bytes(content)
    with pytest.raises(ValueError, match="not a saved policy"):
        learned.load(str(path))


def test_non_finite_weights_are_not_a_policy(tmp_path):
    policy = random_policy()
    policy.weights[0][0, 0] = np.nan
    policy.save(str(tmp_path / "p.npz"))
    with pytest.raises(ValueError, match="non-finite"):
        learned.load(str(tmp_path / "p.npz"))


def test_a_tiny_training_gives_a_finite_policy_cached_and_reused(tmp_path):
    rl()
    first, info = learned.policy("cart_pole", out=str(tmp_path), timesteps=64, seed=0)
    assert not info["cached"] and os.path.exists(info["path"])
    assert all(np.all(np.isfinite(w)) for w in first.weights + first.biases)
    assert np.all(np.isfinite(first(np.zeros(4))))
    second, info2 = learned.policy("cart_pole", out=str(tmp_path), timesteps=64, seed=0)
    assert info2 == {"path": info["path"], "cached": True, "seconds": 0.0, "cpu_seconds": 0.0}
    assert all(np.array_equal(a, b) for a, b in zip(first.weights, second.weights))
    # seeded: a training with the same settings gives the same weights
    third = learned.train(first.settings)
    assert all(np.allclose(a, b, rtol=0, atol=1e-6) for a, b in zip(first.weights, third.weights))


def test_a_corrupt_cache_file_is_trained_again(tmp_path, monkeypatch):
    """Not a traceback: the file is trained again (here by a stand-in training) and
    rewritten, and the next call reads it."""
    trained = []

    def train(settings):
        trained.append(settings)
        return learned.Policy(random_policy().weights, random_policy().biases,
                              settings.action_limit, settings)

    monkeypatch.setattr(learned, "train", train)
    settings = learned._settings("cart_pole", 64, 0)
    path = learned.cache_path(str(tmp_path), settings)
    with open(path, "wb") as f:
        f.write(b"garbage")
    policy, info = learned.policy("cart_pole", out=str(tmp_path), timesteps=64, seed=0)
    assert not info["cached"] and trained == [settings]
    again, info = learned.policy("cart_pole", out=str(tmp_path), timesteps=64, seed=0)
    assert info["cached"] and len(trained) == 1
    assert np.array_equal(again(np.ones(4)), policy(np.ones(4)))


def test_the_numpy_policy_is_stable_baselines3s_deterministic_action():
    rl()
    sb3, _ = learned._require_rl()
    from morphval import envs

    settings = learned.Settings(target="cart_pole")
    env = learned.gym_env(envs.load("cart_pole", random=0), settings.action_limit,
                          settings.obs_scale)
    model = sb3.PPO("MlpPolicy", env, seed=3, device="cpu", n_steps=64, batch_size=64)
    policy = learned._numpy_policy(model, settings)
    x = np.random.default_rng(0).normal(size=(20, 4)).astype(np.float32)
    ours = np.array([policy(v) for v in x])
    theirs = model.predict(settings.obs_scale * x, deterministic=True)[0]
    assert np.allclose(ours, theirs, rtol=0, atol=1e-5)  # torch's float32 against float64


# ---- carried to the originals ------------------------------------------------------------
def test_the_evaluation_can_fail_and_naive_is_the_learned_law_on_the_target():
    target = get("cart_pole")
    result = learned.evaluate(random_policy(), target, episodes=1)
    assert set(result) == set(learned.WAYS)
    assert all(set(r) == WAY_KEYS for r in result.values())
    assert result["dimensionless"]["stabilized_fraction"] == 0  # untrained: falls
    assert result["lqr"]["stabilized_fraction"] == 1
    # on the target, the naive SI law is the learned one in metres and newtons: the same
    # run to rounding (the scalings' round trip, ~1e-16 per step over 1000 steps)
    assert result["naive"]["return"] == pytest.approx(result["dimensionless"]["return"],
                                                      rel=1e-9)


def test_a_good_law_carried_naively_to_a_large_original_fails():
    """The target's LQR as the "policy": carried dimensionlessly it holds the rotary
    pendulum at 10^4 reference lengths; fed raw SI numbers it does not (its torque is the
    cart's force, R = 2150 m times too small)."""
    base = get("rotary_pendulum")
    law = learned.lqr_law(base.target_system())
    result = learned.evaluate(lambda x: law({"position": x[:2], "velocity": x[2:]})
                              if not isinstance(x, dict) else law(x),
                              base, growth=1e4 * base.reference(), episodes=1)
    assert result["dimensionless"]["stabilized_fraction"] == 1
    assert result["naive"]["stabilized_fraction"] == 0
    assert result["lqr"]["return"] == pytest.approx(result["dimensionless"]["return"],
                                                    rel=1e-12)


def test_naive_sends_the_targets_si_output_to_the_grown_original_as_it_is():
    """At R = 100 m the rotary pendulum's torque gets the cart-pole policy's newtons as
    newton metres, and the policy gets the arm's radians as metres (the original's own
    scaling at that size maps the action back to ctrl)."""
    from morphval import envs

    base = get("rotary_pendulum")
    target, law = base.target_system(), random_policy()
    env = envs.load(base, growth=100.0, random=0)
    env.reset()
    physics = env.physics
    action = learned.naive(law, target)(physics)
    t = target.scaling()
    raw = np.concatenate(t.state(physics.data.qpos[:2], physics.data.qvel[:2]))
    assert np.allclose(physics.scaling.input_back(action), t.input_back(law(raw)),
                       rtol=1e-12, atol=0)


def test_the_originals_of_the_cart_pole():
    assert learned.originals("cart_pole") == ["rotary_pendulum", "pendubot"]
    assert "cart_pole" in learned.targets() and "pendubot" not in learned.targets()


# ---- the command line -----------------------------------------------------------------
@pytest.mark.parametrize("argv, says", [
    (["learn", "no_such"], "target"),
    (["learn", "pendubot"], "target"),
    (["learn", "cart_pole", "--episodes", "0"], "episodes"),
    (["learn", "cart_pole", "--timesteps", "10"], "timesteps"),
    (["learn", "cart_pole", "--values", "1,-2"], "--values"),
    (["learn", "cart_pole", "--seed", "-1"], "seed"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, argv, says):
    code, out, err = run(argv + ["--out", str(tmp_path / "o"), "--quiet"])
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and says in err, err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_training_without_the_extra_is_bad_input_naming_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import fails
    code, out, err = run(["learn", "cart_pole", "--timesteps", "64", "--out", str(tmp_path),
                          "--quiet"])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "rl extra" in err and "pip install" in err


@pytest.mark.slow
def test_learn_writes_its_files_with_the_contracts_keys(tmp_path):
    """The whole command at a tiny size: one value, one episode, 64 steps."""
    rl()
    argv = ["learn", "cart_pole", "--timesteps", "64", "--episodes", "1", "--values", "1000",
            "--out", str(tmp_path), "--quiet", "--json"]
    code, out, err = run(argv)
    doc = json.loads(out)
    assert code == 0, err
    assert {"target", "algorithm", "episodes", "seed", "timesteps", "ways",
            "originals"} == set(doc)
    for row in doc["originals"]:
        assert set(row) == ROW_KEYS
        assert all(set(p) == {"value"} | set(learned.WAYS) for p in row["points"])
    for suffix in (".json", ".txt", ".png"):
        assert (tmp_path / f"learn_cart_pole{suffix}").stat().st_size > 0
    again = json.loads(run(argv)[1])  # the second run reads the cached policies
    for first, second in zip(doc["originals"], again["originals"]):
        assert second["training"]["cached"] and not first["training"]["cached"]
        assert second["points"] == first["points"]


@pytest.mark.slow
def test_the_default_training_balances_the_target_and_carries_dimensionlessly(tmp_path):
    """The README's table (measured there with 5 episodes): the default policies hold
    their cart-poles (returns 997.6 and 999.5), carried dimensionlessly they do the same
    on the largest originals (the same to 0.1), and carried naively they do not (792.7
    and 784.5). The bars leave a margin of several times those differences."""
    rl()
    doc = learned.learn("cart_pole", out=str(tmp_path), episodes=2)
    for row in doc["originals"]:
        own, largest = row["on_target"], row["points"][-1]
        assert own["dimensionless"]["return"] >= 990
        assert largest["dimensionless"]["return"] == pytest.approx(
            own["dimensionless"]["return"], abs=1.0)
        assert largest["naive"]["return"] < 950 and largest["naive"]["stabilized_fraction"] == 0
    pendubot = doc["originals"][1]
    assert pendubot["points"][-1]["dimensionless"]["stabilized_fraction"] == 1
