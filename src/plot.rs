//! PNG figures (plotters, bitmap backend; text in the bundled DejaVu Sans).
//!
//! Each figure is drawn into a temporary sibling file, synced and renamed into place.

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result, anyhow};
use plotters::prelude::*;

use crate::training::EpochLoss;

const FONT: &[u8] = include_bytes!("../data/fonts/DejaVuSans.ttf");
pub const SIZE: (u32, u32) = (960, 540);

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in; registering it cannot meet a missing file.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Draws with `draw` onto a white PNG canvas at `path`, atomically.
pub fn png(
    path: &Path,
    draw: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<()>,
) -> Result<()> {
    register_font();
    crate::fsio::write_atomic_at(path, |tmp| {
        let root = BitMapBackend::new(tmp, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
        draw(&root)?;
        root.present().map_err(|e| anyhow!("{e}"))?;
        Ok(())
    })
    .with_context(|| format!("cannot draw {}", path.display()))
}

/// Converts a plotters drawing error into an anyhow error.
pub fn drawing<T, E: std::fmt::Display>(r: std::result::Result<T, E>) -> Result<T> {
    r.map_err(|e| anyhow!("{e}"))
}

/// A chart builder with the figures' caption, margins and label areas.
fn builder<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
) -> ChartBuilder<'a, 'b, BitMapBackend<'b>> {
    let mut builder = ChartBuilder::on(root);
    builder
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75);
    builder
}

/// The legend box of a chart, where the figure leaves room.
fn legend<'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> Result<()> {
    drawing(
        chart
            .configure_series_labels()
            .position(position)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw(),
    )
}

