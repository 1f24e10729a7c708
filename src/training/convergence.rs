//! Whether training had settled when it stopped.
//!
//! ```text
//! late fall = (L[n − k − 1] − L[n − 1]) / L[n − k − 1],   k = ⌈n / 10⌉
//! ```
//!
//! L is the training loss after each of the n epochs: the share of the loss that the last
//! tenth of the epochs still removed. The learning rate has decayed to its lowest there, so
//! a fall of more than [`STILL_FALLING`] means that more epochs would fit the capacities
//! better: on the shipped cells 400 epochs end at a fall of 1.7 %, on other chemistries' cells
//! at 4.7-8.4 %, and their fit keeps improving up to 1200 epochs (README, "The state-of-charge
//! law from storage tests").

use super::EpochLoss;

/// The late fall above which training is reported as still falling.
pub const STILL_FALLING: f64 = 0.03;

/// k: the number of last epochs of n that the late fall spans.
pub fn late_epochs(n: usize) -> usize {
    n.div_ceil(10)
}

/// The late fall of a training history; None for fewer than 10 epochs or a loss that is not
/// finite and positive where it is measured.
pub fn late_fall(history: &[EpochLoss]) -> Option<f64> {
    let n = history.len();
    if n < 10 {
        return None;
    }
    let k = late_epochs(n);
    let (before, last) = (history[n - k - 1].train, history[n - 1].train);
    (before.is_finite() && last.is_finite() && before > 0.0).then(|| (before - last) / before)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn history(losses: &[f64]) -> Vec<EpochLoss> {
        losses
            .iter()
            .enumerate()
            .map(|(epoch, &train)| EpochLoss {
                epoch,
                learning_rate: 0.1,
                train,
                validation: train,
            })
            .collect()
    }

    #[test]
    fn the_fall_spans_the_last_tenth_of_the_epochs() {
        // 20 epochs: k = 2, from the loss after epoch 17 to that after epoch 20.
        let mut losses = vec![1.0; 20];
        losses[17] = 0.5;
        losses[18] = 0.45;
        losses[19] = 0.4;
        assert_eq!(late_epochs(20), 2);
        let fall = late_fall(&history(&losses)).unwrap();
        assert!((fall - 0.2).abs() < 1e-12, "{fall}");
        // 25 epochs: k = ⌈2.5⌉ = 3, so the loss after epoch 22 (index 21) is the reference.
        assert_eq!(late_epochs(25), 3);
        let mut losses = vec![1.0; 25];
        losses[20] = 2.0;
        assert_eq!(late_fall(&history(&losses)).unwrap(), 0.0);
        losses[21] = 2.0;
        assert_eq!(late_fall(&history(&losses)).unwrap(), 0.5);
    }

    #[test]
    fn a_rising_loss_falls_by_a_negative_share() {
        let mut losses = vec![1.0; 10];
        losses[9] = 1.5;
        assert_eq!(late_fall(&history(&losses)).unwrap(), -0.5);
    }

    #[test]
    fn short_or_degenerate_histories_have_no_fall() {
        assert_eq!(late_fall(&history(&[1.0; 9])), None);
        assert_eq!(late_fall(&[]), None);
        assert_eq!(late_fall(&history(&[0.0; 10])), None);
        let mut losses = vec![1.0; 10];
        losses[9] = f64::NAN;
        assert_eq!(late_fall(&history(&losses)), None);
    }
}
