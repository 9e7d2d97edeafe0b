//! The project file: one study saved and reopened identically, by the library and by
//! the command line, with bad fields named.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use exolink::edit::{Document, SpringSetting};
use exolink::evaluate::{Evaluator, evaluate};
use std::path::{Path, PathBuf};
use std::process::Command;

fn lab(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/lab").join(name)
}

fn exolink(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_exolink")).args(args).output().unwrap()
}

/// A study with everything set away from its default: an imported lab gait, springs,
/// the user's body mass and height, speed, ξ and synthesis settings.
fn study() -> Document {
    let mut doc = Document::new(exolink::Design::thesis());
    doc.gait = exolink::project::load_gait(&lab("subject01_walk1_ik.mot")).unwrap();
    doc.hip_spring = SpringSetting {
        enabled: true,
        t_on_percent: 12.5,
        t_off_percent: 61.0,
        k_nm_per_rad: 17.25,
        ..SpringSetting::off()
    };
    doc.knee_spring = SpringSetting {
        enabled: true,
        clutched: false,
        rest_rad: 0.3,
        ..SpringSetting::off()
    };
    doc.subject.thesis_masses = false;
    doc.subject.body_mass_kg = 72.5;
    doc.subject.height_m = Some(1.78);
    doc.settings.speed_fraction = 0.5;
    doc.settings.xi_mm = 7.0;
    doc.settings.min_transmission_deg = 30.0;
    doc.settings.synthesis.seed = 42;
    doc.settings.synthesis.genetic = true;
    doc
}

#[test]
fn a_study_reopens_identical() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exoproj");
    let doc = study();
    exolink::project::save(&doc, &path).unwrap();
    let back = exolink::project::load(&path).unwrap();
    assert_eq!(back, doc);
    // Saving again writes the same bytes.
    let p2 = dir.path().join("again.exoproj");
    exolink::project::save(&back, &p2).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), std::fs::read(&p2).unwrap());
}

#[test]
fn the_command_line_reads_the_studys_gait_subject_and_speed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exoproj");
    let doc = study();
    exolink::project::save(&doc, &path).unwrap();
    let p = path.to_str().unwrap();
    let out = exolink(&["analyze", p, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // J against the study's (imported) gait, computed here from the library …
    let ev = Evaluator::new(&doc.gait.gait, &doc.design.linkage).unwrap();
    let j = evaluate(&ev, &doc.design.prepare(), 720).objective_j.unwrap();
    assert!(
        (v["objective_j"].as_f64().unwrap() - j).abs() < 1e-12,
        "{} vs {j}",
        v["objective_j"]
    );
    // … and not the thesis gait's.
    let thesis = Evaluator::new(&exolink::Gait::thesis(), &doc.design.linkage).unwrap();
    assert!((evaluate(&thesis, &doc.design.prepare(), 720).objective_j.unwrap() - j).abs() > 1e-3);
    // Dynamics: the study's body mass (not Table 7.2) and speed.
    let out = exolink(&["dynamics", p, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mass = doc.mass_model().unwrap().total_kg();
    assert!(
        (v["mass_kg"].as_f64().unwrap() - mass).abs() < 1e-9,
        "{} vs {mass}",
        v["mass_kg"]
    );
    assert_eq!(v["speed_fraction"].as_f64(), Some(0.5));
    let table72 = exolink::dynamics::MassModel::thesis_d112(&doc.design.linkage)
        .unwrap()
        .total_kg();
    assert!((mass - table72).abs() > 0.1);
}

#[test]
fn body_mass_on_the_command_line_applies_to_the_thesis_design_too() {
    // The app honours the user's body mass for D112; so does the CLI.
    let out = exolink(&["dynamics", "--body-mass", "90", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let mut doc = Document::new(exolink::Design::thesis());
    doc.subject.thesis_masses = false;
    doc.subject.body_mass_kg = 90.0;
    let want = doc.mass_model().unwrap().total_kg();
    assert!((v["mass_kg"].as_f64().unwrap() - want).abs() < 1e-9);
}

#[test]
fn bad_fields_are_named_and_nothing_is_half_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exoproj");
    exolink::project::save(&study(), &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let cases = [
        ("\"body_mass_kg\": 72.5", "\"body_mass_kg\": 5.0", "body mass"),
        (
            "\"thigh_length_mm\": 370.0",
            "\"thigh_length_mm\": 380.0",
            "thigh_length_mm",
        ),
        ("\"method\": \"ga\"", "\"method\": \"simplex\"", "synthesis.method"),
        ("\"speed_fraction\": 0.5", "\"speed_fraction\": -1.0", "speed"),
        ("\"schema_version\": 1", "\"schema_version\": 7", "schema_version"),
    ];
    for (from, to, named) in cases {
        assert!(text.contains(from), "{from}");
        let bad = dir.path().join("bad.exoproj");
        std::fs::write(&bad, text.replacen(from, to, 1)).unwrap();
        let e = exolink::project::load(&bad).unwrap_err().to_string();
        assert!(e.contains(named) && e.contains("bad.exoproj"), "{to}: {e}");
    }
}

#[test]
fn a_design_file_opens_as_a_study_with_the_thesis_gait() {
    let doc =
        exolink::project::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/designs/thesis_d112.json")).unwrap();
    assert_eq!(doc, Document::new(exolink::Design::thesis()));
}
