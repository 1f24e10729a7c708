//! The solvers on toy problems without the network, where the optimum is known.

use v2g::schedule::objective::ObjectiveError;
use v2g::schedule::omega_qp::{QpFailed, QpSolution};
use v2g::schedule::pgd::{PgdSettings, solve};
use v2g::schedule::problem::{Project, SmoothObjective};

/// J(u) = Σ wᵢ·(uᵢ − cᵢ)²/2 + σ·Σ uᵢ: separable, badly scaled (w spans 4 decades).
struct Quadratic {
    weight: Vec<f64>,
    centre: Vec<f64>,
    tilt: f64,
}

impl SmoothObjective for Quadratic {
    fn value(&self, u: &[f64]) -> Result<f64, ObjectiveError> {
        Ok(u.iter()
            .zip(&self.weight)
            .zip(&self.centre)
            .map(|((u, w), c)| 0.5 * w * (u - c).powi(2) + self.tilt * u)
            .sum())
    }

    fn value_and_gradient(&self, u: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError> {
        let gradient = u
            .iter()
            .zip(&self.weight)
            .zip(&self.centre)
            .map(|((u, w), c)| w * (u - c) + self.tilt)
            .collect();
        Ok((self.value(u)?, gradient))
    }
}

/// The box [−1, 1]ⁿ.
struct UnitBox;

impl Project for UnitBox {
    fn project(&mut self, v: &[f64]) -> Result<QpSolution, QpFailed> {
        Ok(QpSolution {
            point: v.iter().map(|x| x.clamp(-1.0, 1.0)).collect(),
            exact: true,
            on_active_set: false,
        })
    }

