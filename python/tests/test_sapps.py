"""The Python package against its contract: the Gymnasium API (checked by hand here, with or without
gymnasium; by Gymnasium's own check_env in gymnasium_checks.py), seeded resets, equality with the C++
envs (`sapps env rollout`), zero-copy vector env with autoreset, thread-count independence, and bad
actions. Run with /usr/bin/python3 and PYTHONPATH=<build>/python (ctest does both; with_gymnasium.py
runs it again under each vendored Gymnasium)."""
import json
import os
import subprocess
import unittest

import numpy as np

import sapps

BINARY = os.environ.get("SAPPS_BINARY") or sapps._paths.SAPPS_BINARY


def scripted_action(space, t):
    """The action of `sapps env rollout`: low + (high - low) * ((7t + 3j) mod 11) / 10."""
    j = np.arange(space.shape[0])
    frac = ((7 * t + 3 * j) % 11) / 10.0
    return space.low + (space.high - space.low) * frac


def cpp_rollout(preset, seed, steps, stack=0, sets=()):
    cmd = [BINARY, "env", "rollout", "--config", preset, "--seed", str(seed), "--steps", str(steps), "--stack", str(stack)]
    for s in sets:
        cmd += ["--set", s]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


class GymnasiumContract(unittest.TestCase):
    def check_env(self, env_id, **kwargs):
        env = sapps.make(env_id, **kwargs)
        obs, info = env.reset(seed=3)
        self.assertIsInstance(obs, np.ndarray)
        self.assertEqual(obs.dtype, np.float64)
        self.assertEqual(obs.shape, env.observation_space.shape)
        self.assertIsInstance(info, dict)
        self.assertTrue(env.observation_space.contains(obs) or not np.all(np.isfinite(env.observation_space.high)))
        result = env.step(env.action_space.sample())
        self.assertEqual(len(result), 5)
        obs, reward, terminated, truncated, info = result
        self.assertEqual(obs.shape, env.observation_space.shape)
        self.assertIsInstance(reward, float)
        self.assertIsInstance(terminated, bool)
        self.assertIsInstance(truncated, bool)
        self.assertIsInstance(info, dict)
        self.assertIn("render_modes", env.metadata)
        self.assertEqual(env.spec.id, "sapps/" + env_id)
        self.assertIsNone(env.render())
        # reset(seed) repeats an episode; reset() without a seed continues the random streams.
        a, _ = env.reset(seed=5)
        b, _ = env.reset(seed=5)
        np.testing.assert_array_equal(a, b)
        env.close()

    def test_every_id(self):
        self.check_env("WslAo-v0")
        self.check_env("WslAo-v0", stack=7, **{"atmosphere.velocity": 500})
        self.check_env("QuadcopterHover-v0")
        self.check_env("QuadcopterHoverRealistic-v0")
        for task in ("HalfCheetah-v4", "Walker2d-v4", "Hopper-v4", "Ant-v4", "Swimmer-v4", "Reacher-v4"):
            self.check_env(task)
        self.check_env("ToyReach-v0")
        self.check_env("ToyReach-v0", **{"toy.dims": 3})

    def test_spaces(self):
        env = sapps.make("HalfCheetah-v4")
        self.assertEqual(env.action_space.shape, (6,))
        np.testing.assert_array_equal(env.action_space.low, -np.ones(6))
        self.assertEqual(env.observation_space.shape, (17,))
        if sapps._gym is None:
            self.assertIsInstance(env.action_space, sapps.spaces.Box)
        x = env.action_space.sample()
        self.assertTrue(env.action_space.contains(x))
        self.assertFalse(env.action_space.contains(x + 3))

    def test_unknown_id_and_key(self):
        with self.assertRaisesRegex(ValueError, "unknown sapps env id"):
            sapps.make("CartPole-v1")
        with self.assertRaisesRegex(ValueError, "atmosphere.velocityy"):
            sapps.make("WslAo-v0", **{"atmosphere.velocityy": 5})
        with self.assertRaisesRegex(ValueError, "atmosphere.velocity"):
            sapps.make("WslAo-v0", **{"atmosphere.velocity": -5})


