//! Python bindings of v2g: a thin layer over the library (`v2g._v2g`, wrapped by the `v2g`
//! package). Every call runs without the GIL and inside a panic guard; errors arrive as
//! `ValueError` (bad input, with the CLI's message), `v2g.InfeasibleSession` (with the
//! reachable range) or `RuntimeError` (a fault of v2g itself).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use polars::prelude::{Column, DataType};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use v2g::checkpoint::load_model;
use v2g::config::{parse_toml, read_toml};
use v2g::data::ageing_tests::{
    AgeingCheck, CYCLE_TESTS, RATE_TESTS, STORAGE_TESTS, TestLayout, parse_checks,
};
use v2g::model::evaluator::RateEvaluator;
use v2g::model::export::ExportedModel;
use v2g::model::rate_query::RateQuery;
use v2g::model::{FadeModel, FadeNet};
use v2g::schedule::certify::{Method, solve};
use v2g::schedule::feasible::Infeasible;
use v2g::schedule::fleet::{parse_rows, prepare_base, schedule_fleet};
use v2g::schedule::fleet_results::results_frame;
use v2g::schedule::range::OutOfRange;
use v2g::schedule::series::SeriesCache;
use v2g::schedule::session::{Session, SessionFile};
use v2g::schedule::step_pool::StepPool;
use v2g::schedule::{Algorithm, Scheduler};
use v2g::training::cycle_law::CycleFit;
use v2g::training::model_at_tests::ModelAtTests;
use v2g::training::rate_law::RateFit;
use v2g::training::storage_law::StorageFit;

create_exception!(
    v2g,
    InfeasibleSession,
    PyValueError,
    "No schedule meets the session's target: `reachable` holds the (lowest, highest) final energy, pu, that the session can reach (None when the bounds themselves are empty)."
);

/// The Python exception of a failed call.
fn to_py(py: Python<'_>, err: anyhow::Error) -> PyErr {
    let message = format!("{err:#}");
    if let Some(infeasible) = err.chain().find_map(|c| c.downcast_ref::<Infeasible>()) {
        let exception = InfeasibleSession::new_err(message);
        if let Err(e) = exception
            .value(py)
            .setattr("reachable", infeasible.reachable)
        {
            return e;
        }
        return exception;
    }
    if v2g::is_input_error(&err) {
        PyValueError::new_err(message)
    } else {
        PyRuntimeError::new_err(message)
    }
}

/// Runs `f` without the GIL; a panic becomes an error instead of crossing into Python.
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T> + Send) -> PyResult<T> {
    py.detach(|| {
        v2g::foreign::contain(f)
            .map_err(|panic| anyhow!("internal error in v2g (please report it): {panic}"))?
    })
    .map_err(|e| to_py(py, e))
}

/// A session given as a TOML file path (`kind = "path"`) or as the JSON of a dict with the
/// TOML keys (`kind = "dict"`), validated exactly as the CLI does.
fn session_file(kind: &str, text: &str) -> Result<(SessionFile, PathBuf)> {
    match kind {
        "path" => {
            let path = PathBuf::from(text);
            Ok((read_toml(&path)?, path))
        }
        "dict" => {
            let label = PathBuf::from("session");
            let value: toml::Value =
                serde_json::from_str(text).map_err(|e| v2g::config::ConfigError::Syntax {
                    path: label.clone(),
                    message: format!("{e} (None is not a value: leave the key out)"),
                })?;
            let toml = toml::to_string(&value).context("session: not a table of keys")?;
            Ok((parse_toml(&label, &toml)?, label))
        }
        other => Err(anyhow!("session kind `{other}`: expected path or dict")),
    }
}

fn algorithm(name: &str) -> Result<Algorithm> {
    match name {
        "newton" => Ok(Algorithm::Newton),
        "fista" => Ok(Algorithm::Fista),
        other => Err(v2g::config::ConfigError::Invalid {
            path: "algorithm".into(),
            key: "algorithm".into(),
            value: other.into(),
            fix: "one of newton, fista".into(),
        }
        .into()),
    }
}

fn method(name: &str) -> Result<Method> {
    match name {
        "pgd" => Ok(Method::Pgd),
        "conic" => Ok(Method::Conic),
        "both" => Ok(Method::Both),
        other => Err(v2g::config::ConfigError::Invalid {
            path: "method".into(),
            key: "method".into(),
            value: other.into(),
            fix: "one of pgd, conic, both".into(),
        }
        .into()),
    }
}

