"""Compare the wear v2g prices with the cell model that generated the simulated cells.

The shipped simulated cells come from NREL's BLAST-Lite model of the Panasonic 18650B
NCA-graphite cell (`Nca_Gr_Panasonic3Ah_Battery`, degradation_scalar = 1 for the EV-usage
cells). For each case this script

1. ages a BLAST-Lite cell day by day with an EV-like use (morning and evening drives,
   V2G on workdays, home charging to 0.8-0.9, rest; ambient = base + 8 K seasonal +
   3 K daily; with --reference-tests a full capacity check every 14 days, as the shipped
   cells have; with --nominal-currents C-rates of the cell model's nominal capacity, as the
   shipped cells draw them, instead of the cell's own), one state update per day, counting
   its equivalent full cycles in units of the capacity when new (a swing of state of charge
   moves the day's capacity);
2. runs `v2g schedule --json` at rho = 0 and rho = 1 for a session at that age and
   throughput, with the cell's relative capacity as its state of health `soh` (left out
   with --no-soh, so that v2g estimates it), at the case's session temperature, and with
   --history the mean temperature its history lived at (`history_temperature_c`, for a
   checkpoint with that input; without it v2g estimates it);
3. replays each schedule's energy_pu (the state of charge) at the session temperature on a
   copy of the aged cell and compares the true capacity fade with v2g's summed `fade` and
   `depth_fade`:
   the fade priced at rho = 0, and the extra wear of rho = 1 over rho = 0; with --parts it
   also splits both sides (the model's idle session and its calendar and cycling parts, the
   generator's calendar and cycling states), prints the session's depth of discharge, and
   compares what rho = 1 adds to each part on both sides.

Usage (outside CI; needs a release build and a trained checkpoint):

    python3 -m venv .venv && .venv/bin/pip install -r validation/requirements.txt
    .venv/bin/python validation/blast_check.py --checkpoint checkpoints/picnn

Prints one row per case and a summary, and exits 1 if any ratio lies outside 1 +- tolerance.
`--random N` checks N cases drawn from wide ranges (see `random_cases`; `--ages MIN MAX` sets
their ages, `--offsets LO HI` their session temperatures around the climate) instead of the
five named ones, `--beyond` four cars older than the training cells
(3-8 years); `--parts` adds where the fade comes from on both sides; `--session p_max_kw=7.4`
(repeatable) changes the car or the session of every case (any top-level key of a session file).
"""

import argparse
import copy
import inspect
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
import blast.models

# The generating cell model of the shipped cells; `--model` checks another chemistry.
CELL_MODEL = "Nca_Gr_Panasonic3Ah_Battery"

DAY = 86400.0
# A true margin below this share of the true ρ = 0 fade is reported as slight: the two
# schedules wear the cell alike, and the margin's ratio says little.
SLIGHT_MARGIN = 0.10


def ambient(day, base_c, seconds):
    """Ambient °C at `seconds` from midnight of `day`: base + 8 K seasonal + 3 K daily."""
    season = 8.0 * math.sin(2 * math.pi * (day - 110) / 365.0)
    return base_c + season + 3.0 * np.sin(2 * math.pi * (np.asarray(seconds) / DAY - 0.375))


