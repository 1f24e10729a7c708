//! The shipped cells load and give NASA's reference capacities; the usage table preserves
//! the integrals of the raw usage.

mod common;

use v2g::data::mat::load_cell;
use v2g::data::reference::CapacityCurve;
use v2g::data::usage::{Binning, UsageTable, pieces};

fn assert_capacities(file: &str, expected: &[f64], rel_tol: f64) {
    let cell = load_cell(&common::repo().join(file)).unwrap();
    let curve = CapacityCurve::measure(&cell).unwrap();
    let measured: Vec<f64> = curve.references.iter().map(|r| r.capacity_ah).collect();
    assert_eq!(measured.len(), expected.len(), "{file}: reference count");
    for (k, (m, e)) in measured.iter().zip(expected).enumerate() {
        assert!(
            (m - e).abs() <= rel_tol * e,
            "{file} reference {k}: {m:.5} Ah vs {e} Ah"
        );
    }
}

#[test]
fn rw26_reference_capacities_match_nasa_method() {
    let expected = [
        2.1472, 2.0818, 2.0464, 2.0145, 1.9861, 1.9603, 1.9409, 1.9192, 1.8977, 1.8845, 1.8603,
        1.8418, 1.8277, 1.8127,
    ];
    assert_capacities("data/nasa/RW26.mat", &expected, 1e-3);
}

#[test]
fn sim_b_reference_capacities() {
    let expected = [
        2.7278, 2.6639, 2.6361, 2.6167, 2.5972, 2.5778, 2.5611, 2.5444, 2.5306, 2.5167, 2.5028,
        2.4889, 2.4750, 2.4639, 2.4500, 2.4361, 2.4250, 2.4139, 2.4028, 2.3917, 2.3806, 2.3722,
        2.3611, 2.3500, 2.3389, 2.3306, 2.3194, 2.3111, 2.3000, 2.2917,
    ];
    assert_capacities("data/cells/sim-b.mat", &expected, 1e-3);
}

#[test]
fn sim_a_c_d_reference_counts_and_end_points() {
    for (file, first, last) in [
        ("data/cells/sim-a.mat", 2.7444, 2.3278),
        ("data/cells/sim-c.mat", 2.7250, 2.2583),
        ("data/cells/sim-d.mat", 2.7361, 2.2333),
    ] {
        let cell = load_cell(&common::repo().join(file)).unwrap();
        assert_eq!(cell.steps.len(), 87_120, "{file}: steps");
        let curve = CapacityCurve::measure(&cell).unwrap();
        assert_eq!(curve.references.len(), 30, "{file}: references");
        let q = |k: usize| curve.references[k].capacity_ah;
        assert!((q(0) - first).abs() < 1e-3 * first, "{file}: Q0 {}", q(0));
        assert!((q(29) - last).abs() < 1e-3 * last, "{file}: last {}", q(29));
    }
}

/// Raw integrals over the sample intervals, computed straight from the steps.
fn raw_integrals(cell: &v2g::data::Cell, curve: &CapacityCurve) -> [f64; 4] {
    let (origin, end) = (curve.origin_s(), curve.references.last().unwrap().time_s);
    let q0 = curve.initial_ah();
    let mut sums = [0.0; 4]; // hours, ∫c dt, ∫T dt, ∫age dt
    let mut previous: Option<(f64, f64)> = None;
    for step in &cell.steps {
        let t = &step.time_s;
        if t.is_empty() {
            continue;
        }
        let mut add = |t0: f64, t1: f64, c: f64, temp: f64| {
            if t0 >= origin && t0 < end {
                let h = (t1 - t0) / 3600.0;
                sums[0] += h;
                sums[1] += h * c;
                sums[2] += h * temp;
                sums[3] += h * ((t0 + t1) / 2.0 - origin) / 86_400.0;
            }
        };
        if let Some((t_end, temp_end)) = previous {
            add(t_end, t[0], 0.0, (temp_end + step.temperature_c[0]) / 2.0);
        }
        for i in 1..t.len() {
            let c = -(step.current_a[i - 1] + step.current_a[i]) / 2.0 / q0;
            let temp = (step.temperature_c[i - 1] + step.temperature_c[i]) / 2.0;
            add(t[i - 1], t[i], c, temp);
        }
        previous = Some((*t.last().unwrap(), *step.temperature_c.last().unwrap()));
    }
    sums
}