class SeededReset(unittest.TestCase):
    """reset(seed=s) starts the episode a fresh env starts with reset(seed=s), whatever ran before: what
    Gymnasium's determinism checks assume."""

    def check(self, env_id, **kwargs):
        def seeded_episode(env):
            obs, _ = env.reset(seed=5)
            return [obs] + [env.step(scripted_action(env.action_space, t))[0] for t in range(3)]

        used = sapps.make(env_id, **kwargs)
        used.reset(seed=1)
        for t in range(5):
            used.step(scripted_action(used.action_space, 2 * t))
        expected = seeded_episode(sapps.make(env_id, **kwargs))
        for t, (a, b) in enumerate(zip(expected, seeded_episode(used))):
            np.testing.assert_array_equal(a, b, f"{env_id}: observation {t} after reset(seed=5)")

    def test_every_id_but_ao(self):
        for env_id in sapps.ids():
            if env_id != "WslAo-v0":
                with self.subTest(env_id):
                    self.check(env_id)

    def test_ao_env_with_a_flat_mirror_at_reset(self):
        self.check("WslAo-v0", stack=3, **{"episode.flat_mirror_at_reset": True})

    # The thesis preset (episode.flat_mirror_at_reset = false): a seeded reset used to keep the mirror's
    # last shape, so the first observation depended on the previous episode; it now starts flat.
    def test_ao_env(self):
        self.check("WslAo-v0", stack=3)


class SameAsCpp(unittest.TestCase):
    def compare(self, env_id, preset, stack=0, sets=(), steps=40, **kwargs):
        ref = cpp_rollout(preset, 7, steps, stack, sets)
        env = sapps.make(env_id, stack=stack, **kwargs)
        obs, _ = env.reset(seed=7)
        np.testing.assert_array_equal(obs, np.array(ref["obs0"]))
        for t in range(steps):
            obs, reward, terminated, truncated, _ = env.step(scripted_action(env.action_space, t))
            self.assertEqual(reward, ref["rewards"][t], f"{env_id} step {t}")
            self.assertEqual((terminated, truncated), (ref["terminated"][t], ref["truncated"][t]))
            if terminated or truncated:
                obs, _ = env.reset()
            np.testing.assert_array_equal(obs, np.array(ref["obs"][t]), f"{env_id} step {t}")

    def test_ao(self):
        self.compare("WslAo-v0", "thesis", stack=3, sets=["atmosphere.velocity=50"], **{"atmosphere.velocity": 50})

    def test_quadcopter(self):
        self.compare("QuadcopterHover-v0", "quadcopter/hover", steps=230)

    def test_mujoco(self):
        self.compare("Hopper-v4", "mujoco/hopper", steps=120)

    def test_toy(self):
        self.compare("ToyReach-v0", "toy/reach", steps=120)


class ToyTask(unittest.TestCase):
    """The toy task joined sapps through its task registry alone (exp/tasks/tasks.def): its id comes
    from the registry, and it trains from Python."""

    def test_its_id_comes_from_the_registry(self):
        self.assertIn("ToyReach-v0", sapps.ids())
        env = sapps.make("ToyReach-v0", **{"toy.dims": 4})
        self.assertEqual(env.observation_space.shape, (8,))
        self.assertEqual(env.action_space.shape, (4,))
        self.assertEqual(env.kind, "toy")

    def test_it_trains_from_python(self):
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "toy")
            result = sapps.train("toy/reach/ppo", out=out, seed=1, **{"train.total_steps": 24000})
            self.assertEqual(result["steps"], 24000)
            with open(os.path.join(out, "metrics.jsonl")) as f:
                first = json.loads(f.readline())
            self.assertLess(first["test_return"], -40)
            self.assertGreater(result["test_return"], first["test_return"] + 15)
            with self.assertRaisesRegex(RuntimeError, "toy.dims"):
                sapps.train("toy/reach/ppo", out=os.path.join(tmp, "bad"), **{"toy.dims": 0})
            self.assertFalse(os.path.exists(os.path.join(tmp, "bad")))


