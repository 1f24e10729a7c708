"""examples/distributed_fleet.py on 2 local Dask worker processes against `v2g fleet` on the
same rows: identical J, statuses and totals; a bad row stays a per-row status."""

import importlib.util
import json
import subprocess
import sys

import numpy as np
import pandas as pd

from conftest import REPO, run_cli

EXAMPLE = REPO / "examples/distributed_fleet.py"


def example_module():
    spec = importlib.util.spec_from_file_location("distributed_fleet", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_200_sessions_on_2_workers_equal_the_cli(v2g_bin, checkpoint, tmp_path):
    example = example_module()
    sessions = example.generate_sessions(200, seed=3)
    sessions.loc[17, "e0"] = 1.4  # a deliberately bad row
    table = tmp_path / "sessions.csv"
    sessions.to_csv(table, index=False)

    out = tmp_path / "distributed"
    done = subprocess.run(
        [
            sys.executable, str(EXAMPLE), "--sessions", str(table), "--workers", "2",
            "--partitions", "5", "--checkpoint", str(checkpoint), "--out", str(out),
        ],
        cwd=REPO, capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert "sessions/s" in done.stdout
    ours = pd.read_parquet(out / "results.parquet")
    totals = json.loads((out / "totals.json").read_text())
    assert totals["workers"] == 2 and totals["partitions"] == 5

    cli_out = tmp_path / "results.csv"
    cli = run_cli(
        v2g_bin, "fleet", "--checkpoint", str(checkpoint), "--sessions", str(table),
        "--out", str(cli_out), "--json",
    )
    assert cli.returncode == 0, cli.stderr
    cli_totals = json.loads(cli.stdout)["totals"]
    rows = pd.read_csv(cli_out, keep_default_na=False, na_values=[""]).iloc[:-1]

    assert list(ours["id"]) == list(rows["id"])
    assert list(ours["status"]) == list(rows["status"])
    np.testing.assert_array_equal(
        ours["objective_eur"].to_numpy(float), rows["objective_eur"].to_numpy(float)
    )
    assert ours.loc[17, "status"] == "invalid" and "`e0` = 1.4" in ours.loc[17, "reason"]
    assert (ours["status"] != "invalid").sum() == 199
    for key in ("sessions", "scheduled", "failed", "v2g_cost_eur", "degradation_cost_eur",
                "idle_degradation_eur", "schedule_wear_eur", "objective_eur"):
        assert totals[key] == cli_totals[key], key
