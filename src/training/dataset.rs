//! Training targets: the measured cumulative fade of each cell after each interval, and
//! the linear map from per-row fade rates to those cumulative fades.
//!
//! For cell c with usage rows n (duration hₙ, interval kₙ) the predicted cumulative fade after
//! interval a is Σ_{n : kₙ ≤ a} r(conditionsₙ)·hₙ; its measured value is 1 − Q_{a+1}/Q₀.
//! Stacking all cells' intervals gives `cumulative = M · r` with M[(c,a), n] = hₙ·[kₙ ≤ a].
//! A model with a depth term adds `W · w`, the depth fade w of each 24-h window m counted by
//! W[(c,a), m] = [kₘ ≤ a]. Neither map is built: rows and windows lie in interval order within
//! each cell (as `prepare` writes them), so each product is a running sum S of the stacked
//! values read at two points, (M·r)(c,a) = S(last row of c with kₙ ≤ a) − S(last row before
//! c) — a dense M would cost two passes over [intervals × rows] per epoch, most of its time.
//!
//! A reference discharge reads a capacity that depends on the cell's temperature during it
//! (a warmer cell reaches the cut-off voltage later), so the measured fade is compared with
//! `M · r − β·d`, d the reference's temperature minus the cell's first one (K) and β ≥ 0 the
//! reading's sensitivity per K (see [`super::reading`]).

use anyhow::{Result, bail};
use burn::tensor::{Device, Int, Tensor, TensorData};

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
    /// `[rows, 1]`: hours of each row.
    hours: Tensor<2>,
    /// Sums rows' fades into cumulative fades.
    accumulate: Accumulation,
    /// `[windows, n_x]` normalised x and `[windows, 1]` depth and charge moved of every 24-h
    /// window.
    window_x: Tensor<2>,
    window_depth: Tensor<2>,
    window_moved: Tensor<2>,
    /// Sums windows' fades into cumulative fades.
    accumulate_windows: Accumulation,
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
    pub fn new(cells: &[&PreparedCell], norm: &Normalization, device: &Device) -> Result<Self> {
        use crate::training::evaluate::{conditions as row_conditions, window_conditions};
        let mut conditions = Conditions::default();
        let mut windows = Conditions::default();
        let mut depth = Vec::new();
        let mut moved = Vec::new();
        let mut measured = Vec::new();
        let mut offsets = Vec::new();
        let mut row_blocks = Vec::new();
        let mut window_blocks = Vec::new();
        for cell in cells {
            let n_intervals = cell.curve.references.len() - 1;
            let name = &cell.summary.name;
            row_blocks.push(Block::of(&cell.usage.interval, n_intervals, name, "usage")?);
            window_blocks.push(Block::of(
                &cell.windows.interval,
                n_intervals,
                name,
                "windows",
            )?);
            conditions.extend(&row_conditions(cell));
            windows.extend(&window_conditions(cell));
            depth.extend_from_slice(&cell.windows.depth);
            moved.extend_from_slice(&cell.windows.moved);
            measured.extend(cell.curve.relative().iter().skip(1).map(|q| 1.0 - q));
            offsets.extend(cell.curve.reading_offsets_k());
        }
        let intervals = measured.len();
        let scale = (measured.iter().map(|m| m * m).sum::<f64>() / intervals.max(1) as f64)
            .sqrt()
            .max(1e-12) as f32;
        let reading_energy = if reference_span_k(cells) >= MIN_READING_SPAN_K {
            offsets.iter().map(|d| d * d).sum()
        } else {
            0.0
        };
        let hours = cells.iter().flat_map(|c| c.usage.hours.iter().copied());
        Ok(Self {
            reading_offsets: column(offsets.into_iter(), device),
            reading_energy,
            input: norm.input_of(&conditions, device),
            conditions,
            hours: column(hours, device),
            accumulate: Accumulation::new(&row_blocks, device),
            window_x: norm.x(&windows, device),
            window_depth: column(depth.into_iter(), device),
            window_moved: column(moved.into_iter(), device),
            accumulate_windows: Accumulation::new(&window_blocks, device),
            measured: Tensor::from_data(
                TensorData::new(
                    measured.iter().map(|&m| m as f32).collect::<Vec<_>>(),
                    [intervals, 1],
                ),
                device,
            ),
            scale,
        })
    }

    /// Normalised mean squared error of the cumulative fade,
    /// mean(((M·r − β·d − measured)/scale)²), and the β it used (per K).
    pub fn loss<N: RateNet>(
        &self,
        model: &FadeModel<N>,
        reading: Reading,
    ) -> Result<(Tensor<1>, f64), TensorReadError> {
        let rate = model.rate_of(&self.input);
        let mut predicted = self.accumulate.apply(rate * self.hours.clone());
        // A cell shorter than a day has no window (and burn cannot broadcast zero rows).
        if self.window_depth.dims()[0] > 0
            && let Some(wear) = model.window_fade_of(
                self.window_x.clone(),
                self.window_depth.clone(),
                self.window_moved.clone(),
            )
        {
            predicted = predicted + self.accumulate_windows.apply(wear);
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

/// One cell's items (usage rows or windows) by the interval each adds to.
struct Block {
    items: usize,
    /// For each interval a, the number of the cell's items in intervals ≤ a.
    counted: Vec<usize>,
}

impl Block {
    /// Fails unless `interval` is non-decreasing: the running sums need items in interval order.
    fn of(interval: &[u32], n_intervals: usize, cell: &str, table: &str) -> Result<Self> {
        if let Some(i) = interval.windows(2).position(|w| w[1] < w[0]) {
            bail!(
                "cell {cell}: {table} row {} (interval {}) follows interval {}; the table must be \
                 in interval order as `v2g prepare` writes it (delete the processed folder to rebuild it)",
                i + 1,
                interval[i + 1],
                interval[i]
            );
        }
        let counted = (0..n_intervals)
            .map(|a| interval.partition_point(|&k| k as usize <= a))
            .collect();
        Ok(Self {
            items: interval.len(),
            counted,
        })
    }
}

/// Per-item values `[items, 1]` (all cells' items stacked) → every cell's cumulative sums after
/// each of its intervals `[intervals, 1]`, by two reads (gathers) of one running sum.
#[derive(Debug, Clone)]
struct Accumulation {
    /// `[intervals, 1]`: where the running sum (with a leading 0) ends each cumulative sum …
    end: Tensor<2, Int>,
    /// … and where its cell's items begin.
    start: Tensor<2, Int>,
}

impl Accumulation {
    fn new(blocks: &[Block], device: &Device) -> Self {
        let (mut end, mut start) = (Vec::new(), Vec::new());
        let mut first = 0;
        for block in blocks {
            end.extend(block.counted.iter().map(|&n| (first + n) as i64));
            start.extend(block.counted.iter().map(|_| first as i64));
            first += block.items;
        }
        let index = |v: Vec<i64>| {
            let n = v.len();
            Tensor::<2, Int>::from_data(TensorData::new(v, [n, 1]), device)
        };
        Self {
            end: index(end),
            start: index(start),
        }
    }

    /// - values: `[items, 1]`
    /// - returns `[intervals, 1]`
    fn apply(&self, values: Tensor<2>) -> Tensor<2> {
        let zero = Tensor::zeros([1, 1], &values.device());
        let running = Tensor::cat(vec![zero, values.cumsum(0)], 0);
        running.clone().gather(0, self.end.clone()) - running.gather(0, self.start.clone())
    }
}
