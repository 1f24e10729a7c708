"""The calendar rate's growth with the state of charge, from storage tests of the cell model.

A storage test rests a fresh cell at one state of charge and temperature and measures its
capacity now and then; cells stored at several states of charge give K(soc) in the calendar
fade q = K(soc)·tᵖ. This script runs such tests on a BLAST-Lite cell model (default: the
shipped cells' generator, which was fitted to such tests, Keil et al. 2016): 300 days at
25 °C, one state update per day, states of charge 0.2-0.95. It fits, by least squares, one p
shared by all tests and one ln K per state of charge, then k_K = d ln K / d soc (a straight
line over the tests).

What v2g's calendar part needs is how the rate at a given age responds to the state of charge
the cell rests at now: r_cal ∝ e^(k·soc). When the fade grows as a power of time, the rate at
a given loss q is p·K^(1/p)·q^(1 − 1/p), so k = k_K / p. The script prints that value (the
`[model] calendar_soc_exponent` of a checkpoint trained on this cell's EV-usage records) and checks it
against the generator's own response: a cell pre-aged at 0.6 for a year, then rested one more
day at each state of charge.

`--profile` prints that response over a finer grid of states of charge instead, and how
closely any calendar law convex in the state of charge can follow it over a session's range:
the best e^(k·soc) and the best convex function, each by its largest relative error there
(what a model whose schedule problem stays convex can price at best).

Usage (outside CI): .venv/bin/python validation/storage_fit.py [--model CLASS] [--celsius T]
[--csv PATH | --profile] (`--csv` writes the checks in the table `v2g storage-law --tests`
fits, the capacity each check would read: 1 − the total loss)
"""

import argparse
import copy
import os
import sys

import numpy as np
from scipy.optimize import linprog

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from blast_check import CELL_MODEL, DAY, loss_parts, new_cell  # noqa: E402

STORAGE_SOCS = (0.2, 0.35, 0.5, 0.65, 0.8, 0.95)
STORAGE_DAYS = 300
# Capacity checks of the fit (the first month is left out: break-in and the first update).
CHECK_DAYS = np.arange(30, STORAGE_DAYS + 1, 15)
# --profile: the grid, and the states of charge a parked car's schedule moves through.
PROFILE_SOCS = np.round(np.arange(0.1, 1.001, 0.05), 2)
SESSION_RANGE = (0.3, 0.9)


def rest(cell, day, soc, celsius):
    """One day of rest at `soc` and `celsius` from midnight of `day`."""
    t = day * DAY + np.array([0.0, DAY / 2, DAY])
    cell.update_battery_state(t, np.full(3, soc), np.full(3, celsius))


def storage_test(model, soc, celsius):
    """The calendar and the total loss at each of CHECK_DAYS of a fresh cell stored at `soc`."""
    cell, calendar, total = new_cell(model), [], []
    for day in range(STORAGE_DAYS):
        rest(cell, day, soc, celsius)
        if day + 1 in CHECK_DAYS:
            parts = loss_parts(cell)
            calendar.append(parts[1])
            total.append(parts[0])
    return np.array(calendar), np.array(total)


def write_csv(path, socs, totals, celsius):
    """The tests as `v2g storage-law --tests` reads them: the capacity a check would read."""
    with open(path, "w") as f:
        f.write("soc,days,relative_capacity,celsius\n")
        for soc, losses in zip(socs, totals):
            f.write(f"{soc},0,1,{celsius}\n")
            for day, loss in zip(CHECK_DAYS, losses):
                f.write(f"{soc},{day},{1.0 - loss:.9f},{celsius}\n")


def pooled_fit(tests):
    """Least squares of ln q = ln K_i + p·ln c over tests i of (clock c, loss q) checks:
    (p, [ln K_i])."""
    n = len(tests)
    rows, rhs = [], []
    for i, checks in enumerate(tests):
        for clock, q in checks:
            row = np.zeros(n + 1)
            row[i], row[n] = 1.0, np.log(clock)
            rows.append(row)
            rhs.append(np.log(q))
    solution, *_ = np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)
    return solution[n], solution[:n]


def fit(tests):
    """Least squares of ln q = ln K_s + p·ln t over all tests: (p, [ln K_s])."""
    return pooled_fit([list(zip(CHECK_DAYS, losses)) for losses in tests])


def one_day_response(model, celsius, socs=STORAGE_SOCS):
    """ln of one more day's calendar loss at each of `socs`, after a year at 0.6."""
    aged = new_cell(model)
    for day in range(365):
        rest(aged, day, 0.6, celsius)
    before = loss_parts(aged)[1]
    responses = []
    for soc in socs:
        cell = copy.deepcopy(aged)
        rest(cell, 365, soc, celsius)
        responses.append(np.log(loss_parts(cell)[1] - before))
    return np.array(responses)


def best_exponential(socs, rates):
    """(k, largest relative error) of the best A·e^(k·soc): for a given k the best A leaves
    (m − n)/(m + n) with m, n the largest and smallest rate / e^(k·soc); k on a 0.001 grid."""
    best = (0.0, np.inf)
    for k in np.arange(-5.0, 20.0, 0.001):
        ratio = rates / np.exp(k * socs)
        error = (ratio.max() - ratio.min()) / (ratio.max() + ratio.min())
        if error < best[1]:
            best = (k, error)
    return best


