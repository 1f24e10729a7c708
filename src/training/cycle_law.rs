//! The window term's depth law and the cycling part's throughput law, from cycle-ageing tests
//! ([`crate::data::ageing_tests::CYCLE_TESTS`]).
//!
//! A cell cycled over one depth of discharge D loses q = F(D)·EFCᵖ of its capacity after EFC
//! equivalent full cycles: [`super::power_fit::pooled`] fits one p and ln F(D) per depth, and
//! a straight line through ln F against ln D gives s = d ln F / d ln D. As with the storage
//! law, the rate at a given state of the cell grows as F^(1/p), so the cycling wear per EFC of
//! a cell in a given state grows with the depth as D^(s/p). The window term prices one cycle
//! down by D and back (Θ = 2·D) as ((2 + κ)·D + ε)^γ − ε^γ, ∝ D^(γ − 1) per EFC (a cycle is
//! D of them) where (2 + κ)·D ≫ ε: so γ = 1 + s/p, the `exponent` of `[model] depth_law`.
//! The fade ∝ EFCᵖ is the cycling scale's throughput law (1 + efc)^(p − 1):
//! `[model] efc_exponent = p − 1`.
//!
//! κ (`depth_weight`) does not show in full cycles: it scales one cycle's wear by
//! (2 + κ)^γ, which the trained β takes. It weighs a window's depth against charge moved
//! without a matching discharge, which only tests of partial cycles show.

use serde::Serialize;

use super::power_fit::{
    Concern, LawFitError, Words, concerns, law_lines, range, slope_per_kelvin, spread_concerns,
};
use crate::data::ageing_tests::AgeingCheck;

/// One depth of a fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleLevel {
    pub depth: f64,
    /// Checks fitted (efc > 0).
    pub checks: usize,
    pub last_efc: f64,
    /// The loss at the last check, the control's calendar loss taken off.
    pub last_loss: f64,
    pub ln_f: f64,
    /// ln F(D) minus the straight line through all of them in ln D.
    pub off_line: f64,
    /// This depth's own power of the throughput (None with checks at one EFC only).
    pub own_p: Option<f64>,
}

/// The fit of the tests at one temperature.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleLaw {
    /// The test temperature, if the table gives one.
    pub celsius: Option<f64>,
    pub levels: Vec<CycleLevel>,
    /// The power of the throughput, q ∝ EFCᵖ.
    pub p: f64,
    /// s = d ln F / d ln D.
    pub ln_f_slope: f64,
    /// γ = 1 + s/p: below 1 the wear per EFC falls with the depth, which the window term
    /// (convex, γ ≥ 1) cannot hold.
    pub depth_exponent: f64,
    /// p − 1: the cycling rate ∝ (1 + efc)^(p − 1).
    pub efc_exponent: f64,
}

/// A γ this close to 1 is a wear per EFC that does not depend on the depth.
const NO_DEPTH: f64 = 0.02;

/// How the tests' wear per EFC grows with the depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DepthResponse {
    /// γ ≥ 1 + [`NO_DEPTH`]: the window term's depth law can hold it.
    Grows { exponent: f64 },
    /// |γ − 1| < [`NO_DEPTH`]: the rate terms price it without the window term.
    Flat { exponent: f64 },
    /// γ ≤ 1 − [`NO_DEPTH`]: falls with the depth, which the convex window term cannot hold.
    Falls { exponent: f64 },
}

impl CycleLaw {
    pub fn depth_response(&self) -> DepthResponse {
        let exponent = self.depth_exponent;
        if (exponent - 1.0).abs() < NO_DEPTH {
            DepthResponse::Flat { exponent }
        } else if exponent > 1.0 {
            DepthResponse::Grows { exponent }
        } else {
            DepthResponse::Falls { exponent }
        }
    }

    /// p − 1, if the fade does not accelerate with the cycles (0 < p ≤ 1): the value
    /// `[model] efc_exponent` can hold.
    pub fn holdable_efc_exponent(&self) -> Option<f64> {
        Some(self.efc_exponent).filter(|&e| e > -1.0 && e <= 0.0)
    }

    /// What the fit shows that the held laws do not carry.
    pub fn concerns(&self) -> Vec<Concern> {
        concerns(
            self.levels.iter().filter_map(|l| l.own_p),
            self.levels.iter().map(|l| l.off_line),
        )
    }

