//! Whether the cycling wear per charge moved grows with the C-rate, from cycle-ageing tests
//! over C-rates at one depth ([`crate::data::ageing_tests::RATE_TESTS`]).
//!
//! A cell cycled at one C-rate C loses q = F(C)·EFCᵖ of its capacity after EFC equivalent
//! full cycles: [`super::power_fit::law_lines`] fits one p and ln F(C) per rate, and a straight
//! line through ln F against ln C gives s = d ln F / d ln C. As with the depth, the rate at a
//! given state of the cell grows as F^(1/p), so its wear per EFC grows with the C-rate as
//! C^m, m = s/p.
//!
//! The rate terms price cycling as B(efc)·(a·|c| + PICNN's even part): a·|c| is a wear per
//! charge moved that does not depend on the rate, the PICNN's even part the growth with it.
//! EV capacity records cannot tell a growth with the rate from one with the depth (the days
//! that cycle deeper also run the V2G steps at higher rates), so a PICNN trained on them may
//! learn a rate dependence the cell does not have. Tests with |m| < [`NO_RATE`] show none:
//! the model then holds the PICNN's rate shape at zero (`[model] flat_rate_law`), and the
//! throughput term and the window term carry all cycling.

use serde::Serialize;

use super::power_fit::{Concern, LawFitError, Words, concerns, law_lines};
use crate::data::ageing_tests::AgeingCheck;

/// An |m| below this is a wear per EFC that does not depend on the C-rate: over a fourfold
/// range of rates it changes by less than 15 %, about what a test protocol's own artefacts
/// make of a cell without any rate dependence (a stored control that ages a little unlike
/// the cycled cells: the generator of the shipped cells, whose cycling does not read the
/// rate, gives m = 0.06 through `validation/cycle_fit.py --rate-csv`).
pub const NO_RATE: f64 = 0.1;

/// One C-rate of a fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RateLevel {
    /// Per h.
    pub c_rate: f64,
    /// Checks fitted (efc > 0).
    pub checks: usize,
    pub last_efc: f64,
    /// The loss at the last check, the control's calendar loss taken off.
    pub last_loss: f64,
    pub ln_f: f64,
    /// ln F(C) minus the straight line through all of them in ln C.
    pub off_line: f64,
    /// This rate's own power of the throughput (None with checks at one EFC only).
    pub own_p: Option<f64>,
}

/// The fit of the tests at one temperature.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RateLaw {
    /// The test temperature, if the table gives one.
    pub celsius: Option<f64>,
    pub levels: Vec<RateLevel>,
    /// The power of the throughput, q ∝ EFCᵖ.
    pub p: f64,
    /// s = d ln F / d ln C.
    pub ln_f_slope: f64,
    /// m = s/p: the wear per EFC ∝ C^m at a given state of the cell.
    pub rate_exponent: f64,
}

/// How the tests' wear per EFC responds to the C-rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RateResponse {
    /// |m| < [`NO_RATE`]: the model can hold its rate shape flat.
    Flat { exponent: f64 },
    /// m ≥ [`NO_RATE`]: the PICNN's shape carries it, trained from the capacities.
    Grows { exponent: f64 },
    /// m ≤ −[`NO_RATE`]: falls with the rate, which a convex rate shape cannot hold.
    Falls { exponent: f64 },
}

impl RateLaw {
    pub fn response(&self) -> RateResponse {
        let exponent = self.rate_exponent;
        if exponent.abs() < NO_RATE {
            RateResponse::Flat { exponent }
        } else if exponent > 0.0 {
            RateResponse::Grows { exponent }
        } else {
            RateResponse::Falls { exponent }
        }
    }

    /// What the fit shows that the held law does not carry.
    pub fn concerns(&self) -> Vec<String> {
        concerns(
            self.levels.iter().filter_map(|l| l.own_p),
            self.levels.iter().map(|l| l.off_line),
        )
        .into_iter()
        .map(|concern| match concern {
            Concern::SeveralPowers { low, high } => format!(
                "the C-rates age with different powers of the throughput ({low:.3}–{high:.3}): more than one loss mechanism, so the flat law holds only over the tested rates"
            ),
            Concern::Curved { off } => format!(
                "ln F is off its straight line in ln C-rate by up to {off:.2}: C^m follows these tests only as a chord over the tested rates"
            ),
        })
        .collect()
    }
}

/// The laws of a rate-test table: what `v2g rate-law --json` prints beside the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RateFit {
    /// Rows of the table (0-efc checks included).
    pub checks: usize,
    /// One fit per test temperature, in increasing temperature.
    pub laws: Vec<RateLaw>,
}

impl RateFit {
    pub fn of(checks: &[AgeingCheck]) -> Result<Self, LawFitError> {
        Ok(Self {
            checks: checks.len(),
            laws: fit(checks)?,
        })
    }
}

const WORDS: Words = Words {
    tests: "rate tests",
    at: "cycling at",
    level: "C-rate",
    clock: "throughput",
};

/// Fits the laws at each test temperature (one fit when the table gives none), in increasing
/// temperature.
pub fn fit(checks: &[AgeingCheck]) -> Result<Vec<RateLaw>, LawFitError> {
    Ok(law_lines(checks, WORDS, f64::ln)?
        .into_iter()
        .map(|line| RateLaw {
            celsius: line.celsius,
            levels: line
                .fit
                .levels
                .iter()
                .zip(&line.off_line)
                .map(|(l, &off_line)| RateLevel {
                    c_rate: l.level,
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
            rate_exponent: line.slope / line.fit.p,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact q = c·C^s·EFCᵖ at a few C-rates and throughputs.
    fn exact(s: f64, p: f64) -> Vec<AgeingCheck> {
        let mut rows = vec![];
        for c_rate in [0.25, 0.5, 1.0, 2.0] {
            for efc in [0.0, 50.0, 150.0, 400.0] {
                let loss = 2e-4 * f64::powf(c_rate, s) * f64::powf(efc, p);
                rows.push(AgeingCheck {
                    level: c_rate,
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
    fn an_exact_law_gives_m_equal_to_s_over_p() {
        let law = &fit(&exact(0.2, 0.68)).unwrap()[0];
        assert!((law.p - 0.68).abs() < 1e-12, "p {}", law.p);
        assert!((law.rate_exponent - 0.2 / 0.68).abs() < 1e-12);
        assert_eq!(
            law.response(),
            RateResponse::Grows {
                exponent: law.rate_exponent
            }
        );
        assert!(law.concerns().is_empty());
    }

    #[test]
    fn the_response_is_flat_only_within_the_threshold() {
        // m = s/p just inside and just outside ±NO_RATE.
        let p = 0.7;
        let inside = fit(&exact(0.99 * NO_RATE * p, p)).unwrap();
        assert!(matches!(inside[0].response(), RateResponse::Flat { .. }));
        let above = fit(&exact(1.01 * NO_RATE * p, p)).unwrap();
        assert!(matches!(above[0].response(), RateResponse::Grows { .. }));
        let below = fit(&exact(-1.01 * NO_RATE * p, p)).unwrap();
        assert!(matches!(below[0].response(), RateResponse::Falls { .. }));
    }

    #[test]
    fn one_rate_is_refused_in_the_tests_words() {
        let one: Vec<AgeingCheck> = exact(0.0, 0.68)
            .into_iter()
            .filter(|c| c.level == 0.5)
            .collect();
        let err = fit(&one).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("rate tests: tests at 1 C-rate level(s)"),
            "{err}"
        );
    }
}
