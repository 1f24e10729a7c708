"""Check the method on another BLAST-Lite chemistry in one command, as the README's table of
chemistries was measured.

1. Writes four simulated EV-usage cells of the cell model with `make_ev_cell.py`, in
   sim-ev-a…d's climates and V2G hours (base 15 / 15 / 25 / 25 °C, 0 / 4 / 2 / 6 V2G hours
   per workday), seeds seed + 1 … seed + 4.
2. Trains `configs/picnn-capacities.toml` on a, b and d (validated on c) with only the paths changed.
   With `--laws` it first writes the cell model's storage and cycle tests
   (`storage_fit.py --csv`, `cycle_fit.py --csv`) and names them in `[laws]`, so training
   holds the laws they fit (`--laws storage`: the storage tests only, for a class whose cycle
   tests training refuses); `--depth-weight κ` adds `depth` to the inputs, so the cycle tests
   also set the window term's depth law (800 epochs, as `configs/picnn.toml`);
   `--depth-weight windows` leaves κ to training, which fits it to the cycle tests' law over
   the training cells' windows (as `configs/picnn.toml` does); `--depth-weight fit`
   takes κ from `window_fit.py`'s window fit of the class (from the generator itself).
   `--cycle-celsius 10 25 35` writes the cycle tests at those temperatures into one table,
   from which training also holds the cycling rate's growth with temperature;
   `--storage-celsius 10 25 35` does the same for the storage tests and the calendar rate.
   `--rate-tests` also writes cycle tests over C-rates (`cycle_fit.py --rate-csv`, at the
   middle of those temperatures) as `[laws] rate_tests`: where their wear per EFC does not grow with
   the rate, training holds the PICNN's rate shape at zero (`flat_rate_law`).
   `--history` adds the history temperature (`history_temperature_c`, the mean temperature
   lived at) to the inputs and runs each check also with every car's history given.
   `--parked` adds three parked cells (`make_ev_cell.py --park-soc`: storage at 0.5, 0.7 and
   0.9 in 15, 20 and 25 °C climates, with the EV cells' capacity checks) to the training cells.
3. Replays the tests through the model with `storage-law` / `cycle-law --checkpoint` (with
   `--laws`), and runs `blast_check.py --model CLASS` on the named cases and on `--random N`.

Usage (outside CI; needs a release build):

    .venv/bin/python validation/chemistry_check.py --model Lfp_Gr_250AhPrismatic \\
        --capacity-ah 250 --out /tmp/lfp250 [--laws [storage] [--depth-weight windows|fit|3.6]] \\
        [--random 30] [--train-seed 11]

Everything it writes goes into `--out`; it prints each step's summary lines. The cells are
simulated: say so wherever results on them are shown.
"""

import argparse
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
from blast_check import new_cell  # noqa: E402
from window_fit import depth_law  # noqa: E402
# sim-ev-a…d: (letter, base ambient °C, V2G hours per workday).
CELLS = [("a", 15, 0), ("b", 15, 4), ("c", 25, 2), ("d", 25, 6)]
# Parked cells of --parked: (state of charge, base ambient °C).
PARKED = [(0.5, 15), (0.7, 20), (0.9, 25)]
CYCLE_TESTS_C_RATE = 0.5  # cycle_fit.py's protocol


def run(args, **kwargs):
    """Runs a command from the repository root; stops with its output if it fails."""
    done = subprocess.run(args, cwd=REPO, capture_output=True, text=True, **kwargs)
    if done.returncode != 0:
        sys.exit(f"{' '.join(args)} failed:\n{done.stdout}{done.stderr}")
    return done.stdout


