"""How fast do calendar ageing and cycle fade slow down with age and throughput: the
generator against a checkpoint.

Both parts of the generator's fade are power-law states: at steady stress the cycling loss
per equivalent full cycle falls like EFC^(p_cyc − 1) and the calendar loss per day like
t^(p_cal − 1). A v2g model prices them with B(efc) ∝ (1 + efc)^p′ and A(age) ∝ (1 + age)^p,
and how far it can be trusted beyond the training cells' two years rests on those slopes.
This script

1. replays each cell's own record through the generator with one state update per day (the
   windowing that reproduces the shipped cells, `generator_windows.py`) and measures the
   generator's cycling loss per EFC in the 28 days around given throughputs, and the
   log-log slope between them;
2. reads the checkpoint's cycling fade per EFC at those throughputs and its calendar rate at
   two ages from `v2g rates --json` (at 0.3 /h and 25 °C; B does not depend on the C-rate's
   scale, only on efc) and prints the model's slopes, with the generator's exponents for
   steady stress (p − 1).

    .venv/bin/python validation/power_laws.py --checkpoint checkpoints/picnn data/cells/sim-ev-{a,b,d}.mat

Simulated cells: say so wherever results are shown.
"""

import argparse
import json
import subprocess
import warnings

import numpy as np

from blast_check import CELL_MODEL, new_cell
from generator_windows import DAY, record, state_of_charge

warnings.filterwarnings("ignore", module="blast")


def generator_per_efc(path, throughputs, model):
    """The generator's cycling loss per EFC (fraction of capacity) around each throughput."""
    t, _current, temperature, _, starts, capacities = record(path)
    soc = state_of_charge(t, _current, starts, capacities)
    cell = new_cell(model)
    efc, moved, loss = [], [], []
    for start in np.arange(0.0, t[-1], DAY):
        inside = (t >= start) & (t <= start + DAY)
        if inside.sum() < 2:
            continue
        before_efc, before_loss = cell.stressors["efc"][-1], cell.states["qLoss_EFC"][-1]
        cell.update_battery_state(t[inside], soc[inside], temperature[inside])
        efc.append(cell.stressors["efc"][-1])
        moved.append(cell.stressors["efc"][-1] - before_efc)
        loss.append(cell.states["qLoss_EFC"][-1] - before_loss)
    efc, moved, loss = map(np.array, (efc, moved, loss))
    rates = []
    for target in throughputs:
        if target > efc[-1]:
            rates.append(float("nan"))
            continue
        i = int(np.searchsorted(efc, target))
        window = slice(max(i - 14, 0), i + 14)
        rates.append(loss[window].sum() / moved[window].sum())
    return np.array(rates), efc[-1]


def model_rate(binary, checkpoint, age_days, efc, key):
    out = subprocess.run(
        [binary, "rates", "--checkpoint", checkpoint, "--age-days", str(age_days),
         "--efc", str(efc), "--celsius", "25", "--json"],
        check=True, capture_output=True, text=True).stdout
    row = next(r for r in json.loads(out)["rows"] if abs(r["c_rate"] - 0.3) < 1e-9)
    return row[key]


def slope(x, y):
    return np.log(y[1] / y[0]) / np.log(x[1] / x[0])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cells", nargs="+")
    parser.add_argument("--checkpoint", default="checkpoints/picnn")
    parser.add_argument("--binary", default="target/release/v2g")
    parser.add_argument("--model", default=CELL_MODEL, help="BLAST-Lite cell model class")
    parser.add_argument("--efc", type=float, nargs=2, default=[100.0, 370.0],
                        help="two throughputs inside every cell's range")
    parser.add_argument("--ages", type=float, nargs=2, default=[365.0, 2920.0],
                        help="two ages for the model's calendar slope, days")
    args = parser.parse_args()
    lo, hi = args.efc
    print(f"{'cell':<24}{'EFC at end':>11}{f'per EFC at {lo:g}':>18}{f'at {hi:g}':>11}{'slope':>8}")
    for path in args.cells:
        rates, last = generator_per_efc(path, args.efc, args.model)
        print(f"{path:<24}{last:>11.0f}{rates[0]:>18.3e}{rates[1]:>11.3e}{slope(args.efc, rates):>8.3f}")
    params = new_cell(args.model)._params_life
    p_cyc = params.get("qcyc_p", params.get("p_cyc"))
    p_cal = params.get("qcal_p", params.get("p_cal"))
    throughputs = np.array([250.0, 2000.0])
    cycling = np.array([model_rate(args.binary, args.checkpoint, 730, e, "cycling_per_efc")
                        for e in throughputs])
    ages = np.array(args.ages)
    calendar = np.array([model_rate(args.binary, args.checkpoint, a, 250, "calendar_per_h")
                         for a in ages])
    print(f"generator at steady stress: cycling per EFC ~ EFC^{p_cyc - 1:.3f}, "
          f"calendar per day ~ t^{p_cal - 1:.3f}")
    print(f"{args.checkpoint}: cycling per EFC ~ (1 + efc)^{slope(1 + throughputs, cycling):.3f} "
          f"(efc 250 to 2000), calendar ~ (1 + age)^{slope(1 + ages, calendar):.3f} "
          f"(age {ages[0]:g} to {ages[1]:g} d)")


if __name__ == "__main__":
    main()
