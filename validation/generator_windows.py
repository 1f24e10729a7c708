"""Which state-update windows reproduce a shipped simulated cell's reference capacities?

BLAST-Lite ages a cell by one state update per call of `update_battery_state`, and the
stressors of a call (depth of discharge max − min of the state of charge, equivalent full
cycles, mean rates) are those of its whole window. How the windows were cut therefore shapes
the cycling wear in the data: a day-long window prices a day's throughput at the day's depth,
a per-step window at each step's own swing. This script replays a simulated cell's own record
(current and cell temperature of every sample, from its `.mat` file) through the generating
model with several windowings and compares the simulated capacity at each reference
discharge with the measured one:

    .venv/bin/python validation/generator_windows.py data/cells/sim-ev-a.mat data/cells/sim-ev-d.mat

The state of charge is counted from the start of each reference discharge (a full cell) in
units of that reference's measured capacity. Windows: `day` (midnight to midnight of the
record's clock), `step` (each protocol step), `hour`, `reference` (from one reference
discharge to the next). Simulated cells: say so wherever results are shown.
"""

import argparse
import warnings

import numpy as np
import scipy.io

from blast_check import loss_parts, new_cell

DAY = 86400.0

# BLAST-Lite's own numpy deprecations and its C-rate of a window at rest (0/0).
warnings.filterwarnings("ignore", module="blast")


def record(path):
    """Samples (t s from the first, current A positive when discharging, °C, step index) and
    each reference discharge's start (s) and capacity (Ah)."""
    steps = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)["data"].step
    columns = [[], [], [], []]
    starts, capacities = [], []
    for k, step in enumerate(steps):
        t = np.atleast_1d(step.time).astype(float)
        current = np.atleast_1d(step.current).astype(float)
        for column, values in zip(columns, (t, current, np.atleast_1d(step.temperature).astype(float), np.full(len(t), k))):
            column.append(values)
        if step.comment == "reference discharge":
            starts.append(t[0])
            capacities.append(np.trapz(current, t) / 3600.0)
    t, current, temperature, step = (np.concatenate(c) for c in columns)
    order = np.argsort(t, kind="stable")
    origin = t[order][0]
    return (t[order] - origin, current[order], temperature[order], step[order],
            np.array(starts) - origin, np.array(capacities))


def state_of_charge(t, current, starts, capacities):
    """1 at each reference discharge's start, minus the charge drawn since, per that
    reference's capacity (clipped to [0, 1])."""
    drawn = np.concatenate([[0.0], np.cumsum(0.5 * (current[1:] + current[:-1]) * np.diff(t)) / 3600.0])
    soc = np.ones_like(t)
    ends = np.concatenate([starts[1:], [np.inf]])
    for start, end, capacity in zip(starts, ends, capacities):
        inside = (t >= start) & (t < end)
        first = np.searchsorted(t, start)
        soc[inside] = 1.0 - (drawn[inside] - drawn[first]) / capacity
    return np.clip(soc, 0.0, 1.0)


def edges(kind, t, step, starts):
    if kind == "day":
        cuts = np.arange(0.0, t[-1] + DAY, DAY)
    elif kind == "hour":
        cuts = np.arange(0.0, t[-1] + 3600.0, 3600.0)
    elif kind == "step":
        cuts = np.concatenate([[0.0], t[np.nonzero(np.diff(step))[0] + 1], [t[-1]]])
    elif kind == "reference":
        cuts = np.concatenate([[0.0], starts, [t[-1]]])
    else:
        raise SystemExit(f"unknown window {kind!r}: use day, step, hour or reference")
    # Every reference discharge starts a window, so that the capacity is read there.
    return np.unique(np.concatenate([cuts, starts]))


def distinct_times(t, *columns):
    """The samples with one per time: a step starts where the previous one ended, and the
    generator's mean C-rate of a window (|Δsoc|/Δt per sample pair) reads 0/0 at such a pair and
    drops to 0, which zeroes the cycling of a cell model whose wear grows with the C-rate (NMC
    B1). The state of charge is integrated before, where the pair is each step's own end."""
    keep = np.concatenate([[True], np.diff(t) > 0])
    return (t[keep], *(c[keep] for c in columns))


def replay(t, soc, temperature, cuts, starts, model, scalar):
    """The generator's loss at each reference discharge's start, `[references, 3]`: total
    (1 − relative capacity), calendar and cycling (`blast_check.loss_parts`)."""
    cell = new_cell(model, scalar)
    at_reference = []
    reference = set(starts.tolist())
    for start, end in zip(cuts[:-1], cuts[1:]):
        if start in reference:
            at_reference.append(loss_parts(cell))
        inside = (t >= start) & (t <= end)
        if inside.sum() >= 2:
            cell.update_battery_state(*distinct_times(t[inside], soc[inside], temperature[inside]))
    return np.array(at_reference)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cells", nargs="+", help="simulated cells (.mat, NASA's layout)")
    parser.add_argument("--windows", default="day,step,hour,reference")
    parser.add_argument("--model", default=None, help="BLAST-Lite cell model class")
    parser.add_argument("--degradation-scalar", type=float, default=1.0,
                        help="1 for the sim-ev cells, 3 for sim-a…d")
    args = parser.parse_args()
    print(f"{'cell':<28}{'window':<11}{'windows':>8}{'measured':>10}{'simulated':>10}{'fade ratio':>11}{'rms':>10}")
    for path in args.cells:
        t, current, temperature, step, starts, capacities = record(path)
        soc = state_of_charge(t, current, starts, capacities)
        measured = capacities / capacities[0]
        for kind in args.windows.split(","):
            cuts = edges(kind, t, step, starts)
            lost = replay(t, soc, temperature, cuts, starts, args.model, args.degradation_scalar)[:, 0]
            simulated = (1 - lost) / (1 - lost[0])
            n = min(len(measured), len(simulated))
            ratio = (1 - simulated[n - 1]) / (1 - measured[n - 1])
            rms = np.sqrt(np.mean((simulated[:n] - measured[:n]) ** 2))
            print(f"{path:<28}{kind:<11}{len(cuts) - 1:>8}{measured[n - 1]:>10.4f}{simulated[n - 1]:>10.4f}{ratio:>11.3f}{rms:>10.2e}")


if __name__ == "__main__":
    main()
