"""v2g from Python: the V2G scheduler and its battery-degradation model, built from the Rust
crate.

>>> import v2g
>>> model = v2g.Model.load("checkpoints/picnn")
>>> result = model.schedule("configs/session.toml", rho=0.5)
>>> result["objective_eur"], result["power_kw"][:4]

Every call runs in Rust without holding the GIL, so schedules of one ``Model`` may run from
several Python threads at once. Bad input raises ``ValueError`` with the message the CLI
prints (file, field, value and the fix); a session whose target cannot be reached raises
``InfeasibleSession``; a fault of v2g itself raises ``RuntimeError``.
"""

from __future__ import annotations

import csv
import io
import json
import os
import warnings
from collections.abc import Mapping
from typing import Any, Optional, Sequence, Union

import numpy as np

from ._v2g import FLEET_COLUMNS as _FLEET_COLUMNS
from ._v2g import InfeasibleSession
from ._v2g import Model as _NativeModel
from ._v2g import cycle_law as _native_cycle_law
from ._v2g import rate_law as _native_rate_law
from ._v2g import storage_law as _native_storage_law

__all__ = ["Model", "InfeasibleSession", "V2GWarning", "FLEET_COLUMNS", "storage_law", "cycle_law", "rate_law"]

#: The columns a fleet's sessions table may have (``id`` is required).
FLEET_COLUMNS: tuple[str, ...] = tuple(_FLEET_COLUMNS)

SessionLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]


class V2GWarning(UserWarning):
    """A session condition outside the model's training range (age, temperature, C-rate,
    throughput): the CLI's ``warning:`` lines. Pass ``strict=True`` to make it an error."""


def _session_arg(session: SessionLike) -> tuple[str, str]:
    if isinstance(session, Mapping):
        return "dict", json.dumps(dict(session), allow_nan=True)
    if isinstance(session, (str, os.PathLike)):
        return "path", os.fspath(session)
    raise TypeError(
        f"session: expected a path to a session TOML file or a dict of its keys, got {type(session).__name__}"
    )


def _float_buffer(values: np.ndarray) -> bytes:
    return np.ascontiguousarray(values, dtype=np.float64).tobytes()


def _csv_of_rows(rows: Sequence[Mapping[str, Any]]) -> str:
    columns: list[str] = []
    for row in rows:
        if not isinstance(row, Mapping):
            raise TypeError(f"sessions: expected dicts, got {type(row).__name__}")
        columns.extend(k for k in row if k not in columns)
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    return out.getvalue()


def _table_csv(table: Any) -> Optional[tuple[bytes, str]]:
    """A pandas or polars DataFrame or a CSV path as CSV bytes, with "polars" for a polars
    table and "pandas" otherwise; None for anything else."""
    module = type(table).__module__.split(".")[0]
    if module == "polars":
        return table.write_csv().encode(), "polars"
    if module == "pandas":
        return table.to_csv(index=False).encode(), "pandas"
    if isinstance(table, (str, os.PathLike)):
        with open(table, "rb") as f:
            return f.read(), "pandas"
    return None


def _sessions_csv(sessions: Any) -> tuple[bytes, str]:
    """The sessions as CSV bytes, and the kind of table to return ("polars" or "pandas")."""
    table = _table_csv(sessions)
    if table is not None:
        return table
    if isinstance(sessions, Sequence):
        return _csv_of_rows(sessions).encode(), "pandas"
    raise TypeError(
        "sessions: expected a pandas or polars DataFrame, a list of dicts or a CSV path, "
        f"got {type(sessions).__name__}"
    )


def _fitted_law(native: Any, tests: Any, *args: Any) -> dict[str, Any]:
    """The JSON of `native` (a law fit or replay of the binding) on an ageing-test table,
    with `args` after the table."""
    table = _table_csv(tests)
    if table is None:
        raise TypeError(
            f"tests: expected a pandas or polars DataFrame or a CSV path, got {type(tests).__name__}"
        )
    label = os.fspath(tests) if isinstance(tests, (str, os.PathLike)) else "tests"
    return json.loads(native(label, table[0], *args))


def storage_law(tests: Any) -> dict[str, Any]:
    """The calendar part's growth with the state of charge from a cell's storage tests, as
    ``v2g storage-law --json`` gives it (without the file name): ``checks`` (rows) and
    ``laws``, one per storage temperature, each with ``celsius``, ``p`` (fade ∝ tᵖ),
    ``ln_k_slope`` (d ln K / d soc), ``calendar_soc_exponent`` (k, the value of the training
    configuration's ``[model] calendar_soc_exponent``), ``calendar_age_exponent`` (p − 1, its
    ``[model] calendar_age_exponent``) and ``levels`` (per state of charge:
    ``soc``, ``checks``, ``last_days``, ``last_loss``, ``ln_k``, ``off_line``).

    ``tests`` is a CSV path or a pandas or polars DataFrame with one row per capacity check
    and the columns ``soc``, ``days``, ``relative_capacity`` (÷ the cell's first check) and
    optionally ``celsius``. A bad row raises ``ValueError`` naming the row, the column and
    the fix."""
    return _fitted_law(_native_storage_law, tests)


