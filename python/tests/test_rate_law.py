"""v2g.rate_law against `v2g rate-law --json` on a table of cycle tests over C-rates."""

import io
import json

import pandas as pd
import polars as pl
import pytest

import v2g
from conftest import run_cli

# Two C-rates whose wear per EFC is the same: m = 0, a flat rate law.
FLAT = "c_rate,efc,relative_capacity\n0.5,0,1\n0.5,100,0.99\n0.5,400,0.98\n2,0,1\n2,100,0.99\n2,400,0.98\n"


def test_a_path_and_both_dataframes_give_the_cli_json(v2g_bin, tmp_path):
    table = tmp_path / "rates.csv"
    table.write_text(FLAT)
    done = run_cli(v2g_bin, "rate-law", "--tests", str(table), "--json")
    assert done.returncode == 0, done.stderr
    cli = json.loads(done.stdout)
    assert cli.pop("tests") == str(table)
    for tests in (table, str(table), pd.read_csv(table), pl.read_csv(table)):
        assert v2g.rate_law(tests) == cli
    law = cli["laws"][0]
    assert law["rate_exponent"] == pytest.approx(0.0, abs=1e-12)
    assert [level["c_rate"] for level in law["levels"]] == [0.5, 2.0]


def test_a_bad_row_is_a_value_error_with_the_cli_message():
    tests = pd.read_csv(io.StringIO(FLAT))
    tests.loc[1, "c_rate"] = 0.0
    with pytest.raises(ValueError, match=r"tests: row 3: `c_rate` = 0: the C-rate the cell cycled at"):
        v2g.rate_law(tests)
