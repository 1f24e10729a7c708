//! `v2g export`: the JSON rebuilds the network exactly, without burn.

mod common;

use serde_json::Value;

use v2g::checkpoint::Checkpoint;
use v2g::device;
use v2g::model::Conditions;
use v2g::model::evaluator::{CellState, RateEvaluator};

/// `out = in · W + b` from a JSON Dense layer.
fn dense(layer: &Value, input: &[f64]) -> Vec<f64> {
    let (d_in, d_out) = (
        layer["d_in"].as_u64().unwrap() as usize,
        layer["d_out"].as_u64().unwrap() as usize,
    );
    assert_eq!(input.len(), d_in);
    let w: Vec<f64> = layer["weight"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(w.len(), d_in * d_out);
    let mut out: Vec<f64> = match layer["bias"].as_array() {
        Some(b) => b.iter().map(|v| v.as_f64().unwrap()).collect(),
        None => vec![0.0; d_out],
    };
    for (i, x) in input.iter().enumerate() {
        for (j, o) in out.iter_mut().enumerate() {
            *o += x * w[i * d_out + j];
        }
    }
    out
}

fn softplus(a: f64) -> f64 {
    if a > 30.0 { a } else { a.exp().ln_1p() }
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// log A(x) of a JSON scale.
fn log_scale(scale: &Value, x: &[f64]) -> f64 {
    let mut sum = scale["out_bias"].as_f64().unwrap();
    let power_columns = numbers(&scale["power_columns"]);
    for (c, p) in power_columns.iter().zip(numbers(&scale["power"])) {
        sum += p * x[*c as usize];
    }
    for (i, c) in numbers(&scale["columns"]).iter().enumerate() {
        let (w, b, o) = (
            numbers(&scale["weight"][i]),
            numbers(&scale["bias"][i]),
            numbers(&scale["out"][i]),
        );
        for k in 0..w.len() {
            sum += o[k] * (x[*c as usize] * w[k] + b[k]).tanh();
        }
    }
    sum
}

/// A JSON PICNN with the constant non-convex input 1 at y.
fn picnn(net: &Value, y: f64) -> f64 {
    let mut u = vec![1.0];
    let mut z: Option<Vec<f64>> = None;
    let x_path = net["x_path"].as_array().unwrap();
    for (i, layer) in net["layers"].as_array().unwrap().iter().enumerate() {
        let y_gate = dense(&layer["y_gate"], &u);
        let mut pre: Vec<f64> = dense(&layer["y"], &[y * y_gate[0]])
            .iter()
            .zip(dense(&layer["u"], &u))
            .map(|(a, b)| a + b)
            .collect();
        if let Some(z_prev) = &z {
            let gate: Vec<f64> = dense(&layer["gate"], &u)
                .into_iter()
                .map(|g| g.max(0.0))
                .collect();
            let gz: Vec<f64> = z_prev.iter().zip(&gate).map(|(z, g)| z * g).collect();
            for (p, v) in pre.iter_mut().zip(dense(&layer["z"], &gz)) {
                *p += v;
            }
        }
        z = Some(pre.into_iter().map(softplus).collect());
        if let Some(step) = x_path.get(i) {
            u = dense(step, &u).into_iter().map(f64::tanh).collect();
        }
    }
    z.unwrap()[0]
}

/// The documented formula, read off the JSON alone.
fn rate(
    model: &Value,
    (age, temperature, efc, history): (f64, f64, f64, f64),
    soc: f64,
    c_rate: f64,
) -> f64 {
    let n = &model["normalization"];
    let norm = |key: &str, v: f64| {
        let v = if n[key]["log1p"].as_bool().unwrap_or(false) {
            v.max(0.0).ln_1p()
        } else {
            v
        };
        (v - n[key]["mean"].as_f64().unwrap()) / n[key]["std"].as_f64().unwrap()
    };
    let x = [
        norm("age_days", age),
        norm("temperature_c", temperature),
        norm("efc", efc),
        norm("history_temperature_c", history),
    ];
    let kappa = model["soc_exponent"].as_f64().unwrap();
    let calendar = (log_scale(&model["calendar_scale"], &x) + kappa * norm("soc", soc)).exp();
    let (y, y0) = (norm("c_rate", c_rate), norm("c_rate", 0.0));
    let f = |y| picnn(&model["cycling"], y);
    let delta = 0.02;
    let a = model["throughput"].as_f64().unwrap();
    let even = 0.5 * (f(y) + f(2.0 * y0 - y)) - f(y0);
    let hinge = (c_rate * c_rate + delta * delta).sqrt() - delta;
    let mut shape = a * hinge + even;
    let floor = &model["floor"];
    if !floor.is_null() {
        let tau = floor["softness"].as_f64().unwrap();
        let chord = floor["slope"].as_f64().unwrap() * hinge;
        // τ·ln(e^{u/τ} + e^{v/τ}) − τ·ln 2 without overflow.
        let gap = (shape - chord).abs();
        shape = shape.max(chord) + tau * ((-gap / tau).exp().ln_1p() - 2f64.ln());
    }
    let cycling = log_scale(&model["cycling_scale"], &x).exp() * shape;
    (calendar + cycling) * n["rate_scale_per_h"].as_f64().unwrap()
}

#[test]
fn exported_json_reproduces_the_f64_model_to_1e9_and_burn_to_f32_precision() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("weights.json");
    let out = common::v2g(
        dir.path(),
        &[
            "export",
            "--checkpoint",
            common::shared_checkpoint().to_str().unwrap(),
            "--out",
            out_path.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let model: Value = serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    assert_eq!(model["format"], "v2g-picnn/7");
    assert!(
        model["floor"]["slope"].as_f64().unwrap() > 0.0,
        "the model has a cycling floor"
    );
    assert_eq!(
        model["inputs"]["x"],
        serde_json::json!(["age_days", "temperature_c", "efc", "history_temperature_c"])
    );
    assert_eq!(model["inputs"]["y"]["calendar"], "soc");

    let cpu = device::cpu();
    let checkpoint = Checkpoint::load(common::shared_checkpoint(), &cpu).unwrap();
    let mut conditions = Conditions::default();
    for i in 0..60 {
        conditions.age_days.push(i as f64 * 2.5);
        conditions.temperature_c.push(20.0 + (i % 7) as f64 * 4.0);
        conditions.efc.push(i as f64 * 7.0);
        conditions.history_c.push(8.0 + (i % 5) as f64 * 4.0);
        conditions.soc.push(0.1 + (i % 9) as f64 * 0.1);
        conditions.c_rate.push(-1.6 + (i % 11) as f64 * 0.32);
    }
    let burn = checkpoint.model.rates(&conditions, &cpu).unwrap();
    let exact = RateEvaluator::new(&checkpoint.model).unwrap();
    let scale = model["normalization"]["rate_scale_per_h"].as_f64().unwrap();
    for (i, &from_burn) in burn.iter().enumerate() {
        let json = rate(
            &model,
            (
                conditions.age_days[i],
                conditions.temperature_c[i],
                conditions.efc[i],
                conditions.history_c[i],
            ),
            conditions.soc[i],
            conditions.c_rate[i],
        );
        let state = CellState {
            age_days: conditions.age_days[i],
            temperature_c: conditions.temperature_c[i],
            efc: conditions.efc[i],
            history_temperature_c: Some(conditions.history_c[i]),
        };
        let from_weights = exact
            .parts(&state, conditions.soc[i], conditions.c_rate[i])
            .total_per_h();
        // Compared in the network's own units (rate / scale, of order one).
        let (a, b, c) = (json / scale, from_burn / scale, from_weights / scale);
        assert!(
            (a - c).abs() <= 1e-9 * a.abs().max(1.0),
            "row {i}: JSON {a} vs the f64 model {c}"
        );
        // burn runs in f32 (2⁻²⁴ ≈ 6e-8 per operation, over some thirty of them).
        assert!(
            (a - b).abs() <= 1e-5 * a.abs().max(1.0),
            "row {i}: JSON {a} vs burn {b}"
        );
    }
}
