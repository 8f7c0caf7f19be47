"""sapps against the real Gymnasium, whichever version is importable (with_gymnasium.py runs this under
0.29.1 and 1.3.0): gymnasium's own check_env on every id, from sapps.make and from gymnasium.make; the
spec; the registration; and gymnasium.vector (sync and async, by hand and by id) stepping and
resetting exactly as the single envs do. check_env's warnings are printed, not asserted on."""
import collections
import os
import sys
import unittest
import warnings

import numpy as np

import gymnasium
from gymnasium.envs.registration import EnvSpec
from gymnasium.utils.env_checker import check_env

import sapps

GYMNASIUM_1 = int(gymnasium.__version__.split(".")[0]) >= 1


def scripted_action(space, t):
    """The action of `sapps env rollout`: low + (high - low) * ((7t + 3j) mod 11) / 10."""
    j = np.arange(space.shape[0])
    return space.low + (space.high - space.low) * (((7 * t + 3 * j) % 11) / 10.0)


class Version(unittest.TestCase):
    def test_the_vendored_gymnasium_is_the_one_imported(self):
        expected = os.environ.get("SAPPS_EXPECT_GYMNASIUM")
        if expected:
            self.assertEqual(gymnasium.__version__, expected, gymnasium.__file__)
        self.assertIs(sapps._gym, gymnasium)


class CheckEnv(unittest.TestCase):
    """gymnasium.utils.env_checker.check_env raises on an API violation and warns about style."""

    seen = collections.defaultdict(set)  # warning -> ids, printed once at the end

    def check(self, label, make):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            env = make()
            check_env(env)
            env.close()
        for w in caught:
            self.seen[str(w.message).strip()].add(label)

    @classmethod
    def tearDownClass(cls):
        print(f"\ncheck_env warnings under Gymnasium {gymnasium.__version__}:", file=sys.stderr)
        for message, labels in sorted(cls.seen.items()):
            print(f"  [{len(labels)}] {message[:160]}  ({', '.join(sorted(labels)[:3])}, ...)", file=sys.stderr)

    def test_sapps_make_every_id(self):
        for env_id in sapps.ids():
            with self.subTest(env_id):
                self.check("sapps.make " + env_id, lambda: sapps.make(env_id))

    def test_gymnasium_make_every_id(self):
        for env_id in sapps.ids():
            with self.subTest(env_id):
                self.check("gymnasium.make " + env_id, lambda: gymnasium.make("sapps/" + env_id))

    def test_with_keywords(self):
        # A frame stack shows the mirror's shape at reset, which Gymnasium 1's determinism check
        # compares across seeded resets (it caught the seeded reset that kept the last shape).
        kwargs = dict(stack=3, **{"atmosphere.velocity": 50})
        self.check("sapps.make WslAo-v0 stack=3", lambda: sapps.make("WslAo-v0", **kwargs))
        self.check("gymnasium.make WslAo-v0 stack=3", lambda: gymnasium.make("sapps/WslAo-v0", **kwargs))


class Spec(unittest.TestCase):
    def test_sapps_make_gives_gymnasiums_spec(self):
        for env_id in sapps.ids():
            with self.subTest(env_id):
                env = sapps.make(env_id)
                self.assertIsInstance(env, gymnasium.Env)
                self.assertIsInstance(env.spec, EnvSpec)
                self.assertFalse(env.spec.nondeterministic)
                # The same spec as gymnasium.make gives its unwrapped env.
                self.assertEqual(env.spec, gymnasium.make("sapps/" + env_id).unwrapped.spec)

    def test_spec_keeps_the_keywords_and_makes_the_env_again(self):
        kwargs = dict(stack=3, **{"atmosphere.velocity": 50})
        env = sapps.make("sapps/WslAo-v0", **kwargs)
        self.assertEqual(env.spec.id, "sapps/WslAo-v0")
        self.assertEqual(env.spec.kwargs, dict(env_id="WslAo-v0", **kwargs))
        self.assertEqual(env.spec, gymnasium.make("sapps/WslAo-v0", **kwargs).unwrapped.spec)
        again = env.spec.make()
        self.assertEqual(again.observation_space, env.observation_space)
        np.testing.assert_array_equal(again.reset(seed=4)[0], env.reset(seed=4)[0])

    def test_env_constructed_directly_has_a_spec(self):
        env = sapps.Env("WslAo-v0", stack=2)
        self.assertIsInstance(env.spec, EnvSpec)
        self.assertEqual(env.spec.kwargs, {"env_id": "WslAo-v0", "stack": 2})
        self.assertEqual(env.spec.make().observation_space, env.observation_space)