fn assert_aggregation_preserves_integrals(cell: &v2g::data::Cell, binning: Binning) {
    let curve = CapacityCurve::measure(cell).unwrap();
    let table = UsageTable::build(cell, &curve, binning).unwrap();
    let mut sums = [0.0; 4];
    for i in 0..table.len() {
        let h = table.hours[i];
        sums[0] += h;
        sums[1] += h * table.c_rate[i];
        sums[2] += h * table.temperature_c[i];
        sums[3] += h * table.age_days[i];
    }
    let raw = raw_integrals(cell, &curve);
    for (name, (agg, raw)) in ["hours", "∫c dt", "∫T dt", "∫age dt"]
        .iter()
        .zip(sums.iter().zip(raw))
    {
        assert!(
            (agg - raw).abs() <= 1e-9 * raw.abs().max(1.0),
            "{name}: aggregated {agg} vs raw {raw}"
        );
    }
    // The whole span between the first and the last reference is covered.
    let span_h = (curve.references.last().unwrap().time_s - curve.origin_s()) / 3600.0;
    assert!(
        (sums[0] - span_h).abs() < 1e-9 * span_h,
        "hours {} vs span {span_h}",
        sums[0]
    );
    // Each interval's rows sum to the time between its two references.
    let bounds = curve.boundaries_s();
    for k in 0..bounds.len() - 1 {
        let h: f64 = (0..table.len())
            .filter(|&i| table.interval[i] == k as u32)
            .map(|i| table.hours[i])
            .sum();
        let expected = (bounds[k + 1] - bounds[k]) / 3600.0;
        assert!(
            (h - expected).abs() < 1e-9 * expected,
            "interval {k}: {h} h vs {expected} h"
        );
    }
    // Aggregation really groups: far fewer rows than raw pieces.
    assert!(table.len() < pieces(cell, &curve).len());
}

#[test]
fn aggregation_preserves_integrals_on_a_synthetic_cell() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("synth.mat");
    common::write_cell(&path, &common::synthetic_steps(5));
    let cell = load_cell(&path).unwrap();
    assert_aggregation_preserves_integrals(&cell, Binning::default());
    // Hand check: 1 A for 7200 − 90k s: capacities 2, 1.975, 1.95, … Ah.
    let curve = CapacityCurve::measure(&cell).unwrap();
    assert!((curve.initial_ah() - 2.0).abs() < 1e-12);
    assert!(
        curve
            .interval_fade()
            .iter()
            .all(|f| (f - 0.0125).abs() < 1e-12)
    );
}

#[test]
fn aggregation_preserves_integrals_on_sim_a() {
    let cell = load_cell(&common::repo().join("data/cells/sim-a.mat")).unwrap();
    assert_aggregation_preserves_integrals(&cell, Binning::default());
    assert_aggregation_preserves_integrals(
        &cell,
        Binning {
            c_rate: 0.5,
            temperature_c: 5.0,
            soc: 0.25,
        },
    );
}

mod aggregation_property {
    use proptest::prelude::*;
    use v2g::data::reference::CapacityCurve;
    use v2g::data::usage::Binning;
    use v2g::data::{Cell, Step};

