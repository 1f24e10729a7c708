//! `v2g prepare` on good and bad input, through the real binary.

mod common;

use std::path::Path;

use common::{SynthStep, assert_input_error, synthetic_steps, v2g, write_cell, write_config};

/// The one table folder of the cell named `stem` under `dir/processed` (`<stem>-<digest>`).
fn tables(dir: &Path, stem: &str) -> std::path::PathBuf {
    let found: Vec<_> = std::fs::read_dir(dir.join("processed"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with(&format!("{stem}-"))
        })
        .collect();
    assert_eq!(found.len(), 1, "{found:?}");
    found[0].clone()
}

fn prepare(dir: &Path, cell: &Path) -> std::process::Output {
    let config = write_config(dir, &[cell], &[&dir.join("other.mat")], "");
    write_cell(&dir.join("other.mat"), &synthetic_steps(4));
    v2g(dir, &["prepare", "--config", config.to_str().unwrap()])
}

#[test]
fn prepare_writes_tables_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("good.mat");
    write_cell(&cell, &synthetic_steps(4));
    let out = prepare(dir.path(), &cell);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let stdout = common::stdout(&out);
    assert!(
        stdout.contains("good") && stdout.contains("2.0000"),
        "{stdout}"
    );
    for file in ["steps.csv", "references.csv", "usage.csv", "manifest.json"] {
        assert!(tables(dir.path(), "good").join(file).is_file(), "{file}");
    }
    let refs = std::fs::read_to_string(tables(dir.path(), "good").join("references.csv")).unwrap();
    assert_eq!(
        refs.lines().next().unwrap(),
        "reference,step,time_s,age_days,capacity_ah,relative_capacity,temperature_c"
    );
    assert_eq!(refs.lines().count(), 5);

    // Up-to-date tables are reused: the manifest is not rewritten.
    let manifest = tables(dir.path(), "good").join("manifest.json");
    let before = std::fs::metadata(&manifest).unwrap().modified().unwrap();
    let again = prepare(dir.path(), &cell);
    assert!(again.status.success());
    assert_eq!(
        std::fs::metadata(&manifest).unwrap().modified().unwrap(),
        before
    );

    // A changed source makes them stale.
    write_cell(&cell, &synthetic_steps(5));
    let third = prepare(dir.path(), &cell);
    assert!(third.status.success());
    let refs = std::fs::read_to_string(tables(dir.path(), "good").join("references.csv")).unwrap();
    assert_eq!(refs.lines().count(), 6);
}

#[test]
fn cells_of_one_name_in_two_folders_keep_their_own_tables() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a/cell.mat"), dir.path().join("b/cell.mat"));
    for (path, references) in [(&a, 4), (&b, 6)] {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        write_cell(path, &synthetic_steps(references));
    }
    let config = write_config(dir.path(), &[&a], &[&b], "");
    let out = v2g(
        dir.path(),
        &["prepare", "--config", config.to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let mut counts: Vec<usize> = std::fs::read_dir(dir.path().join("processed"))
        .unwrap()
        .map(|e| {
            let refs = std::fs::read_to_string(e.unwrap().path().join("references.csv")).unwrap();
            refs.lines().count() - 1
        })
        .collect();
    counts.sort();
    assert_eq!(counts, [4, 6]);
}

#[test]
fn missing_cell_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = prepare(dir.path(), &dir.path().join("nope.mat"));
    assert_input_error(&out, &["nope.mat", "file not found"]);
}

#[test]
fn not_a_mat_file() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("text.mat");
    std::fs::write(&cell, "time,current\n".repeat(40)).unwrap();
    assert_input_error(
        &prepare(dir.path(), &cell),
        &["text.mat", "not a readable MAT file"],
    );
}

#[test]
fn truncated_mat_file() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("cut.mat");
    write_cell(&cell, &synthetic_steps(4));
    let bytes = std::fs::read(&cell).unwrap();
    std::fs::write(&cell, &bytes[..bytes.len() / 2]).unwrap();
    assert_input_error(
        &prepare(dir.path(), &cell),
        &["cut.mat", "not a readable MAT file"],
    );
}

#[test]
fn mat_file_without_data_step() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("nostep.mat");
    let mut mat = matrw::MatFile::new();
    mat.insert("data", matrw::matvar!({ procedure: "x" }));
    matrw::save_matfile_v7(cell.to_str().unwrap(), mat, true).unwrap();
    assert_input_error(&prepare(dir.path(), &cell), &["nostep.mat", "`step`"]);
}

