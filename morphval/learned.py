"""A learned policy across scale: one policy trained on a target's dm_env balance task,
carried to the originals that morph to it at growing size.

The thesis's last paragraph of future work asks for "the process for morphing from a
simple to a more complex system ... for the equations of motion and control laws".
Related work carries a policy only between dynamically *similar* systems (Buckingham pi
scaling of the observations and actions); the systems here are not similar but morph, so
the target's policy in the target's dimensionless numbers (``envs``) should hold an
original better the larger it is, while the same weights fed raw SI numbers should not.

* **training**: stable-baselines3's PPO (Schulman et al. 2017, arXiv 1707.06347; the
  library's defaults but those of ``Settings``) on ``envs.load(target, "balance")``,
  seeded, on the CPU with one torch thread, the dimensionless action clipped to
  +-ACTION_LIMIT, the observation scaled by OBS_SCALE, training episodes of
  TRAIN_EPISODE ended early once the pendulum has fallen (FALL_ANGLE). The
  deterministic policy (the Gaussian's mean) is then a small tanh MLP, copied out of
  torch into numpy: ``Policy`` is a plain callable, obs -> action,
  that needs no torch to run. Its weights are cached under the output folder, keyed by
  the training settings (``cache_path``); a second run reuses them, and a file that
  does not read back as such a policy is retrained.
* **transfer, dimensionless**: the policy acts on the original's own environment
  (``envs.load(original, growth=P)``): it sees the target's dimensionless coordinates
  and rates and its output is u_N, mapped to the original's input by its scaling.
* **transfer, naive**: the same weights as an SI policy of the target, pi_SI(x) =
  s_u,t^-1 pi(S_t x) (exactly the learned law on the target in metres, seconds and
  newtons), fed the original's raw SI state (its own coordinates in model order from its
  upright, rad and rad/s, no sign map) and its output sent to the original's input as
  it is (N m where the target's is N): what an off-the-shelf SI environment would do.
  On the target itself the two ways agree to rounding (tested).
* **next to the LQR**: u_N = -K_t x with K_t the LQR (Q = I, R = I) of the target's
  dimensionless linearization (``controllers.lqr.dimensionless_gains``; the original's
  morphed form gives the same K_t), carried dimensionlessly the same way: the
  model-based law the learned one stands beside.

Every law runs the same seeded balance episodes (``EPISODES``, 50 t/gamma each) at each
growth value (``morph.default_values``: 10 to 10^4 reference lengths). An episode's
return is the sum of its rewards (at most 1000); it *stabilized* when the studies' one
judgement (``studies.verdict.stabilized``: every target coordinate within 0.02 of the
goal over the last fifth, in the target's dimensionless coordinates) holds for it and
the physics did not diverge.
"""
from __future__ import annotations

import hashlib
import json
import os
import sys
import time
import zipfile
from dataclasses import asdict, dataclass

import numpy as np
from dm_control.rl import control

from controllers import lqr as law_lqr

from . import envs
from . import progress as P
from .checks import morph
from .errors import InputError, choice, integer
from .studies import verdict as V
from .systems import SYSTEMS, System, get

