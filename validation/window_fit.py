"""Which convex window term fits the generating cell model's daily cycling wear.

Ages four BLAST-Lite cells (`blast_check.ev_day` use with a capacity check every 14 days; base
ambient 10/15/22/28 °C with 1/3/0/2 V2G hours per workday) for 400 days, one state update per
day, and records each day's charge moved Θ = Σ|Δsoc|, depth D = max soc − min soc, throughput
so far and the generator's cycling fade of that day. It then fits, by least squares on that
fade, forms that share v2g's cycling scale B(efc) = exp(b + p·ln(1 + efc)):

- linear + depth: B·(a·Θ + β·((D + ε)^γ − ε^γ)), wear linear in the charge moved plus a power
  of the depth (a rate-only model prices cycles like the first term);
- window (v2g's window term): B·((Θ + κ·D + ε)^γ − ε^γ), convex in the schedule;
- product: B·Θ·(d₀ + D)^g, the generator's own (non-convex) structure, as the floor.

and prints each fit's relative error and what it prices, relative to the product, for one
excursion of depth D that moves k·D (k = 1: charging only, 2: one cycle, 4: two cycles).

Usage (outside CI): .venv/bin/python validation/window_fit.py [--model CLASS]

`--model` fits another BLAST-Lite cell model (default: the shipped cells'); the window fit's
last two parameters are the κ and γ of that cell's `[model] depth_law`.
"""

import argparse
import os
import sys

import numpy as np
from scipy.optimize import least_squares

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blast_check import CELL_MODEL, DAY, ev_day, loss_parts, new_cell, reference_day  # noqa: E402

EPS = 0.01  # v2g's DEPTH_SMOOTHING
HISTORIES = ((10, 1, 1), (15, 3, 2), (22, 0, 3), (28, 2, 4))  # (base °C, V2G h, seed)


def days(model):
    rows = []
    for base_c, v2g_hours, seed in HISTORIES:
        cell, rng, soc, efc = new_cell(model), np.random.default_rng(seed), 0.85, 0.0
        for day in range(400):
            if day % 14 == 0:
                t, s, temp = reference_day(day, base_c, soc)
            else:
                t, s, temp = ev_day(day, base_c, v2g_hours, rng, soc)
            before = loss_parts(cell)[2]
            cell.update_battery_state(day * DAY + t, s, temp)
            moved = np.sum(np.abs(np.diff(s)))
            rows.append((efc, s.max() - s.min(), moved, loss_parts(cell)[2] - before))
            efc += moved / 2
            soc = s[-1]
    rows = np.array(rows)
    return rows[rows[:, 0] > 5]  # from the first days of use on


def forms():
    def scale(p, efc):
        return np.exp(p[0] + p[1] * np.log1p(efc))

    def linear_depth(p, efc, depth, moved):
        swing = (depth + EPS) ** p[4] - EPS ** p[4]
        return scale(p, efc) * (np.exp(p[2]) * moved + np.exp(p[3]) * swing)

    def window(p, efc, depth, moved):
        u = moved + abs(p[2]) * depth
        return scale(p, efc) * ((u + EPS) ** p[3] - EPS ** p[3])

    def product(p, efc, depth, moved):
        return scale(p, efc) * moved * (abs(p[2]) + depth) ** p[3]

    return {
        "linear + depth": (linear_depth, [-10, -0.4, 0, 0, 2]),
        "window": (window, [-10, -0.4, 2, 2]),
        "product": (product, [-10, -0.4, 0.01, 1.4]),
    }


def fit(form, start, efc, depth, moved, fade):
    """Least-squares parameters of one form on the days' cycling fade."""
    return least_squares(lambda p: (form(p, efc, depth, moved) - fade) / fade.mean(), start,
                         max_nfev=20000).x


def depth_law(model):
    """The window fit's (κ, γ) for `model`: the `[model] depth_law` of its cells."""
    efc, depth, moved, fade = days(model).T
    form, start = forms()["window"]
    p = fit(form, start, efc, depth, moved, fade)
    return abs(p[2]), p[3]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default=CELL_MODEL, help="BLAST-Lite cell model class")
    efc, depth, moved, fade = days(parser.parse_args().model).T
    print(f"{len(fade)} days (simulated): depth {depth.min():.2f}-{depth.max():.2f}, "
          f"charge moved {moved.min():.2f}-{moved.max():.2f}\n")
    fitted = {}
    for name, (form, start) in forms().items():
        p = fit(form, start, efc, depth, moved, fade)
        error = np.abs(form(p, efc, depth, moved) / fade - 1)
        fitted[name] = (form, p)
        print(f"{name:15} relative error median {np.median(error):6.1%}, 90th percentile "
              f"{np.quantile(error, 0.9):6.1%}; parameters {np.round(p, 3)}")
    print("\npriced / product's for one excursion of depth D moving k·D, at 300 EFC")
    at = np.array([300.0])
    for k in (1, 2, 4):
        for d in (0.05, 0.2, 0.4, 0.7):
            args = (at, np.array([d]), np.array([k * d]))
            truth = fitted["product"][0](fitted["product"][1], *args)[0]
            cells = "  ".join(f"{name} {form(p, *args)[0] / truth:5.2f}"
                              for name, (form, p) in fitted.items() if name != "product")
            print(f"k {k}  D {d:4.2f}:  {cells}")


if __name__ == "__main__":
    main()