def ev_day(day, base_c, v2g_hours, rng, soc_start, soc_per_c=1.0):
    """One day of EV use: times (s from midnight), soc, temperature (°C). `soc_per_c` is the
    state of charge a C-rate of 1 moves per hour: 1 when C-rates are of the cell's capacity
    now, nominal ÷ capacity now when they are of its nominal capacity (the shipped cells)."""
    workday = day % 7 < 5
    t, soc = [0.0], [soc_start]

    def hold(until):
        t.append(until)
        soc.append(soc[-1])

    def ramp(until, c_rate, lo=0.0, hi=1.0):
        dt_h = (until - t[-1]) / 3600.0
        t.append(until)
        soc.append(min(hi, max(lo, soc[-1] + c_rate * soc_per_c * dt_h)))

    hold(7.5 * 3600)
    ramp(7.5 * 3600 + rng.uniform(20, 60) * 60, -rng.uniform(0.2, 0.5))
    if workday:
        hold(8.5 * 3600)
        steps = int(v2g_hours * 4)
        start = 8.5 * 3600
        for k in range(34):  # 15-min slots 08:30-17:00
            end = start + 900
            if k < steps:
                c = rng.choice([0.1, 0.2, 0.3, 0.44]) * rng.choice([-1, 1])
                if not 0.35 <= soc[-1] + c * soc_per_c * 0.25 <= 0.85:
                    c = -c
                ramp(end, c, 0.35, 0.85)
            else:
                hold(end)
            start = end
        ramp(17 * 3600 + rng.uniform(20, 60) * 60, -rng.uniform(0.2, 0.5))
    hold(18.5 * 3600)
    target = rng.uniform(0.8, 0.9)
    if soc[-1] < target:
        ramp(18.5 * 3600 + (target - soc[-1]) / (0.22 * soc_per_c) * 3600, 0.22, hi=target)
    hold(DAY)
    times = np.array(t)
    return times, np.array(soc), ambient(day, base_c, times)


def lived_temperature(days, base_c):
    """The mean ambient (°C) of `days` days of history: what a session's
    `history_temperature_c` is for these cars (hourly samples of `ambient`)."""
    if days <= 0:
        return base_c
    seconds = (np.arange(24) + 0.5) * 3600.0
    return float(np.mean([np.mean(ambient(day, base_c, seconds)) for day in range(days)]))


def reference_day(day, base_c, soc_start):
    """A capacity check as the shipped cells have one: charge to full, discharge at about
    0.37 C (1 A) to empty, recharge to 0.85; ambient as on any day."""
    h = 3600.0
    t = [0.0, 9 * h, 9 * h + (1 - soc_start) / 0.7 * h, 12 * h + 2.7 * h, 18.5 * h, 18.5 * h + 0.85 / 0.22 * h, DAY]
    s = [soc_start, soc_start, 1.0, 0.0, 0.0, 0.85, 0.85]
    times = np.array(t)
    return times, np.array(s), ambient(day, base_c, times)


def new_cell(model=None, degradation_scalar=1):
    """A fresh cell of the BLAST-Lite class `model` (default: the shipped cells' generator)."""
    name = model or CELL_MODEL
    base = blast.models.BatteryDegradationModel
    cls = getattr(blast.models, name, None)
    if not (inspect.isclass(cls) and issubclass(cls, base) and cls is not base):
        classes = sorted(n for n, c in inspect.getmembers(blast.models, inspect.isclass)
                         if issubclass(c, base) and c is not base)
        print(f"error: --model {name}: BLAST-Lite has no such cell model; its classes are "
              + ", ".join(classes), file=sys.stderr)
        sys.exit(2)
    return cls(degradation_scalar=degradation_scalar)


def aged_cell(days, base_c, v2g_hours, seed, reference_tests=False, model=None, fresh_ah=None):
    """A cell aged `days` of `ev_day` use. With `fresh_ah` (the fresh cell's usable capacity,
    Ah) the days' C-rates are of the cell model's nominal capacity (`cell.cap`), as the shipped
    sim-ev cells draw their currents; without, of the cell's capacity now."""
    cell = new_cell(model)
    rng = np.random.default_rng(seed)
    soc, efc = 0.85, 0.0
    for day in range(days):
        q = float(cell.outputs["q"][-1])
        soc_per_c = 1.0 if fresh_ah is None else cell.cap / (fresh_ah * q)
        if reference_tests and day % 14 == 0:
            t, s, temp = reference_day(day, base_c, soc)
        else:
            t, s, temp = ev_day(day, base_c, v2g_hours, rng, soc, soc_per_c)
        # Throughput in cycles of the capacity when new, ∫|I| dt / (2·Q₀), as the training
        # cells count it: a swing of state of charge moves the day's capacity, q·Q₀.
        efc += np.sum(np.abs(np.diff(s))) / 2 * float(cell.outputs["q"][-1])
        cell.update_battery_state(day * DAY + t, s, temp)
        soc = s[-1]
    return cell, efc


