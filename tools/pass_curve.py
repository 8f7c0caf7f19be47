#!/usr/bin/python3
"""A checkpoint flown through a LEO pass (issue 15): coupling against time and elevation, beside the
flat mirror, the Shack–Hartmann integrator and the oracle on the same screens.

    /usr/bin/python3 tools/pass_curve.py --checkpoint RUN/checkpoint.pt --seed 0 --out DIR \
        [--windows 25] [--repeats 2] [--set atmosphere.layers=4 ...]

It runs `sapps eval --per-episode` with atmosphere.mode = pass (and, unless --set says otherwise, four
Hufnagel–Valley layers with a Bufton wind): test episode i flies window i mod --windows, so
windows × repeats episodes give each window `repeats` screens. Writes DIR/eval.json (sapps's output),
DIR/pass_curve.csv (per window: pass time, elevation, each controller's mean coupling) and, where
matplotlib is installed, DIR/pass_curve.png.
"""
import argparse
import csv
import json
import os
import sys

from sapps_cli import run_json

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True)
    ap.add_argument("--windows", type=int, default=25)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--sapps", default=os.environ.get("SAPPS_BINARY", os.path.join(HERE, "..", "build", "sapps")))
    a = ap.parse_args()
    sets = ["atmosphere.mode=pass", "atmosphere.layers=4", "atmosphere.wind_profile=bufton", f"pass.windows={a.windows}"]
    sets += a.sets  # later ones win
    cmd = [a.sapps, "eval", "--checkpoint", a.checkpoint, "--seed", str(a.seed), "--episodes",
           str(a.windows * a.repeats), "--per-episode"]
    for s in sets:
        cmd += ["--set", s]
    result = run_json(cmd)
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "eval.json"), "w") as f:
        json.dump(result, f, indent=1)
    series = {"student": result["coupling_per_episode"]}
    series.update({name: values for name, values in result["baselines"].items()})
    windows = result["pass_windows"]
    rows = []
    for w in windows:
        row = {"window": w["window"], "time_s": w["time"], "elevation_deg": w["elevation"]}
        for name, values in series.items():
            picked = [v for i, v in enumerate(values) if i % len(windows) == w["window"]]
            row[name] = sum(picked) / len(picked)
        rows.append(row)
    with open(os.path.join(a.out, "pass_curve.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        writer.writeheader()
        writer.writerows(rows)
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no plot", file=sys.stderr)
    else:
        fig, ax = plt.subplots(figsize=(7, 4))
        t = [r["time_s"] for r in rows]
        for name in series:
            ax.plot(t, [100 * r[name] for r in rows], marker="o", ms=3, label=name)
        ax.set_xlabel("time from closest approach (s)")
        ax.set_ylabel("coupling (%)")
        el = ax.twinx()
        el.plot(t, [r["elevation_deg"] for r in rows], color="grey", ls=":", label="elevation")
        el.set_ylabel("elevation (deg)")
        ax.legend(loc="upper left", fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "pass_curve.png"), dpi=120)
    print(json.dumps({"windows": len(rows), "means": {n: sum(r[n] for r in rows) / len(rows) for n in series}}))


if __name__ == "__main__":
    main()
