#!/usr/bin/python3
"""Soak test of a long training run (scripts/soak.sh): starts `sapps train`, samples the process's
resident memory (VmRSS of /proc/PID/status) every second and at every new epoch record, and at the
end checks that the memory stays flat after warm-up and that no loss was ever NaN or infinite (a NaN
epoch mean is written as null in metrics.jsonl). Writes OUT/soak.json and prints its summary as the
last line; exit 0 when both hold, 1 when either fails, 2 on bad arguments.
`soak.py --check OUT WARMUP TOLERANCE` gives the verdict again from a finished soak's samples."""
import json
import math
import os
import subprocess
import sys
import time

LOSSES = ("loss_clip", "loss_vf", "entropy", "loss_reg")


def rss_kb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def records(path):
    out = []
    try:
        with open(path) as f:
            for line in f:
                try:
                    out.append(json.loads(line))
                except ValueError:
                    break  # the line being written
    except OSError:
        pass
    return out


def verdict(cmd, exit_code, wall_s, recs, per_epoch, samples, warmup, tolerance):
    """The soak's summary from its per-epoch records and RSS samples (also used by --check)."""
    epochs = sorted(per_epoch)
    after = [per_epoch[e] for e in epochs if e >= warmup]
    bad_losses = []
    extremes = {k: [math.inf, -math.inf] for k in LOSSES}
    for r in recs:
        if r.get("epoch", 0) == 0:
            continue  # epoch 0 is the untrained policy's evaluation: no losses yet
        for k in LOSSES:
            v = r.get(k)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                bad_losses.append({"epoch": r.get("epoch"), "loss": k, "value": v})
            else:
                extremes[k] = [min(extremes[k][0], v), max(extremes[k][1], v)]
    reference = after[0] if after else None
    flat = bool(after) and all(abs(v - reference) <= tolerance * reference for v in after)
    return {
        "command": cmd,
        "exit_code": exit_code,
        "epochs": len(recs) - 1,
        "steps": recs[-1]["steps"] if recs else 0,
        "wall_s": wall_s,
        "warmup_epochs": warmup,
        "rss_mb_at_warmup_end": reference / 1024 if reference else None,
        "rss_mb_end": after[-1] / 1024 if after else None,
        "rss_mb_max_after_warmup": max(after) / 1024 if after else None,
        "rss_mb_min_after_warmup": min(after) / 1024 if after else None,
        "rss_mb_max": max(s[1] for s in samples) / 1024 if samples else None,
        "rss_flat_within": tolerance,
        "rss_flat": flat,
        "loss_extremes": {k: v for k, v in extremes.items() if math.isfinite(v[0])},
        "non_finite_losses": bad_losses,
        "passed": exit_code == 0 and flat and not bad_losses,
    }


def check(out, warmup, tolerance):
    """--check OUT WARMUP TOLERANCE: the verdict again from OUT/soak.json's samples with another
    warm-up or tolerance (the measurement itself unchanged); prints the summary, rewrites nothing."""
    with open(out + "/soak.json") as f:
        stored = json.load(f)
    per_epoch = {int(e): v for e, v in stored["rss_kb_per_epoch"].items()}
    summary = verdict(stored["command"], stored["exit_code"], stored["wall_s"], records(out + "/metrics.jsonl"),
                      per_epoch, stored["rss_kb_samples"], warmup, tolerance)
    print(json.dumps(summary))
    return 0 if summary["passed"] else 1


def main(argv):
    if len(argv) == 5 and argv[1] == "--check":
        return check(argv[2], int(argv[3]), float(argv[4]))
    if len(argv) < 3 or "--" not in argv:
        print(json.dumps({"error": "usage: soak.py SAPPS_BINARY OUT_DIR WARMUP_EPOCHS TOLERANCE -- TRAIN_ARGS..."}))
        return 2
    binary, out, warmup, tolerance = argv[1], argv[2], int(argv[3]), float(argv[4])
    train_args = argv[argv.index("--") + 1:]
    cmd = [binary, "train", *train_args, "--out", out]
    log = open(out + ".log", "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    samples, per_epoch, seen = [], {}, 0
    start = time.time()
    while proc.poll() is None:
        rss = rss_kb(proc.pid)
        if rss is not None:
            samples.append((round(time.time() - start, 1), rss))
            recs = records(out + "/metrics.jsonl")
            for r in recs[seen:]:
                per_epoch[r["epoch"]] = rss
            seen = len(recs)
        time.sleep(1.0)
    recs = records(out + "/metrics.jsonl")
    summary = verdict(cmd, proc.returncode, round(time.time() - start, 1), recs, per_epoch, samples, warmup, tolerance)
    epochs = sorted(per_epoch)
    with open(out + "/soak.json", "w") as f:
        json.dump({**summary, "rss_kb_per_epoch": {str(e): per_epoch[e] for e in epochs}, "rss_kb_samples": samples}, f)
    print(json.dumps(summary))
    return 0 if summary["passed"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