def loss_parts(cell):
    """(total, calendar, cycling) capacity loss so far: 1 - q, and the sums of the model's
    loss states in time (`qLoss…_t`) and in throughput (`qLoss…EFC`, break-in included).
    Chemistries name their states differently (the LFP model: qLoss_LLI_t, qLoss_LLI_EFC,
    qLoss_BreakIn_EFC); a loss state of neither kind counts in the total only."""
    states = cell.states
    calendar = sum(v[-1] for k, v in states.items() if k.startswith("qLoss") and k.endswith("_t"))
    cycling = sum(v[-1] for k, v in states.items() if k.startswith("qLoss") and "EFC" in k)
    return 1.0 - cell.outputs["q"][-1], calendar, cycling


def true_fade(cell, start_s, energy_pu, dt_h, temperature_c):
    """The replayed session's capacity fade: (total, calendar part, cycling part)."""
    replay = copy.deepcopy(cell)
    before = loss_parts(replay)
    t = start_s + np.arange(len(energy_pu)) * dt_h * 3600
    temp = np.interp(np.arange(len(energy_pu)), np.arange(len(temperature_c)) + 0.5, temperature_c)
    replay.update_battery_state(t, np.array(energy_pu), temp)
    total, calendar, cycling = (a - b for a, b in zip(loss_parts(replay), before))
    return total, calendar, cycling


def session_text(days, efc, e0, e_des, start, session_c, prices, keys=""):
    """A session file of a car at `days` and `efc` on the day-ahead prices from `start`, at
    `session_c`; `keys`: further top-level lines (soh, history, --session)."""
    return (f"age_days = {days}\nefc = {efc:.3f}\n{keys}e0 = {e0}\ne_des = {e_des}\n"
            f"[tariff]\nfile = \"{prices}\"\nstart = \"{start}\"\n"
            f"[temperature]\ncelsius = {session_c}\n")