#: the policy's action bound in u_N (a force of the bob's weight is 1): the target LQR's
#: peak over five balance episodes is 0.61 on the cart-pole and 0.49 on the pendubot's
#: limit (measured), so 1 leaves room
ACTION_LIMIT = 1.0
#: PPO's rollout and minibatch (fewer where the training is shorter than a rollout)
N_STEPS, BATCH_SIZE = 2048, 256
#: seeded balance episodes per law and size
EPISODES = 5
#: PPO's environment steps: the deterministic policy's return on the cart-pole was 504
#: after 24,576 steps, 960 after 32,768 and 992 after 40,960 and 49,152 (seed 0, one
#: 1000-step episode; 73 s of one core for 49,152)
TIMESTEPS = 50_000
#: the training episodes, t/gamma: 10 (200 actions) gives five times the starts of
#: the evaluation's 50 for the same steps
TRAIN_EPISODE = 10.0
#: the network sees OBS_SCALE times the observation: balance keeps the state within ~0.1
#: of the goal, so that unscaled inputs barely move the net's first layer. This, the
#: exploration below, FALL_ANGLE, the bound above and gamma 0.99 together made PPO learn
#: within a few minutes: runs lacking one or more of them stayed at returns of 415-545
#: after 16k-31k steps (seed 0: the pendulum falls); with all of them, 504 after 24,576
#: steps and 960 after 32,768 (not a sweep: each setting's own share is not measured)
OBS_SCALE = 10.0
#: PPO's initial exploration, log of the action's standard deviation: 0.22 in u_N, a
#: third of the LQR's peak (the library's 0 is a standard deviation of the whole bound)
LOG_STD_INIT = -1.5
#: a training episode ends when an angle leaves +-FALL_ANGLE rad (gymnasium's
#: InvertedPendulum ends at 0.2): the environment's reward keeps paying ~0.5 a step for a
#: swinging pendulum, and the lost remainder is what teaches PPO not to let it fall; the
#: evaluation runs the environment as it is, never ended early
FALL_ANGLE = 0.5
CACHE_VERSION = 1


@dataclass(frozen=True)
class Settings:
    """What a trained policy depends on: its cache key. ``params``: the target's
    parameters as (name, value) pairs (a pendubot's limit is a cart-pole of other
    masses than the rotary pendulum's)."""
    target: str
    params: tuple = ()
    timesteps: int = TIMESTEPS
    seed: int = 0
    hidden: tuple = (64, 64)
    n_steps: int = N_STEPS
    batch_size: int = BATCH_SIZE
    learning_rate: float = 1e-3
    gamma: float = 0.99
    action_limit: float = ACTION_LIMIT
    obs_scale: float = OBS_SCALE
    fall_angle: float = FALL_ANGLE
    log_std_init: float = LOG_STD_INIT
    n_epochs: int = 10
    train_episode: float = TRAIN_EPISODE
    algorithm: str = "PPO"
    version: int = CACHE_VERSION

    def key(self) -> str:
        text = json.dumps(asdict(self), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# ---- the policy ------------------------------------------------------------------
class Policy:
    """The deterministic learned law on the target's dm_env: ``policy(observation)`` ->
    u_N (the target's dimensionless inputs, shape (m,)), for an observation of
    ``envs.load`` (its OrderedDict, ``position`` then ``velocity``) or that flattened to
    one array [position, velocity]. A tanh MLP of h = ``settings.obs_scale`` times the
    observation: h = tanh(W h + b) per hidden layer, then a linear layer, clipped to
    +-``limit``; numpy only."""

    def __init__(self, weights, biases, limit: float, settings: Settings):
        self.weights = [np.asarray(w, float) for w in weights]
        self.biases = [np.asarray(b, float) for b in biases]
        self.limit = float(limit)
        self.settings = settings
        self.scale = float(settings.obs_scale)

    def __call__(self, observation) -> np.ndarray:
        if isinstance(observation, dict):
            observation = np.concatenate([observation["position"], observation["velocity"]])
        h = self.scale * np.asarray(observation, float)
        for W, b in zip(self.weights[:-1], self.biases[:-1]):
            h = np.tanh(W @ h + b)
        return np.clip(self.weights[-1] @ h + self.biases[-1], -self.limit, self.limit)

    def save(self, path: str) -> None:
        """Write the weights and settings to ``path`` (.npz) atomically."""
        arrays = {f"W{i}": w for i, w in enumerate(self.weights)}
        arrays |= {f"b{i}": b for i, b in enumerate(self.biases)}
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "wb") as f:
            np.savez(f, limit=self.limit, settings=json.dumps(asdict(self.settings)), **arrays)
        os.replace(tmp, path)


