//! The PICNN and the fade model: convexity by construction, the clipping step, the cycling
//! part's shape (≥ 0, zero at c = 0), checkpoints, accuracy floor.

mod common;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Tensor, TensorData};
use proptest::prelude::*;

use v2g::checkpoint::Checkpoint;
use v2g::config::TrainConfig;
use v2g::device;
use v2g::model::{Picnn, PicnnConfig};

fn random_picnn(seed: u64) -> Picnn {
    let device = device::cpu_autodiff(seed);
    PicnnConfig {
        n_x: 2,
        hidden: vec![32, 8, 1],
    }
    .init(&device)
    .clamp_convex_weights()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// f(x, y) is convex in y: second differences ≥ 0 (in f64) for random weights and inputs.
    #[test]
    fn convex_in_y_for_random_weights(seed in 0u64..1_000_000, age in -3.0f64..3.0, temp in -3.0f64..3.0,
                                      y in -4.0f64..4.0, h in 0.01f64..2.0) {
        let weights = random_picnn(seed).weights().unwrap();
        prop_assert!(weights.min_convex_weight() >= 0.0);
        let f = |y: f64| weights.forward(&[age, temp], y);
        let second = f(y - h) - 2.0 * f(y) + f(y + h);
        prop_assert!(second >= -1e-12, "second difference {second} at y={y}, h={h}");
        // Midpoint convexity too: f((a+b)/2) ≤ (f(a)+f(b))/2.
        prop_assert!(f(y) <= 0.5 * (f(y - h) + f(y + h)) + 1e-12);
        prop_assert!(f(y) >= 0.0, "softplus output is never negative");
    }
}

#[test]
fn f64_reference_matches_burn_forward() {
    let net = random_picnn(3).valid();
    let weights = net.weights().unwrap();
    let cpu = device::cpu();
    let xs: Vec<f32> = (0..20)
        .flat_map(|i| [i as f32 * 0.3 - 3.0, 1.5 - i as f32 * 0.15])
        .collect();
    let ys: Vec<f32> = (0..20).map(|i| i as f32 * 0.4 - 4.0).collect();
    let x = Tensor::<2>::from_data(TensorData::new(xs.clone(), [20, 2]), &cpu);
    let y = Tensor::<2>::from_data(TensorData::new(ys.clone(), [20, 1]), &cpu);
    let burn_out = net.forward(x, y).into_data().try_to_vec::<f32>().unwrap();
    for i in 0..20 {
        let reference = weights.forward(&[xs[2 * i] as f64, xs[2 * i + 1] as f64], ys[i] as f64);
        assert!(
            (burn_out[i] as f64 - reference).abs() < 1e-5 * reference.abs().max(1.0),
            "row {i}"
        );
    }
}

#[test]
fn optimiser_step_then_clip_keeps_convex_weights_nonnegative() {
    let device = device::cpu_autodiff(5);
    let mut net = PicnnConfig {
        n_x: 2,
        hidden: vec![8, 4, 1],
    }
    .init(&device)
    .clamp_convex_weights();
    let x = Tensor::<2>::from_data(
        TensorData::new(vec![0.5f32, -0.2, 1.0, 0.3], [2, 2]),
        &device,
    );
    let y = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, -1.0], [2, 1]), &device);
    let mut optimizer = AdamConfig::new().init();
    // Maximising the output pushes weights up; minimising it drives W(z) below zero.
    let loss = net.forward(x.clone(), y.clone()).sum();
    let grads = GradientsParams::from_grads(loss.backward(), &net);
    let stepped = optimizer.step(0.5, net, grads);
    assert!(
        stepped.weights().unwrap().min_convex_weight() < 0.0,
        "the step alone must leave some W(z) negative"
    );
    net = stepped.clamp_convex_weights();
    assert!(net.weights().unwrap().min_convex_weight() >= 0.0);
    // The clipped parameters stay trainable: a second step runs.
    let loss = net.forward(x, y).sum();
    let grads = GradientsParams::from_grads(loss.backward(), &net);
    let net = optimizer.step(0.5, net, grads).clamp_convex_weights();
    assert!(net.weights().unwrap().min_convex_weight() >= 0.0);
}