def v2g_fade(binary, checkpoint, session, rho):
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "session.toml")
        with open(path, "w") as f:
            f.write(session)
        out = subprocess.run(
            [binary, "schedule", "--checkpoint", checkpoint, "--session", path,
             "--rho", str(rho), "--json", "--out", tmp],
            capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(f"v2g schedule failed on this session:\n{session}\n{out.stderr.strip()}")
        report = json.loads(out.stdout)
    # The replay sees energy_pu only: a round trip within an interval would cycle the cell
    # unseen (v2g schedules none; this guards the check against a binary that does).
    both = max(min(p, m) for p, m in zip(report["charge_kw"], report["discharge_kw"]))
    if both > 1e-9:
        sys.exit(f"v2g bought and sold {both:.3g} kW at once in an interval of this session, "
                 f"cycling the cell where energy_pu shows nothing:\n{session}")
    return report


CASES = [
    # (label, age days, base ambient °C, V2G h per workday, session °C, start, e0, e_des)
    ("young-mild", 120, 12.0, 1.0, 18.0, "2024-03-12T07:00:00Z", 0.5, 0.7),
    ("1y-warm-v2g", 365, 20.0, 3.0, 25.0, "2024-06-14T08:00:00Z", 0.5, 0.7),
    ("1.5y-cool", 540, 10.0, 0.0, 12.0, "2024-01-17T07:00:00Z", 0.5, 0.7),
    ("2y-hot-v2g", 700, 24.0, 5.0, 32.0, "2024-08-02T08:00:00Z", 0.5, 0.7),
    ("8m-temperate", 240, 16.0, 2.0, 20.0, "2024-10-09T07:00:00Z", 0.5, 0.7),
]

# Cars older than the training cells (two years): the model extrapolates in age and throughput.
BEYOND_CASES = [
    ("3y-mild", 1095, 14.0, 2.0, 18.0, "2024-04-10T07:00:00Z", 0.5, 0.7),
    ("4y-hot", 1460, 25.0, 4.0, 33.0, "2024-08-12T08:00:00Z", 0.4, 0.7),
    ("5y-warm", 1825, 20.0, 3.0, 24.0, "2024-07-03T08:00:00Z", 0.45, 0.8),
    ("8y-cool", 2900, 10.0, 1.0, 12.0, "2024-02-05T07:00:00Z", 0.5, 0.75),
]


def random_cases(n, seed, ages=(30, 720), offsets=(-2.0, 10.0)):
    """n cases drawn from wide ranges: age `ages` (default 30-720 d), climate 6-26 °C, 0-6
    V2G hours per workday, session `offsets` K from the climate (default 2 K below to 10 K
    above), arrival 06-10 UTC on any day of 2023-2024, e0 0.35-0.65 and e_des 0.6-0.85."""
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(n):
        base = float(rng.uniform(6, 26))
        day = np.datetime64("2023-01-01") + int(rng.integers(0, 730))
        cases.append((f"random-{k + 1:02d}", int(rng.integers(ages[0], ages[1] + 1)), round(base, 1),
                      float(rng.integers(0, 7)), round(base + float(rng.uniform(*offsets)), 1),
                      f"{day}T{int(rng.integers(6, 11)):02d}:00:00Z",
                      round(float(rng.uniform(0.35, 0.65)), 3), round(float(rng.uniform(0.6, 0.85)), 3)))
    return cases


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", default="checkpoints/picnn")
    parser.add_argument("--binary", default="target/release/v2g")
    parser.add_argument("--tolerance", type=float, default=0.30)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--parts", action="store_true",
                        help="also print where the fade comes from: the model's idle session and its calendar "
                             "and cycling parts, the generator's calendar and cycling parts, the session's "
                             "depth of discharge, and what rho = 1 adds to each part on both sides")
    parser.add_argument("--random", type=int, metavar="N", default=0,
                        help="check N cases drawn at random (see random_cases) instead of the five named ones")
    parser.add_argument("--seed", type=int, default=2026, help="seed of --random")
    parser.add_argument("--ages", type=int, nargs=2, default=[30, 720], metavar=("MIN", "MAX"),
                        help="the ages (days) --random draws from, e.g. 365 2920 for cars of 1-8 years "
                             "(default 30 720, the training cells' two years)")
    parser.add_argument("--offsets", type=float, nargs=2, default=[-2.0, 10.0], metavar=("LO", "HI"),
                        help="the range (K) --random draws the session's temperature from, around the "
                             "car's climate (default -2 10), e.g. -8 -2 for winter sessions of cars "
                             "from milder climates")
    parser.add_argument("--beyond", action="store_true",
                        help="check four cars of 3-8 years (BEYOND_CASES), older than the training cells")
    parser.add_argument("--model", default=CELL_MODEL,
                        help="BLAST-Lite cell model class (for a checkpoint trained on cells of "
                             "another chemistry, e.g. from make_ev_cell.py --model)")
    parser.add_argument("--reference-tests", action="store_true",
                        help="give the histories a capacity check every 14 days, as the shipped cells have")
    parser.add_argument("--nominal-currents", action="store_true",
                        help="draw the histories' C-rates from the cell model's nominal capacity "
                             "(BLAST-Lite's cap, 3.2 Ah for the shipped cells' model) on a cell that holds "
                             "--fresh-ah when new, as the shipped sim-ev cells do (their 0.22 C charge is "
                             "0.704 A on 2.73 Ah), instead of from the cell's own capacity (make_ev_cell.py)")
    parser.add_argument("--fresh-ah", type=float, default=2.73,
                        help="with --nominal-currents: the fresh cell's usable capacity, Ah (default 2.73, "
                             "the shipped sim-ev cells' first references)")
    parser.add_argument("--no-soh", action="store_true",
                        help="leave the state of health (the generator's capacity now ÷ when new) out of "
                             "the sessions, so that v2g estimates it")
    parser.add_argument("--history", action="store_true",
                        help="give each session the mean temperature its car lived at "
                             "(history_temperature_c), for a checkpoint trained with that input")
    parser.add_argument("--session", action="append", default=[], metavar="KEY=VALUE",
                        help="a further top-level session key for every case, e.g. p_max_kw=11 or "
                             "horizon_h=24 (repeatable; TOML values)")
    args = parser.parse_args()
    if bad := [kv for kv in args.session if "=" not in kv]:
        parser.error(f"--session takes KEY=VALUE, got {bad[0]!r} (e.g. --session p_max_kw=11)")
    args.session_keys = "".join(f"{kv}\n" for kv in args.session)
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    prices = os.path.join(repo, "data/prices/nl_day_ahead_hourly_utc.csv")
    rows, ok = [], True
    if args.random > 0 and args.beyond:
        parser.error("--random and --beyond choose different cases: give one of them")
    ages_given = args.ages != parser.get_default("ages")
    if ages_given and args.random == 0:
        parser.error("--ages sets the ages --random draws from: give --random N too")
    if not 1 <= args.ages[0] <= args.ages[1]:
        parser.error(f"--ages takes MIN MAX with 1 <= MIN <= MAX, got {args.ages[0]} {args.ages[1]}")
    if args.fresh_ah != parser.get_default("fresh_ah") and not args.nominal_currents:
        parser.error("--fresh-ah is the capacity --nominal-currents draws on: give --nominal-currents too")
    if not args.fresh_ah > 0:
        parser.error(f"--fresh-ah takes a capacity in Ah above 0, got {args.fresh_ah}")
    offsets_given = args.offsets != parser.get_default("offsets")
    if offsets_given and args.random == 0:
        parser.error("--offsets sets the session temperatures --random draws: give --random N too")
    if not args.offsets[0] <= args.offsets[1]:
        parser.error(f"--offsets takes LO HI with LO <= HI, got {args.offsets[0]} {args.offsets[1]}")
    cases = (random_cases(args.random, args.seed, args.ages, args.offsets) if args.random > 0
             else BEYOND_CASES if args.beyond else CASES)
    for i, (label, days, base_c, v2g_h, session_c, start, e0, e_des) in enumerate(cases):
        cell, efc = aged_cell(days, base_c, v2g_h, seed=100 + i, reference_tests=args.reference_tests,
                              model=args.model, fresh_ah=args.fresh_ah if args.nominal_currents else None)
        soh = "" if args.no_soh else f"soh = {float(cell.outputs['q'][-1]):.4f}\n"
        if args.history:
            soh += f"history_temperature_c = {lived_temperature(days, base_c):.2f}\n"
        session = session_text(days, efc, e0, e_des, start, session_c, prices, soh + args.session_keys)
        start_s = days * DAY + 8 * 3600
        result, parts = {}, {}
        for rho in (0.0, 1.0):
            report = v2g_fade(args.binary, args.checkpoint, session, rho)
            energy = report["energy_pu"]
            temps = report["temperature_c"]
            # The rate terms' fade per interval plus the depth term's per 24-h window.
            fade = sum(report["fade"]) + sum(report.get("depth_fade", []))
            # θ2 is γ·capacity·(Σ fade + Σ depth_fade), so the idle part in € converts back
            # to fade units.
            idle = report["idle_degradation_eur"] * fade / report["degradation_cost_eur"]
            model_calendar = sum(report["calendar_fade"])
            total, calendar, cycling = true_fade(cell, start_s, energy, report["dt_h"], temps)
            result[rho] = (fade, total)
            soh_priced = report.get("state_of_health", 1.0)
            parts[rho] = dict(model_idle=idle, model_calendar=model_calendar,
                              model_cycling=fade - model_calendar, true_calendar=calendar,
                              true_cycling=cycling, depth=max(energy) - min(energy))
        level = result[0.0][0] / result[0.0][1]
        margin_model = result[1.0][0] - result[0.0][0]
        margin_true = result[1.0][1] - result[0.0][1]
        margin = margin_model / margin_true if margin_true > 0 else float("nan")
        passed = bool(abs(level - 1) <= args.tolerance and abs(margin - 1) <= args.tolerance)
        ok &= passed
        rows.append(dict(case=label, age_days=days, efc=round(float(efc), 1),
                         soh=round(float(cell.outputs["q"][-1]), 4), soh_priced=round(float(soh_priced), 4),
                         base_c=base_c,
                         v2g_h=v2g_h, session_c=session_c,
                         fade_rho0_model=float(result[0.0][0]), fade_rho0_true=float(result[0.0][1]),
                         extra_rho1_model=float(margin_model), extra_rho1_true=float(margin_true),
                         level_ratio=float(level), margin_ratio=float(margin), passed=passed,
                         parts={str(rho): {k: float(v) for k, v in p.items()} for rho, p in parts.items()}))
    if args.json:
        print(json.dumps(rows))
    else:
        print(f"{'case':14} {'age':>5} {'efc':>6} {'T':>5}  {'fade0 v2g':>10} {'fade0 true':>10} {'ratio':>6}  "
              f"{'extra v2g':>10} {'extra true':>10} {'ratio':>6}")
        for r in rows:
            print(f"{r['case']:14} {r['age_days']:5d} {r['efc']:6.1f} {r['session_c']:5.1f}  "
                  f"{r['fade_rho0_model']:10.3e} {r['fade_rho0_true']:10.3e} {r['level_ratio']:6.2f}  "
                  f"{r['extra_rho1_model']:10.3e} {r['extra_rho1_true']:10.3e} {r['margin_ratio']:6.2f}"
                  f"{'' if r['passed'] else '  OUTSIDE'}")
        within = lambda key: sum(abs(r[key] - 1) <= args.tolerance for r in rows)
        spread = lambda key: "{:.2f} / {:.2f} / {:.2f}".format(*np.nanpercentile([r[key] for r in rows], [0, 50, 100]))
        print(f"\nwithin ±{args.tolerance:.0%}: level {within('level_ratio')}/{len(rows)}, "
              f"margin {within('margin_ratio')}/{len(rows)}, both {sum(r['passed'] for r in rows)}/{len(rows)}; "
              f"min / median / max: level {spread('level_ratio')}, margin {spread('margin_ratio')}")
        # A margin that is a small difference of two fades makes its ratio say little: the
        # generator wears the two schedules alike, and a few per cent of either fade decide.
        outside = [r for r in rows if not r["passed"]]
        slight = [r for r in outside if abs(r["extra_rho1_true"]) < SLIGHT_MARGIN * r["fade_rho0_true"]]
        if outside:
            print(f"of the {len(outside)} outside, {len(slight)} have a true margin below "
                  f"{SLIGHT_MARGIN:.0%} of the true ρ = 0 fade" +
                  (f" ({', '.join(r['case'] for r in slight)})" if slight else ""))
        if args.parts:
            print("\nwhere the fade comes from (v2g: its calendar part A·exp(κ·s) and the rest, cycling; idle = the"
                  "\nsame session at zero power; truth: the generator's calendar and cycling states;"
                  "\ndepth = max - min state of charge)")
            print(f"{'case':14} {'rho':>3}  {'idle v2g':>9} {'cal v2g':>9} {'cyc v2g':>9}  "
                  f"{'cal true':>9} {'cyc true':>9}  {'depth':>5}")
            for r in rows:
                for rho, p in r["parts"].items():
                    print(f"{r['case']:14} {float(rho):3.0f}  {p['model_idle']:9.2e} {p['model_calendar']:9.2e} "
                          f"{p['model_cycling']:9.2e}  {p['true_calendar']:9.2e} {p['true_cycling']:9.2e}  "
                          f"{p['depth']:5.2f}")
            # The margin by part: what ρ = 1 adds to each, v2g over truth.
            ratios = {}
            for part in ("calendar", "cycling"):
                ratios[part] = [(r["parts"]["1.0"][f"model_{part}"] - r["parts"]["0.0"][f"model_{part}"]) /
                                (r["parts"]["1.0"][f"true_{part}"] - r["parts"]["0.0"][f"true_{part}"])
                                for r in rows
                                if abs(r["parts"]["1.0"][f"true_{part}"] - r["parts"]["0.0"][f"true_{part}"]) >
                                SLIGHT_MARGIN * r["fade_rho0_true"]]
            print("margin by part (ρ = 1 minus ρ = 0, v2g / truth, where the true change exceeds "
                  f"{SLIGHT_MARGIN:.0%} of the true ρ = 0 fade): " + "; ".join(
                      f"{part} {sum(abs(x - 1) <= args.tolerance for x in v)}/{len(v)} within ±{args.tolerance:.0%}, "
                      + ("min / median / max {:.2f} / {:.2f} / {:.2f}".format(*np.percentile(v, [0, 50, 100])) if v else "none")
                      for part, v in ratios.items()))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