def load(path: str, settings: Settings | None = None) -> Policy:
    """The policy saved at ``path``; ValueError where the file is not one (unreadable,
    inconsistent shapes, non-finite weights) or was trained with other ``settings``."""
    try:
        with np.load(path, allow_pickle=False) as f:
            saved = Settings(**{k: _tuples(v) for k, v in
                                json.loads(str(f["settings"])).items()})
            n = len(saved.hidden) + 1
            weights = [f[f"W{i}"] for i in range(n)]
            biases = [f[f"b{i}"] for i in range(n)]
            limit = float(f["limit"])
    except (OSError, KeyError, ValueError, TypeError, EOFError, zipfile.BadZipFile) as exc:
        raise ValueError(f"{path}: not a saved policy ({type(exc).__name__}: {exc})") from None
    if settings is not None and saved != settings:
        raise ValueError(f"{path}: trained with other settings")
    shapes_chain = all(a.shape[0] == b.shape[1] for a, b in zip(weights, weights[1:]))
    if not (shapes_chain and all(w.shape[0] == b.shape[0] for w, b in zip(weights, biases))
            and all(np.all(np.isfinite(a)) for a in weights + biases)):
        raise ValueError(f"{path}: inconsistent or non-finite weights")
    return Policy(weights, biases, limit, saved)


def _tuples(value):
    """JSON's lists back into the tuples of ``Settings``."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def cache_path(out: str, settings: Settings) -> str:
    return os.path.join(out, f"policy_{settings.target}_{settings.key()}.npz")


def policy(target="cart_pole", *, out: str = "learn", timesteps: int = TIMESTEPS,
           seed: int = 0) -> tuple[Policy, dict]:
    """The learned balance policy of ``target`` (a System, or the name of one at its
    defaults; e.g. ``get("pendubot").target_system()``): read from ``out``'s cache, or trained
    (and cached) where the cache has none or an unreadable one. Returns it with what
    happened: ``{"path", "cached", "seconds", "cpu_seconds"}`` (the training's wall and
    process CPU time; 0 when cached)."""
    settings = _settings(target, timesteps, seed)
    path = cache_path(out, settings)
    if os.path.exists(path):
        try:
            return load(path, settings), {"path": path, "cached": True, "seconds": 0.0,
                                          "cpu_seconds": 0.0}
        except ValueError as exc:
            P.note(f"  {exc}: training again")
    start, cpu = time.perf_counter(), time.process_time()
    trained = train(settings)
    os.makedirs(out, exist_ok=True)
    trained.save(path)
    return trained, {"path": path, "cached": False, "seconds": time.perf_counter() - start,
                     "cpu_seconds": time.process_time() - cpu}


def _settings(target, timesteps, seed) -> Settings:
    if not isinstance(target, System):
        target = get(choice("target", target, targets()))
    timesteps = integer("timesteps", timesteps, lo=64)
    seed = integer("seed", seed, lo=0)
    n_steps = min(N_STEPS, timesteps)
    return Settings(target=target.name,
                    params=tuple((k, float(v)) for k, v in asdict(target.params).items()),
                    timesteps=timesteps, seed=seed, n_steps=n_steps,
                    batch_size=min(BATCH_SIZE, n_steps))


def _target(settings: Settings) -> System:
    return get(settings.target, **dict(settings.params))


def targets() -> list[str]:
    """The systems that some registered system morphs to."""
    return sorted({get(name).target.name for name in SYSTEMS
                   if get(name).target is not None})


def originals(target: str) -> list[str]:
    """The registered systems whose target is ``target``, in registry order."""
    return [name for name in SYSTEMS
            if get(name).target is not None and get(name).target.name == target]


# ---- training -----------------------------------------------------------------------
def _require_rl():
    """stable-baselines3 and torch, or InputError naming the extra.

    Triton (torch's GPU kernel compiler, which a CPU run never uses) is kept from
    loading: its LLVM crashes the process (SIGSEGV, measured with torch 2.16 and
    triton 3.9) when it loads after Mesa's, which dm_control loads under
    MUJOCO_GL=egl, and torch's optimizers import it through torch._dynamo."""
    sys.modules.setdefault("triton", None)
    try:
        import stable_baselines3
        import torch
    except ImportError as exc:
        raise InputError("learn", f"training needs the rl extra (pip install "
                                  f"'morphval[rl]'): {exc}") from None
    return stable_baselines3, torch


def gym_env(env: control.Environment, limit: float, scale: float = 1.0,
            fall: float = np.inf):
    """``env`` as a gymnasium.Env (what stable-baselines3 trains on): flat observations
    [position, velocity] times ``scale``, a Box action of +-``limit``, the episode
    ended (terminated) once an angle leaves +-``fall``; reset(seed) reseeds its starts."""
    angles = np.array([c != "rho" for c in env.task.coordinates])
    import gymnasium

    class Adapter(gymnasium.Env):
        def __init__(self):
            n = sum(v.shape[0] for v in env.observation_spec().values())
            m = env.action_spec().shape[0]
            self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (n,), np.float32)
            self.action_space = gymnasium.spaces.Box(-limit, limit, (m,), np.float32)

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            if seed is not None:
                env.task.random.seed(seed)
            return scale * _flat(env.reset().observation), {}

        def step(self, action):
            try:
                step = env.step(np.asarray(action, float))
            except control.PhysicsError:
                return np.zeros(self.observation_space.shape, np.float32), 0.0, True, False, {}
            fallen = bool(np.any(np.abs(step.observation["position"][angles]) > fall))
            return (scale * _flat(step.observation), float(step.reward), fallen,
                    step.last(), {})

    return Adapter()