    fn minimize_linear(&mut self, cost: &[f64]) -> Result<QpSolution, QpFailed> {
        Ok(QpSolution {
            point: cost
                .iter()
                .map(|c| if *c > 0.0 { -1.0 } else { 1.0 })
                .collect(),
            exact: true,
            on_active_set: false,
        })
    }
}

#[test]
fn fista_finds_the_clamped_minimiser_of_a_separable_quadratic() {
    let n = 20;
    let problem = Quadratic {
        weight: (0..n)
            .map(|i| 10f64.powf(-2.0 + 4.0 * i as f64 / n as f64))
            .collect(),
        centre: (0..n).map(|i| -3.0 + 6.0 * i as f64 / n as f64).collect(),
        tilt: 0.01,
    };
    // Per coordinate: uᵢ* = clamp(cᵢ − σ/wᵢ, −1, 1).
    let expected: Vec<f64> = problem
        .weight
        .iter()
        .zip(&problem.centre)
        .map(|(w, c)| (c - problem.tilt / w).clamp(-1.0, 1.0))
        .collect();
    let settings = PgdSettings {
        max_iterations: 5000,
        tolerance: 1e-9,
        // The box projection is exact: only the gradient mapping decides.
        projection_accuracy_kw: 0.0,
        ..PgdSettings::default()
    };
    let result = solve(&problem, &mut UnitBox, &vec![0.0; n], &settings).unwrap();
    assert!(result.converged, "{:?}", result.stopped_by);
    for (i, (u, e)) in result.power_kw.iter().zip(&expected).enumerate() {
        assert!((u - e).abs() < 1e-5, "coordinate {i}: {u} vs {e}");
    }
}

#[test]
fn fista_stops_with_a_status_when_the_objective_is_not_finite() {
    struct Broken;
    impl SmoothObjective for Broken {
        fn value(&self, u: &[f64]) -> Result<f64, ObjectiveError> {
            Ok(if u[0] > 0.5 { f64::NAN } else { -u[0] })
        }
        fn value_and_gradient(&self, u: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError> {
            Ok((self.value(u)?, vec![-1.0]))
        }
    }
    let result = solve(&Broken, &mut UnitBox, &[0.0], &PgdSettings::default()).unwrap();
    assert!(!result.converged);
    assert!(result.stopped_by.unwrap().contains("not finite"));
    assert!(result.objective.is_finite());
}

#[test]
fn fista_does_not_stop_on_a_small_gradient_mapping_while_j_is_far_from_its_minimum() {
    // J(u) = ½·10⁶·(u₀ − ½)² + u₁/10 on [−1, 1]²: from (−1, 1), ‖∇J(u₀)‖ ≈ 1.5e6 puts the
    // gradient-mapping threshold at 0.15, above the flat coordinate's slope 0.1. The
    // gradient-mapping test passes once u₀ has settled, with u₁ still near 1 (J 0.2 above its
    // minimum); the Frank–Wolfe certificate keeps the method going to the corner u₁ = −1.
    struct StiffAndFlat;
    impl SmoothObjective for StiffAndFlat {
        fn value(&self, u: &[f64]) -> Result<f64, ObjectiveError> {
            Ok(0.5e6 * (u[0] - 0.5).powi(2) + 0.1 * u[1])
        }
        fn value_and_gradient(&self, u: &[f64]) -> Result<(f64, Vec<f64>), ObjectiveError> {
            Ok((self.value(u)?, vec![1e6 * (u[0] - 0.5), 0.1]))
        }
    }
    let settings = PgdSettings {
        max_iterations: 20_000,
        projection_accuracy_kw: 0.0,
        ..PgdSettings::default()
    };
    let result = solve(&StiffAndFlat, &mut UnitBox, &[-1.0, 1.0], &settings).unwrap();
    assert!(result.converged, "{:?}", result.stopped_by);
    assert!(result.timings.certificates >= 1);
    assert!(
        (result.power_kw[0] - 0.5).abs() < 1e-6,
        "{:?}",
        result.power_kw
    );
    // The minimum is J = −0.1; the certificate allows 5e-7 of |J|.
    assert!(
        result.objective + 0.1 <= 5e-7 * 0.1,
        "J = {}",
        result.objective
    );
}

/// Eight 15-min intervals of a 50 kWh car on 22 kW with 90 % losses each way, from 0.5 to
/// 0.68-0.72.
fn eight_intervals() -> v2g::schedule::feasible::Bounds {
    v2g::schedule::feasible::Bounds {
        steps: 8,
        p_max_kw: 22.0,
        discharge_max_kw: vec![22.0; 8],
        charge_gain: 0.9 * 0.25 / 50.0,
        discharge_gain: 0.25 / (0.9 * 50.0),
        soh: 1.0,
        e0: 0.5,
        e_min: 0.2,
        e_max: 0.9,
        final_lo: 0.68,
        final_hi: 0.72,
    }
}

/// A QP rebound to another session's constraints (`OmegaQp::rebind`: the trade-off reuses
/// clarabel's set-up across ρ, the fleet across a worker's rows) solves that session's
/// problem exactly as a QP built for it does, also when the objective's scale changes. A
/// different layout is refused.
#[test]
fn a_rebound_qp_solves_the_new_sessions_problem() {
    use clarabel::algebra::CscMatrix;
    use v2g::schedule::feasible::Bounds;
    use v2g::schedule::omega_qp::OmegaQp;

    let first = eight_intervals();
    // A small battery on a slow charger: data of another scale than the first session's.
    let second = Bounds {
        p_max_kw: 3.7,
        discharge_max_kw: vec![3.7; 8],
        charge_gain: 0.95 * 0.25 / 6.0,
        discharge_gain: 0.25 / (0.95 * 6.0),
        e0: 0.6,
        final_lo: 0.79,
        final_hi: 0.81,
        ..first.clone()
    };
    let (n, x) = (3 * first.steps, 2 * first.steps);
    let identity =
        || CscMatrix::new_from_triplets(n, n, (0..x).collect(), (0..x).collect(), vec![1.0; x]);
    // min ½‖z − v‖²: q = −v on the powers.
    let q: Vec<f64> = (0..n)
        .map(|i| {
            if i < x {
                -(3.0 + (i as f64).sin() * 4.0)
            } else {
                0.0
            }
        })
        .collect();
    let mut reused = OmegaQp::new(&first, identity(), &q, &[], 1e-12).unwrap();
    let before = reused.solve(None, &q).unwrap().point;
    assert!(reused.rebind(&second, &[]));
    // The second session's objective at another scale (its Hessian, as a Newton step's
    // changes from one session to the next): the same minimiser, other data norms.
    let scaled = |values: &[f64]| values.iter().map(|v| 100.0 * v).collect::<Vec<f64>>();
    let (p_second, q_second) = (scaled(&identity().nzval), scaled(&q));
    let after = reused.solve(Some(&p_second), &q_second).unwrap().point;
    let mut built = identity();
    built.nzval.clone_from(&p_second);
    let fresh = OmegaQp::new(&second, built, &q_second, &[], 1e-12)
        .unwrap()
        .solve(None, &q_second)
        .unwrap()
        .point;
    // Exactly, not only within the tolerance: a fleet's rows must not depend on the rows
    // their worker solved before (clarabel's equilibration, if on, would keep the first
    // session's scaling).
    assert_eq!(after, fresh, "rebound vs built for the second session");
    assert!(
        second.violation(&after) <= 1e-8,
        "outside the new Ω: {after:?}"
    );
    let final_energy = |b: &Bounds, p: &[f64]| *b.energy(p).last().unwrap();
    assert!(
        (final_energy(&first, &before) - 0.70).abs() <= 0.021
            && (final_energy(&second, &after) - 0.80).abs() <= 0.011,
        "each solve ends in its own session's target window"
    );
    let longer = Bounds {
        steps: 9,
        ..second.clone()
    };
    assert!(!reused.rebind(&longer, &[]), "another T is another layout");
    let restricted = Bounds {
        discharge_max_kw: vec![2.0; 8],
        ..second
    };
    assert!(
        !reused.rebind(&restricted, &[]),
        "a discharge limit below p_max adds a row per interval"
    );
    // Sessions restricted in other intervals (no selling where a round trip pays) share
    // one layout: a QP built for one solves the other exactly as one built for it.
    let mut built_restricted =
        OmegaQp::new(&restricted, identity(), &q_second, &[], 1e-12).unwrap();
    let elsewhere = Bounds {
        discharge_max_kw: [0.0, 0.0, 3.7, 3.7, 3.7, 3.7, 0.0, 3.7].to_vec(),
        ..restricted.clone()
    };
    assert!(built_restricted.rebind(&elsewhere, &[]));
    let rebound = built_restricted.solve(None, &q_second).unwrap().point;
    let fresh = OmegaQp::new(&elsewhere, identity(), &q_second, &[], 1e-12)
        .unwrap()
        .solve(None, &q_second)
        .unwrap()
        .point;
    assert_eq!(
        rebound, fresh,
        "rebound vs built for the other restrictions"
    );
    let sells = |x: &[f64], t: usize| x[elsewhere.steps + t];
    assert!(
        [0, 1, 6].iter().any(|&t| sells(&after, t) > 0.1),
        "unrestricted, the objective sells in those intervals: {after:?}"
    );
    assert!(
        elsewhere.violation(&rebound) <= 1e-8
            && [0, 1, 6].iter().all(|&t| sells(&rebound, t) <= 1e-8),
        "no selling where the session forbids it: {rebound:?}"
    );
}

/// A QP that tries the previous solution's active set (`OmegaQp::trying_active_sets`, the
/// Newton step's) gives clarabel's minimiser: on a set that still holds (the objective
/// moved a little, as between Newton steps), including an interval idle at e_max, where
/// the held rows imply one another, and when the objective moves so far that the set is
/// wrong and clarabel must solve.
#[test]
fn a_qp_on_the_previous_active_set_gives_clarabels_minimiser() {
    use clarabel::algebra::CscMatrix;
    use v2g::schedule::feasible::Bounds;
    use v2g::schedule::omega_qp::OmegaQp;

    let bounds = Bounds {
        e_max: 0.85,
        final_lo: 0.2,
        final_hi: 0.85,
        ..eight_intervals()
    };
    let (n, x) = (3 * bounds.steps, 2 * bounds.steps);
    // ½‖P⁺ − v⁺‖² + 25·‖P⁻ − v⁻‖² + 5e-4·‖e‖²: curvature on the energies, as a Newton
    // step has; selling weighs more, so that charging into e_max is cut, not offset by
    // selling at once.
    let hessian = || {
        let weight = |i: usize| match i {
            i if i < bounds.steps => 1.0,
            i if i < x => 50.0,
            _ => 1e-3,
        };
        let weights = (0..n).map(weight).collect();
        CscMatrix::new_from_triplets(n, n, (0..n).collect(), (0..n).collect(), weights)
    };
    // Full charging into e_max, two idle intervals there, then discharging to the target.
    let net: [f64; 8] = [22.0, 22.0, 22.0, 22.0, 0.0, 0.0, -22.0, -22.0];
    let linear = |scale: f64| -> Vec<f64> {
        let mut q = vec![0.0; n];
        for (t, v) in net.iter().enumerate() {
            q[t] = -scale * v.max(0.0);
            q[bounds.steps + t] = -50.0 * scale * (-v).max(0.0);
        }
        q
    };
    let plain = |q: &[f64]| {
        let mut qp = OmegaQp::new(&bounds, hessian(), q, &[], 1e-12).unwrap();
        qp.solve(None, q).unwrap().point
    };
    let mut trying = OmegaQp::new(&bounds, hessian(), &linear(1.0), &[], 1e-12)
        .unwrap()
        .trying_active_sets();
    let mut on_active_set = 0;
    // The last objective reverses the schedule: a wrong set, which must be refused.
    for scale in [1.0, 1.001, 1.002, 0.999, -1.0] {
        let q = linear(scale);
        let solved = trying.solve(Some(&hessian().nzval), &q).unwrap();
        on_active_set += usize::from(solved.on_active_set);
        let reference = plain(&q);
        // clarabel's point is accurate to about the square root of its gap: compare the
        // objective, and the point loosely.
        let objective = |point: &[f64]| {
            let energy = &bounds.energy(point)[1..];
            let z: Vec<f64> = point.iter().chain(energy).copied().collect();
            let weights = hessian().nzval;
            z.iter()
                .zip(&weights)
                .zip(&q)
                .map(|((z, w), q)| 0.5 * w * z * z + q * z)
                .sum::<f64>()
        };
        let (fast, exact) = (objective(&solved.point), objective(&reference));
        assert!(
            fast <= exact + 1e-10 * exact.abs(),
            "scale {scale}: {fast} above clarabel's {exact}"
        );
        let gap = solved
            .point
            .iter()
            .zip(&reference)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(gap <= 1e-4, "scale {scale}: {gap} kW from clarabel's");
        assert!(bounds.violation(&solved.point) <= 1e-9, "scale {scale}");
        if scale < 0.0 {
            assert!(
                !solved.on_active_set,
                "a reversed objective has another set"
            );
        }
    }
    assert_eq!(on_active_set, 3, "the three small moves keep the set");
    let idle = plain(&linear(1.0));
    let energy = bounds.energy(&idle);
    for t in [4, 5] {
        assert!(
            idle[t].abs() < 1e-5 && idle[bounds.steps + t].abs() < 1e-5,
            "interval {t} idles: {idle:?}"
        );
        assert!((energy[t + 1] - 0.85).abs() < 1e-6, "at e_max: {energy:?}");
    }
}

/// Where the price is near zero, charging and discharging at once costs almost nothing: a
/// wear term in the net C-rate has no curvature along P⁻ₜ = η²·P⁺ₜ, and a price just below
/// zero makes that direction pay a little, up to P⁺ₜ + P⁻ₜ = p_max. clarabel ends with that
/// row's slack and multiplier both near zero; the next QP must still hold it, or its
/// system leaves the flat direction free and is refused as inaccurate.
#[test]
fn a_degenerate_power_limit_stays_in_the_active_set() {
    use clarabel::algebra::CscMatrix;
    use v2g::schedule::omega_qp::OmegaQp;

    let bounds = eight_intervals();
    let steps = bounds.steps;
    let n = 3 * steps;
    let (k_in, k_out) = (bounds.charge_gain, bounds.discharge_gain);
    // ½·w·(k⁺P⁺ − k⁻P⁻ − cₜ)² per interval (the net C-rate tracking a target) and a little
    // curvature on the energies: the upper triangle of P.
    let w = 1e4;
    let hessian = || {
        let (mut rows, mut cols, mut vals) = (vec![], vec![], vec![]);
        for t in 0..steps {
            let (i, o) = (t, steps + t);
            rows.extend([i, i, o]);
            cols.extend([i, o, o]);
            vals.extend([w * k_in * k_in, -w * k_in * k_out, w * k_out * k_out]);
            rows.push(2 * steps + t);
            cols.push(2 * steps + t);
            vals.push(1e-3);
        }
        CscMatrix::new_from_triplets(n, n, rows, cols, vals)
    };
    let target = [0.05, 0.05, 0.03, 0.0, 0.0, 0.01, 0.02, 0.03];
    let linear = |scale: f64| -> Vec<f64> {
        let mut q = vec![0.0; n];
        for (t, c) in target.iter().enumerate() {
            // −w·cₜ·(k⁺, −k⁻) from the square, and a price of −3e-4 € per kW and interval.
            q[t] = -w * scale * c * k_in - 3e-4;
            q[steps + t] = w * scale * c * k_out + 3e-4;
        }
        q
    };
    let mut trying = OmegaQp::new(&bounds, hessian(), &linear(1.0), &[], 1e-8)
        .unwrap()
        .trying_active_sets();
    let mut on_active_set = 0;
    for scale in [1.0, 1.001, 1.002, 0.999] {
        let q = linear(scale);
        let solved = trying.solve(Some(&hessian().nzval), &q).unwrap();
        on_active_set += usize::from(solved.on_active_set);
        let simultaneous = (0..steps)
            .map(|t| solved.point[t].min(solved.point[steps + t]))
            .fold(0.0f64, f64::max);
        assert!(
            simultaneous > 1.0,
            "scale {scale}: the price pays for charging and discharging at once, {simultaneous} kW"
        );
        assert!(bounds.violation(&solved.point) <= 1e-9, "scale {scale}");
    }
    assert_eq!(on_active_set, 3, "the three small moves keep the set");
}
