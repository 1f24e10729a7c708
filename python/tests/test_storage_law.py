"""v2g.storage_law against `v2g storage-law --json` on the shipped storage tests."""

import json

import pandas as pd
import polars as pl
import pytest

import v2g
from conftest import REPO, run_cli

SHIPPED = REPO / "data/storage/sim-storage-nca-25c.csv"


def test_a_path_and_both_dataframes_give_the_cli_json(v2g_bin):
    done = run_cli(v2g_bin, "storage-law", "--tests", str(SHIPPED), "--json")
    assert done.returncode == 0, done.stderr
    cli = json.loads(done.stdout)
    assert cli.pop("tests") == str(SHIPPED)
    for tests in (SHIPPED, str(SHIPPED), pd.read_csv(SHIPPED), pl.read_csv(SHIPPED)):
        assert v2g.storage_law(tests) == cli
    law = cli["laws"][0]
    assert law["calendar_soc_exponent"] == pytest.approx(2.335, abs=5e-4)
    assert law["calendar_age_exponent"] == pytest.approx(law["p"] - 1.0, abs=1e-12)
    assert [level["soc"] for level in law["levels"]] == [0.2, 0.35, 0.5, 0.65, 0.8, 0.95]


def test_a_bad_row_is_a_value_error_with_the_cli_message():
    tests = pd.read_csv(SHIPPED)
    tests.loc[3, "soc"] = 35.0
    with pytest.raises(ValueError, match=r"tests: row 5: `soc` = 35: a state of charge per unit"):
        v2g.storage_law(tests)
    with pytest.raises(TypeError, match="expected a pandas or polars DataFrame or a CSV path"):
        v2g.storage_law([1, 2, 3])


def test_a_model_replays_the_tests_as_the_cli_does(v2g_bin, model, checkpoint):
    done = run_cli(
        v2g_bin, "storage-law", "--tests", str(SHIPPED), "--checkpoint", str(checkpoint), "--json"
    )
    assert done.returncode == 0, done.stderr
    cli = json.loads(done.stdout)["model"]
    for tests in (SHIPPED, pd.read_csv(SHIPPED)):
        replay = model.storage_tests(tests)
        assert replay["laws"] == cli["laws"]
        assert replay["power_laws"] == cli["power_laws"]
    levels = cli["laws"][0]["levels"]
    assert [level["level"] for level in levels] == [0.2, 0.35, 0.5, 0.65, 0.8, 0.95]
    assert all(level["ratio"] == level["model_loss"] / level["tests_loss"] for level in levels)
    with pytest.raises(ValueError, match=r"celsius \(--celsius\) = 30: the table gives each check's temperature"):
        model.storage_tests(SHIPPED, celsius=30.0)
    without = pd.read_csv(SHIPPED).drop(columns=["celsius"])
    with pytest.raises(ValueError, match="tests: no celsius column"):
        model.storage_tests(without)
    assert model.storage_tests(without, celsius=25.0)["laws"] == cli["laws"]