def _flat(observation) -> np.ndarray:
    return np.concatenate([observation["position"], observation["velocity"]]).astype(np.float32)


def train(settings: Settings) -> Policy:
    """PPO on the target's balance task (module docstring), its deterministic policy
    copied into a numpy ``Policy``; progress as a bar of environment steps."""
    sb3, torch = _require_rl()
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)
    target = _target(settings)
    kwargs = {"time_limit": settings.train_episode * target.scaling().gamma}
    env = gym_env(envs.load(target, environment_kwargs=kwargs, random=settings.seed),
                  settings.action_limit, settings.obs_scale, settings.fall_angle)
    model = sb3.PPO("MlpPolicy", env, seed=settings.seed, device="cpu",
                    n_steps=settings.n_steps, batch_size=settings.batch_size,
                    n_epochs=settings.n_epochs, learning_rate=settings.learning_rate,
                    gamma=settings.gamma, verbose=0,
                    policy_kwargs={"net_arch": list(settings.hidden),
                                   "log_std_init": settings.log_std_init})

    class Bar(BaseCallback):
        def _on_training_start(self):
            self.bar = P.bar(settings.timesteps, f"training PPO on {settings.target}", "step")

        def _on_step(self):
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self):
            self.bar.close()

    model.learn(settings.timesteps, callback=Bar())
    return _numpy_policy(model, settings)


def _numpy_policy(model, settings: Settings) -> Policy:
    """The deterministic action of stable-baselines3's MlpPolicy: action_net of
    mlp_extractor.policy_net of the flattened observation (tanh layers)."""
    import torch

    layers = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    layers.append(model.policy.action_net)
    return Policy([l.weight.detach().double().numpy() for l in layers],
                  [l.bias.detach().double().numpy() for l in layers],
                  settings.action_limit, settings)