def best_convex(rates):
    """The largest relative error of the best convex function on the (even) grid: the linear
    programme min t s.t. |g_i − r_i| ≤ t·r_i, g_(i−1) − 2·g_i + g_(i+1) ≥ 0."""
    n = len(rates)
    cost = np.zeros(n + 1)
    cost[n] = 1.0
    rows, bounds = [], []
    for i, r in enumerate(rates):
        for sign in (1.0, -1.0):  # ±(g_i − r_i) − t·r_i ≤ 0
            row = np.zeros(n + 1)
            row[i], row[n] = sign, -r
            rows.append(row)
            bounds.append(sign * r)
    for i in range(1, n - 1):  # −(g_(i−1) − 2·g_i + g_(i+1)) ≤ 0
        row = np.zeros(n + 1)
        row[i - 1], row[i], row[i + 1] = -1.0, 2.0, -1.0
        rows.append(row)
        bounds.append(0.0)
    result = linprog(cost, A_ub=np.array(rows), b_ub=np.array(bounds),
                     bounds=[(None, None)] * (n + 1))
    if not result.success:
        raise RuntimeError(f"the convex fit failed: {result.message}")
    return result.x[n] if result.x[n] > 0 else 0.0  # a solver tolerance below an exact fit


def profile(model, celsius):
    """Print the one-day response on PROFILE_SOCS and the best convex laws over SESSION_RANGE."""
    with np.errstate(divide="ignore", invalid="ignore"):  # a loss ≤ 0 is refused below
        rates = np.exp(one_day_response(model, celsius, PROFILE_SOCS))
    positive = np.isfinite(rates) & (rates > 0)
    if not positive.all():
        bad = ", ".join(f"{s:g}" for s in PROFILE_SOCS[~positive])
        print(f"error: --model {model}: one day's calendar loss (its qLoss…_t states) is not "
              f"positive at soc {bad}, so it has no calendar rate to profile", file=sys.stderr)
        sys.exit(2)
    middle = rates[np.argmin(np.abs(PROFILE_SOCS - 0.5))]
    print(f"{model}, one more day at each soc after a year at 0.6, {celsius:g} °C (simulated)")
    print("soc   " + " ".join(f"{s:5.2f}" for s in PROFILE_SOCS))
    print("rate  " + " ".join(f"{r / middle:5.2f}" for r in rates) + "   (relative to 0.5)")
    low, high = SESSION_RANGE
    inside = (PROFILE_SOCS >= low - 1e-9) & (PROFILE_SOCS <= high + 1e-9)
    k, error = best_exponential(PROFILE_SOCS[inside], rates[inside])
    print(f"over {low:g}–{high:g}: the best e^(k·soc) (k = {k:.3f}) is off by up to "
          f"{100 * error:.1f} %; the best convex law by up to "
          f"{100 * best_convex(rates[inside]):.1f} %")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--model", default=CELL_MODEL, help="BLAST-Lite cell model class")
    parser.add_argument("--celsius", type=float, default=25.0, help="storage temperature, °C")
    parser.add_argument("--csv", metavar="PATH",
                        help="also write the tests' capacity checks for `v2g storage-law --tests`")
    parser.add_argument("--profile", action="store_true",
                        help="print the generator's response over a finer soc grid and the best "
                             "convex laws instead of running the storage tests")
    args = parser.parse_args()
    if args.profile:
        if args.csv:
            parser.error("--profile runs no storage tests, so it writes no --csv")
        profile(args.model, args.celsius)
        return

    socs = np.array(STORAGE_SOCS)
    runs = [storage_test(args.model, soc, args.celsius) for soc in socs]
    tests = [calendar for calendar, _ in runs]
    if args.csv:
        write_csv(args.csv, socs, [total for _, total in runs], args.celsius)
    p, ln_k = fit(tests)
    k_storage, intercept = np.polyfit(socs, ln_k, 1)
    line_error = ln_k - (intercept + k_storage * socs)
    print(f"{args.model}, storage at {args.celsius:g} °C for {STORAGE_DAYS} days (simulated)")
    print("soc    loss at 300 d   ln K    off the line")
    for soc, losses, lk, off in zip(socs, tests, ln_k, line_error):
        print(f"{soc:.2f}   {losses[-1]:.4e}    {lk:+.3f}   {off:+.3f}")
    print(f"fade ∝ t^p with p = {p:.3f}; d ln K / d soc = {k_storage:.3f}")
    kappa = k_storage / p
    print(f"the rate at a given age: k = {k_storage:.3f} / {p:.3f} = {kappa:.3f} per unit of soc "
          f"([model] calendar_soc_exponent = {kappa:.2f})")
    response = one_day_response(args.model, args.celsius)
    k_day, _ = np.polyfit(socs, response, 1)
    print(f"check, the generator's own response (one day at each soc after a year at 0.6): "
          f"d ln r / d soc = {k_day:.3f}")


if __name__ == "__main__":
    main()