/// Native-endian f64 values of a bytes buffer (NumPy's `tobytes()` of a float64 array).
fn floats(name: &str, bytes: &[u8]) -> Result<Vec<f64>> {
    if !bytes.len().is_multiple_of(8) {
        return Err(anyhow!(
            "{name}: {} bytes is not a float64 array",
            bytes.len()
        ));
    }
    Ok(bytes
        .chunks_exact(8)
        .map(|b| f64::from_ne_bytes(b.try_into().expect("chunks of 8")))
        .collect())
}

fn float_bytes(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_ne_bytes()).collect()
}

/// A trained checkpoint, loaded once and shared by every call (and thread).
#[pyclass(frozen, module = "v2g._v2g")]
struct Model {
    model: FadeModel<FadeNet>,
    device: burn::tensor::Device,
    evaluator: RateEvaluator,
    dir: PathBuf,
    /// Newton-step QPs kept between calls.
    steps: StepPool,
}

impl Model {
    fn scheduler(&self, algorithm: Algorithm) -> Scheduler<'_> {
        Scheduler::with_evaluator(&self.model, self.evaluator.clone(), self.device.clone())
            .with_algorithm(algorithm)
            .with_steps(self.steps.clone())
    }
}

#[pymethods]
impl Model {
    /// Loads the checkpoint folder written by `v2g train`.
    #[staticmethod]
    fn load(py: Python<'_>, checkpoint_dir: PathBuf) -> PyResult<Self> {
        detached(py, || {
            let (model, device) = load_model(&checkpoint_dir)?;
            let evaluator = RateEvaluator::new(&model)?;
            Ok(Self {
                model,
                device,
                evaluator,
                dir: checkpoint_dir,
                steps: StepPool::default(),
            })
        })
    }

    /// The checkpoint folder.
    #[getter]
    fn checkpoint_dir(&self) -> PathBuf {
        self.dir.clone()
    }

