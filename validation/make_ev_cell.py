"""Write a simulated EV-usage cell in NASA's `.mat` layout, aged by the generating cell model.

The shipped `sim-ev-*` cells are NREL BLAST-Lite's `Nca_Gr_Panasonic3Ah_Battery`
(degradation_scalar = 1) used as an EV: drives, workday V2G steps, home charging, rest, and a
reference test every 14 days. This script makes another such cell with a climate and a V2G
use of your choice, so that a checkpoint can be scored on a cell it has never seen:

    .venv/bin/python validation/make_ev_cell.py --base-c 20 --v2g-hours 3 --out /tmp/ev-20-3.mat
    target/release/v2g eval --checkpoint checkpoints/picnn --cells /tmp/ev-20-3.mat

The daily use is `blast_check.ev_day` (the same script's EV day), or with `--park-soc S` a
cell parked at S all day (a storage test with the same capacity checks, in the same layout,
for training beside the EV cells); every 14th day is a
reference test: a 2 A charge to full, a rest, a 1 A reference discharge to empty (its
capacity is the cell model's capacity that day), a rest and a recharge to 0.85 (a parked cell
returns to S the next morning at 0.22 C). Currents are
C-rate × the cell's current capacity; NASA's sign convention (positive when discharging).
The cell temperature is the ambient (these currents heat an 18650 by well under 1 K).
Voltages are a stand-in (a straight line from 3.2 V empty to 4.2 V full): v2g does not read
them. By default a reference discharge reads the cell model's capacity exactly; the shipped
sim-ev cells read more from a warmer cell (1.7e-4 to 2.0e-4 of Q₀ per K, see
`reading_check.py`), which `--reading-per-k` imitates: the discharge then lasts
capacity·(1 + β·(T − 25 °C)) / 1 A, T the ambient at its middle. The cell is simulated: say
so wherever results on it are shown.
"""

import argparse
import datetime
import struct
import zlib

import numpy as np
from blast_check import CELL_MODEL, DAY, ambient, ev_day, new_cell

REFERENCE_EVERY_DAYS = 14
START = datetime.datetime(2014, 1, 1)  # the shipped cells' first day
# The shipped sim-ev cells' 1 A discharge capacity when fresh, Ah (2.72-2.74); reference
# charges at 2 A and discharges at 1 A, scaled with --capacity-ah for another cell.
FRESH_CAPACITY_AH = 2.73
CHARGE_A, REFERENCE_A = 2.0, 1.0


# A minimal MAT v5 writer in the layout of the shipped cells: doubles, UTF-8 char arrays and
# structs, payloads of up to 4 bytes in the small-element form, the variable zlib-compressed.
MI_INT8, MI_INT32, MI_UINT32, MI_DOUBLE, MI_MATRIX, MI_COMPRESSED, MI_UTF8 = 1, 5, 6, 9, 14, 15, 16
MX_STRUCT, MX_CHAR, MX_DOUBLE = 2, 4, 6


def element(kind, payload):
    if 0 < len(payload) <= 4 and kind not in (MI_MATRIX, MI_COMPRESSED):
        return struct.pack("<HH", kind, len(payload)) + payload.ljust(4, b"\0")
    pad = 0 if kind == MI_COMPRESSED else (-len(payload)) % 8
    return struct.pack("<II", kind, len(payload)) + payload + b"\0" * pad


def matrix(mx_class, dims, name, body):
    flags = element(MI_UINT32, struct.pack("<II", mx_class, 0))
    shape = element(MI_INT32, struct.pack(f"<{len(dims)}i", *dims))
    return element(MI_MATRIX, flags + shape + element(MI_INT8, name.encode()) + body)


def encode(value, name=""):
    if isinstance(value, str):
        return matrix(MX_CHAR, (1, len(value)), name, element(MI_UTF8, value.encode()))
    if isinstance(value, dict):
        return struct_array([value], name)
    if isinstance(value, list):
        return struct_array(value, name)
    values = np.asarray(value, dtype="<f8").ravel()
    return matrix(MX_DOUBLE, (1, len(values)), name, element(MI_DOUBLE, values.tobytes()))


