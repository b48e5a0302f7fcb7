"""The dm_env environments (``morphval.envs``): dm_env's own conformance tests for every
system and task, the morph seen through the observation, and the LQR example."""
import importlib.util
import math
import pathlib

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import specs, test_utils

from morphval import envs
from morphval.errors import InputError
from morphval.systems import SYSTEMS, ParameterError, morphing
from morphval.systems.cart_pole import CartPole
from morphval.systems.pendubot import Pendubot

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: the systems that offer balance alone (the balls have no hanging state; the cranes
#: balance hanging: nothing to swing up to). Declared here, not asked of ``envs.tasks``:
#: that derives each target's limit (~12 s at collection); test_timing_and_tasks holds
#: the declaration to ``envs.tasks`` of every registered system, so every (system, task)
#: pair it offers has its conformance class below
BALANCE_ONLY = ("ball_beam", "ball_arc", "bridge_crane", "tower_crane")
CASES = [(name, task) for name in SYSTEMS
         for task in (envs.TASKS[:1] if name in BALANCE_ONLY else envs.TASKS)]
MORPH_CASES = [(name, family) for name in morphing() for family in SYSTEMS[name].family_names()]
#: agent steps per episode in the conformance tests: the mixin's 20-action sequence
#: (here 25) then crosses an episode's end
EPISODE_STEPS = 10


def short(name, **kwargs):
    """``envs.load`` with an episode of EPISODE_STEPS agent steps."""
    gamma = SYSTEMS[name]().scaling().gamma
    limit = EPISODE_STEPS * envs.N_SUB_STEPS * envs.PHYSICS_STEP * gamma
    return envs.load(name, environment_kwargs={"time_limit": limit}, random=0, **kwargs)


def conformance(name, task):
    """dm_env's EnvironmentTestMixin on ``name`` doing ``task``, plus finite rollouts."""

    class Conformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
        def make_object_under_test(self):
            return short(name, task=task)

        def make_action_sequence(self):
            rng = np.random.default_rng(1)
            shape = self.environment.action_spec().shape
            for _ in range(25):
                yield 0.1 * rng.standard_normal(shape)

        def test_finite_rewards_and_observations(self):
            step = self.environment.reset()
            for action in self.make_action_sequence():
                step = self.environment.step(action)
                self.assertTrue(all(np.all(np.isfinite(v)) for v in step.observation.values()))
                if step.reward is not None:
                    self.assertTrue(0 <= step.reward <= 1)

    Conformance.__name__ = Conformance.__qualname__ = f"TestConformance_{name}_{task}"
    return Conformance


for _name, _task in CASES:
    _cls = conformance(_name, _task)
    globals()[_cls.__name__] = _cls
del _cls


def rollout(env, steps, seed=1):
    """Observations (position, velocity) of ``steps`` agent steps of small random inputs."""
    rng = np.random.default_rng(seed)
    step, out = env.reset(), []
    for _ in range(steps):
        out.append(np.concatenate([step.observation["position"], step.observation["velocity"]]))
        step = env.step(0.1 * rng.standard_normal(env.action_spec().shape))
    return np.array(out)


@pytest.mark.parametrize("name", morphing())
def test_start_is_the_targets(name):
    """The same seed starts the original at any size and its target in the same
    dimensionless state (measured: 5.9e-13 at 1e4 reference lengths, from the arms' q1 - pi)."""
    cls = SYSTEMS[name]
    target = envs.load(cls().target_system(), random=5).reset().observation
    grown = envs.load(name, growth=1e4 * cls().reference(), random=5).reset().observation
    for key in ("position", "velocity"):
        np.testing.assert_allclose(grown[key], target[key], rtol=0, atol=1e-11)


@pytest.mark.parametrize("name, family", MORPH_CASES)
def test_observations_converge_to_the_targets(name, family):
    """Under the same inputs the grown system's observations tend to its target's with the
    morph's order. Measured, worst over 5 t/gamma at 1e2, 1e3, 1e4 reference lengths:
    rotary pendulum 4.6e-7, 4.6e-9, 4.6e-11 (order 2.00); rotary double pendulum 3.5e-5,
    3.5e-7, 3.5e-9 (2.00); pendubot (tip) 2.0e-2, 1.9e-3, 1.9e-4 (1.00); two-link (tip)
    4.8e-3, 4.7e-4, 4.6e-5; ball and arc 7.5e-4, 7.4e-5, 7.5e-6; acrobot (tip) 7.6e-2,
    7.2e-3, 7.2e-4; three-link (tip) 0.23, 2.3e-2, 2.3e-3 (all 1.00)."""
    cls = SYSTEMS[name]
    expected = cls().growth_family(family).expected_order
    target = rollout(envs.load(cls().target_system(family), random=3), 100)
    errors = [np.abs(rollout(envs.load(name, growth=P * cls().reference(), family=family,
                                       random=3), 100) - target).max() for P in (1e3, 1e4)]
    assert errors[1] < 5e-3
    assert math.log10(errors[0] / errors[1]) == pytest.approx(expected, abs=0.1)


def test_dimensionless_invariance():
    """A cart-pole ten times larger (l, m_c, m_p scaled alike) reads the same observations:
    the agent's time step and the physics step are fixed in t/gamma (measured: 3.5e-12)."""
    small = rollout(envs.load("cart_pole", random=2), 100)
    large = rollout(envs.load("cart_pole", l=2.15, m_c=4.4, m_p=1.4, random=2), 100)
    np.testing.assert_allclose(large, small, rtol=0, atol=1e-10)


@pytest.mark.parametrize("name", morphing())
def test_actions_are_the_targets_inputs(name):
    """D B_n = B of the target: the original's dimensionless input is the target's."""
    system = SYSTEMS[name]()
    D = np.diag(system.target_signs)
    B = system.equations("dimensionless").input_matrix()
    target = system.target_system().equations("dimensionless").input_matrix()
    np.testing.assert_array_equal(D @ B, target)


def test_timing_and_tasks():
    env = envs.load("pendubot")
    gamma = env.physics.scaling.gamma
    assert env.control_timestep() == pytest.approx(0.05 * gamma, rel=1e-12)
    assert env.physics.timestep() == pytest.approx(0.005 * gamma, rel=1e-12)
    names = list(dict.fromkeys(n for n, _ in CASES))  # the systems registered at collection
    offered = {name: envs.tasks(name) for name in names}
    assert offered == {name: tuple(t for n, t in CASES if n == name) for name in names}
    assert [n for n in names if "swingup" not in offered[n]] == list(BALANCE_ONLY)


@pytest.mark.parametrize("name", ["rotary_pendulum", "pendubot", "three_link"])
def test_swingup_starts_hanging(name):
    """Swingup starts at the target's hanging equilibrium: the first pendulum at pi."""
    env = envs.load(name, "swingup", random=0)
    q = env.reset().observation["position"]
    assert abs(q[1] - np.pi) < 0.05 and np.all(np.abs(np.delete(q, 1)) < 0.05)
    assert env.step(np.zeros(env.action_spec().shape)).reward < 1e-3


def test_bounded_action_spec():
    """A model with a ctrlrange gets a BoundedArray in dimensionless inputs (s_u < 0 for
    the pendubot swaps the bounds)."""

    class LimitedPendubot(Pendubot):
        def mjcf(self, variant="joint"):
            root = super().mjcf(variant)
            root.find("actuator", "u").set_attributes(ctrllimited=True, ctrlrange=(-2, 1))
            return root

    system = LimitedPendubot()
    spec = envs.load(system).action_spec()
    s_u = system.scaling().s_u[0]
    assert isinstance(spec, specs.BoundedArray)
    np.testing.assert_allclose([spec.minimum[0], spec.maximum[0]], sorted([-2 * s_u, s_u]))
    assert type(envs.load(CartPole()).action_spec()) is specs.Array


@pytest.mark.parametrize("kwargs, match", [
    (dict(Rr=3.0), "parameter Rr: unknown for rotary_pendulum"),
    (dict(R=-1.0), "parameter R: must be > 0"),
    (dict(R="big"), "parameter R: must be a number"),
    (dict(task="swing"), "did you mean 'swingup'"),
    (dict(growth=0.0), "growth: must be in"),
    (dict(family="tip"), "family of rotary_pendulum"),
    (dict(growth=10.0, family="tip"), "family of rotary_pendulum"),
    (dict(environment_kwargs={"time_limt": 1.0}), "did you mean 'time_limit'"),
    (dict(environment_kwargs={"control_timestep": 1e-4}), "environment_kwargs: Control timestep"),
])
def test_bad_input(kwargs, match):
    with pytest.raises(InputError, match=match):
        envs.load("rotary_pendulum", **kwargs)


def test_bad_system_and_task():
    with pytest.raises(InputError, match="did you mean 'cart_pole'"):
        envs.load("cartpole")
    with pytest.raises(InputError, match="must be one of balance, got 'swingup'"):
        envs.load("ball_beam", "swingup")
    with pytest.raises(InputError, match="family: cart_pole does not morph"):
        envs.load("cart_pole", family="tip")
    with pytest.raises(ParameterError, match="point-mass second link"):
        envs.load("pendubot", Lc2=0.3)


def test_lqr_example(capsys):
    """The example's one K converges on the rotary pendulum over a short episode."""
    spec = importlib.util.spec_from_file_location("lqr_env", ROOT / "examples" / "lqr_env.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    assert example.main("rotary_pendulum", values=(10.0, 1000.0), episode=5.0) == 0
    assert "converges" in capsys.readouterr().out


def test_first_step_has_no_reward():
    step = envs.load("cart_pole").reset()
    assert step.step_type is dm_env.StepType.FIRST and step.reward is None
