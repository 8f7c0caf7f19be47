"""sapps's gymnasium code path (subclassing gymnasium.Env, registration, gymnasium's Box), run in a
child interpreter that imports a stand-in gymnasium (fake_gymnasium/): gymnasium itself is not a
Debian package."""
import os
import subprocess
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))

CHILD = r"""
import numpy as np, gymnasium, sapps
assert sapps._gym is gymnasium
env = gymnasium.make("sapps/QuadcopterHover-v0")
assert isinstance(env, gymnasium.Env) and isinstance(env, sapps.Env)
assert isinstance(env.action_space, gymnasium.spaces.Box) and env.action_space.shape == (1,)
assert env.spec.id == "sapps/QuadcopterHover-v0", env.spec.id
obs, info = env.reset(seed=3)
assert env.np_random is not None          # gymnasium.Env.reset(seed) ran
a = env.step(np.array([0.1]))
assert len(a) == 5 and a[0].shape == (2,)
assert all(("sapps/" + i) in gymnasium.registry for i in sapps.ids())
env2 = gymnasium.make("sapps/WslAo-v0", stack=3, **{"atmosphere.velocity": 50})
assert env2.observation_space.shape[0] == 3 * (25 + 9), env2.observation_space.shape
print("ok")
"""


class WithGymnasium(unittest.TestCase):
    def test_envs_are_gymnasium_envs_and_registered(self):
        path = os.pathsep.join([os.path.join(HERE, "fake_gymnasium"), os.environ.get("PYTHONPATH", "")])
        r = subprocess.run([sys.executable, "-c", CHILD], env=dict(os.environ, PYTHONPATH=path),
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout.strip(), "ok")


if __name__ == "__main__":
    unittest.main()