def config_text(out, laws, depth_weight, train_seed, rate_tests=False, parked=False, history=False):
    """configs/picnn-capacities.toml for the cells in `out`, with `[laws]` when asked."""
    with open(os.path.join(REPO, "configs/picnn-capacities.toml")) as f:
        text = f.read()
    if train_seed is not None:
        if "\nseed = 7\n" not in text:
            sys.exit("configs/picnn-capacities.toml no longer sets `seed = 7`: update chemistry_check.py's --train-seed")
        text = text.replace("\nseed = 7\n", f"\nseed = {train_seed}\n")
        text = text.replace("(seeds 7, 8, 9)", f"(seeds {train_seed}, {train_seed + 1}, {train_seed + 2})")
    for letter, _, _ in CELLS:
        text = text.replace(f'"data/cells/sim-ev-{letter}.mat"', f'"{out}/cell-{letter}.mat"')
    if parked:
        first = f'train = ["{out}/cell-a.mat"'
        if first not in text:
            sys.exit("configs/picnn-capacities.toml no longer trains on sim-ev-a first: update chemistry_check.py's --parked")
        names = "".join(f'"{out}/parked-{soc:g}.mat", ' for soc, _ in PARKED)
        text = text.replace(first, f'train = [{names}"{out}/cell-a.mat"')
    text = text.replace('"data/processed"', f'"{out}/processed"')
    text = text.replace('"checkpoints/picnn-capacities"', f'"{out}/checkpoint"')
    if history:
        text = text.replace('"efc", "soc"', '"efc", "history_temperature_c", "soc"')
    if depth_weight is not None:
        text = text.replace('"soc", "c_rate"]', '"soc", "depth", "c_rate"]')
        text = text.replace("epochs = 400", "epochs = 800")
    if laws:
        text += f'\n[laws]\nstorage_tests = "{out}/storage.csv"\n'
    if laws == "both":
        text += f'cycle_tests = "{out}/cycles.csv"\n'
        if depth_weight not in (None, "windows"):
            text += f"depth_weight = {depth_weight}\n"
    if rate_tests:
        text += f'rate_tests = "{out}/rates.csv"\n'
    return text


def one_table(python, script, model, temperatures, stem):
    """`script --csv` at every temperature asked for, as one table `stem`.csv (the header once)."""
    tables = []
    for celsius in temperatures:
        part = f"{stem}-{celsius:g}.csv"
        run([python, f"{HERE}/{script}", "--model", model, "--celsius", str(celsius), "--csv", part])
        with open(part) as f:
            tables.append(f.read().splitlines())
    with open(f"{stem}.csv", "w") as f:
        f.write("\n".join(tables[0] + [row for table in tables[1:] for row in table[1:]]) + "\n")


