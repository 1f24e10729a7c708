"""How much of the depth of cycling can a shipped cell's capacity checks show?

The generator prices a day's cycling by its throughput and its depth of discharge D (one
state update per day, see `generator_windows.py`): k ∝ 1.86e-6 + 1.77e-4·D, raised to
1/0.699, times the throughput and a factor of the cycling loss so far. The capacities
measure the sum of that wear over the 14 days between two references. This script replays a
cell's own record through the generator by days, keeps each day's cycling loss, and fits the
14-day sums with the generator's history factor times

- the throughput alone (cycling priced per charge moved, whatever the depth),
- the throughput times the generator's depth factor (its own structure),

by one least-squares scale each. The RMS residual of the first is the depth's signal in the
data; it is compared with the rounding of the capacities themselves (each reference capacity
of the shipped sim-ev cells is a multiple of 1/1800 Ah: a 1 A discharge sampled every 2 s):

    .venv/bin/python validation/depth_signal.py data/cells/sim-ev-*.mat

Simulated cells: say so wherever results are shown.
"""

import argparse
import warnings

import numpy as np

from blast_check import new_cell
from generator_windows import DAY, record, state_of_charge

warnings.filterwarnings("ignore", module="blast")

REFERENCE_EVERY_DAYS = 14
# The generator's cycling exponents (Nca_Gr_Panasonic3Ah_Battery): p and k's terms.
P_CYCLING, K_THROUGHPUT, K_DEPTH = 0.699, 1.86e-6, 1.77e-4


def days(path):
    """Per day from the second reference period on: the generator's cycling loss, the
    charge moved Θ = Σ|Δs|, the depth max − min s and the cycling loss before the day."""
    t, current, temperature, _, starts, capacities = record(path)
    soc = state_of_charge(t, current, starts, capacities)
    cell = new_cell()
    rows = []
    for day, start in enumerate(np.arange(0.0, t[-1], DAY)):
        inside = (t >= start) & (t <= start + DAY)
        if inside.sum() < 2:
            continue
        before = cell.states["qLoss_EFC"][-1]
        s = soc[inside]
        cell.update_battery_state(t[inside], s, temperature[inside])
        rows.append((day, cell.states["qLoss_EFC"][-1] - before, np.sum(np.abs(np.diff(s))),
                     s.max() - s.min(), before))
    rows = np.array(rows)
    # The first period starts from a loss of 0, where the history factor is unbounded.
    return rows[rows[:, 0] >= REFERENCE_EVERY_DAYS], capacities[0]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cells", nargs="+")
    parser.add_argument("--capacity-step-ah", type=float, default=1 / 1800,
                        help="the rounding of the reference capacities, Ah")
    args = parser.parse_args()
    rounding = args.capacity_step_ah / np.sqrt(12)
    print(f"{'cell':<28}{'depth mean':>11}{'sd':>6}{'throughput only, Ah':>21}{'with depth, Ah':>16}{'rounding, Ah':>14}")
    for path in args.cells:
        rows, q0 = days(path)
        day, loss, moved, depth, so_far = rows.T
        period = (day // REFERENCE_EVERY_DAYS).astype(int)
        periods = slice(period.min(), None)
        measured = np.bincount(period, weights=loss)[periods]
        history = so_far ** ((P_CYCLING - 1) / P_CYCLING)
        residuals = []
        for priced in (moved, moved * (K_THROUGHPUT + K_DEPTH * depth) ** (1 / P_CYCLING)):
            model = np.bincount(period, weights=priced * history)[periods]
            scale = np.dot(model, measured) / np.dot(model, model)
            residuals.append(np.sqrt(np.mean((measured - scale * model) ** 2)) * q0)
        print(f"{path:<28}{depth.mean():>11.2f}{depth.std():>6.2f}{residuals[0]:>21.2e}{residuals[1]:>16.2e}{rounding:>14.2e}")


if __name__ == "__main__":
    main()