#[test]
fn trained_checkpoint_reloads_with_identical_predictions_and_beats_the_floor() {
    let dir = tempfile::tempdir().unwrap();
    let config = TrainConfig::load(&common::test_config(dir.path())).unwrap();
    let metrics = v2g::app::train::train_from_config(&config, false).unwrap();
    let held_out = metrics
        .evaluation
        .picnn
        .cells
        .iter()
        .find(|c| c.name == "sim-ev-c")
        .unwrap();
    // A constant rate reaches 0.72 on sim-ev-c; a broken or untrained model far less.
    assert!(held_out.r2 > 0.9, "sim-ev-c R² {}", held_out.r2);
    assert!(metrics.evaluation.convexity.holds());
    // The shipped cells' references run at 5-35 °C; regressed on the generating cell model's
    // own capacities, their readings grow by 1.7e-4 to 2.0e-4 of Q₀ per K
    // (validation/reading_check.py). Without the reading term β stays 0.
    assert!(
        (1.2e-4..2.5e-4).contains(&metrics.reading_per_k),
        "reading β {} per K",
        metrics.reading_per_k
    );

    let cpu = device::cpu();
    let loaded = Checkpoint::load(&config.output.checkpoint, &cpu).unwrap();
    let cells = v2g::data::prepare::load_all(
        &config.data.processed,
        &config.data.validate,
        config.data.binning(),
    )
    .unwrap();
    let conditions = v2g::training::evaluate::conditions(&cells[0]);
    let reloaded = loaded.model.rates(&conditions, &cpu).unwrap();
    assert_eq!(loaded.reading.picnn_per_k, metrics.reading_per_k);
    let score =
        v2g::training::evaluate::score(&cells[0], &reloaded, &[], loaded.reading.picnn_per_k)
            .unwrap();
    assert_eq!(
        score.predicted_ah, held_out.predicted_ah,
        "reloaded model predicts differently"
    );

    // A checkpoint from before the reading term has no reading.json: it loads with β = 0.
    std::fs::remove_file(config.output.checkpoint.join(v2g::checkpoint::READING)).unwrap();
    let older = Checkpoint::load(&config.output.checkpoint, &cpu).unwrap();
    assert_eq!(older.reading, v2g::training::ReadingSensitivity::default());
}

/// The trained model's structure on a grid over its training ranges: r_cyc ≥ 0 everywhere,
/// exactly 0 at c = 0, growing away from 0 in both directions, and r_cal non-decreasing in
/// the state of charge.
#[test]
fn cycling_wear_is_nonnegative_with_its_minimum_zero_at_rest() {
    use v2g::model::evaluator::{CellState, RateEvaluator};
    let cpu = device::cpu();
    let checkpoint = Checkpoint::load(common::shared_checkpoint(), &cpu).unwrap();
    let model = RateEvaluator::new(&checkpoint.model).unwrap();
    let n = &model.norm;
    let grid = |lo: f64, hi: f64, k: usize| -> Vec<f64> {
        (0..k)
            .map(|i| lo + (hi - lo) * i as f64 / (k - 1) as f64)
            .collect()
    };
    let efc = n.efc.expect("the test config uses throughput");
    for age_days in grid(0.0, n.age_days.max, 5) {
        for temperature_c in grid(n.temperature_c.min, n.temperature_c.max, 5) {
            for efc in grid(0.0, efc.max, 4) {
                let state = CellState {
                    age_days,
                    temperature_c,
                    efc,
                    history_temperature_c: None,
                };
                let at = |c: f64| model.parts(&state, 0.6, c).cycling_per_h;
                assert_eq!(at(0.0), 0.0, "r_cyc(0) at {state:?}");
                let mut previous = 0.0;
                for k in 1..=15 {
                    let c = 0.1 * k as f64;
                    let (up, down) = (at(c), at(-c));
                    assert!(
                        up > previous * (1.0 - 1e-9) && up > 0.0,
                        "r_cyc({c}) = {up} at {state:?}"
                    );
                    assert!(down > 0.0, "r_cyc({}) = {down} at {state:?}", -c);
                    previous = up;
                }
                let calendar: Vec<f64> = grid(0.0, 1.0, 11)
                    .iter()
                    .map(|&s| model.parts(&state, s, 0.0).calendar_per_h)
                    .collect();
                assert!(
                    calendar.windows(2).all(|w| w[1] >= w[0]),
                    "r_cal not monotone: {calendar:?}"
                );
            }
        }
    }
}