class Registration(unittest.TestCase):
    def test_every_id_is_registered(self):
        for env_id in sapps.ids():
            self.assertIn("sapps/" + env_id, gymnasium.registry)
            self.assertEqual(gymnasium.spec("sapps/" + env_id).entry_point, "sapps:Env")

    def test_gymnasium_make(self):
        env = gymnasium.make("sapps/QuadcopterHover-v0")
        self.assertIsInstance(env.unwrapped, sapps.Env)
        self.assertIsInstance(env.action_space, gymnasium.spaces.Box)
        self.assertEqual(env.action_space.shape, (1,))
        self.assertEqual(env.spec.id, "sapps/QuadcopterHover-v0")
        obs, info = env.reset(seed=3)
        self.assertIsNotNone(env.unwrapped._np_random)  # gymnasium.Env.reset(seed) ran
        result = env.step(np.array([0.1]))
        self.assertEqual(len(result), 5)
        self.assertEqual(result[0].shape, (2,))
        ao = gymnasium.make("sapps/WslAo-v0", stack=3, **{"atmosphere.velocity": 50})
        self.assertEqual(ao.observation_space.shape, (3 * (25 + 9),))


def reference(env_id, num_envs, seed, steps, next_step):
    """What a vector env of `num_envs` sapps.make envs must return, stepped one env at a time: env i
    reset with seed + i, actions scripted_action(t + i), ended envs reset without a seed, either in the
    same step (the final observation kept aside) or, in Gymnasium 1's default, in the next step (reward
    0, not ended)."""
    envs = [sapps.make(env_id) for _ in range(num_envs)]
    first = np.stack([env.reset(seed=seed + i)[0] for i, env in enumerate(envs)])
    pending = [False] * num_envs
    trace = []
    for t in range(steps):
        rows = []
        for i, env in enumerate(envs):
            final = None
            if pending[i]:
                obs, _ = env.reset()
                reward, terminated, truncated, pending[i] = 0.0, False, False, False
            else:
                obs, reward, terminated, truncated, _ = env.step(scripted_action(env.action_space, t + i))
                if terminated or truncated:
                    if next_step:
                        pending[i] = True
                    else:
                        final, (obs, _) = obs, env.reset()
            rows.append((obs, reward, terminated, truncated, final))
        trace.append(rows)
    return first, trace


class Vector(unittest.TestCase):
    NUM_ENVS, SEED = 3, 11

    def run_and_compare(self, envs, env_id, steps):
        mode = envs.metadata.get("autoreset_mode")
        next_step = GYMNASIUM_1 and getattr(mode, "value", mode) == "NextStep"
        first, trace = reference(env_id, self.NUM_ENVS, self.SEED, steps, next_step)
        obs, infos = envs.reset(seed=self.SEED)
        np.testing.assert_array_equal(obs, first)
        ended = 0
        for t, rows in enumerate(trace):
            actions = np.stack([scripted_action(envs.single_action_space, t + i) for i in range(self.NUM_ENVS)])
            obs, rewards, terminated, truncated, infos = envs.step(actions)
            np.testing.assert_array_equal(obs, np.stack([r[0] for r in rows]), f"{env_id} step {t}")
            np.testing.assert_array_equal(rewards, [r[1] for r in rows], f"{env_id} step {t}")
            np.testing.assert_array_equal(terminated, [r[2] for r in rows], f"{env_id} step {t}")
            np.testing.assert_array_equal(truncated, [r[3] for r in rows], f"{env_id} step {t}")
            key = "final_obs" if GYMNASIUM_1 else "final_observation"
            for i, row in enumerate(rows):
                if row[4] is not None:
                    np.testing.assert_array_equal(infos[key][i], row[4], f"{env_id} step {t} env {i}")
            ended += int(np.sum(terminated | truncated))
        self.assertGreater(ended, 0, "no episode ended: the resets were not exercised")
        envs.close()

    def sync(self, env_id, **kwargs):
        return gymnasium.vector.SyncVectorEnv([lambda: sapps.make(env_id) for _ in range(self.NUM_ENVS)], **kwargs)

    def test_sync_vector_env(self):
        for env_id, steps in (("QuadcopterHover-v0", 230), ("Hopper-v4", 120)):
            with self.subTest(env_id):
                self.run_and_compare(self.sync(env_id), env_id, steps)

    @unittest.skipUnless(GYMNASIUM_1, "Gymnasium 1's autoreset modes")
    def test_sync_vector_env_same_step_autoreset(self):
        envs = self.sync("QuadcopterHover-v0", autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP)
        self.run_and_compare(envs, "QuadcopterHover-v0", 230)

    def test_async_vector_env(self):
        envs = gymnasium.vector.AsyncVectorEnv([lambda: sapps.make("QuadcopterHover-v0") for _ in range(self.NUM_ENVS)])
        self.run_and_compare(envs, "QuadcopterHover-v0", 120)

    def test_by_id(self):
        if GYMNASIUM_1:
            envs = gymnasium.make_vec("sapps/QuadcopterHover-v0", num_envs=self.NUM_ENVS, vectorization_mode="sync")
        else:
            envs = gymnasium.vector.make("sapps/QuadcopterHover-v0", num_envs=self.NUM_ENVS, asynchronous=False)
        self.assertEqual(envs.single_observation_space, sapps.make("QuadcopterHover-v0").observation_space)
        self.run_and_compare(envs, "QuadcopterHover-v0", 120)

    def test_ao_by_id_with_keywords(self):
        kwargs = dict(stack=3, **{"atmosphere.velocity": 50})
        if GYMNASIUM_1:
            envs = gymnasium.make_vec("sapps/WslAo-v0", num_envs=2, vectorization_mode="sync", **kwargs)
        else:
            envs = gymnasium.vector.make("sapps/WslAo-v0", num_envs=2, asynchronous=False, **kwargs)
        obs, _ = envs.reset(seed=0)
        self.assertEqual(obs.shape, (2, 3 * (25 + 9)))
        self.assertTrue(envs.observation_space.contains(obs))
        obs, rewards, *_ = envs.step(envs.action_space.sample())
        self.assertEqual(rewards.shape, (2,))
        envs.close()