/// Range of the finite values, widened by 5 % (and made non-empty).
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// Train and validation loss per epoch (log scale).
pub fn loss(path: &Path, history: &[EpochLoss]) -> Result<()> {
    png(path, |root| {
        let positive = history
            .iter()
            .flat_map(|e| [e.train, e.validation])
            .filter(|v| *v > 0.0 && v.is_finite());
        let (lo, hi) = positive.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
        let (lo, hi) = if lo.is_finite() {
            (lo / 1.5, hi * 1.5)
        } else {
            (1e-6, 1.0)
        };
        let mut chart = drawing(
            builder(
                root,
                "PICNN training: normalised MSE of the cumulative fade",
            )
            .build_cartesian_2d(0..history.len().max(1), (lo..hi).log_scale()),
        )?;
        drawing(
            chart
                .configure_mesh()
                .x_desc("epoch")
                .y_desc("loss")
                .y_label_formatter(&|v| format!("{v:.0e}"))
                .draw(),
        )?;
        for (label, color, pick) in [
            (
                "train",
                BLUE,
                (|e: &EpochLoss| e.train) as fn(&EpochLoss) -> f64,
            ),
            ("validation", RED, |e: &EpochLoss| e.validation),
        ] {
            let points: Vec<(usize, f64)> = history
                .iter()
                .map(|e| (e.epoch, pick(e)))
                .filter(|(_, v)| *v > 0.0 && v.is_finite())
                .collect();
            drawing(chart.draw_series(LineSeries::new(points, color.stroke_width(2))))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}

/// Measured and predicted capacity over the cell's age (the paper's Fig. 4).
pub fn capacity(
    path: &Path,
    title: &str,
    age_days: &[f64],
    measured: &[f64],
    predicted: &[f64],
) -> Result<()> {
    png(path, |root| {
        let (x0, x1) = padded_range(age_days.iter().copied());
        let (y0, y1) = padded_range(measured.iter().chain(predicted).copied());
        let mut chart = drawing(builder(root, title).build_cartesian_2d(x0..x1, y0..y1))?;
        drawing(
            chart
                .configure_mesh()
                .x_desc("age (days since first reference)")
                .y_desc("capacity (Ah)")
                .draw(),
        )?;
        let measured_points: Vec<(f64, f64)> = age_days
            .iter()
            .copied()
            .zip(measured.iter().copied())
            .collect();
        drawing(
            chart.draw_series(
                measured_points
                    .iter()
                    .map(|&p| Circle::new(p, 4, BLACK.filled())),
            ),
        )?
        .label("measured")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
        let predicted_points: Vec<(f64, f64)> = age_days
            .iter()
            .copied()
            .zip(predicted.iter().copied())
            .collect();
        drawing(chart.draw_series(LineSeries::new(predicted_points, BLUE.stroke_width(2))))?
            .label("predicted from usage")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}

/// Charging power as bars over the tariff (the paper's Fig. 6a).
pub fn schedule(
    path: &Path,
    title: &str,
    dt_h: f64,
    power_kw: &[f64],
    tariff_eur_per_kwh: &[f64],
    p_max_kw: f64,
) -> Result<()> {
    png(path, |root| {
        let hours = dt_h * power_kw.len() as f64;
        let (t0, t1) = padded_range(tariff_eur_per_kwh.iter().copied());
        let mut chart = drawing(
            builder(root, title)
                .right_y_label_area_size(75)
                .build_cartesian_2d(0.0..hours, -p_max_kw * 1.05..p_max_kw * 1.05),
        )?
        .set_secondary_coord(0.0..hours, t0..t1);
        drawing(
            chart
                .configure_mesh()
                .x_desc("hours from start")
                .y_desc("battery power (kW, + charging)")
                .draw(),
        )?;
        drawing(
            chart
                .configure_secondary_axes()
                .y_desc("tariff (€/kWh)")
                .draw(),
        )?;
        let bars = power_kw.iter().enumerate().map(|(t, &p)| {
            let (x0, x1) = (t as f64 * dt_h, (t as f64 + 0.9) * dt_h);
            let color = if p >= 0.0 {
                BLUE.mix(0.7)
            } else {
                GREEN.mix(0.7)
            };
            Rectangle::new([(x0, 0.0), (x1, p)], color.filled())
        });
        drawing(chart.draw_series(bars))?
            .label("power (blue: charge, green: discharge)")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], BLUE.mix(0.7).filled()));
        let steps: Vec<(f64, f64)> = tariff_eur_per_kwh
            .iter()
            .enumerate()
            .flat_map(|(t, &a)| [(t as f64 * dt_h, a), ((t + 1) as f64 * dt_h, a)])
            .collect();
        drawing(chart.draw_secondary_series(LineSeries::new(steps, RED.stroke_width(2))))?
            .label("tariff")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}

/// Energy in the battery over the session with its bounds and target window (Fig. 6b).
pub fn energy(
    path: &Path,
    title: &str,
    dt_h: f64,
    energy_pu: &[f64],
    bounds: (f64, f64),
    target: (f64, f64),
) -> Result<()> {
    png(path, |root| {
        let hours = dt_h * (energy_pu.len() - 1) as f64;
        let mut chart = drawing(builder(root, title).build_cartesian_2d(0.0..hours, 0.0..1.0))?;
        drawing(
            chart
                .configure_mesh()
                .x_desc("hours from start")
                .y_desc("energy (per unit of capacity)")
                .draw(),
        )?;
        for (level, label) in [(bounds.0, "e_min"), (bounds.1, "e_max")] {
            drawing(chart.draw_series(LineSeries::new(
                vec![(0.0, level), (hours, level)],
                RGBColor(90, 90, 90).stroke_width(2),
            )))?
            .label(label)
            .legend(|(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 20, y)],
                    RGBColor(90, 90, 90).stroke_width(2),
                )
            });
        }
        drawing(chart.draw_series(std::iter::once(Rectangle::new(
            [(hours - dt_h, target.0), (hours, target.1)],
            RED.mix(0.4).filled(),
        ))))?
        .label("target e_des ± eps")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], RED.mix(0.4).filled()));
        let points: Vec<(f64, f64)> = energy_pu
            .iter()
            .enumerate()
            .map(|(t, &e)| (t as f64 * dt_h, e))
            .collect();
        drawing(chart.draw_series(LineSeries::new(points, BLUE.stroke_width(3))))?
            .label("energy")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(3)));
        legend(&mut chart, SeriesLabelPosition::LowerMiddle)?;
        Ok(())
    })
}

/// One labelled point of a trade-off figure.
pub struct TradeoffPoint {
    pub label: String,
    pub schedule_wear_eur: f64,
    pub v2g_cost_eur: f64,
}