# ---- the laws carried to an original --------------------------------------------------
def naive(law, target):
    """``law`` (obs -> u_N on ``target``) made an SI policy of the target and fed an
    original's raw SI state: a function of the original's ``envs.Physics`` (at whatever
    size it was grown to) giving the action for its environment (module docstring)."""
    t = target.scaling()

    def act(physics) -> np.ndarray:
        o, n = physics.scaling, physics.J.shape[1]  # the grown original's own scaling
        q = physics.data.qpos[:n] - o.q0
        qd = physics.data.qvel[:n]
        position, velocity = t.state(q + t.q0, qd)  # the raw numbers as the target's SI
        u_si = t.input_back(law(np.concatenate([position, velocity])))
        return o.input(u_si)  # sent to the original's input as they are

    return act


def lqr_law(target):
    """u_N = -K_t x, the LQR (Q = I, R = I) of ``target``'s dimensionless equations (an
    original's morphed ones: the same gains, bit for bit, measured)."""
    K = law_lqr.dimensionless_gains(target, "dimensionless", law_lqr.LQRWeights())
    return lambda observation: -K @ _flat(observation).astype(float)


def run_episodes(env, act, episodes: int, bar=None) -> dict:
    """``episodes`` episodes of ``act`` (observation, physics -> action) on ``env``:
    mean, min and max return and the fraction the studies' judgement calls stabilized."""
    returns, stabilized = [], []
    for _ in range(episodes):
        step = env.reset()
        total, t, q, diverged = 0.0, [0.0], [step.observation["position"]], False
        while not step.last():
            try:
                step = env.step(act(step.observation, env.physics))
            except control.PhysicsError:
                diverged = True
                break
            total += step.reward
            t.append(env.physics.time())
            q.append(step.observation["position"])
        returns.append(total)
        stabilized.append(V.stabilized(np.array(t), np.array(q), np.zeros(len(q[0])),
                                       diverged=diverged))
        if bar is not None:
            bar.update()
    return {"return": float(np.mean(returns)), "return_min": float(np.min(returns)),
            "return_max": float(np.max(returns)),
            "stabilized_fraction": float(np.mean(stabilized))}


WAYS = ("dimensionless", "naive", "lqr")


def _actors(policy_, target):
    naive_act = naive(policy_, target)
    lqr_act = lqr_law(target)
    return {"dimensionless": lambda obs, physics: policy_(obs),
            "naive": lambda obs, physics: naive_act(physics),
            "lqr": lambda obs, physics: lqr_act(obs)}


def evaluate(policy_, system, *, growth=None, episodes=EPISODES, seed=0, bar=None) -> dict:
    """{way: run_episodes} for the three laws on ``system`` (a System) at ``growth``
    (None: as it is), each from the same seeded starts."""
    target = system.target_system() if system.target is not None else system
    out = {}
    for way, act in _actors(policy_, target).items():
        env = envs.load(system, growth=growth, random=seed)
        out[way] = run_episodes(env, act, episodes, bar)
    return out


# ---- the study ------------------------------------------------------------------------
def learn(target: str = "cart_pole", *, out: str = "learn", timesteps: int = TIMESTEPS,
          seed: int = 0, episodes: int = EPISODES, values=None) -> dict:
    """Carry the learned balance policy to every original whose target is ``target``, at
    every growth value (``values``, for every original; default each one's
    ``morph.default_values``): the JSON document of ``morphval learn``. Each original's
    policy is trained (or read from ``out``'s cache) on its own limit, the target at the
    parameters it morphs to; the first family of each original grows."""
    _settings(target, timesteps, seed)  # every argument checked before any work
    episodes = integer("episodes", episodes, lo=1)
    if values is not None and not (len(values) and all(np.isfinite(v) and v > 0
                                                       for v in values)):
        raise InputError("values", f"must be positive and finite, got {values}")
    names = originals(target)
    sizes = {n: list(values or morph.default_values(get(n))) for n in names}
    rows = [_original(get(n), sizes[n], out, timesteps, seed) for n in names]
    total = len(WAYS) * episodes * sum(1 + len(v) for v in sizes.values())
    with P.bar(total, "evaluating", "episode") as bar:
        for row, name in zip(rows, names):
            _evaluate_row(row, get(name), episodes, seed, bar)
            P.note(f"  {name}: {_summary(row)}")
    return {"target": target, "algorithm": "PPO", "episodes": episodes, "seed": seed,
            "timesteps": timesteps, "ways": list(WAYS), "originals": rows}


