"""v2g.cycle_law against `v2g cycle-law --json` on the shipped cycle tests."""

import json

import pandas as pd
import polars as pl
import pytest

import v2g
from conftest import REPO, run_cli

SHIPPED = REPO / "data/cycling/sim-cycle-nca-25c.csv"


def test_a_path_and_both_dataframes_give_the_cli_json(v2g_bin):
    done = run_cli(v2g_bin, "cycle-law", "--tests", str(SHIPPED), "--json")
    assert done.returncode == 0, done.stderr
    cli = json.loads(done.stdout)
    assert cli.pop("tests") == str(SHIPPED)
    for tests in (SHIPPED, str(SHIPPED), pd.read_csv(SHIPPED), pl.read_csv(SHIPPED)):
        assert v2g.cycle_law(tests) == cli
    law = cli["laws"][0]
    assert law["depth_exponent"] == pytest.approx(2.454, abs=5e-4)
    assert [level["depth"] for level in law["levels"]] == [0.1, 0.2, 0.4, 0.6, 0.8, 1.0]


def test_a_bad_row_is_a_value_error_with_the_cli_message():
    tests = pd.read_csv(SHIPPED)
    tests.loc[3, "depth"] = 40.0
    with pytest.raises(ValueError, match=r"tests: row 5: `depth` = 40: a depth of discharge per unit"):
        v2g.cycle_law(tests)
    with pytest.raises(TypeError, match="expected a pandas or polars DataFrame or a CSV path"):
        v2g.cycle_law([1, 2, 3])


def test_a_model_replays_the_tests_as_the_cli_does(v2g_bin, model, checkpoint):
    done = run_cli(
        v2g_bin, "cycle-law", "--tests", str(SHIPPED), "--checkpoint", str(checkpoint),
        "--c-rate", "0.5", "--json",
    )
    assert done.returncode == 0, done.stderr
    cli = json.loads(done.stdout)["model"]
    replay = model.cycle_tests(pl.read_csv(SHIPPED), 0.5)
    assert replay["laws"] == cli["laws"]
    assert replay["c_rate"] == 0.5
    assert len(cli["laws"][0]["levels"]) == 6
    with pytest.raises(ValueError, match=r"c_rate \(--c-rate\) = 0"):
        model.cycle_tests(SHIPPED, 0.0)