class Vector(unittest.TestCase):
    def test_zero_copy_and_autoreset(self):
        envs = sapps.make_vec("QuadcopterHover-v0", num_envs=3, threads=2)
        obs, _ = envs.reset(seed=1)
        address = obs.__array_interface__["data"][0]
        first = None
        for t in range(100):
            obs, rewards, terminated, truncated, infos = envs.step(np.full((3, 1), 0.1))
            self.assertEqual(obs.__array_interface__["data"][0], address, "a new buffer: the obs were copied")
            if first is None:
                first = obs
        self.assertTrue(np.shares_memory(first, obs))  # the same buffer, rewritten in place
        self.assertEqual(obs.shape, (3, 2))
        self.assertEqual(rewards.dtype, np.float64)
        self.assertEqual(truncated.dtype, np.bool_)
        self.assertTrue(truncated.all())  # 100-step episodes
        self.assertTrue(infos["_final_observation"].all())
        self.assertEqual(infos["final_observation"][0].shape, (2,))
        # Gymnasium's layout: every info key comes with its "_key" mask of the envs that have it.
        for key in ("height", "measured_height", "height_error", "velocity", "command", "active_command"):
            np.testing.assert_array_equal(infos["_" + key], [True, True, True], key)
        # Autoreset: the returned obs are the next episodes' first ones (z ≈ 0.1), not the final ones.
        self.assertTrue(np.all(np.abs(obs[:, 0] - 0.1) <= 0.011))
        self.assertTrue(np.all(np.array([f[0] for f in infos["final_observation"]]) > 0.5))

    # envs/vector_env.cpp steps each env into a thread_local Transition, whose info used to keep the
    # keys of the env that thread stepped before ("coupling" of an AO env in a quadcopter's infos).
    def test_infos_hold_only_the_envs_own_keys(self):
        ao = sapps.make_vec("WslAo-v0", num_envs=2)
        ao.reset(seed=0)
        ao.step(np.zeros((2, 9)))
        envs = sapps.make_vec("QuadcopterHover-v0", num_envs=2)
        envs.reset(seed=0)
        infos = envs.step(np.zeros((2, 1)))[4]
        single = sapps.make("QuadcopterHover-v0")
        single.reset(seed=0)
        own = set(single.step(np.zeros(1))[4])
        self.assertEqual({k for k in infos if not k.startswith("_")}, own)

    def test_threads_do_not_change_results(self):
        runs = []
        for threads in (1, 2):
            envs = sapps.make_vec("WslAo-v0", num_envs=4, threads=threads)
            obs, _ = envs.reset(seed=2)
            trace = [obs.copy()]
            for t in range(25):
                a = np.stack([scripted_action(envs.single_action_space, t + i) for i in range(4)])
                obs, rewards, *_ = envs.step(a)
                trace += [obs.copy(), rewards.copy()]
            runs.append(trace)
        for a, b in zip(*runs):
            np.testing.assert_array_equal(a, b)


class BadActions(unittest.TestCase):
    def test_single_env(self):
        env = sapps.make("WslAo-v0")
        env.reset(seed=0)
        a = np.zeros(env.action_space.shape)
        a[4] = np.inf
        with self.assertRaisesRegex(ValueError, r"action\[4\] = inf"):
            env.step(a)
        with self.assertRaisesRegex(ValueError, "expected 9"):
            env.step(np.zeros(3))
        env.step(np.zeros(9))  # the env is still usable

    def test_vector_env_names_the_row(self):
        envs = sapps.make_vec("QuadcopterHover-v0", num_envs=3)
        envs.reset(seed=0)
        a = np.zeros((3, 1))
        a[2, 0] = np.nan
        with self.assertRaisesRegex(ValueError, r"env 2: action\[0\] = nan"):
            envs.step(a)
        with self.assertRaisesRegex(ValueError, r"shape \(3, 1\)"):
            envs.step(np.zeros((2, 1)))


if __name__ == "__main__":
    unittest.main()
