#!/usr/bin/env python3
"""How far a MuJoCo task's raw observation moves per step under uniform random actions.

SAPPS's term is smallest where ‖Δμ‖ = ‖Δs‖ / c_hm, so this ‖Δs‖ is the scale against which a
table's c_hm is read (REPRODUCTION.md, MuJoCo). Prints one JSON line per task: the median, mean and
quartiles of ‖s_{t+1} − s_t‖ over `steps` steps (pairs that span a reset are skipped).

    PYTHONPATH=build/python /usr/bin/python3 tools/obs_step_norm.py [--steps 3000] [--seed 0] [TASK ...]
"""
import argparse
import json
import sys

import numpy as np

import sapps

TASKS = ["HalfCheetah-v4", "Walker2d-v4", "Reacher-v4", "Swimmer-v4", "Ant-v4"]


def step_norms(task, steps, seed):
    env = sapps.make(task)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    low, high = env.action_space.low, env.action_space.high
    norms = []
    for _ in range(steps):
        nxt, _, terminated, truncated, _ = env.step(rng.uniform(low, high).astype(np.float64))
        norms.append(float(np.linalg.norm(np.asarray(nxt, dtype=np.float64) - np.asarray(obs, dtype=np.float64))))
        obs = nxt
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return np.asarray(norms)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("tasks", nargs="*", default=TASKS)
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    if a.steps < 1:
        print(json.dumps({"error": "--steps must be at least 1", "key": "--steps"}))
        return 2
    for task in a.tasks:
        n = step_norms(task, a.steps, a.seed)
        q1, med, q3 = np.percentile(n, [25, 50, 75])
        print(json.dumps({"task": task, "steps": a.steps, "seed": a.seed, "median": round(float(med), 4),
                          "mean": round(float(n.mean()), 4), "q1": round(float(q1), 4), "q3": round(float(q3), 4)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