    /// The model's non-convex inputs besides age and temperature (`efc` when it uses
    /// throughput) and whether its calendar part takes the state of charge.
    #[getter]
    fn optional_inputs(&self) -> Vec<&'static str> {
        let norm = &self.evaluator.norm;
        let mut names = Vec::new();
        if norm.efc.is_some() {
            names.push("efc");
        }
        if norm.soc.is_some() {
            names.push("soc");
        }
        if norm.history_c.is_some() {
            names.push("history_temperature_c");
        }
        names
    }

    /// r_cal and r_cyc (fraction of Q₀ per hour) at each point of equally long float64
    /// buffers; `efc`, `soc` and `history_temperature_c` are None or buffers of the same
    /// length.
    #[pyo3(signature = (age_days, temperature_c, c_rate, efc=None, soc=None, history_temperature_c=None))]
    // One argument per model input: the Python keyword arguments.
    #[allow(clippy::too_many_arguments)]
    fn rate_parts<'py>(
        &self,
        py: Python<'py>,
        age_days: &[u8],
        temperature_c: &[u8],
        c_rate: &[u8],
        efc: Option<&[u8]>,
        soc: Option<&[u8]>,
        history_temperature_c: Option<&[u8]>,
    ) -> PyResult<(Bound<'py, PyBytes>, Bound<'py, PyBytes>)> {
        let (calendar, cycling) = detached(py, || {
            let age = floats("age_days", age_days)?;
            let temperature = floats("temperature_c", temperature_c)?;
            let c = floats("c_rate", c_rate)?;
            let efc = efc.map(|b| floats("efc", b)).transpose()?;
            let soc = soc.map(|b| floats("soc", b)).transpose()?;
            let history = history_temperature_c
                .map(|b| floats("history_temperature_c", b))
                .transpose()?;
            let n = age.len();
            let lengths = [
                temperature.len(),
                c.len(),
                efc.as_ref().map_or(n, Vec::len),
                soc.as_ref().map_or(n, Vec::len),
                history.as_ref().map_or(n, Vec::len),
            ];
            if lengths.iter().any(|&l| l != n) {
                return Err(anyhow!("rates: the inputs have different lengths"));
            }
            let mut calendar = Vec::with_capacity(n);
            let mut cycling = Vec::with_capacity(n);
            for i in 0..n {
                let query = RateQuery {
                    age_days: age[i],
                    efc: efc.as_ref().map(|e| e[i]),
                    celsius: temperature[i],
                    soc: soc.as_ref().map(|s| s[i]),
                    history_celsius: history.as_ref().map(|h| h[i]),
                };
                let name = |key: &str| {
                    let key = match key {
                        "celsius" => "temperature_c",
                        "history_celsius" => "history_temperature_c",
                        key => key,
                    };
                    ("rates".to_string(), format!("{key}[{i}]"))
                };
                let (state, soc) = query.resolve(&self.evaluator.norm, &name)?;
                if !c[i].is_finite() {
                    return Err(v2g::config::ConfigError::Invalid {
                        path: "rates".into(),
                        key: format!("c_rate[{i}]"),
                        value: c[i].to_string(),
                        fix: "a finite C-rate, 1/h (+ = charging)".into(),
                    }
                    .into());
                }
                let parts = self.evaluator.parts(&state, soc, c[i]);
                calendar.push(parts.calendar_per_h);
                cycling.push(parts.cycling_per_h);
            }
            Ok((float_bytes(&calendar), float_bytes(&cycling)))
        })?;
        Ok((PyBytes::new(py, &calendar), PyBytes::new(py, &cycling)))
    }

    /// One session solved as `v2g schedule --json` does; returns that JSON.
    #[allow(clippy::too_many_arguments)] // the Python keywords of `v2g.Model.schedule`
    #[pyo3(signature = (kind, session, rho=None, method_name="pgd", algorithm_name="newton", strict=false))]
    fn schedule(
        &self,
        py: Python<'_>,
        kind: &str,
        session: &str,
        rho: Option<f64>,
        method_name: &str,
        algorithm_name: &str,
        strict: bool,
    ) -> PyResult<String> {
        detached(py, || {
            let method = method(method_name)?;
            let algorithm = algorithm(algorithm_name)?;
            let (file, label) = session_file(kind, session)?;
            let resolved = Session::resolve(file, &label, &SeriesCache::default())?;
            let resolved = match rho {
                Some(rho) => resolved.with_rho(rho)?,
                None => resolved,
            };
            let report = solve(
                &self.scheduler(algorithm),
                &resolved,
                &label.display().to_string(),
                method,
            )?;
            if strict && let Some(first) = report.schedule.warnings.first() {
                return Err(OutOfRange(first.clone()).into());
            }
            Ok(serde_json::to_string(&report)?)
        })
    }

    /// Schedules the rows of a sessions CSV (the `v2g fleet` columns) against a base
    /// session, on `threads` cores (all when None); returns the `results.csv` columns as
    /// (name, values) pairs, one value per row.
    #[pyo3(signature = (sessions_csv, kind, base_session, algorithm_name="newton", threads=None))]
    fn fleet(
        &self,
        py: Python<'_>,
        sessions_csv: Vec<u8>,
        kind: &str,
        base_session: &str,
        algorithm_name: &str,
        threads: Option<usize>,
    ) -> PyResult<Vec<(String, Py<PyAny>)>> {
        let frame = detached(py, || {
            let algorithm = algorithm(algorithm_name)?;
            let (base, label) = session_file(kind, base_session)?;
            let cache = prepare_base(&base, &label)?;
            let rows = parse_rows(Path::new("sessions"), sessions_csv)?;
            let run = || {
                schedule_fleet(
                    &self.model,
                    &self.device,
                    algorithm,
                    &base,
                    &cache,
                    &rows,
                    &|| {},
                )
            };
            let results = match threads {
                Some(0) => {
                    return Err(anyhow!(
                        "fleet: threads = 0: give at least 1, or None for all cores"
                    ));
                }
                Some(n) => rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .context("fleet: cannot start the worker threads")?
                    .install(run),
                None => run(),
            };
            Ok(results_frame(&results, None)?)
        })?;
        frame
            .get_columns()
            .iter()
            .map(|column| Ok((column.name().to_string(), column_values(py, column)?)))
            .collect()
    }

    /// The storage-test table `tests` (CSV, named `label` in errors) replayed through the
    /// model's calendar part: the `model` of `v2g storage-law --checkpoint --json`.
    #[pyo3(signature = (label, tests, celsius=None))]
    fn storage_tests(
        &self,
        py: Python<'_>,
        label: &str,
        tests: Vec<u8>,
        celsius: Option<f64>,
    ) -> PyResult<String> {
        detached(py, || {
            let path = Path::new(label);
            let checks = parse_checks(&STORAGE_TESTS, path, tests)?;
            let fit = StorageFit::of(&checks)
                .with_context(|| format!("{}: cannot fit", path.display()))?;
            let replay = ModelAtTests::storage(&self.dir, &self.evaluator, path, &fit, celsius)?;
            Ok(serde_json::to_string(&replay)?)
        })
    }

    /// The cycle-test table `tests` (CSV, named `label` in errors), run at `c_rate`, replayed
    /// through the model's cycling part: the `model` of `v2g cycle-law --checkpoint --json`.
    #[pyo3(signature = (label, tests, c_rate, celsius=None))]
    fn cycle_tests(
        &self,
        py: Python<'_>,
        label: &str,
        tests: Vec<u8>,
        c_rate: f64,
        celsius: Option<f64>,
    ) -> PyResult<String> {
        detached(py, || {
            let path = Path::new(label);
            let checks = parse_checks(&CYCLE_TESTS, path, tests)?;
            let fit =
                CycleFit::of(&checks).with_context(|| format!("{}: cannot fit", path.display()))?;
            let replay =
                ModelAtTests::cycling(&self.dir, &self.evaluator, path, &fit, c_rate, celsius)?;
            Ok(serde_json::to_string(&replay)?)
        })
    }

    /// The weights and normalisation as `v2g export` writes them (JSON text).
    fn export(&self, py: Python<'_>) -> PyResult<String> {
        detached(py, || {
            Ok(serde_json::to_string(&ExportedModel::new(
                self.evaluator.weights.clone(),
                self.evaluator.norm.clone(),
            ))?)
        })
    }

    fn __repr__(&self) -> String {
        format!("v2g.Model({:?})", self.dir.display().to_string())
    }
}

