"""The window term's depth law from cycle-ageing tests of the cell model.

A cycle-ageing test cycles a fresh cell over one depth of discharge D and measures its
capacity now and then; cells cycled at several depths give F(D) in the cycling fade
q = F(D)·EFCᵖ. This script runs such tests on a BLAST-Lite cell model (default: the shipped
cells' generator) at 25 °C: cycles at 0.5 C around a state of charge of 0.5, as many a day as
fit in 24 h, one state update per day, depths 0.1-1, checks every 20 EFC to 400 EFC. A
control cell stored at the tests' mean state of charge and temperature gives the calendar
loss at each check's day; the fit takes it off (the generator's own cycling state is what it
should then see).

`v2g cycle-law --tests` fits the table this script writes (`--csv`: each check's capacity and
the control's loss, `calendar_loss`): p, ln F per depth,
s = d ln F / d ln D, and γ = 1 + s/p. The script checks that against the generator's own
response: a cell pre-aged by 200 EFC at D = 0.5, then cycled one more day at each depth; the
slope of ln(cycling loss per EFC) against ln D is what γ − 1 prices.

`--rate-csv PATH` also writes cycle tests over C-rates at one depth (`RATE_DEPTH`, the 80 %
of many makers' cycle-life tests) for `[laws] rate_tests`: the same protocol at each of
`RATE_C_RATES`, with the same control.

Usage (outside CI): .venv/bin/python validation/cycle_fit.py [--model CLASS] [--celsius T]
[--csv PATH] [--rate-csv PATH]
"""

import argparse
import copy
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blast_check import CELL_MODEL, DAY, loss_parts, new_cell  # noqa: E402
from storage_fit import pooled_fit, rest  # noqa: E402

DEPTHS = (0.1, 0.2, 0.4, 0.6, 0.8, 1.0)
C_RATE = 0.5
CHECK_EFC = np.arange(20, 401, 20)
RATE_DEPTH = 0.8
RATE_C_RATES = (0.25, 0.5, 1.0, 2.0)
MID_SOC = 0.5


