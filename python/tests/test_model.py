"""The Python API against the CLI on the same checkpoint: schedules, fleets, rates, export
and errors."""

import json
import threading
import tomllib

import numpy as np
import pandas as pd
import polars as pl
import pytest

import v2g
from conftest import REPO, run_cli


def default_session() -> dict:
    with open(REPO / "configs/session.toml", "rb") as f:
        return tomllib.load(f)


def cli_json(v2g_bin, checkpoint, tmp_path, *args):
    done = run_cli(
        v2g_bin, *args, "--checkpoint", str(checkpoint), "--json", "--out", str(tmp_path / "out")
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.mark.parametrize("method", ["pgd", "both"])
def test_schedule_is_the_cli_json(model, v2g_bin, checkpoint, tmp_path, method):
    cli = cli_json(v2g_bin, checkpoint, tmp_path, "schedule", "--method", method, "--rho", "0.3")
    for session in ("configs/session.toml", default_session()):
        ours = model.schedule(session, rho=0.3, method=method)
        assert set(ours) == set(cli)
        assert ours["objective_eur"] == cli["objective_eur"]
        assert ours["power_kw"] == cli["power_kw"]
        for key in ("lower_bound_eur", "gap_rel", "conic_objective_eur"):
            assert ours[key] == cli[key]


def test_fleet_is_the_cli_results(model, v2g_bin, checkpoint, tmp_path):
    out = tmp_path / "results.csv"
    done = run_cli(
        v2g_bin, "fleet", "--checkpoint", str(checkpoint),
        "--sessions", "configs/fleet-sessions.csv", "--out", str(out),
    )
    assert done.returncode == 0, done.stderr
    cli = pd.read_csv(out, keep_default_na=False, na_values=[""]).iloc[:-1]  # without TOTAL
    text = pd.read_csv(REPO / "configs/fleet-sessions.csv", dtype=str, keep_default_na=False)
    tables = {
        "pandas": model.fleet(text, "configs/session.toml"),
        "polars": model.fleet(
            pl.read_csv(REPO / "configs/fleet-sessions.csv", infer_schema_length=0),
            default_session(),
        ).to_pandas(),
        "dicts": model.fleet(text.to_dict("records"), "configs/session.toml"),
        "path": model.fleet(REPO / "configs/fleet-sessions.csv", "configs/session.toml", threads=1),
    }
    for name, ours in tables.items():
        assert list(ours.columns) == list(cli.columns), name
        assert list(ours["status"]) == list(cli["status"]), name
        np.testing.assert_array_equal(
            ours["objective_eur"].to_numpy(float), cli["objective_eur"].to_numpy(float), err_msg=name
        )
    assert set(cli["status"]) == {"ok", "infeasible", "invalid"}


def test_polars_in_polars_out(model):
    frame = pl.DataFrame({"id": ["a", "b"], "rho": [0.0, 1.0]})
    assert isinstance(model.fleet(frame, "configs/session.toml"), pl.DataFrame)


def test_rates_match_the_cli_and_broadcast(model, v2g_bin, checkpoint, tmp_path):
    cli = cli_json(
        v2g_bin, checkpoint, tmp_path,
        "rates", "--age-days", "365", "--efc", "250", "--celsius", "25",
    )
    c = np.array([row["c_rate"] for row in cli["rows"]])
    calendar, cycling = model.rate_parts(365, 25, c, efc=250)
    np.testing.assert_array_equal(calendar, [row["calendar_per_h"] for row in cli["rows"]])
    np.testing.assert_array_equal(cycling, [row["cycling_per_h"] for row in cli["rows"]])
    np.testing.assert_array_equal(model.rates(365, 25, c, efc=250), calendar + cycling)
    grid = model.rates(np.array([30.0, 365.0]), 25, c[:, None], efc=np.array([20.0, 250.0]))
    assert grid.shape == (len(c), 2)
    _, cycling = model.rate_parts(365, 25, np.linspace(-1.5, 1.5, 61), efc=250)
    assert cycling.min() >= 0 and cycling[30] == 0


def test_rates_read_the_history_temperature_as_the_cli_does(model, v2g_bin, checkpoint, tmp_path):
    assert "history_temperature_c" in model.inputs
    cli = cli_json(
        v2g_bin, checkpoint, tmp_path, "rates", "--age-days", "365", "--efc", "250",
        "--celsius", "25", "--history-celsius", "10",
    )
    c = np.array([row["c_rate"] for row in cli["rows"]])
    calendar, _ = model.rate_parts(365, 25, c, efc=250, history_temperature_c=10)
    np.testing.assert_array_equal(calendar, [row["calendar_per_h"] for row in cli["rows"]])
    # A battery that lived warmer ages slower now, by the model's e^(h·ΔT).
    cool, warm = model.rate_parts(365, 25, 0.0, efc=250, history_temperature_c=np.array([10.0, 20.0]))[0]
    h = cli["power_laws"]["calendar_history_per_kelvin"]
    assert h < 0 and np.isclose(np.log(warm / cool) / 10, h, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="history_temperature_c"):
        model.rate_parts(365, 25, 0.0, efc=250, history_temperature_c=200)


def test_export_is_the_cli_file(model, v2g_bin, checkpoint, tmp_path):
    out = tmp_path / "weights.json"
    done = run_cli(v2g_bin, "export", "--checkpoint", str(checkpoint), "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert model.export() == json.loads(out.read_text())


def test_bad_input_raises_value_error_with_the_cli_message(model, v2g_bin, checkpoint, tmp_path):
    path = tmp_path / "session.toml"
    path.write_text((REPO / "configs/session.toml").read_text().replace("rho = 0.5", "rho = 1.5"))
    done = run_cli(v2g_bin, "schedule", "--checkpoint", str(checkpoint), "--session", str(path))
    assert done.returncode == 2
    with pytest.raises(ValueError) as raised:
        model.schedule(path)
    assert str(raised.value) in done.stderr
    assert "`rho` = 1.5" in str(raised.value)
    with pytest.raises(ValueError, match="unknown field `p_max`"):
        model.schedule({**default_session(), "p_max": 11})
    with pytest.raises(ValueError, match="efc"):
        model.rates(365, 25, 0.5)
    with pytest.raises(ValueError, match="unknown input 'pressure'"):
        model.rates(365, 25, 0.5, efc=250, pressure=1)
    with pytest.raises(ValueError, match=r"age_days\[1\]"):
        model.rates([365, -1], 25, 0.5, efc=250)
    with pytest.raises(ValueError, match="method"):
        model.schedule("configs/session.toml", method="fast")
    with pytest.raises(ValueError, match="no such checkpoint folder"):
        v2g.Model.load(tmp_path / "nowhere")
    with pytest.raises(ValueError, match="unknown column `colour`") as raised:
        model.fleet([{"id": "a", "colour": "red"}], "configs/session.toml")
    assert str(raised.value).endswith(", ".join(v2g.FLEET_COLUMNS))


def test_infeasible_session_carries_the_reachable_range(model):
    session = {**default_session(), "e_des": 0.9, "p_max_kw": 1}
    with pytest.raises(v2g.InfeasibleSession) as raised:
        model.schedule(session)
    low, high = raised.value.reachable
    assert 0.2 <= low < high < 0.88
    assert isinstance(raised.value, ValueError)
    assert "reachable range" in str(raised.value)


def test_bad_fleet_rows_and_a_bad_base_session(model):
    rows = [{"id": "good"}, {"id": "bad", "e0": 1.4}, {"id": "far", "e_des": 0.9, "p_max_kw": 1}]
    out = model.fleet(rows, "configs/session.toml")
    assert list(out["status"]) == ["ok", "invalid", "infeasible"]
    assert "`e0` = 1.4" in out["reason"][1]
    with pytest.raises(ValueError, match="`p_max_kw` = -3"):
        model.fleet(rows, {**default_session(), "p_max_kw": -3})


def test_the_state_of_health_is_given_or_estimated(model):
    estimated = model.schedule(default_session())
    assert estimated["state_of_health_source"] == "estimated"
    assert 0.5 < estimated["state_of_health"] < 1.0
    given = model.schedule({**default_session(), "soh": estimated["state_of_health"]})
    assert given["state_of_health_source"] == "given"
    assert given["objective_eur"] == estimated["objective_eur"]
    out = model.fleet([{"id": "aged", "soh": 0.8}, {"id": "unknown"}], "configs/session.toml")
    assert list(out["soh_source"]) == ["given", "estimated"]
    assert out["soh"][0] == 0.8
    with pytest.raises(ValueError, match="`soh` = 1.2"):
        model.schedule({**default_session(), "soh": 1.2})


def test_out_of_range_warns_or_fails_with_strict(model):
    old = {**default_session(), "age_days": 5000, "efc": 3000}
    with pytest.warns(v2g.V2GWarning, match="outside the training range"):
        result = model.schedule(old)
    assert result["warnings"]
    with pytest.raises(ValueError, match="strict"):
        model.schedule(old, strict=True)


def test_threads_share_one_model_and_run_without_the_gil(model):
    sessions = [{**default_session(), "rho": r} for r in np.linspace(0, 1, 8)]
    serial = [model.schedule(s)["objective_eur"] for s in sessions]
    parallel = [None] * len(sessions)

    def solve(i):
        parallel[i] = model.schedule(sessions[i])["objective_eur"]

    threads = [threading.Thread(target=solve, args=(i,)) for i in range(len(sessions))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert parallel == serial

    # While a long fleet runs in another thread, this thread keeps executing Python.
    rows = [{"id": f"ev-{i}", "rho": (i % 11) / 10} for i in range(300)]
    worker = threading.Thread(target=model.fleet, args=(rows, "configs/session.toml"))
    ticks = 0
    worker.start()
    while worker.is_alive():
        ticks += 1
    worker.join()
    assert ticks > 10_000
