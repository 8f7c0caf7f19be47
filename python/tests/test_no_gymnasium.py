"""sapps without Gymnasium: a child interpreter in which `import gymnasium` fails (even where it is
installed) still gets working envs, sapps's own Box and an EnvSpec with the fields Gymnasium's has."""
import subprocess
import sys
import unittest

CHILD = r"""
import sys
sys.modules["gymnasium"] = None  # makes `import gymnasium` raise ImportError
import numpy as np, sapps
assert sapps._gym is None
assert sapps.Box is sapps.spaces.Box
env = sapps.make("QuadcopterHover-v0", **{"quadcopter.max_steps": 50})
assert isinstance(env.action_space, sapps.spaces.Box)
assert isinstance(env.spec, sapps.EnvSpec), type(env.spec)
assert env.spec.id == "sapps/QuadcopterHover-v0", env.spec.id
assert env.spec.kwargs == {"env_id": "QuadcopterHover-v0", "quadcopter.max_steps": 50}, env.spec.kwargs
assert env.spec.nondeterministic is False and env.spec.max_episode_steps is None
obs, info = env.reset(seed=3)
assert obs.shape == (2,) and isinstance(info, dict)
result = env.step(env.action_space.sample())
assert len(result) == 5 and result[0].shape == (2,)
again = env.spec.make()
np.testing.assert_array_equal(again.reset(seed=3)[0], env.reset(seed=3)[0])
envs = sapps.make_vec("QuadcopterHover-v0", num_envs=2)
obs, _ = envs.reset(seed=0)
assert obs.shape == (2, 2)
print("ok")
"""


class WithoutGymnasium(unittest.TestCase):
    def test_envs_work_without_gymnasium(self):
        r = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout.strip(), "ok")


if __name__ == "__main__":
    unittest.main()
