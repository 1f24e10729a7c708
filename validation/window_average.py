"""The check's ratios if the calendar part averaged each window's stress before its power law.

BLAST-Lite's calendar rate of a state update is (mean over the window of k)^(1/p) (times its
loss state), where the model sums e^a per interval, a = k·s + q·T in the held laws: the
model prices a window whose state of charge or temperature swings above the generator, by
the window's factor J = mean(e^a) / (mean(e^(p·a)))^(1/p) ≥ 1. This script measures what
pricing the calendar part per window as the generator does would change, offline and on the
checkpoint's own schedules:

1. the training days' mean factor J_train, calendar-weighted over the training cells' days
   (each cell's own record, one window per day, as the data were made): a model trained with
   the windowed form would carry a calendar level J_train higher;
2. for each `blast_check.py --random N` case, the ρ = 0 and ρ = 1 schedules as `v2g schedule`
   prices them, and again with their calendar part × J_train / J of the session (one window);
3. both ratios (level, margin) against the generator for both pricings.

The schedules stay those of the per-interval model: this measures the pricing, not what a
model with the windowed form would schedule. k, q and p are read from `v2g export` (the soc
exponent, the temperature slope and 1 + the age exponent of the calendar part).

    .venv/bin/python validation/window_average.py --checkpoint checkpoints/picnn \\
        --train-cells data/cells/sim-ev-a.mat data/cells/sim-ev-b.mat data/cells/sim-ev-d.mat

The cells are simulated: say so wherever results are shown.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blast_check import DAY, aged_cell, random_cases, session_text, true_fade, v2g_fade  # noqa: E402
from generator_windows import edges, record, state_of_charge  # noqa: E402

PRICES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                      "data/prices/nl_day_ahead_hourly_utc.csv")


def held_laws(binary, checkpoint):
    """(k per unit of soc, q per K, p) of the checkpoint's calendar part."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "weights.json")
        out = subprocess.run([binary, "export", "--checkpoint", checkpoint, "--out", path],
                             capture_output=True, text=True)
        if out.returncode != 0:
            print(f"v2g export failed:\n{out.stderr.strip()}", file=sys.stderr)
            sys.exit(out.returncode)
        with open(path) as f:
            weights = json.load(f)
    norm, scale = weights["normalization"], weights["calendar_scale"]
    if weights["soc_exponent"] is None or weights["inputs"]["x"][:2] != ["age_days", "temperature_c"]:
        sys.exit("error: --checkpoint: the calendar part needs the soc input and age and temperature "
                 "as its first inputs (the default configuration's)")
    slope = dict(zip(scale["power_columns"], scale["power"]))
    if 0 not in slope or 1 not in slope:
        sys.exit("error: --checkpoint: its calendar part has no power law in age and temperature")
    return (weights["soc_exponent"] / norm["soc"]["std"], slope[1] / norm["temperature_c"]["std"],
            1.0 + slope[0] / norm["age_days"]["std"])


def window_factor(soc, temperature, t, laws):
    """mean(e^a) / (mean(e^(p·a)))^(1/p) over one window, trapezoid in time."""
    k, q, p = laws
    a = k * np.asarray(soc) + q * np.asarray(temperature)
    t = np.asarray(t, dtype=float)
    mean = lambda v: np.trapz(v, t) / (t[-1] - t[0])
    return mean(np.exp(a)) / mean(np.exp(p * a)) ** (1 / p), mean(np.exp(a))


def training_factor(paths, laws):
    """The training days' factor, weighted by each day's calendar intensity mean(e^a)·duration."""
    weighted, total = 0.0, 0.0
    for path in paths:
        t, current, temperature, step, starts, capacities = record(path)
        soc = state_of_charge(t, current, starts, capacities)
        cuts = edges("day", t, step, starts)
        for start, end in zip(cuts[:-1], cuts[1:]):
            inside = (t >= start) & (t <= end)
            ti = t[inside]
            if len(ti) < 3 or ti[-1] <= ti[0]:
                continue
            factor, intensity = window_factor(soc[inside], temperature[inside], ti, laws)
            weight = intensity * (ti[-1] - ti[0])
            weighted += factor * weight
            total += weight
    return weighted / total


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", default="checkpoints/picnn")
    parser.add_argument("--binary", default="target/release/v2g")
    parser.add_argument("--train-cells", nargs="+", required=True,
                        help="the checkpoint's training cells (.mat), for the training days' factor")
    parser.add_argument("--random", type=int, default=30, metavar="N")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--tolerance", type=float, default=0.30)
    args = parser.parse_args()
    if missing := [c for c in args.train_cells if not os.path.isfile(c)]:
        parser.error(f"--train-cells: no such file: {missing[0]}")
    if not os.path.isfile(args.binary):
        parser.error(f"--binary {args.binary}: not found (build it with cargo build --release)")
    if args.random < 1:
        parser.error(f"--random takes a number of cases of at least 1, got {args.random}")
    laws = held_laws(args.binary, args.checkpoint)
    j_train = training_factor(args.train_cells, laws)
    print(f"held laws k {laws[0]:.3f} per unit of soc, q {laws[1]:.4f} per K, p {laws[2]:.3f}; "
          f"training days' factor {j_train:.4f} (simulated cells)")
    print(f"{'case':14} {'J':>6}  {'level':>6} {'margin':>7}  {'windowed level':>14} {'margin':>7}")
    counts = [0, 0]
    for i, (label, days, base_c, v2g_h, session_c, start, e0, e_des) in enumerate(
            random_cases(args.random, args.seed)):
        cell, efc = aged_cell(days, base_c, v2g_h, seed=100 + i)
        session = session_text(days, efc, e0, e_des, start, session_c, PRICES,
                               f"soh = {float(cell.outputs['q'][-1]):.4f}\n")
        priced, windowed, truth, factors = {}, {}, {}, {}
        for rho in (0.0, 1.0):
            report = v2g_fade(args.binary, args.checkpoint, session, rho)
            energy = np.array(report["energy_pu"])
            fade = sum(report["fade"]) + sum(report.get("depth_fade", []))
            calendar = sum(report["calendar_fade"])
            steps = np.arange(len(energy))
            temperature = np.interp(steps, np.arange(len(report["temperature_c"])) + 0.5,
                                    report["temperature_c"])
            factors[rho], _ = window_factor(energy, temperature, steps * report["dt_h"], laws)
            priced[rho] = fade
            windowed[rho] = fade - calendar + calendar * j_train / factors[rho]
            truth[rho] = true_fade(cell, days * DAY + 8 * 3600, energy, report["dt_h"],
                                   report["temperature_c"])[0]
        row = []
        for k, model in enumerate((priced, windowed)):
            level = model[0.0] / truth[0.0]
            margin = (model[1.0] - model[0.0]) / (truth[1.0] - truth[0.0])
            counts[k] += abs(level - 1) <= args.tolerance and abs(margin - 1) <= args.tolerance
            row += [level, margin]
        print(f"{label:14} {factors[1.0]:6.3f}  {row[0]:6.2f} {row[1]:7.2f}  {row[2]:14.2f} {row[3]:7.2f}")
    print(f"\nboth within ±{args.tolerance:.0%}: as priced {counts[0]}/{args.random}, "
          f"calendar per window {counts[1]}/{args.random} (J: the ρ = 1 session's factor)")


if __name__ == "__main__":
    main()
