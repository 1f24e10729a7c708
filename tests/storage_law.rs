//! `v2g storage-law`: the calendar part's state-of-charge law from storage tests.

mod common;

use std::path::Path;

/// The shipped simulated storage tests of the cells' generating cell model.
fn shipped() -> String {
    common::repo()
        .join("data/storage/sim-storage-nca-25c.csv")
        .display()
        .to_string()
}

#[test]
fn the_shipped_tests_give_the_generators_law_in_text_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = common::v2g(dir.path(), &["storage-law", "--tests", &shipped()]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let text = common::stdout(&out);
    // validation/storage_fit.py fits the same tests to p = 0.507, k = 2.335.
    assert!(text.contains("p = 0.507"), "{text}");
    assert!(
        text.contains("[model] calendar_soc_exponent = 2.34"),
        "{text}"
    );
    assert!(text.contains("at 25 °C:"), "{text}");
    let out = common::v2g(
        dir.path(),
        &["storage-law", "--tests", &shipped(), "--json"],
    );
    assert!(out.status.success(), "{}", common::stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&common::stdout(&out)).unwrap();
    assert_eq!(json["checks"].as_u64(), Some(120));
    let law = &json["laws"][0];
    assert_eq!(law["celsius"].as_f64(), Some(25.0));
    assert_eq!(law["levels"].as_array().unwrap().len(), 6);
    let k = law["calendar_soc_exponent"].as_f64().unwrap();
    let ratio = law["ln_k_slope"].as_f64().unwrap() / law["p"].as_f64().unwrap();
    assert!((k - ratio).abs() < 1e-12);
    assert!((k - 2.335).abs() < 5e-4, "k = {k}");
    for level in law["levels"].as_array().unwrap() {
        let own = level["own_p"].as_f64().unwrap();
        assert!((own - 0.507).abs() < 5e-4, "own p {own}");
    }
    assert!(!text.contains("different powers of time"), "{text}");
}

#[test]
fn levels_ageing_with_different_powers_of_time_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("soc,days,relative_capacity\n");
    for (soc, p) in [(0.3, 0.4), (0.9, 0.6)] {
        for days in [30.0_f64, 300.0] {
            let loss = 1e-3 * days.powf(p);
            text.push_str(&format!("{soc},{days},{}\n", 1.0 - loss));
        }
    }
    let path = table(dir.path(), &text);
    let out = common::v2g(dir.path(), &["storage-law", "--tests", &path]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let printed = common::stdout(&out);
    assert!(
        printed.contains("different powers of time (0.400–0.600)"),
        "{printed}"
    );
}

/// A storage table in `dir` with `text` as its content; returns its path.
fn table(dir: &Path, text: &str) -> String {
    let path = dir.join("storage.csv");
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

#[test]
fn a_bad_storage_table_is_refused_naming_the_row_and_the_fix() {
    let good = "soc,days,relative_capacity\n0.2,0,1\n0.2,30,0.99\n0.2,90,0.985\n0.8,0,1\n0.8,30,0.98\n0.8,90,0.97\n";
    for (text, needles) in [
        (
            good.replace("soc,days", "cell,soc,days")
                .replace("\n0.", "\nx,0."),
            vec!["unknown column `cell`", "optionally celsius"],
        ),
        (
            "soc,days\n0.2,0\n0.2,30\n0.8,30\n".to_string(),
            vec!["no column `relative_capacity`"],
        ),
        (
            good.replace("0.8,30,0.98", "80,30,0.98"),
            vec!["row 6", "`soc` = 80", "percent ÷ 100"],
        ),
        (
            good.replace("0.2,30,0.99", "0.2,30,2.9"),
            vec!["row 3", "`relative_capacity` = 2.9", "amp-hours"],
        ),
        (
            good.replace("0.2,0,1", "0.2,0,0.98"),
            vec!["row 2", "1 at day 0"],
        ),
        (
            good.replace("0.2,90,0.985", "0.2,ninety,0.985"),
            vec!["row 4", "`days` = \"ninety\"", "must be a number"],
        ),
        (
            good.replace("0.8,", "0.2,"),
            vec!["cannot fit", "two or more"],
        ),
        (
            good.replace(",90,", ",30,"),
            vec!["cannot fit", "one storage time only"],
        ),
        ("soc,days,relative_capacity\n".to_string(), vec!["no rows"]),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let path = table(dir.path(), &text);
        let out = common::v2g(dir.path(), &["storage-law", "--tests", &path]);
        let mut expected = vec!["storage.csv"];
        expected.extend(needles);
        common::assert_input_error(&out, &expected);
    }
    let dir = tempfile::tempdir().unwrap();
    let out = common::v2g(dir.path(), &["storage-law", "--tests", "missing.csv"]);
    common::assert_input_error(&out, &["missing.csv", "file not found"]);
}
