//! `v2g export`: a checkpoint's PICNN as documented JSON.

use std::path::Path;

use anyhow::Result;

use crate::checkpoint::Checkpoint;
use crate::model::export::ExportedModel;
use crate::{device, fsio};

pub fn run(checkpoint: &Path, out: &Path) -> Result<()> {
    let checkpoint = Checkpoint::load(checkpoint, &device::cpu())?;
    let model = &checkpoint.model;
    fsio::write_json(
        out,
        &ExportedModel::new(model.weights()?, model.norm.clone()),
    )?;
    println!(
        "weights of {} written to {}",
        checkpoint.dir.display(),
        out.display()
    );
    Ok(())
}
