"""sapps.Policy against docs/policy-format.md and a numpy forward pass: the files are written here
from the documented layout (not by sapps), so a reader that drifted from its documentation fails."""
import os
import struct
import tempfile
import unittest

import numpy as np

import sapps

GROUPS = {"trunk": 1, "obs_head": 2, "act_head": 3, "combiner": 4, "mean": 5}
ACTIVATIONS = {"none": 0, "relu": 1, "tanh": 2}


def crc32c(data):
    crc = 0xFFFFFFFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF


def write_policy(path, kind, obs_dim, action_dim, stack, max_action, offset, scale, low, high, layers):
    """layers: (group, activation, weight[out, in], bias[out]) in file order. Version 1."""
    f32 = lambda a: np.asarray(a, dtype="<f4").tobytes()
    source = b"test_policy.py"
    table = b"".join(struct.pack("<4I", GROUPS[g], w.shape[1], w.shape[0], ACTIVATIONS[a]) for g, a, w, _ in layers)
    body = f32(offset) + f32(scale) + f32(low) + f32(high) + table + source + b"\0" * (-len(source) % 4)
    body += b"".join(f32(w) + f32(b) for _, _, w, b in layers)
    size = 64 + len(body) + 4
    header = b"SAPPSPOL" + struct.pack("<IIQIIIIIfIIff", 1, 64, size, kind, obs_dim, action_dim, stack, len(layers),
                                       max_action, len(source), 0, 0.0, 0.0)
    data = header + body
    with open(path, "wb") as out:
        out.write(data + struct.pack("<I", crc32c(data)))


def f32(a):
    return np.asarray(a, dtype=np.float32)


def dense(layers, x):
    for _, act, w, b in layers:
        x = w.astype(np.float64) @ x + b
        x = np.maximum(x, 0) if act == "relu" else np.tanh(x) if act == "tanh" else x
    return x


def random_layer(rng, group, n_in, n_out, act):
    return (group, act, rng.normal(0, 1 / np.sqrt(n_in), (n_out, n_in)).astype(np.float32),
            rng.normal(0, 0.1, n_out).astype(np.float32))


class PolicyRuntime(unittest.TestCase):
    def setUp(self):
        tmp = tempfile.TemporaryDirectory()
        self.addCleanup(tmp.cleanup)
        self.dir = tmp.name

    def test_mlp_matches_numpy(self):
        rng = np.random.default_rng(1)
        layers = [random_layer(rng, "trunk", 3, 16, "tanh"), random_layer(rng, "trunk", 16, 16, "tanh"),
                  random_layer(rng, "mean", 16, 2, "none")]
        offset, scale = rng.normal(size=3), rng.uniform(0.5, 2, 3)
        low, high = np.array([-0.5, -1.0]), np.array([0.5, 1.0])
        path = os.path.join(self.dir, "mlp.sapps")
        write_policy(path, 1, 3, 2, 0, 0.0, offset, scale, low, high, layers)
        p = sapps.Policy(path)
        self.assertEqual((p.obs_dim, p.action_dim), (3, 2))
        for _ in range(20):
            obs = rng.normal(size=3) * 3
            action = p.act(obs)
            mu = dense(layers, (obs - offset.astype(np.float32)) * scale.astype(np.float32))
            np.testing.assert_allclose(p.mean, mu, atol=1e-5)
            np.testing.assert_array_equal(action, np.clip(p.mean, f32(low), f32(high)))  # the box is stored as f32

    def test_ao_stacks_frames_as_documented(self):
        rng = np.random.default_rng(2)
        O, A, k, H = 4, 2, 3, 12
        layers = [random_layer(rng, "obs_head", k * O, H, "relu"), random_layer(rng, "act_head", k * A, H, "relu"),
                  random_layer(rng, "combiner", 2 * H, 8, "relu"), random_layer(rng, "mean", 8, A, "none")]
        low, high = -np.ones(A) * 0.3, np.ones(A) * 0.3
        path = os.path.join(self.dir, "ao.sapps")
        write_policy(path, 2, O, A, k, 2.0, np.zeros(O), np.ones(O), low, high, layers)
        p = sapps.Policy(path)
        self.assertEqual(p.stack, k)
        for prepare in (False, True):
            obs_frames, act_frames = np.zeros((k, O)), np.zeros((k, A))
            p.reset()
            for t in range(12):
                obs = rng.normal(size=O)
                if t > 0:  # oldest out; the newest action frame is the last applied action
                    obs_frames = np.roll(obs_frames, -1, axis=0)
                    act_frames = np.roll(act_frames, -1, axis=0)
                    act_frames[-1] = applied
                obs_frames[-1] = obs
                applied = p.act(obs)
                x = np.concatenate([dense(layers[:1], obs_frames.ravel().astype(np.float32)),
                                    dense(layers[1:2], act_frames.ravel().astype(np.float32))])
                mu = 2.0 * np.tanh(dense(layers[2:], x))
                np.testing.assert_allclose(p.mean, mu, atol=1e-5, err_msg=f"step {t}")
                np.testing.assert_array_equal(applied, np.clip(p.mean, f32(low), f32(high)))
                if prepare:
                    p.prepare()

    def test_bad_input_is_refused_with_the_reason(self):
        rng = np.random.default_rng(3)
        layers = [random_layer(rng, "trunk", 2, 4, "relu"), random_layer(rng, "mean", 4, 1, "none")]
        path = os.path.join(self.dir, "small.sapps")
        write_policy(path, 1, 2, 1, 0, 0.0, np.zeros(2), np.ones(2), [-1.0], [1.0], layers)
        p = sapps.Policy(path)
        with self.assertRaisesRegex(ValueError, r"observation\[1\] = nan is not finite"):
            p.act([0.0, float("nan")])
        with self.assertRaisesRegex(ValueError, "observation has 3 values, expected 2"):
            p.act([0.0, 1.0, 2.0])
        with open(path, "rb") as f:
            data = bytearray(f.read())
        data[70] ^= 1
        bad = os.path.join(self.dir, "corrupt.sapps")
        with open(bad, "wb") as f:
            f.write(bytes(data))
        with self.assertRaisesRegex(OSError, "checksum"):
            sapps.Policy(bad)
        with self.assertRaises(OSError):
            sapps.Policy(os.path.join(self.dir, "missing.sapps"))


if __name__ == "__main__":
    unittest.main()
