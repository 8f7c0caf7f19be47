"""sapps for Python: the WSL-AO, quadcopter and MuJoCo environments of sapps (C++), with the
Gymnasium API.

    import sapps
    env = sapps.make("WslAo-v0", stack=7, **{"atmosphere.velocity": 50})
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    envs = sapps.make_vec("WslAo-v0", num_envs=16, threads=2)   # numpy views, no copies, autoreset

    policy = sapps.Policy("v50_sapps.sapps")   # a deployed actor (sapps export), no LibTorch
    policy.reset(); action = policy.act(obs)    # raw observations in; an AO policy stacks frames itself

    result = sapps.train("toy/reach/ppo", out="runs/toy", seed=0, **{"train.total_steps": 20000})

Ids (also as "sapps/<id>"; sapps.ids() lists them, from the task registry): WslAo-v0,
QuadcopterHover-v0, QuadcopterHoverRealistic-v0, the MuJoCo tasks HalfCheetah-v4, Walker2d-v4, Hopper-v4,
Ant-v4, Swimmer-v4, Reacher-v4, and the toy reach task ToyReach-v0. Keyword arguments:
config (another preset or a .toml file), stack (AO frame stack), and any configuration key
"section.name" (docs/config.md, docs/mujoco-config.md, docs/quadcopter-config.md) as a keyword.
When gymnasium is importable the envs are gymnasium.Env subclasses whose spec is Gymnasium's EnvSpec
(the one gymnasium.make would give), the ids are registered with gymnasium.make, and the spaces are
gymnasium.spaces.Box; otherwise sapps.spaces.Box and sapps.EnvSpec.
"""
import json
import os
import subprocess

import numpy as np

from . import _sapps
from ._paths import CONFIG_DIR, SAPPS_BINARY

try:
    import gymnasium as _gym
except ImportError:  # the envs work without it
    _gym = None

if _gym is not None:
    from gymnasium.spaces import Box

    _GYMNASIUM_1 = int(_gym.__version__.split(".")[0]) >= 1
    # Gymnasium 1 names the autoreset modes (its wrappers require the enum); 0.29's all reset at once.
    _SAME_STEP = _gym.vector.AutoresetMode.SAME_STEP if _GYMNASIUM_1 else "same-step"
    # Gymnasium 1's make_vec builds VectorEnv by default; 0.29's experimental one could not pass it the id.
    _vector_entry_point = {"vector_entry_point": "sapps:VectorEnv"} if _GYMNASIUM_1 else {}
else:
    from .spaces import Box

    _GYMNASIUM_1, _SAME_STEP, _vector_entry_point = False, "same-step", {}

__all__ = ["make", "make_vec", "ids", "train", "Env", "VectorEnv", "Box", "Policy"]

Policy = _sapps.Policy

# id -> (preset, seconds per step for render_fps): every task's ids, from sapps's task registry.
_IDS = {id: (preset, dt) for id, preset, dt in _sapps.gym_ids()}


def ids():
    """Every env id sapps.make accepts (without the "sapps/" namespace)."""
    return sorted(_IDS)


class EnvSpec:
    """The fields of gymnasium.envs.registration.EnvSpec that sapps fills, for when gymnasium is absent."""

    def __init__(self, id, kwargs):
        self.id, self.entry_point, self.kwargs = id, "sapps:Env", dict(kwargs)
        self.reward_threshold = None
        self.nondeterministic = False  # the same state, seed and actions give the same observations
        self.max_episode_steps = None  # the envs truncate their episodes themselves

    def make(self, **kwargs):
        return Env(**dict(self.kwargs, **kwargs))

    def __repr__(self):
        return f"EnvSpec(id={self.id!r}, kwargs={self.kwargs!r})"


def _spec(name, kwargs):
    """The spec that gymnasium.make("sapps/<name>", **kwargs) gives its (unwrapped) env, so that sapps.make
    and gymnasium.make describe an env alike and spec.make() builds it again."""
    kwargs = dict(env_id=name, **kwargs)
    if _gym is None:
        return EnvSpec("sapps/" + name, kwargs)
    return _gym.envs.registration.EnvSpec(id="sapps/" + name, entry_point="sapps:Env", nondeterministic=False,
                                          max_episode_steps=None, order_enforce=False, disable_env_checker=True,
                                          kwargs=kwargs, **_vector_entry_point)


def _resolve(env_id):
    name = env_id[len("sapps/"):] if env_id.startswith("sapps/") else env_id
    if name not in _IDS:
        raise ValueError(f"unknown sapps env id {env_id!r}; known: {', '.join(ids())}")
    return name


def _overrides(kwargs):
    """Keyword arguments "section.name" (or section__name) -> "section.name=value" strings."""
    out = []
    for key, value in kwargs.items():
        key = key.replace("__", ".")
        if "." not in key:
            raise ValueError(f"unknown keyword {key!r}: configuration keys are 'section.name' (e.g. 'atmosphere.velocity')")
        text = ("true" if value else "false") if isinstance(value, bool) else str(value)
        out.append(f"{key}={text}")
    return out


def _box(d):
    return Box(low=d["low"].reshape(d["shape"]), high=d["high"].reshape(d["shape"]), shape=tuple(d["shape"]),
               dtype=np.float64)


