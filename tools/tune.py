#!/usr/bin/python3
"""`sapps tune`: hyperparameter search with Optuna (Debian's python3-optuna) over sapps training runs.
Each trial is one `sapps train` run in OUT/trial_<number>; its test metric (test coupling for the AO
env, test return otherwise) is reported to Optuna after every epoch, so the pruner can stop a poor
trial early (the run is terminated; its folder stays). The study lives in STORAGE: SQLite in OUT by
default, or any Optuna storage URL (e.g. postgresql://...) so that many machines share one study;
rerunning continues it. The last line printed is one JSON object."""
import argparse
import json
import os
import signal
import subprocess
import sys
import time

import optuna

# Search spaces: key -> ("log", low, high) | ("float", low, high) | ("int", low, high) | ("choice", [values]).
# The AO env's are the thesis's Table 6.3 (PPO and the smoothing terms, tuned for the quasi-static and
# dynamic cases alike); its "buffer size 10 000 -> 30 000" has no key here: PPO empties its collect
# buffer every 400 steps, so the size only bounds it. The other envs' are centred on their presets.
AO_SPACES = {
    "common": {
        "ppo.lr": ("log", 1e-7, 1e-1),
        "ppo.clip": ("float", 0.01, 0.40),
        "ppo.batch_size": ("int", 64, 512),
        "network.hidden": ("int", 80, 640),
        "env.stack": ("int", 1, 10),
        "episode.flat_mirror_at_reset": ("choice", [True, False]),
    },
    "none": {},
    "sapps": {"sapps.lambda": ("log", 1e-3, 1.0), "sapps.c_hm": ("log", 1e-2, 1e2)},
    "caps": {"caps.lambda_t": ("log", 1e-3, 1.0), "caps.lambda_s": ("log", 1e-3, 1.0)},
    # Not in Table 6.3 (LipsNet has no tuning table in the thesis): around Table 6.6's values.
    "lipsnet_g": {"lipsnet.lambda": ("log", 1e-8, 1e-3), "lipsnet.lr_k": ("log", 1e-8, 1e-4)},
    "lipsnet_l": {"lipsnet.lambda": ("log", 1e-8, 1e-3), "lipsnet.lr_k": ("log", 1e-8, 1e-4)},
}
OTHER_SPACES = {
    "common": {"ppo.lr": ("log", 1e-5, 3e-3), "ppo.clip": ("choice", [0.1, 0.2, 0.3])},
    "none": {},
    "sapps": {"sapps.lambda": ("log", 1e-3, 1.0), "sapps.c_hm": ("float", 0.5, 10.0)},
    "caps": {"caps.lambda_t": ("log", 1e-3, 1.0), "caps.lambda_s": ("log", 1e-3, 1.0), "caps.sigma": ("log", 1.0, 1000.0)},
}


def builtin_space(env, kind):
    spaces = AO_SPACES if env == "ao" else OTHER_SPACES
    return dict(spaces["common"], **spaces.get(kind, {}))


def suggest(trial, space):
    sets = []
    for key, spec in space.items():
        kind = spec[0]
        if kind == "log":
            v = trial.suggest_float(key, spec[1], spec[2], log=True)
        elif kind == "float":
            v = trial.suggest_float(key, spec[1], spec[2])
        elif kind == "int":
            v = trial.suggest_int(key, spec[1], spec[2])
        elif kind == "choice":
            v = trial.suggest_categorical(key, spec[1])
        else:
            raise SystemExit(f"search space {key}: unknown kind {kind!r}")
        if isinstance(v, bool):
            sets.append(f"{key}={'true' if v else 'false'}")  # TOML's spelling, not Python's
        else:
            sets.append(f"{key}={v!r}" if isinstance(v, float) else f"{key}={v}")
    return sets


def records(path, seen):
    """The new complete lines of metrics.jsonl after the first `seen`."""
    try:
        with open(path) as f:
            lines = [l for l in f.read().split("\n")[:-1] if l.strip()]
    except FileNotFoundError:
        return []
    return [json.loads(l) for l in lines[seen:]]