def depth_weight(text):
    """`--depth-weight`: a κ > 0, `windows` or `fit`."""
    if text in ("windows", "fit"):
        return text
    try:
        kappa = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is neither a number nor 'windows' or 'fit'")
    if not kappa > 0:
        raise argparse.ArgumentTypeError(f"κ must be > 0, got {text}")
    return kappa


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", required=True, help="BLAST-Lite cell model class")
    parser.add_argument("--capacity-ah", type=float, required=True,
                        help="the cells' fresh capacity, Ah (scales the reference currents)")
    parser.add_argument("--out", required=True, help="folder for the cells, config, checkpoint")
    parser.add_argument("--seed", type=int, default=1000, help="the cells' seeds are seed + 1 … + 4")
    parser.add_argument("--laws", nargs="?", const="both", choices=["both", "storage"], default=None,
                        help="hold the laws of the cell model's storage and cycle tests ([laws]); "
                             "'storage': its storage tests only")
    parser.add_argument("--depth-weight", type=depth_weight, default=None, metavar="KAPPA|windows|fit",
                        help="with --laws: add the window term, its depth law from the cycle tests "
                             "and this κ ('windows': fitted by training to the tests' law over the "
                             "training cells' windows; 'fit': window_fit.py's κ of the class)")
    parser.add_argument("--storage-celsius", type=float, nargs="+", default=[25.0], metavar="T",
                        help="with --laws: the storage tests' temperatures, °C (default 25; several "
                             "give the calendar rate's growth with temperature, model.calendar_per_kelvin)")
    parser.add_argument("--cycle-celsius", type=float, nargs="+", default=[25.0], metavar="T",
                        help="with --laws: the cycle tests' temperatures, °C (default 25; several "
                             "give the cycling rate's growth with temperature, model.cycling_per_kelvin)")
    parser.add_argument("--rate-tests", action="store_true",
                        help="with --laws: also cycle tests over C-rates as [laws] rate_tests")
    parser.add_argument("--parked", action="store_true",
                        help="also train on three parked cells (storage with the EV cells' capacity checks)")
    parser.add_argument("--train-seed", type=int, default=None, metavar="N",
                        help="training's [training] seed (default: picnn-capacities.toml's 7; its race starts N … N + 2)")
    parser.add_argument("--random", type=int, default=30, metavar="N",
                        help="random cases of blast_check.py (0: the named cases only)")
    parser.add_argument("--history", action="store_true",
                        help="add history_temperature_c (the mean temperature lived at) to the inputs, "
                             "and check with and without each car's history given")
    parser.add_argument("--binary", default="target/release/v2g")
    args = parser.parse_args()
    if args.storage_celsius != [25.0] and not args.laws:
        parser.error("--storage-celsius needs --laws")
    if args.cycle_celsius != [25.0] and args.laws != "both":
        parser.error("--cycle-celsius needs --laws with the cycle tests")
    if args.rate_tests and args.laws != "both":
        parser.error("--rate-tests needs --laws with the cycle tests")
    if args.depth_weight is not None and args.laws != "both":
        parser.error("--depth-weight needs --laws with the cycle tests (it weighs the depth law they set)")
    new_cell(args.model)  # an unknown class stops here, before any folder is written
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    python = sys.executable
    if args.depth_weight == "fit":
        args.depth_weight, gamma = depth_law(args.model)
        print(f"window fit (window_fit.py, simulated): κ {args.depth_weight:.3f}, γ {gamma:.3f}")
        if args.depth_weight < 1e-3:
            sys.exit(f"window_fit.py finds no depth weight for {args.model} (κ {args.depth_weight:.2e}): "
                     "its cycle wear does not grow with the depth; run without --depth-weight")

    for i, (letter, base_c, v2g_hours) in enumerate(CELLS, start=1):
        print(run([python, f"{HERE}/make_ev_cell.py", "--model", args.model,
                   "--capacity-ah", str(args.capacity_ah), "--base-c", str(base_c),
                   "--v2g-hours", str(v2g_hours), "--seed", str(args.seed + i),
                   "--out", f"{out}/cell-{letter}.mat"]).strip())
    if args.parked:
        for k, (soc, base_c) in enumerate(PARKED, start=11):
            print(run([python, f"{HERE}/make_ev_cell.py", "--model", args.model,
                       "--capacity-ah", str(args.capacity_ah), "--base-c", str(base_c),
                       "--v2g-hours", "0", "--park-soc", str(soc), "--seed", str(args.seed + k),
                       "--out", f"{out}/parked-{soc:g}.mat"]).strip())
    if args.laws:
        one_table(python, "storage_fit.py", args.model, args.storage_celsius, f"{out}/storage")
    if args.laws == "both":
        one_table(python, "cycle_fit.py", args.model, args.cycle_celsius, f"{out}/cycles")
        if args.rate_tests:
            middle = sorted(args.cycle_celsius)[len(args.cycle_celsius) // 2]
            print(run([python, f"{HERE}/cycle_fit.py", "--model", args.model, "--celsius",
                       str(middle), "--rate-csv", f"{out}/rates.csv"]).splitlines()[0])
    config = f"{out}/config.toml"
    with open(config, "w") as f:
        f.write(config_text(out, args.laws, args.depth_weight, args.train_seed, args.rate_tests,
                            args.parked, args.history))

    trained = subprocess.run([args.binary, "train", "--config", config, "--quiet"], cwd=REPO,
                             capture_output=True, text=True)
    if trained.returncode != 0:
        sys.exit(f"training failed:\n{trained.stderr}")
    if trained.stderr.strip():
        print(trained.stderr.strip())
    for line in trained.stdout.splitlines():
        if line.startswith(("trained", "calendar part", "cycling part", "window term", "cell-c",
                            "structure")):
            print(line)

    if args.laws:
        checkpoint = f"{out}/checkpoint"
        replays = [("storage-law", "storage.csv", [])]
        if args.laws == "both":
            replays.append(("cycle-law", "cycles.csv", ["--c-rate", str(CYCLE_TESTS_C_RATE)]))
        for command, table, extra in replays:
            text = run([args.binary, command, "--tests", f"{out}/{table}",
                        "--checkpoint", checkpoint, *extra])
            print(text[text.index("the model "):].strip())

    check = [python, f"{HERE}/blast_check.py", "--checkpoint", f"{out}/checkpoint",
             "--binary", args.binary, "--model", args.model]
    draws = [("named", [])] + ([(f"--random {args.random}", ["--random", str(args.random), "--parts"])]
                               if args.random else [])
    if args.history:
        draws += [(f"{name} --history", extra + ["--history"]) for name, extra in draws]
    for name, extra in draws:
        # blast_check exits 1 when a case lies outside the band: its summary is the result.
        done = subprocess.run(check + extra, cwd=REPO, capture_output=True, text=True)
        summary = [line for line in done.stdout.splitlines()
                   if line.startswith(("within", "of the", "margin by part"))]
        if not summary:
            sys.exit(f"blast_check.py failed:\n{done.stdout}{done.stderr}")
        print(f"{name}:")
        print("\n".join(summary))


if __name__ == "__main__":
    main()