#[test]
fn step_with_mismatched_lengths() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("lengths.mat");
    let mut steps = synthetic_steps(4);
    steps[2].current.pop();
    write_cell(&cell, &steps);
    assert_input_error(
        &prepare(dir.path(), &cell),
        &["lengths.mat", "step 2", "`current`", "same length"],
    );
}

#[test]
fn nan_current() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("nan.mat");
    let mut steps = synthetic_steps(4);
    steps[5].current[3] = f64::NAN;
    write_cell(&cell, &steps);
    assert_input_error(
        &prepare(dir.path(), &cell),
        &["nan.mat", "step 5", "`current` sample 3", "NaN"],
    );
}

#[test]
fn infinite_temperature() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("inf.mat");
    let mut steps = synthetic_steps(4);
    steps[1].temperature[0] = f64::INFINITY;
    write_cell(&cell, &steps);
    assert_input_error(
        &prepare(dir.path(), &cell),
        &["inf.mat", "step 1", "`temperature` sample 0", "inf"],
    );
}

#[test]
fn time_backwards_within_a_step() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("back.mat");
    let mut steps = synthetic_steps(4);
    steps[3].time[4] = steps[3].time[2];
    write_cell(&cell, &steps);
    assert_input_error(
        &prepare(dir.path(), &cell),
        &["back.mat", "step 3", "goes backwards at sample 4"],
    );
}

#[test]
fn time_backwards_between_steps() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("order.mat");
    let mut steps = synthetic_steps(4);
    let earlier = steps[2].time[0] - 500.0;
    steps[3] = SynthStep::constant("rest (random walk)", earlier, 100.0, 10.0, 0.0, 25.0);
    write_cell(&cell, &steps);
    assert_input_error(
        &prepare(dir.path(), &cell),
        &["order.mat", "step 3", "before step 2 ended"],
    );
}

#[test]
fn fewer_than_three_references() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("two.mat");
    write_cell(&cell, &synthetic_steps(2));
    assert_input_error(
        &prepare(dir.path(), &cell),
        &["two.mat", "2 reference discharge(s)", "at least 3"],
    );
}

fn config_error(text: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let out = v2g(dir.path(), &["prepare", "--config", path.to_str().unwrap()]);
    let mut all = vec!["bad.toml"];
    all.extend_from_slice(needles);
    assert_input_error(&out, &all);
}

const GOOD: &str = "[data]\ntrain = [\"a.mat\"]\nvalidate = [\"b.mat\"]\n\n[training]\nseed = 1\n\n[output]\ncheckpoint = \"ckpt\"\n";

#[test]
fn config_syntax_error_names_line_and_column() {
    config_error(&GOOD.replace("seed = 1", "seed = = 1"), &["line 6, column"]);
}

#[test]
fn config_unknown_key() {
    config_error(
        &GOOD.replace("seed = 1", "seed = 1\nepoch = 3"),
        &["unknown field `epoch`"],
    );
}

#[test]
fn config_wrong_type() {
    config_error(
        &GOOD.replace("seed = 1", "seed = \"one\""),
        &["line 6", "expected u64", "seed = \"one\""],
    );
}

#[test]
fn config_missing_required_key() {
    config_error(&GOOD.replace("seed = 1\n", ""), &["missing field `seed`"]);
}

#[test]
fn config_bad_architecture() {
    config_error(
        &format!("{GOOD}\n[model]\nhidden = [32, 8]\n"),
        &["model.hidden", "ending in 1"],
    );
}

#[test]
fn config_scale_width_is_refused_where_it_changes_nothing() {
    // With throughput among the inputs the state scales have no free terms.
    config_error(
        &format!("{GOOD}\n[model]\nscale_width = 8\n"),
        &["model.scale_width", "8", "remove the key"],
    );
    config_error(
        &format!(
            "{GOOD}\n[model]\nscale_width = 0\ninputs = [\"age_days\", \"temperature_c\", \"c_rate\"]\n"
        ),
        &["model.scale_width", "at least one hidden unit"],
    );
}

#[test]
fn config_file_missing() {
    let dir = tempfile::tempdir().unwrap();
    let out = v2g(dir.path(), &["prepare", "--config", "absent.toml"]);
    assert_input_error(&out, &["absent.toml", "cannot read"]);
}
