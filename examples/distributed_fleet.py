"""Schedule a fleet larger than one machine on Dask distributed.

The sessions table is split into partitions; each Dask worker process loads the checkpoint
once (a worker plugin) and schedules the partitions it is given with ``Model.fleet``; the
client gathers the rows in order and writes ``results.parquet`` and ``totals.json``.

Needs Python ≥ 3.11 (tomllib) and python/requirements-test.txt (dask[distributed], pandas,
pyarrow). Locally (a LocalCluster of worker processes on this machine):

    python examples/distributed_fleet.py --n 100000 --workers 2

On a running cluster (the workers need ``pip install ./python`` and the tariff and
temperature files the base session names, at the same paths):

    python examples/distributed_fleet.py --scheduler tcp://scheduler:8786 --sessions fleet.csv

Rows that cannot be scheduled keep their status (invalid, infeasible, error) and reason and
never fail the job. The sessions-per-second figure counts the scheduling only: cluster
start-up and model loading come before it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import tomllib

import numpy as np
import pandas as pd
from dask.distributed import Client, LocalCluster, WorkerPlugin, get_worker

import v2g

PLUGIN = "v2g-model"


class LoadModel(WorkerPlugin):
    """Loads the checkpoint once per worker process, when the worker starts."""

    name = PLUGIN

    def __init__(self, checkpoint: str):
        self.checkpoint = checkpoint
        self.model = None

    def setup(self, worker):
        self.model = v2g.Model.load(self.checkpoint)


def schedule_partition(sessions: pd.DataFrame, base_session: dict, threads: int) -> pd.DataFrame:
    """One partition through the worker's model (runs on a worker)."""
    model = get_worker().plugins[PLUGIN].model
    return model.fleet(sessions, base_session, threads=threads)


def generate_sessions(n: int, seed: int = 0) -> pd.DataFrame:
    """n plausible sessions in May 2024: arrival 06-11 h, 8-12 h parked, mixed cars and ages."""
    rng = np.random.default_rng(seed)
    day = rng.integers(1, 29, n)
    hour = rng.integers(6, 12, n)
    age = rng.uniform(30, 700, n).round(1)
    return pd.DataFrame(
        {
            "id": [f"ev-{i:07d}" for i in range(n)],
            "start": [f"2024-05-{d:02d}T{h:02d}:00:00Z" for d, h in zip(day, hour)],
            "horizon_h": rng.choice([8.0, 10.0, 12.0], n),
            "e0": rng.uniform(0.3, 0.6, n).round(3),
            "e_des": rng.uniform(0.6, 0.8, n).round(3),
            "capacity_kwh": rng.choice([50.0, 57.5, 64.0, 77.0], n),
            "p_max_kw": rng.choice([7.4, 11.0, 22.0], n),
            "rho": rng.uniform(0, 1, n).round(2),
            "age_days": age,
            "efc": (age * rng.uniform(0.4, 0.7, n)).round(1),
        }
    )


def base_session_dict(path: str) -> dict:
    """The base session as a dict, its data files made absolute (workers may run elsewhere)."""
    with open(path, "rb") as f:
        session = tomllib.load(f)
    for table in ("tariff", "temperature"):
        if "file" in session.get(table, {}):
            session[table]["file"] = os.path.abspath(session[table]["file"])
    return session


def sequential_sum(values) -> float:
    """Row by row, as `v2g fleet` adds its totals (so both give the same bits)."""
    total = 0.0
    for v in values:
        total += v
    return total


def totals(results: pd.DataFrame, seconds: float) -> dict:
    done = results[results["objective_eur"].notna()]
    sums = {
        column: sequential_sum(done[column])
        for column in (
            "v2g_cost_eur",
            "degradation_cost_eur",
            "idle_degradation_eur",
            "schedule_wear_eur",
            "objective_eur",
        )
    }
    return {
        "sessions": len(results),
        "scheduled": len(done),
        "failed": len(results) - len(done),
        **sums,
        "seconds": seconds,
        "sessions_per_second": len(results) / seconds,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--sessions", help="sessions CSV (the `v2g fleet` columns)")
    source.add_argument("--n", type=int, default=10_000, help="generate this many sessions")
    parser.add_argument("--seed", type=int, default=0, help="seed of the generated sessions")
    parser.add_argument("--checkpoint", default="checkpoints/picnn")
    parser.add_argument("--session", default="configs/session.toml", help="base session")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler")
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    parser.add_argument("--threads", type=int, default=1, help="cores per worker process")
    parser.add_argument("--partitions", type=int, help="default: 4 per worker")
    parser.add_argument("--out", default="out/distributed")
    args = parser.parse_args()

    if args.sessions:
        sessions = pd.read_csv(args.sessions, dtype=str, keep_default_na=False)
    else:
        sessions = generate_sessions(args.n, args.seed)
    base = base_session_dict(args.session)
    checkpoint = os.path.abspath(args.checkpoint)
    # Fail here, once, on a bad checkpoint or base session rather than in every task.
    v2g.Model.load(checkpoint).fleet(sessions.head(0), base)

    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    workers = len(client.scheduler_info(n_workers=-1)["workers"])
    client.register_plugin(LoadModel(checkpoint))

    parts = args.partitions or 4 * workers
    bounds = np.linspace(0, len(sessions), parts + 1).astype(int)
    chunks = [sessions.iloc[a:b] for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    clock = time.perf_counter()
    futures = client.map(
        schedule_partition, chunks, base_session=base, threads=args.threads, pure=False
    )
    results = pd.concat(client.gather(futures), ignore_index=True)
    seconds = time.perf_counter() - clock
    client.close()

    os.makedirs(args.out, exist_ok=True)
    results.to_parquet(os.path.join(args.out, "results.parquet"), index=False)
    summary = totals(results, seconds)
    summary.update(workers=workers, threads_per_worker=args.threads, partitions=len(chunks))
    with open(os.path.join(args.out, "totals.json"), "w") as f:
        json.dump(summary, f, indent=2)
    print(
        f"{summary['scheduled']} of {summary['sessions']} sessions scheduled on {workers} "
        f"worker(s) x {args.threads} thread(s) in {seconds:.2f} s: "
        f"{summary['sessions_per_second']:.0f} sessions/s; objective {summary['objective_eur']:.2f} EUR; "
        f"results.parquet and totals.json in {args.out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