    /// A cell built in memory: reference discharges of 1 A with usage steps in between whose
    /// currents, temperatures, durations and sampling are drawn at random.
    fn cell(usage: &[(f64, f64, f64, usize)], references: usize) -> Cell {
        let mut steps = Vec::new();
        let mut t = 0.0;
        let mut push = |comment: &str,
                        current: f64,
                        temperature: f64,
                        seconds: f64,
                        samples: usize,
                        t: &mut f64| {
            let relative: Vec<f64> = (0..samples)
                .map(|i| seconds * i as f64 / (samples - 1) as f64)
                .collect();
            let time: Vec<f64> = relative.iter().map(|r| *t + r).collect();
            *t = time.last().unwrap() + 0.7;
            steps.push(Step {
                comment: comment.to_string(),
                kind: if current > 0.0 { 'D' } else { 'C' },
                voltage_v: vec![3.7; samples],
                current_a: (0..samples)
                    .map(|i| current * (1.0 + 0.01 * i as f64))
                    .collect(),
                temperature_c: (0..samples).map(|i| temperature + 0.1 * i as f64).collect(),
                relative_time_s: relative,
                time_s: time,
            });
        };
        for k in 0..references {
            push(
                "reference discharge",
                1.0,
                25.0,
                7000.0 - 50.0 * k as f64,
                50,
                &mut t,
            );
            for &(current, temperature, seconds, samples) in usage {
                push(
                    "random walk",
                    current,
                    temperature,
                    seconds,
                    samples,
                    &mut t,
                );
            }
        }
        Cell {
            name: "prop".into(),
            source: "prop.mat".into(),
            procedure: String::new(),
            description: String::new(),
            steps,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// Σ hours, ∫c dt, ∫T dt and ∫age dt of the grouped table equal the raw sums over pieces.
        #[test]
        fn grouped_integrals_equal_raw_sums(
            usage in prop::collection::vec((-4.5f64..4.5, 15.0f64..45.0, 10.0f64..4000.0, 2usize..40), 1..8),
            references in 3usize..6,
            c_width in 0.01f64..1.0,
            t_width in 0.1f64..5.0,
        ) {
            let cell = cell(&usage, references);
            let curve = CapacityCurve::measure(&cell).unwrap();
            let table = v2g::data::usage::UsageTable::build(&cell, &curve, Binning { c_rate: c_width, temperature_c: t_width, soc: 0.1 }).unwrap();
            let pieces = v2g::data::usage::pieces(&cell, &curve);
            let origin = curve.origin_s();
            let raw = pieces.iter().fold([0.0; 4], |mut s, p| {
                let h = (p.end_s - p.start_s) / 3600.0;
                s[0] += h;
                s[1] += h * p.c_rate;
                s[2] += h * p.temperature_c;
                s[3] += h * ((p.start_s + p.end_s) / 2.0 - origin) / 86_400.0;
                s
            });
            let grouped = (0..table.len()).fold([0.0; 4], |mut s, i| {
                let h = table.hours[i];
                s[0] += h;
                s[1] += h * table.c_rate[i];
                s[2] += h * table.temperature_c[i];
                s[3] += h * table.age_days[i];
                s
            });
            for k in 0..4 {
                prop_assert!((grouped[k] - raw[k]).abs() <= 1e-9 * raw[k].abs().max(1.0), "integral {}: {} vs {}", k, grouped[k], raw[k]);
            }
        }
    }
}

#[test]
fn ev_cells_reference_counts_and_end_points() {
    for (file, first, last) in [
        ("data/cells/sim-ev-a.mat", 2.7361, 2.5622),
        ("data/cells/sim-ev-b.mat", 2.7167, 2.5261),
        ("data/cells/sim-ev-c.mat", 2.7156, 2.4761),
        ("data/cells/sim-ev-d.mat", 2.7228, 2.4628),
    ] {
        let cell = load_cell(&common::repo().join(file)).unwrap();
        let curve = CapacityCurve::measure(&cell).unwrap();
        assert_eq!(curve.references.len(), 53, "{file}: references");
        let q = |k: usize| curve.references[k].capacity_ah;
        assert!((q(0) - first).abs() < 1e-3 * first, "{file}: Q0 {}", q(0));
        assert!((q(52) - last).abs() < 1e-3 * last, "{file}: last {}", q(52));
    }
}

/// The reference temperatures the reading term relies on: the lab cells' references run in a
/// chamber (within the `MIN_READING_SPAN_K` under which no reading sensitivity is fitted),
/// the EV cells' through the seasons; the first reference's offset is 0 by definition.
#[test]
fn reference_temperatures_lab_in_a_chamber_ev_through_the_seasons() {
    use v2g::training::reading::MIN_READING_SPAN_K;
    for (file, span_min, span_max) in [
        ("data/cells/sim-a.mat", 0.0, 0.2),
        ("data/cells/sim-d.mat", 0.0, 0.3),
        ("data/cells/sim-ev-a.mat", 18.0, 20.0),
        ("data/cells/sim-ev-c.mat", 18.0, 20.5),
    ] {
        let cell = load_cell(&common::repo().join(file)).unwrap();
        let curve = CapacityCurve::measure(&cell).unwrap();
        let offsets = curve.reading_offsets_k();
        assert_eq!(offsets.len(), curve.references.len() - 1);
        let temperatures: Vec<f64> = curve.references.iter().map(|r| r.temperature_c).collect();
        let span = temperatures
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
            - temperatures.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            (span_min..span_max).contains(&span),
            "{file}: span {span} K"
        );
        assert_eq!(span < MIN_READING_SPAN_K, span_max < 1.0, "{file}");
        let last = temperatures[temperatures.len() - 1] - temperatures[0];
        assert!((offsets[offsets.len() - 1] - last).abs() < 1e-12, "{file}");
    }
}

