//! `v2g schedule`: the optimal charging profile of one session.

use std::path::Path;

use anyhow::Result;
use burn::module::Module;
use polars::prelude::*;

use crate::checkpoint::Checkpoint;
use crate::data::tables::write_csv;
use crate::model::{FadeModel, Picnn};
use crate::schedule::pgd::PgdSettings;
use crate::schedule::session::Session;
use crate::schedule::{Schedule, Scheduler};
use crate::{device, plot};

/// The checkpoint's PICNN with constant weights on the autodiff device (∇ w.r.t. inputs only).
pub fn load_model(checkpoint: &Path) -> Result<(FadeModel<Picnn>, burn::tensor::Device)> {
    let device = device::cpu_autodiff(0);
    let checkpoint = Checkpoint::load(checkpoint, &device)?;
    let model = FadeModel {
        net: checkpoint.model.net.valid(),
        norm: checkpoint.model.norm,
    };
    Ok((model, device))
}

/// Loads a session file, with `rho` overriding its ρ.
pub fn load_session(path: &Path, rho: Option<f64>) -> Result<Session> {
    let session = Session::load(path)?;
    Ok(match rho {
        Some(rho) => session.with_rho(rho)?,
        None => session,
    })
}

fn schedule_table(s: &Schedule) -> PolarsResult<DataFrame> {
    let steps = s.power_kw.len();
    df!(
        "t" => (0..steps as u32).collect::<Vec<_>>(),
        "start_h" => (0..steps).map(|t| t as f64 * s.dt_h).collect::<Vec<_>>(),
        "tariff_eur_per_kwh" => s.tariff_eur_per_kwh.clone(),
        "temperature_c" => s.temperature_c.clone(),
        "power_kw" => s.power_kw.clone(),
        "energy_pu" => s.energy_pu[1..].to_vec(),
        "fade" => s.fade.clone(),
    )
}

/// Writes `schedule.csv`, `schedule.png` and `energy.png` into `out`.
pub fn write_outputs(out: &Path, session: &Session, s: &Schedule) -> Result<()> {
    std::fs::create_dir_all(out)?;
    write_csv(&out.join("schedule.csv"), &mut schedule_table(s)?)?;
    let f = &session.file;
    let title = format!(
        "ρ = {:.2}: V2G cost {:.2} €, degradation cost {:.2} €",
        s.rho, s.v2g_cost_eur, s.degradation_cost_eur
    );
    plot::schedule(
        &out.join("schedule.png"),
        &title,
        s.dt_h,
        &s.power_kw,
        &s.tariff_eur_per_kwh,
        f.p_max_kw,
    )?;
    let target = (f.e_min.max(f.e_des - f.eps), f.e_max.min(f.e_des + f.eps));
    plot::energy(
        &out.join("energy.png"),
        &title,
        s.dt_h,
        &s.energy_pu,
        (f.e_min, f.e_max),
        target,
    )
}

pub fn summary(s: &Schedule) -> String {
    format!(
        "ρ = {:.3}: V2G cost {:.4} €, degradation cost {:.4} €, objective {:.4} €\nfinal energy {:.4} pu; {} iterations, converged: {}, gradient-mapping norm {:.2e}, {:.1} ms (gradients {:.1} ms in {}, values {:.1} ms in {}, projections {:.1} ms in {}){}",
        s.rho,
        s.v2g_cost_eur,
        s.degradation_cost_eur,
        s.objective_eur,
        s.energy_pu.last().copied().unwrap_or(f64::NAN),
        s.iterations,
        s.converged,
        s.grad_map_norm,
        s.solve_ms,
        s.timings.gradient_ms,
        s.timings.gradients,
        s.timings.value_ms,
        s.timings.values,
        s.timings.projection_ms,
        s.timings.projections,
        s.stopped_by
            .as_ref()
            .map(|w| format!("\nstopped: {w}"))
            .unwrap_or_default()
    )
}

pub fn run(
    checkpoint: &Path,
    session: &Path,
    rho: Option<f64>,
    out: &Path,
    json: bool,
) -> Result<()> {
    let (model, device) = load_model(checkpoint)?;
    let session = load_session(session, rho)?;
    let scheduler = Scheduler {
        model: &model,
        device,
        settings: PgdSettings::default(),
    };
    let schedule = scheduler.schedule(&session)?;
    write_outputs(out, &session, &schedule)?;
    if json {
        println!("{}", serde_json::to_string(&schedule)?);
    } else {
        println!("{}", summary(&schedule));
        println!(
            "schedule.csv, schedule.png, energy.png in {}",
            out.display()
        );
    }
    Ok(())
}