/// A results column as a Python list (None for a missing number).
fn column_values(py: Python<'_>, column: &Column) -> PyResult<Py<PyAny>> {
    let fail = |e: polars::error::PolarsError| PyRuntimeError::new_err(e.to_string());
    let values = match column.dtype() {
        DataType::String => column
            .str()
            .map_err(fail)?
            .into_iter()
            .map(|v| v.unwrap_or_default().to_string())
            .collect::<Vec<_>>()
            .into_pyobject(py)?
            .into_any()
            .unbind(),
        _ => column
            .cast(&DataType::Float64)
            .map_err(fail)?
            .f64()
            .map_err(fail)?
            .into_iter()
            .collect::<Vec<Option<f64>>>()
            .into_pyobject(py)?
            .into_any()
            .unbind(),
    };
    Ok(values)
}

/// The JSON of `fit` on the CSV `tests` of an ageing-test table of `layout` (named `label` in
/// errors), as the CLI's `--json` gives it without the file name.
fn law_json(
    py: Python<'_>,
    layout: &'static TestLayout,
    label: &str,
    tests: Vec<u8>,
    fit: fn(&[AgeingCheck]) -> Result<String>,
) -> PyResult<String> {
    detached(py, || {
        let path = Path::new(label);
        let checks = parse_checks(layout, path, tests)?;
        fit(&checks).with_context(|| format!("{}: cannot fit", path.display()))
    })
}

/// Fits the calendar part's state-of-charge law to a storage-test table, as
/// `v2g storage-law --json` does.
#[pyfunction]
fn storage_law(py: Python<'_>, label: &str, tests: Vec<u8>) -> PyResult<String> {
    law_json(py, &STORAGE_TESTS, label, tests, |checks| {
        Ok(serde_json::to_string(&StorageFit::of(checks)?)?)
    })
}

/// Fits the window term's depth law and the throughput law to a cycle-test table, as
/// `v2g cycle-law --json` does.
#[pyfunction]
fn cycle_law(py: Python<'_>, label: &str, tests: Vec<u8>) -> PyResult<String> {
    law_json(py, &CYCLE_TESTS, label, tests, |checks| {
        Ok(serde_json::to_string(&CycleFit::of(checks)?)?)
    })
}

/// Whether the cycling wear per charge moved grows with the C-rate, from a table of cycle
/// tests over C-rates, as `v2g rate-law --json` does.
#[pyfunction]
fn rate_law(py: Python<'_>, label: &str, tests: Vec<u8>) -> PyResult<String> {
    law_json(py, &RATE_TESTS, label, tests, |checks| {
        Ok(serde_json::to_string(&RateFit::of(checks)?)?)
    })
}

#[pymodule]
fn _v2g(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_function(wrap_pyfunction!(storage_law, m)?)?;
    m.add_function(wrap_pyfunction!(cycle_law, m)?)?;
    m.add_function(wrap_pyfunction!(rate_law, m)?)?;
    m.add("InfeasibleSession", m.py().get_type::<InfeasibleSession>())?;
    m.add("FLEET_COLUMNS", v2g::schedule::fleet::COLUMNS.to_vec())?;
    Ok(())
}