def cycle_law(tests: Any) -> dict[str, Any]:
    """The window term's depth law and the cycling part's throughput law from a cell's
    cycle-ageing tests, as ``v2g cycle-law --json`` gives it (without the file name):
    ``checks`` (rows) and ``laws``, one per test temperature, each with ``celsius``, ``p``
    (fade ∝ EFCᵖ), ``ln_f_slope`` (d ln F / d ln depth), ``depth_exponent`` (γ = 1 +
    ln_f_slope / p, the ``exponent`` of the training configuration's ``[model] depth_law``),
    ``efc_exponent`` (p − 1, its ``[model] efc_exponent``) and ``levels`` (per depth:
    ``depth``, ``checks``, ``last_efc``, ``last_loss``, ``ln_f``, ``off_line``, ``own_p``).

    ``tests`` is a CSV path or a pandas or polars DataFrame with one row per capacity check
    and the columns ``depth`` (of discharge, per unit), ``efc`` (equivalent full cycles),
    ``relative_capacity`` (÷ the cell's first check) and optionally ``celsius`` and
    ``calendar_loss`` (a stored control's loss on the check's day, taken off). A bad row
    raises ``ValueError`` naming the row, the column and the fix."""
    return _fitted_law(_native_cycle_law, tests)


def rate_law(tests: Any) -> dict[str, Any]:
    """Whether the cycling wear per charge moved grows with the C-rate, from a cell's cycle
    tests over C-rates at one depth, as ``v2g rate-law --json`` gives it (without the file
    name): ``checks`` (rows) and ``laws``, one per test temperature, each with ``celsius``,
    ``p`` (fade ∝ EFCᵖ), ``ln_f_slope`` (d ln F / d ln C), ``rate_exponent`` (m = ln_f_slope
    / p: the wear per EFC ∝ C^m; below 0.1 in size the training configuration's ``[laws]
    rate_tests`` sets ``[model] flat_rate_law``) and ``levels`` (per C-rate: ``c_rate``,
    ``checks``, ``last_efc``, ``last_loss``, ``ln_f``, ``off_line``, ``own_p``).

    ``tests`` is a CSV path or a pandas or polars DataFrame with one row per capacity check
    and the columns ``c_rate`` (per h), ``efc``, ``relative_capacity`` and optionally
    ``celsius`` and ``calendar_loss``. A bad row raises ``ValueError`` naming the row, the
    column and the fix."""
    return _fitted_law(_native_rate_law, tests)