/// The cycling floor on the trained model: below c₀ (the C-rate under which the training
/// cells moved 1 % of their charge) the wear per unit of smoothed throughput h(c) stays at
/// least half of its value at c₀, where the convex shape alone keeps falling toward its flat
/// minimum at rest.
#[test]
fn slow_cycling_keeps_at_least_half_the_wear_per_charge_of_c0() {
    use v2g::model::evaluator::{CellState, RateEvaluator};
    use v2g::model::floor::hinge;
    let cpu = device::cpu();
    let checkpoint = Checkpoint::load(common::shared_checkpoint(), &cpu).unwrap();
    let model = RateEvaluator::new(&checkpoint.model).unwrap();
    let c0 = model
        .norm
        .c_floor_per_h
        .expect("a trained model has a floor");
    assert!(c0 > 0.01 && c0 < 1.0, "c0 = {c0} /h");
    for (age_days, temperature_c, efc) in [
        (30.0, 10.0, 20.0),
        (365.0, 25.0, 250.0),
        (700.0, 30.0, 600.0),
    ] {
        let state = CellState {
            age_days,
            temperature_c,
            efc,
            history_temperature_c: None,
        };
        let per_charge = |c: f64| model.parts(&state, 0.6, c).cycling_per_h / hinge(c);
        let at_c0 = per_charge(c0);
        for share in [0.01, 0.1, 0.3, 0.6, 0.9] {
            for c in [share * c0, -share * c0] {
                assert!(
                    per_charge(c) >= 0.5 * at_c0,
                    "at {state:?}: wear per charge {} at c = {c} /h, {at_c0} at c0 = {c0}",
                    per_charge(c)
                );
            }
        }
    }
}

/// The state-of-health estimate is the model's own fade so far: for each training cell of
/// the checkpoint, the fade the estimate gives a battery of the cell's final age and
/// throughput at the cell's mean temperature is within 10 % of the fade the model predicts
/// over the cell's actual usage at that temperature (every row's rate and every window's
/// term summed).
#[test]
fn estimated_fade_so_far_matches_the_models_replay_of_its_training_cells() {
    use v2g::data::prepare;
    use v2g::model::evaluator::{CellState, RateEvaluator};
    let checkpoint = Checkpoint::load(common::shared_checkpoint(), &device::cpu()).unwrap();
    let evaluator = RateEvaluator::new(&checkpoint.model).unwrap();
    let training_use = evaluator
        .norm
        .training_use
        .expect("a model with throughput stores its training use");
    let data = &checkpoint.config.data;
    let cells = prepare::load_all(&data.processed, &data.train, data.binning()).unwrap();
    for cell in &cells {
        let u = &cell.usage;
        // The estimate prices a battery at one temperature throughout (seasons aside: the
        // calendar part's growth with temperature makes a year of seasons age a cell more
        // than its mean temperature does), so the replay holds the cell at its mean.
        let hours: f64 = u.hours.iter().sum();
        let mean_temperature = u
            .temperature_c
            .iter()
            .zip(&u.hours)
            .map(|(t, h)| t * h)
            .sum::<f64>()
            / hours;
        let state = |i: usize| CellState {
            age_days: u.age_days[i],
            temperature_c: mean_temperature,
            efc: u.efc[i],
            history_temperature_c: Some(mean_temperature),
        };
        let rows: f64 = (0..u.len())
            .map(|i| {
                evaluator
                    .parts(&state(i), u.soc[i], u.c_rate[i])
                    .total_per_h()
                    * u.hours[i]
            })
            .sum();
        let w = &cell.windows;
        let windows: f64 = (0..w.len())
            .map(|i| {
                let state = CellState {
                    age_days: w.age_days[i],
                    temperature_c: mean_temperature,
                    efc: w.efc[i],
                    history_temperature_c: Some(mean_temperature),
                };
                evaluator
                    .window_fade(&state, w.depth[i], w.moved[i])
                    .unwrap_or(0.0)
            })
            .sum();
        let latest = |column: &[f64]| column.iter().copied().fold(0.0, f64::max);
        let (age, efc) = (latest(&u.age_days), latest(&u.efc));
        let estimated = training_use.fade_so_far(
            &evaluator,
            &CellState {
                age_days: age,
                temperature_c: mean_temperature,
                efc,
                history_temperature_c: Some(mean_temperature),
            },
        );
        let replayed = rows + windows;
        assert!(
            (estimated / replayed - 1.0).abs() < 0.10,
            "{}: estimated {estimated:.4e}, replayed {replayed:.4e}",
            cell.summary.name
        );
        let new = CellState {
            age_days: 0.0,
            temperature_c: 25.0,
            efc: 0.0,
            history_temperature_c: None,
        };
        assert_eq!(training_use.estimate(&evaluator, &new), 1.0);
    }
}
