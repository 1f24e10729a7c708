//! Training targets: the measured cumulative fade of each cell after each interval, and
//! the linear map from per-row fade rates to those cumulative fades.
//!
//! For cell c with usage rows n (duration hₙ, interval kₙ) the predicted cumulative fade after
//! interval a is Σ_{n : kₙ ≤ a} r(conditionsₙ)·hₙ; its measured value is 1 − Q_{a+1}/Q₀.
//! Stacking all cells' intervals gives `cumulative = M · r` with M[(c,a), n] = hₙ·[kₙ ≤ a],
//! one matrix product per evaluation. A model with a depth term adds `W · w`, the depth fade
//! w of each 24-h window m counted by W[(c,a), m] = [kₘ ≤ a].
//!
//! A reference discharge reads a capacity that depends on the cell's temperature during it
//! (a warmer cell reaches the cut-off voltage later), so the measured fade is compared with
//! `M · r − β·d`, d the reference's temperature minus the cell's first one (K) and β ≥ 0 the
//! reading's sensitivity per K (see [`super::reading`]).

use burn::tensor::{Device, Tensor, TensorData};

use super::reading::{MIN_READING_SPAN_K, Reading, fitted_per_k, reference_span_k};
use crate::data::PreparedCell;
use crate::model::fade::{TensorReadError, column, scalar};
use crate::model::{Conditions, FadeModel, NetInput, Normalization, RateNet};

/// The usage rows of a set of cells with the targets of their capacity curves.
#[derive(Debug, Clone)]
pub struct FadeTargets {
    /// Raw conditions of every usage row of every cell.
    pub conditions: Conditions,
    /// Normalised inputs of every row.
    input: NetInput,
    /// `[intervals, rows]`: hours of each row counted in each cumulative fade.
    accumulate: Tensor<2>,
    /// `[windows, n_x]` normalised x and `[windows, 1]` depth and charge moved of every 24-h
    /// window.
    window_x: Tensor<2>,
    window_depth: Tensor<2>,
    window_moved: Tensor<2>,
    /// `[intervals, windows]`: 1 where a window's fade counts in a cumulative fade.
    accumulate_windows: Tensor<2>,
    /// `[intervals, 1]`: measured cumulative fade.
    measured: Tensor<2>,
    /// `[intervals, 1]`: the temperature of the reference ending each interval minus the
    /// cell's first reference's (K).
    reading_offsets: Tensor<2>,
    /// Σ d² of the offsets (K²); 0, so that β stays 0, when the references lie within
    /// [`MIN_READING_SPAN_K`].
    reading_energy: f64,
    /// Root-mean-square of the measured cumulative fades: the loss is in units of it.
    scale: f32,
}

impl FadeTargets {
    pub fn new(cells: &[&PreparedCell], norm: &Normalization, device: &Device) -> Self {
        use crate::training::evaluate::{conditions as row_conditions, window_conditions};
        let mut conditions = Conditions::default();
        let mut windows = Conditions::default();
        let mut depth = Vec::new();
        let mut moved = Vec::new();
        let mut measured = Vec::new();
        let mut offsets = Vec::new();
        // (first row, first window, first interval, cell)
        let mut blocks: Vec<(usize, usize, usize, &PreparedCell)> = Vec::new();
        for cell in cells {
            blocks.push((conditions.len(), windows.len(), measured.len(), cell));
            conditions.extend(&row_conditions(cell));
            windows.extend(&window_conditions(cell));
            depth.extend_from_slice(&cell.windows.depth);
            moved.extend_from_slice(&cell.windows.moved);
            measured.extend(cell.curve.relative().iter().skip(1).map(|q| 1.0 - q));
            offsets.extend(cell.curve.reading_offsets_k());
        }
        let (rows, n_windows, intervals) = (conditions.len(), windows.len(), measured.len());
        let mut accumulate = vec![0.0f32; intervals * rows];
        let mut accumulate_windows = vec![0.0f32; intervals * n_windows];
        for (first_row, first_window, first_interval, cell) in blocks {
            let n_intervals = cell.curve.references.len() - 1;
            for (i, (&k, &h)) in cell
                .usage
                .interval
                .iter()
                .zip(&cell.usage.hours)
                .enumerate()
            {
                for a in (k as usize)..n_intervals {
                    accumulate[(first_interval + a) * rows + first_row + i] = h as f32;
                }
            }
            for (m, &k) in cell.windows.interval.iter().enumerate() {
                for a in (k as usize)..n_intervals {
                    accumulate_windows[(first_interval + a) * n_windows + first_window + m] = 1.0;
                }
            }
        }
        let scale = (measured.iter().map(|m| m * m).sum::<f64>() / intervals.max(1) as f64)
            .sqrt()
            .max(1e-12) as f32;
        let reading_energy = if reference_span_k(cells) >= MIN_READING_SPAN_K {
            offsets.iter().map(|d| d * d).sum()
        } else {
            0.0
        };
        Self {
            reading_offsets: column(offsets.into_iter(), device),
            reading_energy,
            input: norm.input_of(&conditions, device),
            conditions,
            accumulate: Tensor::from_data(TensorData::new(accumulate, [intervals, rows]), device),
            window_x: norm.x(&windows, device),
            window_depth: column(depth.into_iter(), device),
            window_moved: column(moved.into_iter(), device),
            accumulate_windows: Tensor::from_data(
                TensorData::new(accumulate_windows, [intervals, n_windows]),
                device,
            ),
            measured: Tensor::from_data(
                TensorData::new(
                    measured.iter().map(|&m| m as f32).collect::<Vec<_>>(),
                    [intervals, 1],
                ),
                device,
            ),
            scale,
        }
    }

    /// Normalised mean squared error of the cumulative fade,
    /// mean(((M·r − β·d − measured)/scale)²), and the β it used (per K).
    pub fn loss<N: RateNet>(
        &self,
        model: &FadeModel<N>,
        reading: Reading,
    ) -> Result<(Tensor<1>, f64), TensorReadError> {
        let rate = model.rate_of(&self.input);
        let mut predicted = self.accumulate.clone().matmul(rate);
        // A cell shorter than a day has no window (and burn cannot broadcast zero rows).
        if self.window_depth.dims()[0] > 0
            && let Some(wear) = model.window_fade_of(
                self.window_x.clone(),
                self.window_depth.clone(),
                self.window_moved.clone(),
            )
        {
            predicted = predicted + self.accumulate_windows.clone().matmul(wear);
        }
        let mut residual = predicted - self.measured.clone();
        let per_kelvin = match reading {
            Reading::Given(per_kelvin) => per_kelvin,
            // References at one temperature: no moment to read back in every epoch.
            Reading::Fitted if self.reading_energy == 0.0 => 0.0,
            // Least squares in β alone, clamped at 0. β is the minimiser of the loss, so the
            // loss's gradient in the network holds it fixed (the envelope theorem).
            Reading::Fitted => {
                let moment = (residual.clone() * self.reading_offsets.clone()).sum();
                fitted_per_k(scalar(moment)?, self.reading_energy)
            }
        };
        if per_kelvin != 0.0 {
            residual = residual - self.reading_offsets.clone() * per_kelvin;
        }
        let error = residual / self.scale;
        Ok(((error.clone() * error).mean(), per_kelvin))
    }
}
