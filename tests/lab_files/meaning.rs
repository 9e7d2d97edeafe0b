//! Gait data checked for meaning, not only for form: a corrupt value, a stated unit the
//! values contradict, one column given as both joints, the time given as a joint. Each
//! imported with exit 0 and a wrong answer before.

use super::lab;
use crate::common::normative;
use exolink::gait_import::{ImportOptions, from_csv, from_opensim};

#[test]
fn one_corrupt_cell_is_refused_not_scored_as_a_perfect_fit() {
    let text = std::fs::read_to_string(normative("schwartz2008_Free_sagittal_hip_knee.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[9].split(',').map(str::to_string).collect();
    cells[1] = "1e308".into();
    lines[9] = cells.join(",");
    let e = from_csv(&lines.join("\n"), "corrupt.csv", &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("joint `hip`") && e.contains("±180°") && e.contains("corrupt.csv"),
        "{e}"
    );
    // The number is printed short, not as 309 digits.
    assert!(e.len() < 300, "{e}");
    // A thesis-style table goes through the same check.
    let thesis = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/gait_bovi2011.csv")).unwrap();
    let row = thesis.lines().nth(3).unwrap();
    let hip = row.split(',').nth(1).unwrap();
    let bad = thesis.replacen(row, &row.replacen(hip, "1e300", 1), 1);
    assert!(bad != thesis);
    let e = exolink::Gait::from_csv(&bad, "table.csv").unwrap_err().to_string();
    assert!(e.contains("±180°"), "{e}");
}

#[test]
fn a_header_saying_radians_over_degrees_is_refused_naming_both() {
    let text = std::fs::read_to_string(lab("normal_gait.mot")).unwrap();
    assert!(text.contains("inDegrees=yes"));
    let wrong = text.replacen("inDegrees=yes", "inDegrees=no", 1);
    let e = from_opensim(&wrong, "wrong.mot", &ImportOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("inDegrees=no") && e.contains("only degrees"), "{e}");
    // Stated as the truth, it imports.
    let deg = ImportOptions {
        units: Some(exolink::gait_import::AngleUnit::Degrees),
        ..ImportOptions::default()
    };
    assert!(from_opensim(&wrong, "wrong.mot", &deg).is_ok());
}

#[test]
fn the_hip_and_knee_are_two_columns_and_neither_is_the_time() {
    let text = std::fs::read_to_string(lab("subject01_walk1_ik.mot")).unwrap();
    let same = ImportOptions {
        knee: Some("hip_flexion_r".into()),
        ..ImportOptions::default()
    };
    let e = from_opensim(&text, "s.mot", &same).unwrap_err().to_string();
    assert!(e.contains("both be column `hip_flexion_r`"), "{e}");
    let time = ImportOptions {
        hip: Some("time".into()),
        ..ImportOptions::default()
    };
    let e = from_opensim(&text, "s.mot", &time).unwrap_err().to_string();
    assert!(e.contains("`time` is the time column"), "{e}");
    // Without the flags the file imports.
    assert!(from_opensim(&text, "s.mot", &ImportOptions::default()).is_ok());
}