def metric(record):
    c = record.get("test_coupling_mean")
    return c if c is not None else record.get("test_return")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sapps", required=True, help="the sapps binary")
    p.add_argument("--config", required=True)
    p.add_argument("--kind", required=True, help="the config's regulariser.kind (selects the search space)")
    p.add_argument("--env", default="ao", help="the config's env.kind (the learning-rate range)")
    p.add_argument("--trials", type=int, default=20)
    p.add_argument("--out", required=True)
    p.add_argument("--storage", default=None, help="Optuna storage URL (default sqlite:///OUT/study.db)")
    p.add_argument("--study", default="sapps", help="study name")
    p.add_argument("--seed", type=int, default=0, help="sampler seed; every trial trains with this seed")
    p.add_argument("--pruner", default="median", help="median | none | threshold:LOWER")
    p.add_argument("--space", default=None, help="a JSON file {key: [kind, ...]} replacing the built-in space")
    p.add_argument("--set", action="append", default=[], help="override for every trial")
    a = p.parse_args()

    os.makedirs(a.out, exist_ok=True)
    storage = a.storage or "sqlite:///" + os.path.abspath(os.path.join(a.out, "study.db"))
    if a.space:
        with open(a.space) as f:
            space = {k: tuple(v) for k, v in json.load(f).items()}
    else:
        space = builtin_space(a.env, a.kind)
    if a.pruner == "median":
        pruner = optuna.pruners.MedianPruner(n_startup_trials=3, n_warmup_steps=2)
    elif a.pruner == "none":
        pruner = optuna.pruners.NopPruner()
    elif a.pruner.startswith("threshold:"):
        pruner = optuna.pruners.ThresholdPruner(lower=float(a.pruner.split(":", 1)[1]))
    else:
        raise SystemExit(f"--pruner {a.pruner!r}: median | none | threshold:LOWER")
    study = optuna.create_study(study_name=a.study, storage=storage, load_if_exists=True, direction="maximize",
                                sampler=optuna.samplers.TPESampler(seed=a.seed), pruner=pruner)

    def objective(trial):
        run_dir = os.path.join(a.out, f"trial_{trial.number}")
        cmd = [a.sapps, "train", "--config", a.config, "--seed", str(a.seed), "--out", run_dir]
        for s in a.set + suggest(trial, space):
            cmd += ["--set", s]
        trial.set_user_attr("run_dir", run_dir)
        with open(run_dir + ".log", "w") as log:
            proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
            seen = 0
            while True:
                done = proc.poll() is not None
                for r in records(os.path.join(run_dir, "metrics.jsonl"), seen):
                    seen += 1
                    v = metric(r)
                    if v is None:
                        continue
                    trial.report(v, r["epoch"])
                    if trial.should_prune():
                        proc.send_signal(signal.SIGTERM)
                        proc.wait()
                        raise optuna.TrialPruned()
                if done:
                    break
                time.sleep(0.2)
        if proc.returncode != 0:
            raise RuntimeError(f"trial {trial.number}: sapps train exited {proc.returncode}; see {run_dir}.log")
        with open(os.path.join(run_dir, "result.json")) as f:
            result = json.load(f)
        v = result.get("test_coupling_mean")
        return v if v is not None else result["test_return"]

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study.optimize(objective, n_trials=a.trials, catch=(RuntimeError,))
    states = [t.state for t in study.trials]
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    out = {"storage": storage, "study": a.study, "trials": len(study.trials),
           "complete": len(complete), "pruned": states.count(optuna.trial.TrialState.PRUNED),
           "failed": states.count(optuna.trial.TrialState.FAIL)}
    if complete:
        out["best_value"] = study.best_value
        out["best_params"] = study.best_params
        out["best_run"] = study.best_trial.user_attrs.get("run_dir")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