/// Throughput and state of charge of the usage table: the grouped ∫efc dt equals the raw sum
/// over the pieces, efc ends at ∫|I| dt / (2·Q₀) over the whole span, and the state of
/// charge stays in [0, 1], full (1) where each interval starts.
#[test]
fn usage_throughput_and_state_of_charge() {
    use v2g::data::usage::pieces;
    let cell = load_cell(&common::repo().join("data/cells/sim-ev-b.mat")).unwrap();
    let curve = CapacityCurve::measure(&cell).unwrap();
    let table = UsageTable::build(&cell, &curve, Binning::default()).unwrap();
    let raw = pieces(&cell, &curve);
    let hours = |p: &v2g::data::usage::Piece| (p.end_s - p.start_s) / 3600.0;
    let raw_efc: f64 = raw.iter().map(|p| hours(p) * p.efc).sum();
    let raw_soc: f64 = raw.iter().map(|p| hours(p) * p.soc).sum();
    let grouped_efc: f64 = (0..table.len())
        .map(|i| table.hours[i] * table.efc[i])
        .sum();
    let grouped_soc: f64 = (0..table.len())
        .map(|i| table.hours[i] * table.soc[i])
        .sum();
    assert!(
        (grouped_efc - raw_efc).abs() <= 1e-9 * raw_efc,
        "∫efc dt {grouped_efc} vs {raw_efc}"
    );
    assert!(
        (grouped_soc - raw_soc).abs() <= 1e-9 * raw_soc,
        "∫soc dt {grouped_soc} vs {raw_soc}"
    );
    let q0 = curve.initial_ah();
    let throughput: f64 = raw
        .iter()
        .map(|p| (p.c_rate * q0 * hours(p)).abs())
        .sum::<f64>()
        / (2.0 * q0);
    let last = raw.last().unwrap();
    let end_efc = last.efc + 0.5 * (last.c_rate * q0 * hours(last)).abs() / (2.0 * q0);
    assert!(
        (end_efc - throughput).abs() < 1e-9 * throughput,
        "{end_efc} vs {throughput}"
    );
    // Two years of EV use with V2G on workdays: hundreds of cycles, none decreasing.
    assert!((500.0..800.0).contains(&throughput), "efc {throughput}");
    assert!(raw.windows(2).all(|w| w[1].efc >= w[0].efc));
    assert!(raw.iter().all(|p| (0.0..=1.0).contains(&p.soc)));
    for b in curve.boundaries_s().iter().take(52) {
        let first = raw.iter().find(|p| p.start_s >= *b).unwrap();
        assert!(
            first.soc > 0.99,
            "soc {} at the start of a reference discharge",
            first.soc
        );
    }
}

/// A file whose header text lacks the comma after "MAT-file", as scipy's `savemat` writes it
/// ("MATLAB 5.0 MAT-file Platform: posix, …", NUL-padded), loads like the original.
#[test]
fn header_text_as_scipy_writes_it_is_accepted() {
    let original = common::repo().join("data/cells/sim-ev-b.mat");
    let mut bytes = std::fs::read(&original).unwrap();
    let text = b"MATLAB 5.0 MAT-file Platform: posix, Created on: Mon Dec 14 11:17:48 2026";
    bytes[..116].fill(0);
    bytes[..text.len()].copy_from_slice(text);
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("scipy-header.mat");
    std::fs::write(&copy, &bytes).unwrap();
    let (a, b) = (load_cell(&original).unwrap(), load_cell(&copy).unwrap());
    assert_eq!(a.steps.len(), b.steps.len());
    let (qa, qb) = (
        CapacityCurve::measure(&a).unwrap(),
        CapacityCurve::measure(&b).unwrap(),
    );
    assert_eq!(qa.relative(), qb.relative());
    assert_eq!(qa.initial_ah(), qb.initial_ah());
}