def struct_array(items, name):
    fields = list(items[0])
    length = max(len(f) for f in fields) + 1
    names = b"".join(f.encode().ljust(length, b"\0") for f in fields)
    body = element(MI_INT32, struct.pack("<i", length)) + element(MI_INT8, names)
    body += b"".join(encode(item[f]) for item in items for f in fields)
    return matrix(MX_STRUCT, (1, len(items)), name, body)


def write_mat(path, name, value):
    text = b"MATLAB 5.0 MAT-file, written by v2g's validation/make_ev_cell.py"
    header = text.ljust(116, b" ") + b"\0" * 8 + struct.pack("<H", 0x0100) + b"IM"
    with open(path, "wb") as out:
        out.write(header)
        out.write(element(MI_COMPRESSED, zlib.compress(encode(value, name))))


def reference_day(day, base_c, soc_start, capacity_ah, scale, reading_per_k):
    """Breakpoints (s from midnight, soc) of a reference test day and its step labels."""
    h = 3600.0
    charge_end = 9 * h + (1 - soc_start) * capacity_ah / (CHARGE_A * scale) * h
    discharge_start = charge_end + 0.5 * h
    duration = capacity_ah / (REFERENCE_A * scale) * h
    middle_c = ambient(day, base_c, discharge_start + 0.5 * duration)
    discharge_end = discharge_start + duration * (1 + reading_per_k * (middle_c - 25.0))
    recharge_start = discharge_end + 0.5 * h
    recharge_end = recharge_start + 0.85 / 0.22 * h
    t = [0.0, 9 * h, charge_end, discharge_start, discharge_end, recharge_start, recharge_end, DAY]
    s = [soc_start, soc_start, 1.0, 1.0, 0.0, 0.0, 0.85, 0.85]
    labels = [
        ("R", "rest (random walk)"),
        ("C", "reference charge"),
        ("R", "rest post reference charge"),
        ("D", "reference discharge"),
        ("R", "rest post reference discharge"),
        ("C", "charge (random walk)"),
        ("R", "rest (random walk)"),
    ]
    return np.array(t), np.array(s), labels


def parked_day(soc_start, park_soc):
    """Breakpoints (s from midnight, soc) of a parked day: to `park_soc` at 0.22 C from 09:00
    (at least a minute, so that no two breakpoints share a time), then rest."""
    h = 3600.0
    move = max(60.0, abs(park_soc - soc_start) / 0.22 * h)
    return np.array([0.0, 9 * h, 9 * h + move, DAY]), np.array([soc_start, soc_start, park_soc, park_soc])