    /// A concern in the words of cycle tests.
    pub fn explain(concern: Concern) -> String {
        match concern {
            Concern::SeveralPowers { low, high } => format!(
                "the depths age with different powers of the throughput ({low:.3}–{high:.3}): more than one loss mechanism (break-in, a knee), so p and γ hold only over the tested range"
            ),
            Concern::Curved { off } => format!(
                "ln F is off its straight line in ln depth by up to {off:.2}: depth^(γ − 1) follows this law only as a chord over the tested depths"
            ),
        }
    }
}

/// The laws of a cycle-test table: what `v2g cycle-law --json` prints beside the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CycleFit {
    /// Rows of the table (0-efc checks included).
    pub checks: usize,
    /// One fit per test temperature, in increasing temperature.
    pub laws: Vec<CycleLaw>,
    /// With tests at several temperatures: the one law a model holds for all of them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub across_temperatures: Option<AcrossTemperatures>,
}

impl CycleFit {
    pub fn of(checks: &[AgeingCheck]) -> Result<Self, LawFitError> {
        let laws = fit(checks)?;
        Ok(Self {
            checks: checks.len(),
            across_temperatures: AcrossTemperatures::of(&laws),
            laws,
        })
    }
}

/// Tests at several temperatures as one law: the model's depth and throughput laws do not
/// depend on the temperature, so γ and p are the means of the temperatures' fits, and the
/// cycling rate grows with it as e^(c·T).
///
/// At a given state of the cell the wear per EFC grows as F^(1/p) (as with the depth), so
/// c = d ln F(D₀)/dT ÷ p̄: the least-squares slope over the temperatures of each fit's line
/// ln F = a + s·ln D at one reference depth D₀ (the geometric mean of the tested depths),
/// divided by the mean power p̄.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AcrossTemperatures {
    /// The test temperatures, °C.
    pub celsius: Vec<f64>,
    /// Mean p.
    pub p: f64,
    /// Mean γ.
    pub depth_exponent: f64,
    /// Mean p − 1.
    pub efc_exponent: f64,
    /// D₀.
    pub reference_depth: f64,
    /// ln F(D₀) of each temperature.
    pub ln_f: Vec<f64>,
    /// c, per K: `[model] cycling_per_kelvin`.
    pub cycling_per_kelvin: f64,
    /// The largest and smallest p and γ of the temperatures' fits.
    pub p_range: (f64, f64),
    pub depth_exponent_range: (f64, f64),
}

impl AcrossTemperatures {
    /// What the means do not carry: p or γ that differ between the temperatures.
    pub fn concerns(&self) -> Vec<String> {
        spread_concerns(&[("p", self.p_range), ("γ", self.depth_exponent_range)])
    }

    /// None unless at least two fits have distinct temperatures.
    pub fn of(laws: &[CycleLaw]) -> Option<Self> {
        let celsius: Vec<f64> = laws.iter().map(|l| l.celsius).collect::<Option<_>>()?;
        let ln_depths: Vec<f64> = laws
            .iter()
            .flat_map(|l| l.levels.iter().map(|level| level.depth.ln()))
            .collect();
        let ln_reference = ln_depths.iter().sum::<f64>() / ln_depths.len() as f64;
        let ln_f: Vec<f64> = laws
            .iter()
            .map(|law| {
                // Any level's point on the line, moved along it to D₀.
                let level = &law.levels[0];
                level.ln_f - level.off_line + law.ln_f_slope * (ln_reference - level.depth.ln())
            })
            .collect();
        let slope = slope_per_kelvin(&celsius, &ln_f)?;
        let n = laws.len() as f64;
        let p = laws.iter().map(|l| l.p).sum::<f64>() / n;
        Some(Self {
            p,
            depth_exponent: laws.iter().map(|l| l.depth_exponent).sum::<f64>() / n,
            efc_exponent: p - 1.0,
            reference_depth: ln_reference.exp(),
            cycling_per_kelvin: slope / p,
            p_range: range(laws.iter().map(|l| l.p)),
            depth_exponent_range: range(laws.iter().map(|l| l.depth_exponent)),
            ln_f,
            celsius,
        })
    }
}

const WORDS: Words = Words {
    tests: "cycle tests",
    at: "cycling at",
    level: "depth",
    clock: "throughput",
};

