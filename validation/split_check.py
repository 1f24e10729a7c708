"""Where a checkpoint puts a simulated cell's fade, against the cell model that made the cell.

Capacities measured every two weeks fix a cell's total fade, not how it splits into calendar
ageing and cycling wear: in an EV record age and throughput grow together, so a model can
trade one for the other and still fit. A schedule prices another use than the record's (a
session cycles more or less than the training days), and there the split decides the price.
This script replays each cell's own record (current and temperature of every sample, from
its `.mat` file; the state of charge counted from each reference discharge, one state update
per day as the data were made, `generator_windows.py`) through the generating cell model and
sums its calendar and cycling loss states from the first reference to the last, then prints
them beside the checkpoint's split from `v2g eval --json` (calendar part; cycling as the rate
terms plus the window term):

    .venv/bin/python validation/split_check.py --checkpoint checkpoints/picnn data/cells/sim-ev-*.mat

The cells are simulated: say so wherever results are shown.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from generator_windows import edges, record, replay, state_of_charge  # noqa: E402

warnings.filterwarnings("ignore", module="blast")


def generator_split(path, model, scalar):
    """(calendar, cycling) loss of the generator from the first reference to the last."""
    t, current, temperature, step, starts, capacities = record(path)
    soc = state_of_charge(t, current, starts, capacities)
    lost = replay(t, soc, temperature, edges("day", t, step, starts), starts, model, scalar)
    return lost[-1, 1] - lost[0, 1], lost[-1, 2] - lost[0, 2]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cells", nargs="+", help="simulated cells (.mat, NASA's layout)")
    parser.add_argument("--checkpoint", default="checkpoints/picnn")
    parser.add_argument("--binary", default="target/release/v2g")
    parser.add_argument("--model", default=None, help="BLAST-Lite cell model class (default: the shipped cells')")
    parser.add_argument("--degradation-scalar", type=float, default=1.0, help="1 for the sim-ev cells, 3 for sim-a…d")
    args = parser.parse_args()
    if missing := [c for c in args.cells if not os.path.isfile(c)]:
        parser.error(f"no such cell file: {missing[0]} (give simulated cells in NASA's .mat layout)")
    if not os.path.isfile(args.binary):
        parser.error(f"--binary {args.binary}: not found (build it with cargo build --release)")
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run([args.binary, "eval", "--checkpoint", args.checkpoint, "--cells", *args.cells,
                              "--json", "--out", tmp], capture_output=True, text=True)
    if out.returncode != 0:
        print(f"v2g eval failed:\n{out.stderr.strip()}", file=sys.stderr)
        sys.exit(out.returncode)
    split = json.loads(out.stdout)["split"]
    print("fade from the first reference to the last, % of Q0 (simulated cells): checkpoint | generator")
    print(f"{'cell':<28}{'calendar':>20}{'cycling':>20}{'calendar ratio':>16}{'cycling ratio':>15}")
    for path, s in zip(args.cells, split):
        calendar, cycling = generator_split(path, args.model, args.degradation_scalar)
        model_cycling = s["cycling"] + s["window"]
        print(f"{path:<28}{100 * s['calendar']:9.3f} |{100 * calendar:8.3f}{100 * model_cycling:11.3f} |"
              f"{100 * cycling:7.3f}{s['calendar'] / calendar:16.3f}{model_cycling / cycling:15.3f}")


if __name__ == "__main__":
    main()