def cycling_day(cell, day, depth, celsius, c_rate=C_RATE):
    """One day of cycles over `depth` around MID_SOC at `c_rate`; returns the EFC done."""
    half_h = depth / c_rate
    cycles = max(1, int(24 // (2 * half_h)))
    low, high = MID_SOC - depth / 2, MID_SOC + depth / 2
    t, soc = [0.0], [low]
    for _ in range(cycles):
        t += [t[-1] + half_h * 1800, t[-1] + half_h * 3600, t[-1] + half_h * 5400,
              t[-1] + 2 * half_h * 3600]
        soc += [(low + high) / 2, high, (low + high) / 2, low]
    if t[-1] < 24 * 3600:
        t.append(24 * 3600.0)
        soc.append(low)
    seconds = day * DAY + np.array(t)
    cell.update_battery_state(seconds, np.array(soc), np.full(len(t), celsius))
    return cycles * depth


def cycle_test(model, depth, celsius, c_rate=C_RATE):
    """(efc, day, total loss, cycling loss) at each of CHECK_EFC of a fresh cell cycled over
    `depth` at `c_rate`."""
    cell, efc, checks, day = new_cell(model), 0.0, [], 0
    for target in CHECK_EFC:
        while efc < target - 1e-9:
            efc += cycling_day(cell, day, depth, celsius, c_rate)
            day += 1
        total, _, cycling = loss_parts(cell)
        checks.append((efc, day, total, cycling))
    return checks


def control_losses(model, days, celsius):
    """The total loss of a cell stored at MID_SOC after each of 0…days days."""
    cell, losses = new_cell(model), [0.0]
    for day in range(days):
        rest(cell, day, MID_SOC, celsius)
        losses.append(loss_parts(cell)[0])
    return losses


def write_csv(path, depths, tests, control, celsius, level="depth"):
    """The tests as `v2g cycle-law --tests` reads them (with level "c_rate": as `[laws]
    rate_tests` reads them): the capacity a check would read and the control's loss on its
    day."""
    with open(path, "w") as f:
        f.write(f"{level},efc,relative_capacity,calendar_loss,celsius\n")
        for depth, checks in zip(depths, tests):
            f.write(f"{depth},0,1,0,{celsius}\n")
            for efc, day, total, _ in checks:
                f.write(f"{depth},{efc:.6f},{1.0 - total:.9f},{control[day]:.9f},{celsius}\n")


def fit(tests):
    """Least squares of ln q = ln F_D + p·ln EFC over all tests: (p, [ln F_D])."""
    return pooled_fit([[(efc, q) for efc, _, _, q in checks] for checks in tests])


def one_day_response(model, celsius):
    """ln of one more day's cycling loss per EFC at each depth, after 200 EFC at 0.5."""
    aged, efc, day = new_cell(model), 0.0, 0
    while efc < 200:
        efc += cycling_day(aged, day, 0.5, celsius)
        day += 1
    before = loss_parts(aged)[2]
    responses = []
    for depth in DEPTHS:
        cell = copy.deepcopy(aged)
        done = cycling_day(cell, day, depth, celsius)
        responses.append(np.log((loss_parts(cell)[2] - before) / done))
    return np.array(responses)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", default=CELL_MODEL, help="BLAST-Lite cell model class")
    parser.add_argument("--celsius", type=float, default=25.0, help="test temperature, °C")
    parser.add_argument("--csv", metavar="PATH",
                        help="also write the tests' capacity checks for `v2g cycle-law --tests`")
    parser.add_argument("--rate-csv", metavar="PATH",
                        help=f"also write tests over the C-rates {RATE_C_RATES} at depth {RATE_DEPTH} "
                             "for `[laws] rate_tests`")
    args = parser.parse_args()

    if args.rate_csv:
        rates = np.array(RATE_C_RATES)
        rate_tests = [cycle_test(args.model, RATE_DEPTH, args.celsius, c) for c in rates]
        days = max(day for checks in rate_tests for _, day, _, _ in checks)
        write_csv(args.rate_csv, rates, rate_tests, control_losses(args.model, days, args.celsius),
                  args.celsius, level="c_rate")
        p, ln_f = fit(rate_tests)
        s, _ = np.polyfit(np.log(rates), ln_f, 1)
        print(f"rate tests at depth {RATE_DEPTH}: fade ∝ EFC^p with p = {p:.3f}; d ln F / d ln C = {s:.3f}; "
              f"wear per EFC ∝ C^{s / p:.3f} (simulated)")

    depths = np.array(DEPTHS)
    tests = [cycle_test(args.model, depth, args.celsius) for depth in depths]
    if args.csv:
        days = max(day for checks in tests for _, day, _, _ in checks)
        write_csv(args.csv, depths, tests, control_losses(args.model, days, args.celsius),
                  args.celsius)
    p, ln_f = fit(tests)
    s, intercept = np.polyfit(np.log(depths), ln_f, 1)
    off = ln_f - (intercept + s * np.log(depths))
    print(f"{args.model}, cycles at {C_RATE} C around {MID_SOC} at {args.celsius:g} °C (simulated)")
    print("depth  loss at 400 EFC   ln F    off the line")
    for depth, checks, lf, o in zip(depths, tests, ln_f, off):
        print(f"{depth:.2f}   {checks[-1][3]:.4e}      {lf:+.3f}   {o:+.3f}")
    print(f"fade ∝ EFC^p with p = {p:.3f}; d ln F / d ln D = {s:.3f}")
    print(f"γ = 1 + {s:.3f} / {p:.3f} = {1 + s / p:.3f}; efc_exponent = {p - 1:.3f}")
    response = one_day_response(args.model, args.celsius)
    slope, _ = np.polyfit(np.log(depths), response, 1)
    print(f"check, the generator's own response (one day at each depth after 200 EFC at 0.5): "
          f"d ln(loss per EFC) / d ln D = {slope:.3f}")


if __name__ == "__main__":
    main()