/// V2G cost against degradation cost along ρ, with reference points (the paper's Fig. 5).
pub fn tradeoff(
    path: &Path,
    title: &str,
    curve: &[TradeoffPoint],
    references: &[TradeoffPoint],
) -> Result<()> {
    png(path, |root| {
        let all = || curve.iter().chain(references);
        let (x0, x1) = padded_range(all().map(|p| p.schedule_wear_eur));
        let (y0, y1) = padded_range(all().map(|p| p.v2g_cost_eur));
        let mut chart = drawing(builder(root, title).build_cartesian_2d(x0..x1, y0..y1))?;
        drawing(
            chart
                .configure_mesh()
                .x_desc("schedule wear: θ2 − idle calendar ageing (€)")
                .y_desc("V2G cost θ1 (€, negative = revenue)")
                .draw(),
        )?;
        let points: Vec<(f64, f64)> = curve
            .iter()
            .map(|p| (p.schedule_wear_eur, p.v2g_cost_eur))
            .collect();
        drawing(chart.draw_series(LineSeries::new(points.clone(), BLUE.stroke_width(2))))?
            .label("optimal schedules, ρ from 0 to 1")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
        drawing(chart.draw_series(curve.iter().map(|p| {
            EmptyElement::at((p.schedule_wear_eur, p.v2g_cost_eur))
                + Circle::new((0, 0), 4, BLUE.filled())
                + Text::new(p.label.clone(), (6, -14), ("sans-serif", 13))
        })))?;
        drawing(chart.draw_series(references.iter().map(|p| {
            EmptyElement::at((p.schedule_wear_eur, p.v2g_cost_eur))
                + TriangleMarker::new((0, 0), 7, RED.filled())
                + Text::new(p.label.clone(), (8, 4), ("sans-serif", 14))
        })))?
        .label("references")
        .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, RED.filled()));
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        Ok(())
    })
}

/// One curve of the rates figure: r (fraction of Q₀ per hour) over C-rates.
pub struct RateCurve {
    pub label: String,
    pub c_rate: Vec<f64>,
    pub rate_per_h: Vec<f64>,
}

/// The fade rate against the C-rate, one curve per cell state.
pub fn rates(path: &Path, title: &str, curves: &[RateCurve]) -> Result<()> {
    png(path, |root| {
        let (x0, x1) = padded_range(curves.iter().flat_map(|c| c.c_rate.iter().copied()));
        let (_, y1) = padded_range(curves.iter().flat_map(|c| c.rate_per_h.iter().copied()));
        let mut chart = drawing(builder(root, title).build_cartesian_2d(x0..x1, 0.0..y1))?;
        drawing(
            chart
                .configure_mesh()
                .x_desc("C-rate (1/h, + = charging)")
                .y_desc("fade rate r (fraction of Q0 per hour)")
                .y_label_formatter(&|v| format!("{v:.1e}"))
                .draw(),
        )?;
        let colors = [BLUE, RED, GREEN, MAGENTA, CYAN];
        for (curve, color) in curves.iter().zip(colors.iter().cycle()) {
            let points: Vec<(f64, f64)> = curve
                .c_rate
                .iter()
                .copied()
                .zip(curve.rate_per_h.iter().copied())
                .collect();
            let style = color.stroke_width(2);
            drawing(chart.draw_series(LineSeries::new(points, style)))?
                .label(curve.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
        legend(&mut chart, SeriesLabelPosition::UpperMiddle)?;
        Ok(())
    })
}

/// One named series over the days of a year.
pub struct YearSeries {
    pub label: String,
    pub values: Vec<f64>,
}

/// Daily series over a year (x: day of the year), one line per series.
pub fn year_lines(path: &Path, title: &str, y_desc: &str, series: &[YearSeries]) -> Result<()> {
    png(path, |root| {
        let days = series.iter().map(|s| s.values.len()).max().unwrap_or(1) as f64;
        let (y0, y1) = padded_range(series.iter().flat_map(|s| s.values.iter().copied()));
        let mut chart = drawing(builder(root, title).build_cartesian_2d(0.0..days, y0..y1))?;
        drawing(
            chart
                .configure_mesh()
                .x_desc("day of the year")
                .y_desc(y_desc)
                .draw(),
        )?;
        let colors = [BLACK, BLUE, RED, GREEN, MAGENTA, CYAN];
        for (s, color) in series.iter().zip(colors.iter().cycle()) {
            let points: Vec<(f64, f64)> = s
                .values
                .iter()
                .enumerate()
                .map(|(d, v)| (d as f64 + 1.0, *v))
                .collect();
            let style = color.stroke_width(2);
            drawing(chart.draw_series(LineSeries::new(points, style)))?
                .label(s.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        Ok(())
    })
}