def _original(base: System, values, out, timesteps, seed) -> dict:
    """An original's row before evaluation: its limit's policy and training record."""
    limit = base.target_system()
    learned, training = policy(limit, out=out, timesteps=timesteps, seed=seed)
    return {"system": base.name, "family": base.family(None),
            "parameter": base.growth_parameter,
            "reference_length": base.reference(), "target_params": asdict(limit.params),
            "training": training, "policy": learned, "values": [float(v) for v in values]}


def _evaluate_row(row: dict, base: System, episodes: int, seed: int, bar) -> None:
    """Fill ``row`` with the laws' results on the limit (``on_target``) and per value."""
    learned = row.pop("policy")
    row["on_target"] = evaluate(learned, base.target_system(), episodes=episodes,
                                seed=seed, bar=bar)
    row["points"] = [{"value": v, **evaluate(learned, base, growth=v, episodes=episodes,
                                             seed=seed, bar=bar)}
                     for v in row.pop("values")]


def _summary(row: dict) -> str:
    last = row["points"][-1]
    return ", ".join(f"{way} {last[way]['stabilized_fraction']:.0%}" for way in WAYS) + \
        f" stabilized at {row['parameter']} = {last['value']:.4g}"


# ---- reading it -----------------------------------------------------------------------
def table(doc: dict) -> str:
    """Per original and value, each way's mean return and stabilized fraction."""
    lines = [f"learned {doc['algorithm']} policy on {doc['target']}'s balance task "
             f"({doc['timesteps']} steps, seed {doc['seed']}), carried to its originals; "
             f"{doc['episodes']} episodes per law and size (return at most 1000)"]
    for row in doc["originals"]:
        training = row["training"]
        how = ("read from the cache" if training["cached"]
               else f"trained in {training['seconds']:.0f} s "
                    f"({training['cpu_seconds']:.0f} s of CPU)")
        head = f"{row['parameter']} [m]"
        lines += ["", f"{row['system']} ({row['family']}), policy {how}: {training['path']}",
                  f"{head:>12}" + "".join(f"{w:>22}" for w in WAYS),
                  f"{'':>12}" + f"{'return':>12}{'stabilized':>11}" * len(WAYS)]
        for label, point in [("target", row["on_target"])] + [
                (f"{p['value']:.4g}", p) for p in row["points"]]:
            lines.append(f"{label:>12}" + "".join(
                f"{point[w]['return']:>12.1f}{point[w]['stabilized_fraction']:>11.0%}"
                for w in WAYS))
    return "\n".join(lines)


def plot(doc: dict, path: str) -> None:
    """Return against the growth value, one panel per original, one curve per way; the
    policy's return on the limit as a dotted line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .output.figures import save

    rows = doc["originals"]
    fig, axes = plt.subplots(1, len(rows), figsize=(5 * len(rows), 3.8), squeeze=False,
                             layout="constrained")
    for ax, row in zip(axes[0], rows):
        values = [p["value"] for p in row["points"]]
        for way, style in zip(WAYS, ("o-", "s--", "^:")):
            ax.plot(values, [p[way]["return"] for p in row["points"]], style, label=way)
        ax.axhline(row["on_target"]["dimensionless"]["return"], color="grey", ls=":",
                   label="policy on the target")
        ax.set_xscale("log")
        ax.set_xlabel(f"{row['parameter']} [m]")
        ax.set_ylabel("balance return (max 1000)")
        ax.set_title(f"{row['system']} -> {doc['target']}", fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    save(fig, path)