class Env(_gym.Env if _gym is not None else object):
    """One sapps env with the Gymnasium API. Observations are float64 arrays (the AO detector's are
    already quantised to the preset's obs dtype); actions are clipped to the box by the env."""

    def __init__(self, env_id="WslAo-v0", config=None, stack=0, render_mode=None, **kwargs):
        name = _resolve(env_id)
        preset, dt = _IDS[name]
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: sapps envs have no render mode (use `sapps render` for AO images)")
        self._env = _sapps.Env(config or preset, _overrides(kwargs), CONFIG_DIR, int(stack))
        self.observation_space = _box(self._env.observation_space)
        self.action_space = _box(self._env.action_space)
        self.metadata = {"render_modes": [], "render_fps": 1.0 / dt}
        self.render_mode = None
        # The arguments given, as gymnasium.make would record them (it replaces this spec with its own).
        given = dict(kwargs)
        if config is not None:
            given["config"] = config
        if stack:
            given["stack"] = stack
        self.spec = _spec(name, given)
        self.kind = self._env.kind

    def reset(self, *, seed=None, options=None):
        if _gym is not None:
            super().reset(seed=seed)
        return self._env.reset(None if seed is None else int(seed))

    def step(self, action):
        return self._env.step(np.asarray(action, dtype=np.float64).ravel())

    def render(self):
        return None

    def close(self):
        self._env = None


class VectorEnv(_gym.vector.VectorEnv if _gym is not None else object):
    """N sapps envs stepped together on a C++ thread pool (EnvPool-style); a gymnasium.vector.VectorEnv
    when gymnasium is importable. step() returns numpy views of buffers this object owns: no copies,
    rewritten in place by the next step (copy what you keep). Ended envs reset at once (same-step
    autoreset); infos["final_observation"][i] is the last observation of env i's episode (None where it
    did not end), infos["_final_observation"] the mask, and under Gymnasium 1 also its names final_obs
    and final_info. Every info key has its "_key" mask; an ended env's infos are its last step's.
    Results do not depend on `threads`."""

    def __init__(self, env_id="WslAo-v0", num_envs=1, threads=1, config=None, stack=0, **kwargs):
        name = _resolve(env_id)
        preset, _ = _IDS[name]
        self._envs = _sapps.VectorEnv(config or preset, _overrides(kwargs), CONFIG_DIR, int(num_envs), int(threads),
                                      int(stack))
        self.num_envs = int(num_envs)
        self.single_observation_space = _box(self._envs.observation_space)
        self.single_action_space = _box(self._envs.action_space)
        n = self.num_envs
        so, sa = self.single_observation_space, self.single_action_space
        self.observation_space = Box(np.broadcast_to(so.low, (n,) + so.shape), np.broadcast_to(so.high, (n,) + so.shape),
                                     shape=(n,) + so.shape, dtype=np.float64)
        self.action_space = Box(np.broadcast_to(sa.low, (n,) + sa.shape), np.broadcast_to(sa.high, (n,) + sa.shape),
                                shape=(n,) + sa.shape, dtype=np.float64)
        self.metadata = {"autoreset_mode": _SAME_STEP}
        self.render_mode = None
        self.spec = None  # gymnasium.make_vec sets it
        self.closed = False
        self.is_vector_env = True  # what Gymnasium 0.29's wrappers look for
        self.viewer = None  # Gymnasium 0.29's VectorEnv has one

    def reset(self, *, seed=None, options=None):
        return self._envs.reset(None if seed is None else int(seed))

    def step(self, actions):
        obs, rewards, terminated, truncated, infos = self._envs.step(np.asarray(actions, dtype=np.float64))
        if _GYMNASIUM_1 and "final_observation" in infos:
            # Gymnasium 1's same-step names beside the documented ones (its wrappers read these).
            ended = infos["_final_observation"]
            final_info = {k: (v & ended if k.startswith("_") else v) for k, v in infos.items()
                          if not k.startswith(("final_", "_final_"))}
            infos.update(final_obs=infos["final_observation"], _final_obs=ended, final_info=final_info,
                         _final_info=ended)
        return obs, rewards, terminated, truncated, infos

    def close(self, **kwargs):
        self._envs = None
        self.closed = True


def make(env_id, **kwargs):
    """sapps.make("WslAo-v0", **config) -> Env."""
    env = Env(env_id, **kwargs)
    env.spec = _spec(_resolve(env_id), kwargs)  # exactly the keywords given, as gymnasium.make records them
    return env


def make_vec(env_id, num_envs=1, threads=1, **kwargs):
    """N envs of one id on `threads` C++ threads -> VectorEnv."""
    return VectorEnv(env_id, num_envs=num_envs, threads=threads, **kwargs)


def train(config, out, seed=0, resume=False, **kwargs):
    """Trains a training preset or .toml file with the sapps binary (`sapps train`) into the run folder
    `out`; keyword arguments "section.name" are its --set overrides. Returns the run's result.json as a
    dict. A refused configuration or a failed run raises RuntimeError with sapps's JSON error line."""
    cmd = [os.environ.get("SAPPS_BINARY", SAPPS_BINARY), "train", "--config", str(config), "--seed", str(int(seed)),
           "--out", os.fspath(out)]
    if resume:
        cmd.append("--resume")
    for assignment in _overrides(kwargs):
        cmd += ["--set", assignment]
    done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        lines = (done.stdout + done.stderr).strip().splitlines()
        raise RuntimeError(f"sapps train exited with {done.returncode}: {lines[-1] if lines else ''}")
    with open(os.path.join(out, "result.json")) as f:
        return json.load(f)


if _gym is not None:
    for _name in _IDS:
        if "sapps/" + _name not in _gym.registry:
            _gym.register(id="sapps/" + _name, entry_point="sapps:Env", kwargs={"env_id": _name}, **_vector_entry_point)