def segment_label(dsoc):
    if dsoc > 0:
        return ("C", "charge (random walk)")
    if dsoc < 0:
        return ("D", "discharge (random walk)")
    return ("R", "rest (random walk)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base-c", type=float, required=True, help="base ambient, °C")
    parser.add_argument("--v2g-hours", type=float, required=True, help="V2G hours per workday")
    parser.add_argument("--days", type=int, default=730, help="the last reference test is on the last multiple of 14")
    parser.add_argument("--seed", type=int, default=303)
    parser.add_argument("--model", default=CELL_MODEL, help="BLAST-Lite cell model class")
    parser.add_argument("--capacity-ah", type=float, default=FRESH_CAPACITY_AH,
                        help="the fresh cell's reference capacity (reference currents scale with it)")
    parser.add_argument("--reading-per-k", type=float, default=0.0,
                        help="how much more a reference discharge reads per K above 25 °C, "
                             "fraction of the capacity (the shipped sim-ev cells: about 1.8e-4)")
    parser.add_argument("--park-soc", type=float, default=None, metavar="S",
                        help="park the cell at state of charge S between the capacity checks instead "
                             "of using it as an EV (needs --v2g-hours 0)")
    parser.add_argument("--out", required=True, help="the .mat file to write")
    args = parser.parse_args()
    if args.park_soc is not None and not (0.0 <= args.park_soc <= 1.0 and args.v2g_hours == 0):
        parser.error(f"--park-soc {args.park_soc}: a state of charge 0 to 1, with --v2g-hours 0")

    cell = new_cell(args.model)
    scale = args.capacity_ah / FRESH_CAPACITY_AH
    rng = np.random.default_rng(args.seed)
    steps = []
    soc = 0.85
    last_reference = args.days // REFERENCE_EVERY_DAYS * REFERENCE_EVERY_DAYS
    for day in range(last_reference + 1):
        capacity = args.capacity_ah * float(cell.outputs["q"][-1])
        if day % REFERENCE_EVERY_DAYS == 0:
            t, s, labels = reference_day(day, args.base_c, soc, capacity, scale, args.reading_per_k)
        else:
            t, s = parked_day(soc, args.park_soc) if args.park_soc is not None else \
                ev_day(day, args.base_c, args.v2g_hours, rng, soc)[:2]
            labels = [segment_label(b - a) for a, b in zip(s[:-1], s[1:])]
        for k, (t0, t1) in enumerate(zip(t[:-1], t[1:])):
            if t1 <= t0:
                continue
            kind, comment = labels[k]
            if day == last_reference and comment == "charge (random walk)":
                break  # the file ends with the last reference test
            rate = (s[k + 1] - s[k]) / ((t1 - t0) / 3600.0)  # soc per hour
            current = -rate * capacity  # NASA: positive when discharging
            if comment == "reference discharge":
                current = REFERENCE_A * scale  # its length, not its current, carries the reading
            spacing = 2.0 if comment == "reference discharge" else (450.0 if kind == "R" else 300.0)
            rel = np.arange(0.0, t1 - t0, spacing)
            rel = np.append(rel, t1 - t0)
            soc_samples = s[k] + rate * rel / 3600.0
            steps.append(
                {
                    "type": kind,
                    "comment": comment,
                    "relativeTime": rel,
                    # Absolute times from the breakpoints, so a step ends where the next begins.
                    "time": np.append(day * DAY + t0 + rel[:-1], day * DAY + t1),
                    "current": np.full(len(rel), current),
                    "voltage": 3.2 + np.clip(soc_samples, 0.0, 1.0),
                    "temperature": ambient(day, args.base_c, t0 + rel),
                    "date": (START + datetime.timedelta(seconds=day * DAY + t0)).strftime("%d-%b-%Y %H:%M:%S"),
                }
            )
        cell.update_battery_state(day * DAY + t, s, ambient(day, args.base_c, t))
        soc = s[-1]

    fields = ("comment", "type", "relativeTime", "time", "current", "voltage", "temperature", "date")
    data = {
        "procedure": ("storage at one state of charge, periodic reference tests (simulated)"
                      if args.park_soc is not None else
                      "EV use: daily drives, workday parking with V2G steps, home charging, periodic reference tests (simulated)"),
        "description": (
            (f"Simulated parked cell ({args.model}, BLAST-Lite ageing x1.0) at state of charge "
             f"{args.park_soc}, base ambient {args.base_c} C, reference test every "
             if args.park_soc is not None else
             f"Simulated EV-usage cell ({args.model}, BLAST-Lite ageing x1.0), base ambient "
             f"{args.base_c} C, {args.v2g_hours} h/day of V2G steps on workdays, reference test every ")
            + f"{REFERENCE_EVERY_DAYS} days; reference reading {args.reading_per_k:g} per K; seed {args.seed}"
        ),
        "step": [{k: step[k] for k in fields} for step in steps],
    }
    write_mat(args.out, "data", data)
    print(f"{args.out}: {len(steps)} steps, final relative capacity {float(cell.outputs['q'][-1]):.4f}")


if __name__ == "__main__":
    main()