class Model:
    """A trained fade-rate model (a checkpoint folder written by ``v2g train``)."""

    def __init__(self, native: _NativeModel):
        self._native = native

    @classmethod
    def load(cls, checkpoint_dir: Union[str, "os.PathLike[str]"]) -> "Model":
        """Loads a checkpoint folder; raises ``ValueError`` naming the file when it is
        missing, incomplete or from another model version."""
        return cls(_NativeModel.load(os.fspath(checkpoint_dir)))

    @property
    def checkpoint_dir(self) -> str:
        return os.fspath(self._native.checkpoint_dir)

    @property
    def inputs(self) -> tuple[str, ...]:
        """The model's inputs: age and temperature, then ``efc`` and ``soc`` where it takes
        them, then the C-rate."""
        return ("age_days", "temperature_c", *self._native.optional_inputs, "c_rate")

    def rate_parts(
        self, age_days: Any, temperature_c: Any, c_rate: Any, **other_inputs: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """The calendar part r_cal and the cycling part r_cyc of the relative capacity-fade
        rate (fraction of the initial capacity per hour), broadcast over the inputs.

        ``age_days`` (days since the first reference), ``temperature_c`` (°C) and
        ``c_rate`` (1/h, + = charging) are numbers or arrays; ``other_inputs`` are ``efc``
        (equivalent full cycles so far, required when the model uses throughput), ``soc``
        (state of charge of the calendar part, default 0.5) and ``history_temperature_c``
        (the mean temperature lived at so far, °C, for a model with that input; default
        ``temperature_c``)."""
        unknown = sorted(set(other_inputs) - {"efc", "soc", "history_temperature_c"})
        if unknown:
            raise ValueError(
                f"rates: unknown input {unknown[0]!r}; this model takes {', '.join(self.inputs)}"
            )
        names = ["age_days", "temperature_c", "c_rate", *other_inputs]
        arrays = np.broadcast_arrays(
            *(np.asarray(v, dtype=np.float64) for v in (age_days, temperature_c, c_rate, *other_inputs.values()))
        )
        shape = arrays[0].shape
        flat = {n: _float_buffer(a.reshape(-1)) for n, a in zip(names, arrays)}
        calendar, cycling = self._native.rate_parts(
            flat["age_days"],
            flat["temperature_c"],
            flat["c_rate"],
            efc=flat.get("efc"),
            soc=flat.get("soc"),
            history_temperature_c=flat.get("history_temperature_c"),
        )
        return (
            np.frombuffer(calendar, dtype=np.float64).reshape(shape).copy(),
            np.frombuffer(cycling, dtype=np.float64).reshape(shape).copy(),
        )

    def rates(self, age_days: Any, temperature_c: Any, c_rate: Any, **other_inputs: Any) -> np.ndarray:
        """The relative capacity-fade rate r = r_cal + r_cyc (fraction of the initial
        capacity per hour); inputs as for :meth:`rate_parts`."""
        calendar, cycling = self.rate_parts(age_days, temperature_c, c_rate, **other_inputs)
        return calendar + cycling

    def schedule(
        self,
        session: SessionLike,
        rho: Optional[float] = None,
        method: str = "pgd",
        *,
        algorithm: str = "newton",
        strict: bool = False,
    ) -> dict[str, Any]:
        """Solves one session; returns the dict ``v2g schedule --json`` prints.

        ``session`` is a session TOML path or a dict of its keys (tables as nested dicts;
        relative data paths are relative to the working folder, as for the CLI). ``rho``
        overrides the session's ρ. ``method`` is ``"pgd"``, ``"conic"`` (the exact cone
        program with its dual bound) or ``"both"``; ``algorithm`` is ``"newton"`` or
        ``"fista"``. Conditions outside the training range give a :class:`V2GWarning`, or
        with ``strict`` a ``ValueError``."""
        kind, text = _session_arg(session)
        result = json.loads(
            self._native.schedule(
                kind, text, rho=rho, method_name=method, algorithm_name=algorithm, strict=strict
            )
        )
        for message in result.get("warnings", []):
            warnings.warn(message, V2GWarning, stacklevel=2)
        return result

    def fleet(
        self,
        sessions: Any,
        base_session: SessionLike,
        *,
        algorithm: str = "newton",
        threads: Optional[int] = None,
    ) -> Any:
        """Schedules every session of a fleet, as ``v2g fleet`` does; returns a DataFrame with
        the ``results.csv`` columns (without its TOTAL row), one row per session.

        ``sessions`` is a pandas or polars DataFrame, a list of dicts or a CSV path, with the
        columns of :data:`FLEET_COLUMNS`; missing columns and empty cells take the base
        session's values. A bad row never stops the others: its ``status`` is ``invalid``,
        ``infeasible`` or ``error`` and ``reason`` says why. A polars table gives a polars
        result, anything else a pandas one. ``threads`` caps the cores used (all when None).
        """
        data, flavour = _sessions_csv(sessions)
        kind, text = _session_arg(base_session)
        columns = self._native.fleet(data, kind, text, algorithm_name=algorithm, threads=threads)
        if flavour == "polars":
            import polars

            return polars.DataFrame(dict(columns))
        try:
            import pandas
        except ImportError as e:
            raise ImportError("fleet: the result is a pandas DataFrame: pip install pandas") from e
        return pandas.DataFrame(dict(columns))

    def storage_tests(self, tests: Any, celsius: Optional[float] = None) -> dict[str, Any]:
        """The cell's storage tests replayed through the model's calendar part, as the
        ``model`` of ``v2g storage-law --checkpoint --json``: per test temperature and state of
        charge, at its last check, ``tests_loss``, ``model_loss`` and their ``ratio``, and the
        model's ``power_laws``. ``tests`` is what :func:`storage_law` takes; ``celsius`` is the
        tests' temperature for a table without a ``celsius`` column."""
        return _fitted_law(self._native.storage_tests, tests, celsius)

    def cycle_tests(
        self, tests: Any, c_rate: float, celsius: Optional[float] = None
    ) -> dict[str, Any]:
        """The cell's cycle-ageing tests, run without rest at ``c_rate`` (per h), replayed
        through the model's cycling part, as the ``model`` of ``v2g cycle-law --checkpoint
        --c-rate C --json``: per depth at its last check, ``tests_loss``, ``model_loss`` and
        their ``ratio``. ``tests`` is what :func:`cycle_law` takes; ``celsius`` is the tests'
        temperature for a table without a ``celsius`` column."""
        return _fitted_law(self._native.cycle_tests, tests, c_rate, celsius)

    def export(self) -> dict[str, Any]:
        """The weights and normalisation, as ``v2g export`` writes them."""
        return json.loads(self._native.export())

    def __repr__(self) -> str:
        return repr(self._native)
