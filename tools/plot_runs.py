#!/usr/bin/python3
"""Learning curves of sapps runs, in the thesis's style: per experiment, the test coupling (AO) or test
return (other envs) and the action fluctuation against env steps, mean ± std over seeds per method,
with the classical controllers' coupling as horizontal lines. Called by `sapps plot` and
`sapps report --plot` with the report's JSON (`sapps report DIR`'s last line) and the output path;
Debian's matplotlib (/usr/bin/python3)."""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def series(run_dir, column):
    # metrics.jsonl, which sapps checked line by line before calling this script
    steps, values = [], []
    with open(run_dir + "/metrics.jsonl") as f:
        for line in f:
            record = json.loads(line)
            if record.get(column) is not None:
                steps.append(int(record["steps"]))
                values.append(float(record[column]))
    return dict(zip(steps, values))


def mean_std(runs, column, scale):
    curves = [series(r, column) for r in runs]
    common = sorted(set.intersection(*(set(c) for c in curves))) if curves else []
    means, stds = [], []
    for s in common:
        v = [c[s] * scale for c in curves]
        m = sum(v) / len(v)
        means.append(m)
        stds.append(math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else 0.0)
    return common, means, stds


def main(report_path, out_path):
    with open(report_path) as f:
        report = json.load(f)
    experiments = []
    for g in report["groups"]:
        if g["experiment"] not in experiments:
            experiments.append(g["experiment"])
    fig, axes = plt.subplots(len(experiments), 2, figsize=(11, 3.6 * len(experiments)), squeeze=False)
    for row, experiment in enumerate(experiments):
        groups = [g for g in report["groups"] if g["experiment"] == experiment]
        coupling = any(g["coupling_mean"] is not None for g in groups)
        column, scale, label = ("test_coupling_mean", 100.0, "test coupling (%)") if coupling else ("test_return", 1.0, "test return")
        for col, (col_name, col_scale, col_label) in enumerate([(column, scale, label),
                                                                ("test_action_fluctuation", 1.0, "action fluctuation")]):
            ax = axes[row][col]
            for g in groups:
                steps, m, s = mean_std(g["runs"], col_name, col_scale)
                if not steps:
                    continue
                line, = ax.plot(steps, m, label=f"{g['method']} (n={g['n']})")
                ax.fill_between(steps, [a - b for a, b in zip(m, s)], [a + b for a, b in zip(m, s)],
                                color=line.get_color(), alpha=0.2, linewidth=0)
            if col == 0 and coupling:
                for r in report.get("references", []):
                    if r["experiment"] == experiment and r["coupling_mean"] is not None:
                        ax.axhline(r["coupling_mean"] * 100.0, linestyle="--", linewidth=1, color="gray" if r["controller"] == "flat" else "black",
                                   label=r["method"])
            ax.set_title(experiment, fontsize=9)
            ax.set_xlabel("env steps")
            ax.set_ylabel(col_label)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: plot_runs.py REPORT.json OUT.png")
    main(sys.argv[1], sys.argv[2])
