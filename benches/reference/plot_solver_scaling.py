"""docs/figures/solver_scaling.png and .csv: POMCPOW's tree queries per second against tree
queries per step on Tiger (depth 10, zero leaf, one thread, CPU-time clock), before and after
issue 24's changes, with pomdp-py's POMCP on the same axes.

Inputs: JSON lines of `influence-sim solve tiger --depth 10 --queries Q --threads 1 --seed 3`
summaries, one per binary and budget ({"bin": NAME, "queries": Q, "r": {sims_per_sec, ...}}),
and the output of benches/reference/pomdp_py_tiger.py. matplotlib is not a dependency of the
project: run it in the same throwaway virtual environment as pomdp_py_tiger.py.

    python plot_solver_scaling.py SOLVE.jsonl POMDP_PY.json LABEL_OLD LABEL_NEW OUT_PREFIX
"""
import csv
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(solve_path, peer_path, old_label, new_label, prefix):
    rows = [json.loads(line) for line in open(solve_path) if line.startswith("{")]
    peer = json.load(open(peer_path))["rows"]
    bins = list(dict.fromkeys(r["bin"] for r in rows))
    labels = dict(zip(bins, [old_label, new_label]))
    with open(prefix + ".csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["planner", "queries_per_step", "queries_per_sec", "tree_steps_per_query",
                    "tree_steps_per_sec"])
        for r in rows:
            s = r["r"]
            w.writerow([labels[r["bin"]], r["queries"], round(s["sims_per_sec"]),
                        s.get("tree_steps_per_query") or "", round(s.get("tree_steps_per_sec") or 0) or ""])
        for p in peer:
            w.writerow(["pomdp-py POMCP", p["sims_per_step"], round(p["sims_per_sec"]), "", ""])
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=150)
    for b, marker in zip(bins, ["o", "s"]):
        pts = [(r["queries"], r["r"]["sims_per_sec"]) for r in rows if r["bin"] == b]
        ax.plot(*zip(*pts), marker=marker, label=f"POMCPOW, {labels[b]}")
    ax.plot([p["sims_per_step"] for p in peer], [p["sims_per_sec"] for p in peer], marker="^",
            label="pomdp-py 1.3.5.1 POMCP (Cython)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("tree queries per step")
    ax.set_ylabel("tree queries per second (one core)")
    ax.set_title("Tiger, depth 10: throughput against budget")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(prefix + ".png")


if __name__ == "__main__":
    main(*sys.argv[1:6])