class SappsVectorEnv(unittest.TestCase):
    """sapps.make_vec (the C++ thread pool) is a gymnasium.vector.VectorEnv with same-step autoreset, so
    Gymnasium's vector wrappers take it, and Gymnasium 1's make_vec builds it by id."""

    def test_is_a_gymnasium_vector_env(self):
        envs = sapps.make_vec("QuadcopterHover-v0", num_envs=3, threads=2)
        self.assertIsInstance(envs, gymnasium.vector.VectorEnv)
        self.assertIs(envs.unwrapped, envs)
        self.assertEqual(envs.observation_space, gymnasium.vector.utils.batch_space(envs.single_observation_space, 3))
        self.assertEqual(envs.action_space, gymnasium.vector.utils.batch_space(envs.single_action_space, 3))
        if GYMNASIUM_1:
            self.assertIs(envs.metadata["autoreset_mode"], gymnasium.vector.AutoresetMode.SAME_STEP)
        envs.close()
        envs.close()  # closing twice is allowed
        self.assertTrue(envs.closed)

    def test_info_masks_and_final_observations(self):
        envs = sapps.make_vec("WslAo-v0", num_envs=2, **{"episode.steps": 4})
        _, infos = envs.reset(seed=0)
        np.testing.assert_array_equal(infos["_coupling"], [True, True])
        for t in range(4):
            obs, rewards, terminated, truncated, infos = envs.step(np.zeros((2, 9)))
        self.assertTrue(truncated.all())
        np.testing.assert_array_equal(infos["_coupling"], [True, True])
        np.testing.assert_array_equal(infos["_final_observation"], [True, True])
        if GYMNASIUM_1:  # Gymnasium 1's names as well
            np.testing.assert_array_equal(infos["_final_obs"], [True, True])
            np.testing.assert_array_equal(infos["final_obs"][1], infos["final_observation"][1])
            np.testing.assert_array_equal(infos["_final_info"], [True, True])
            np.testing.assert_array_equal(infos["final_info"]["coupling"], infos["coupling"])
            np.testing.assert_array_equal(infos["final_info"]["_coupling"], [True, True])

    def test_record_episode_statistics(self):
        if GYMNASIUM_1:
            wrapper = gymnasium.wrappers.vector.RecordEpisodeStatistics
        else:
            wrapper = gymnasium.wrappers.RecordEpisodeStatistics
        envs = wrapper(sapps.make_vec("QuadcopterHover-v0", num_envs=3))
        envs.reset(seed=0)
        returns = np.zeros(3)
        for t in range(100):  # one 100-step episode
            _, rewards, _, truncated, infos = envs.step(np.full((3, 1), 0.05))
            returns += rewards
        self.assertTrue(truncated.all())
        np.testing.assert_array_equal(infos["_episode"], [True, True, True])
        np.testing.assert_allclose(infos["episode"]["r"], returns, rtol=1e-5)  # 0.29 sums in float32
        np.testing.assert_array_equal(infos["episode"]["l"], [100, 100, 100])

    @unittest.skipUnless(GYMNASIUM_1, "Gymnasium 1's make_vec and vector_entry_point")
    def test_make_vec_by_id_builds_it(self):
        envs = gymnasium.make_vec("sapps/QuadcopterHover-v0", num_envs=3, threads=2)
        self.assertIsInstance(envs.unwrapped, sapps.VectorEnv)
        self.assertEqual(envs.spec.id, "sapps/QuadcopterHover-v0")
        direct = sapps.make_vec("QuadcopterHover-v0", num_envs=3)
        np.testing.assert_array_equal(envs.reset(seed=4)[0], direct.reset(seed=4)[0])
        for t in range(120):
            actions = np.full((3, 1), 0.01 * (t % 7))
            a, b = envs.step(actions), direct.step(actions)
            for x, y in zip(a[:4], b[:4]):
                np.testing.assert_array_equal(x, y)


if __name__ == "__main__":
    unittest.main()
