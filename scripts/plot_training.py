#!/usr/bin/python3
"""Plots a training log (hoidini train's log.csv) as a PNG: the training loss (raw and a running
mean), the validation loss of the live and the EMA weights, and the "repeat the last prefix frame"
baseline, all in normalised x0-MSE on a log scale.

usage: plot_training.py LOG.csv OUT.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def column(rows, key):
    return [(int(r["step"]), float(r[key])) for r in rows if r[key] != ""]


def running_mean(points, window):
    out, acc = [], []
    for step, value in points:
        acc.append(value)
        if len(acc) > window:
            acc.pop(0)
        out.append((step, sum(acc) / len(acc)))
    return out


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with open(sys.argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{sys.argv[1]}: no rows")
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
    train = column(rows, "train_loss")
    window = max(1, len(train) // 50)
    ax.plot(*zip(*train), color="#9ecae1", linewidth=0.6, label="train (per step)")
    ax.plot(*zip(*running_mean(train, window)), color="#3182bd", label=f"train (mean of {window})")
    for key, style, label in (("val_loss", "o-", "validation"), ("val_loss_ema", "s-", "validation, EMA"),
                              ("val_baseline", "--", "baseline: repeat last prefix frame")):
        points = column(rows, key)
        if points:
            ax.plot(*zip(*points), style, markersize=3, label=label)
    ax.set_yscale("log")
    ax.set_xlabel("step")
    ax.set_ylabel("x0 MSE (normalised features)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(sys.argv[2])


if __name__ == "__main__":
    main()
