"""What one equivalent full cycle costs: the generating cell model against a checkpoint.

Ages a BLAST-Lite cell through an EV history as `blast_check.py` does, then replays 24-h
windows on copies of it, each one symmetric cycle from the window's top state of charge down
by a depth d and back at a C-rate c (one state update per window, as the check's sessions
have), and prints the generator's cycling fade per equivalent full cycle (EFC = Σ|Δsoc|/2 = d)
beside the checkpoint's: `cycling_per_efc` from `v2g rates --json` (2·r_cyc(c)/|c|) at the same
age, throughput and temperature (the model's cycling part is even in c, so a cycle of depth d
at rate c costs d times that), plus, for a model with a depth term, the window's
`depth_fade_per_efc` at depth d. A second table compares the calendar rate at rest over the
state of charge.

Usage (outside CI; needs a release build and a trained checkpoint):

    .venv/bin/python validation/cycle_cost.py --age-days 472 --base-c 12 --v2g-hours 3 --celsius 12
"""

import argparse
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blast_check import CELL_MODEL, DAY, aged_cell, true_fade  # noqa: E402

STEP_H = 0.25
DEPTHS = (0.05, 0.1, 0.2, 0.4, 0.6)
RATES = (0.1, 0.2, 0.4)
SOCS = (0.3, 0.5, 0.7, 0.9)


def cycle_path(top, depth, rate, steps):
    """State of charge every STEP_H hours: down by `depth` at `rate`, back up, then rest."""
    down = np.arange(0.0, depth, rate * STEP_H)
    path = np.concatenate([top - down, top - depth + down, [top]])
    if len(path) > steps:
        raise ValueError(f"a cycle of depth {depth} at {rate}/h does not fit in {steps * STEP_H} h")
    return np.concatenate([path, np.full(steps - len(path), top)])


def model_rates(binary, checkpoint, age, efc, celsius, soc):
    out = subprocess.run(
        [binary, "rates", "--checkpoint", checkpoint, "--age-days", str(age), "--efc", f"{efc:.3f}",
         "--celsius", str(celsius), "--soc", str(soc), "--json"],
        capture_output=True, text=True, check=True)
    report = json.loads(out.stdout)
    rows = {round(r["c_rate"], 6): r for r in report["rows"]}
    depths = {round(d["depth"], 6): d["depth_fade_per_efc"] for d in report.get("depths", [])}
    return rows, depths


def depth_per_efc(depths, depth):
    """The model's depth fade per EFC at `depth`, interpolated in its table (0 without one)."""
    if not depths:
        return 0.0
    grid = sorted(depths)
    return float(np.interp(depth, grid, [depths[d] for d in grid]))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", default="checkpoints/picnn")
    parser.add_argument("--binary", default="target/release/v2g")
    parser.add_argument("--model", default=CELL_MODEL, help="BLAST-Lite cell model class")
    parser.add_argument("--age-days", type=int, default=365)
    parser.add_argument("--base-c", type=float, default=15.0, help="climate of the history, °C")
    parser.add_argument("--v2g-hours", type=float, default=2.0, help="V2G hours per workday in the history")
    parser.add_argument("--celsius", type=float, default=20.0, help="cell temperature of the replayed windows")
    parser.add_argument("--top", type=float, default=0.8, help="state of charge a cycle starts and ends at")
    parser.add_argument("--seed", type=int, default=100)
    args = parser.parse_args()

    cell, efc = aged_cell(args.age_days, args.base_c, args.v2g_hours, args.seed, model=args.model)
    steps = int(24 / STEP_H) + 1
    start = args.age_days * DAY + 8 * 3600
    temps = np.full(steps - 1, args.celsius)
    at_top, depths = model_rates(args.binary, args.checkpoint, args.age_days, efc, args.celsius, args.top)
    print(f"cell aged {args.age_days} d at {args.base_c} °C with {args.v2g_hours} V2G h/workday: "
          f"efc {efc:.1f}; windows at {args.celsius} °C (simulated data)\n")
    print("cycling fade per equivalent full cycle (fraction of Q0), generator | v2g")
    print(f"{'depth':>6} " + " ".join(f"{'c=' + str(c) + '/h':>21}" for c in RATES))
    for depth in DEPTHS:
        cells = []
        for rate in RATES:
            _, _, cycling = true_fade(cell, start, cycle_path(args.top, depth, rate, steps), STEP_H, temps)
            model = at_top[round(rate, 6)]["cycling_per_efc"] + depth_per_efc(depths, depth)
            cells.append(f"{cycling / depth:9.2e} | {model:9.2e}")
        print(f"{depth:6.2f} " + " ".join(f"{c:>21}" for c in cells))
    print("\ncalendar fade per hour at rest, generator | v2g")
    for soc in SOCS:
        _, calendar, _ = true_fade(cell, start, np.full(steps, soc), STEP_H, temps)
        model = model_rates(args.binary, args.checkpoint, args.age_days, efc, args.celsius, soc)[0][0.0]
        print(f"soc {soc:4.2f}: {calendar / 24:9.2e} | {model['calendar_per_h']:9.2e}")


if __name__ == "__main__":
    main()