/// Fits the laws at each test temperature (one fit when the table gives none), in increasing
/// temperature.
pub fn fit(checks: &[AgeingCheck]) -> Result<Vec<CycleLaw>, LawFitError> {
    Ok(law_lines(checks, WORDS, f64::ln)?
        .into_iter()
        .map(|line| CycleLaw {
            celsius: line.celsius,
            levels: line
                .fit
                .levels
                .iter()
                .zip(&line.off_line)
                .map(|(l, &off_line)| CycleLevel {
                    depth: l.level,
                    checks: l.checks,
                    last_efc: l.last_clock,
                    last_loss: l.last_loss,
                    ln_f: l.ln_k,
                    off_line,
                    own_p: l.own_p,
                })
                .collect(),
            p: line.fit.p,
            ln_f_slope: line.slope,
            depth_exponent: 1.0 + line.slope / line.fit.p,
            efc_exponent: line.fit.p - 1.0,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact q = c·D^s·EFCᵖ at a few depths and throughputs.
    fn exact(c: f64, s: f64, p: f64) -> Vec<AgeingCheck> {
        let mut rows = vec![];
        for depth in [0.1, 0.3, 0.9] {
            for efc in [0.0, 50.0, 150.0, 400.0] {
                let loss = c * f64::powf(depth, s) * f64::powf(efc, p);
                rows.push(AgeingCheck {
                    level: depth,
                    clock: efc,
                    relative_capacity: 1.0 - loss,
                    celsius: None,
                    calendar_loss: None,
                });
            }
        }
        rows
    }

    #[test]
    fn an_exact_law_gives_gamma_one_plus_s_over_p() {
        let law = &fit(&exact(2e-4, 0.96, 0.68)).unwrap()[0];
        assert!((law.p - 0.68).abs() < 1e-12, "p {}", law.p);
        assert!((law.ln_f_slope - 0.96).abs() < 1e-12);
        assert!((law.depth_exponent - (1.0 + 0.96 / 0.68)).abs() < 1e-12);
        assert!((law.efc_exponent + 0.32).abs() < 1e-12);
        assert!(law.levels.iter().all(|l| l.off_line.abs() < 1e-12));
        assert_eq!(law.levels[2].last_efc, 400.0);
        assert_eq!(law.levels[0].checks, 3);
    }

    #[test]
    fn tests_at_three_temperatures_give_the_growth_per_kelvin_at_the_mean_power() {
        // F(D) = c(T)·D^s with ln c falling 0.026 per K: c = −0.026 / p.
        let mut rows = vec![];
        for celsius in [10.0, 25.0, 35.0] {
            let c = 2e-4 * f64::exp(-0.026 * (celsius - 25.0));
            rows.extend(exact(c, 0.96, 0.68).into_iter().map(|check| AgeingCheck {
                celsius: Some(celsius),
                ..check
            }));
        }
        let fit = CycleFit::of(&rows).unwrap();
        assert_eq!(fit.laws.len(), 3);
        let across = fit.across_temperatures.unwrap();
        assert_eq!(across.celsius, vec![10.0, 25.0, 35.0]);
        assert!(
            (across.cycling_per_kelvin + 0.026 / 0.68).abs() < 1e-9,
            "{across:?}"
        );
        assert!((across.depth_exponent - (1.0 + 0.96 / 0.68)).abs() < 1e-9);
        assert!((across.efc_exponent + 0.32).abs() < 1e-9);
        // The geometric mean of 0.1, 0.3 and 0.9.
        assert!((across.reference_depth - 0.3).abs() < 1e-12);
        // One temperature: nothing across.
        assert!(
            CycleFit::of(&exact(2e-4, 0.96, 0.68))
                .unwrap()
                .across_temperatures
                .is_none()
        );
    }

    #[test]
    fn a_wear_per_cycle_that_falls_with_depth_gives_gamma_below_one() {
        let law = &fit(&exact(2e-4, -0.2, 0.5)).unwrap()[0];
        assert!((law.depth_exponent - 0.6).abs() < 1e-12);
    }

    #[test]
    fn one_depth_is_refused_in_the_tests_words() {
        let one: Vec<AgeingCheck> = exact(2e-4, 0.96, 0.68)
            .into_iter()
            .filter(|c| c.level == 0.3)
            .collect();
        let err = fit(&one).unwrap_err();
        assert!(matches!(err, LawFitError::OneLevel { found: 1, .. }));
        assert!(
            err.to_string()
                .starts_with("cycle tests: tests at 1 depth level(s)")
        );
    }
}
