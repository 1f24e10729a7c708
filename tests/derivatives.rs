//! The fast path's J over x = (P⁺, P⁻): its gradient against central finite differences and against burn's
//! autodiff through the network, its Hessian against differences of the gradient, and its
//! values against the plain burn forward pass, on random sessions and points.

mod common;

use std::path::Path;

use proptest::prelude::*;

use v2g::checkpoint::load_model;
use v2g::model::evaluator::RateEvaluator;
use v2g::schedule::conditioned::Conditioned;
use v2g::schedule::feasible::Bounds;
use v2g::schedule::objective::Objective;
use v2g::schedule::problem::{SecondOrder, SmoothObjective};
use v2g::schedule::series::SeriesCache;
use v2g::schedule::session::{Session, SessionFile, TariffSource, TemperatureSource};

/// A 12 h session at ρ with a temperature forecast swinging by `swing` K.
fn session(rho: f64, e0: f64, swing: f64) -> Session {
    let file = SessionFile {
        tariff: TariffSource {
            file: Some(common::repo().join("data/prices/nl_day_ahead_hourly_utc.csv")),
            start: Some("2024-06-14T08:00:00Z".into()),
            ..TariffSource::default()
        },
        temperature: TemperatureSource {
            values_c: Some(
                (0..48)
                    .map(|t| 20.0 + swing * (t as f64 / 48.0 * std::f64::consts::TAU).sin())
                    .collect(),
            ),
            ..TemperatureSource::default()
        },
        age_days: 365.0,
        efc: Some(250.0),
        rho,
        e0,
        ..SessionFile::default()
    };
    Session::resolve(file, Path::new("test-session"), &SeriesCache::default()).unwrap()
}

fn max_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, |m, x| m.max(x.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn gradient_and_curvature_match_differences_and_autodiff(
        x in prop::collection::vec(0.0f64..11.0, 96),
        direction in prop::collection::vec(-1.0f64..1.0, 96),
        rho in 0.0f64..1.0,
        e0 in 0.3f64..0.8,
        swing in 0.0f64..7.5,
    ) {
        let (model, device) = load_model(common::shared_checkpoint()).unwrap();
        let evaluator = RateEvaluator::new(&model).unwrap();
        let s = session(rho, e0, swing);
        let bounds = Bounds::of(&s);
        let fast = Conditioned::new(&evaluator, &s);
        let plain = Objective::new(&model, &s, &device);
        let (value, gradient) = fast.value_and_gradient(&x).unwrap();
        let scale = max_abs(gradient.iter().copied()).max(1e-9);

        // Central differences in f64, h = 1e-4 kW (truncation ~h²·J‴ ≪ 1e-6 of ∇J).
        let h = 1e-4;
        for i in [0, 7, 23, 47, 48, 70, 95] {
            let mut up = x.clone();
            let mut down = x.clone();
            up[i] += h;
            down[i] -= h;
            let fd = (fast.value(&up).unwrap() - fast.value(&down).unwrap()) / (2.0 * h);
            prop_assert!((fd - gradient[i]).abs() <= 1e-6 * scale, "i = {i}: {fd} vs {}", gradient[i]);
        }

        // burn's autodiff through the network, in f64: the same function as the fast path's
        // (same weights; values agree to 1e-13 of J's terms, gradients, through other
        // formulas for the same derivatives, to 5e-9 of their scale in these cases; with
        // the former f32 reference path the bounds were 1e-5 and 1e-3).
        let (plain_value, plain_gradient) = plain.value_and_gradient(&x).unwrap();
        // J = ρ·θ1 + (1 − ρ)·θ2 can cancel to far below its terms, whose size sets the error.
        let theta1 = fast.with_rho(1.0).value(&x).unwrap();
        let theta2 = fast.with_rho(0.0).value(&x).unwrap();
        let terms = (rho * theta1.abs() + (1.0 - rho) * theta2.abs()).max(value.abs()).max(1e-2);
        prop_assert!((plain_value - value).abs() <= 1e-12 * terms, "{plain_value} vs {value} (terms {terms})");
        let diff = max_abs(plain_gradient.iter().zip(&gradient).map(|(a, b)| a - b));
        prop_assert!(diff <= 1e-7 * scale, "autodiff differs by {diff} (scale {scale})");

        // H·v from the curvature factors, Eᵀ(D·Δd + Mᵀh·M·Δd), against
        // (∇J(x + εv) − ∇J(x − εv))/2ε.
        let (second_value, second_gradient, curvature) = fast.second_order(&x).unwrap();
        prop_assert_eq!(second_value, value);
        prop_assert_eq!(&second_gradient, &gradient);
        let steps = bounds.energy_steps(&direction);
        let mut before = 0.0;
        let soc_part: Vec<f64> = steps.iter().zip(&curvature.soc).map(|(d, h)| {
            let ds = before + 0.5 * d;
            before += d;
            h * ds
        }).collect();
        let mut later = 0.0;
        let mut per_step = vec![0.0; 48];
        for j in (0..48).rev() {
            per_step[j] = curvature.energy_step[j] * steps[j] + 0.5 * soc_part[j] + later;
            later += soc_part[j];
        }
        let hv: Vec<f64> = per_step.iter().map(|q| bounds.charge_gain * q)
            .chain(per_step.iter().map(|q| -bounds.discharge_gain * q))
            .collect();
        let eps = 1e-5;
        let shifted = |sign: f64| -> Vec<f64> {
            x.iter().zip(&direction).map(|(p, d)| p + sign * eps * d).collect()
        };
        let g_up = fast.value_and_gradient(&shifted(1.0)).unwrap().1;
        let g_down = fast.value_and_gradient(&shifted(-1.0)).unwrap().1;
        let hv_scale = max_abs(hv.iter().copied()).max(1e-12);
        for j in 0..96 {
            let fd = (g_up[j] - g_down[j]) / (2.0 * eps);
            prop_assert!((fd - hv[j]).abs() <= 1e-4 * hv_scale, "j = {j}: {fd} vs {}", hv[j]);
        }
    }
}
