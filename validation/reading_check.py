"""How much does a shipped simulated cell's reference capacity read per K of its temperature?

A reference test discharges the cell at 1 A to 3.2 V; a warmer cell reaches the cut-off later
and reads a larger capacity. This script replays each cell's own record through the generating
cell model (one state update per day, the windowing that reproduces the shipped cells, see
`generator_windows.py`), which gives the capacity the cell really has at each reference, and
regresses the measured capacities on it and on the reference discharge's mean cell
temperature:

    Q_measured,k = a·q_generator,k + b·T_k + c

b / Q₀ is the reading's sensitivity β (fraction of Q₀ per K) that `v2g train` fits beside the
fade (`reading.json` of a checkpoint). With `--checkpoint` the trained β is printed beside it.

    .venv/bin/python validation/reading_check.py data/cells/sim-ev-*.mat --checkpoint checkpoints/picnn

Simulated cells: say so wherever results are shown.
"""

import argparse
import json
import os
import warnings

import numpy as np

from generator_windows import edges, record, replay, state_of_charge

warnings.filterwarnings("ignore", module="blast")


def reference_temperatures(t, temperature, step, starts):
    """Time-weighted mean cell temperature (°C) of each reference discharge, from the samples
    `record` returned: the step holding the last sample at each reference's start (a step
    that ends there comes first, as `record` keeps the steps' order)."""
    means = []
    for start in starts:
        inside = step == step[np.searchsorted(t, start, side="right") - 1]
        means.append(np.trapz(temperature[inside], t[inside]) / (t[inside][-1] - t[inside][0]))
    return np.array(means)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cells", nargs="+", help="simulated cells (.mat, NASA's layout)")
    parser.add_argument("--checkpoint", help="a trained checkpoint folder: print its β")
    parser.add_argument("--model", default=None, help="BLAST-Lite cell model class")
    parser.add_argument("--degradation-scalar", type=float, default=1.0,
                        help="1 for the sim-ev cells, 3 for sim-a…d")
    args = parser.parse_args()
    print(f"{'cell':<28}{'T min °C':>9}{'T max °C':>9}{'β per K':>10}"
          f"{'rms without T, Ah':>19}{'rms with T, Ah':>16}")
    for path in args.cells:
        t, current, temperature, step, starts, capacities = record(path)
        soc = state_of_charge(t, current, starts, capacities)
        generator = replay(t, soc, temperature, edges("day", t, step, starts), starts,
                           args.model, args.degradation_scalar)
        n = len(generator)
        measured, reading = capacities[:n], reference_temperatures(t, temperature, step, starts)[:n]
        one = np.ones(n)
        residuals, coefficients = [], []
        for columns in ([generator, one], [generator, reading, one]):
            design = np.vstack(columns).T
            fit = np.linalg.lstsq(design, measured, rcond=None)[0]
            residuals.append(np.sqrt(np.mean((measured - design @ fit) ** 2)))
            coefficients.append(fit)
        beta = coefficients[1][1] / measured[0]
        print(f"{path:<28}{reading.min():>9.1f}{reading.max():>9.1f}{beta:>10.2e}"
              f"{residuals[0]:>19.2e}{residuals[1]:>16.2e}")
    if args.checkpoint:
        with open(os.path.join(args.checkpoint, "reading.json")) as f:
            trained = json.load(f)
        print(f"trained ({args.checkpoint}): β = {trained['picnn_per_k']:.2e} per K "
              f"(its MLP baseline {trained['mlp_per_k']:.2e})")


if __name__ == "__main__":
    main()
