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
2. prints the checkpoint's exponents as `v2g rates --json` reports them (`power_laws`),
   beside the generator's exponents for steady stress (p − 1).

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
    t, current, temperature, _, starts, capacities = record(path)
    soc = state_of_charge(t, current, starts, capacities)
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


def model_power_laws(binary, checkpoint):
    """The checkpoint's exponents (`power_laws` of `v2g rates --json`; any state will do)."""
    out = subprocess.run(
        [binary, "rates", "--checkpoint", checkpoint, "--age-days", "365", "--efc", "250",
         "--celsius", "25", "--json"],
        check=True, capture_output=True, text=True).stdout
    return json.loads(out)["power_laws"]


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
    args = parser.parse_args()
    lo, hi = args.efc
    print(f"{'cell':<24}{'EFC at end':>11}{f'per EFC at {lo:g}':>18}{f'at {hi:g}':>11}{'slope':>8}")
    for path in args.cells:
        rates, last = generator_per_efc(path, args.efc, args.model)
        print(f"{path:<24}{last:>11.0f}{rates[0]:>18.3e}{rates[1]:>11.3e}{slope(args.efc, rates):>8.3f}")
    params = new_cell(args.model)._params_life
    p_cyc = params.get("qcyc_p", params.get("p_cyc"))
    p_cal = params.get("qcal_p", params.get("p_cal"))
    laws = model_power_laws(args.binary, args.checkpoint)
    print(f"generator at steady stress: cycling per EFC ~ EFC^{p_cyc - 1:.3f}, "
          f"calendar per day ~ t^{p_cal - 1:.3f}")
    print(f"{args.checkpoint}: cycling per EFC ~ (1 + efc)^{laws['cycling_efc_exponent']:.3f}, "
          f"calendar ~ (1 + age)^{laws['calendar_age_exponent']:.3f}")


if __name__ == "__main__":
    main()
