#!/usr/bin/python3
"""Coupling at each step of the test episodes: a checkpoint beside the flat mirror, Shack–Hartmann and
the oracle, on the test screens of `sapps report` (issue 15).

    /usr/bin/python3 tools/episode_profile.py --checkpoint RUN/checkpoint.pt --seed 0 --out DIR [--steps 20]

The test episodes start from seeded resets, so an episode cut to K steps (`sapps eval --set
episode.steps=K`) is the first K steps of the full one: step K's mean coupling is K·m_K − (K−1)·m_(K−1)
from the means m_K over K = 1 … --steps. Writes DIR/episode_profile.csv (step, then each controller's
mean coupling at that step over the test episodes) and DIR/episode_profile.json (the evals' means).
"""
import argparse
import csv
import json
import os
import sys

from sapps_cli import run_json

HERE = os.path.dirname(os.path.abspath(__file__))


def eval_means(sapps, checkpoint, seed, steps, sets):
    cmd = [sapps, "eval", "--checkpoint", checkpoint, "--seed", str(seed), "--per-episode", "--set", f"episode.steps={steps}"]
    for s in sets:
        cmd += ["--set", s]
    result = run_json(cmd)
    means = {"student": result["coupling_mean"]}
    for name, values in result["baselines"].items():
        means[name] = sum(values) / len(values)
    return means


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--sapps", default=os.environ.get("SAPPS_BINARY", os.path.join(HERE, "..", "build", "sapps")))
    a = ap.parse_args()
    if a.steps < 1:
        sys.exit("--steps must be >= 1")
    cumulative = [eval_means(a.sapps, a.checkpoint, a.seed, k, a.sets) for k in range(1, a.steps + 1)]
    names = list(cumulative[0].keys())
    rows = []
    for k, means in enumerate(cumulative, start=1):
        row = {"step": k}
        for name in names:
            before = cumulative[k - 2][name] * (k - 1) if k > 1 else 0.0
            row[name] = means[name] * k - before
        rows.append(row)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "episode_profile.json"), "w") as f:
        json.dump({"checkpoint": a.checkpoint, "seed": a.seed, "sets": a.sets,
                   "cumulative_means": [{"steps": k, **m} for k, m in enumerate(cumulative, start=1)]}, f, indent=1)
    with open(os.path.join(a.out, "episode_profile.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["step"] + names)
        writer.writeheader()
        writer.writerows(rows)
    for r in rows:
        print(r["step"], " ".join(f"{n} {100 * r[n]:.2f}" for n in names))


if __name__ == "__main__":
    main()
