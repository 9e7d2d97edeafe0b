//! The project file: one study saved and reopened identically, by the library and by
//! the command line, with bad fields named.

use super::common;
use common::{exolink, lab};

use exolink::analysis::evaluate::{Evaluator, evaluate};
use exolink::study::{Document, SpringSetting};
use std::path::Path;

/// A study with everything set away from its default: an imported lab gait, springs,
/// the user's body mass and height, speed, ξ and synthesis settings.
fn study() -> Document {
    let mut doc = Document::new(exolink::Design::thesis());
    doc.gait = exolink::io::project::load_gait(&lab("subject01_walk1_ik.mot")).unwrap();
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
    doc.settings.synthesis.method = exolink::synthesis::Method::Genetic;
    doc.settings.synthesis.codesign_evaluations = 5000;
    doc
}

#[test]
fn a_study_reopens_identical() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exoproj");
    let doc = study();
    exolink::io::project::save(&doc, &path).unwrap();
    let back = exolink::io::project::load(&path).unwrap();
    assert_eq!(back, doc);
    // Saving again writes the same bytes.
    let p2 = dir.path().join("again.exoproj");
    exolink::io::project::save(&back, &p2).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), std::fs::read(&p2).unwrap());
}

#[test]
fn the_command_line_reads_the_studys_gait_subject_and_speed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exoproj");
    let doc = study();
    exolink::io::project::save(&doc, &path).unwrap();
    let p = path.to_str().unwrap();
    let out = exolink(&["analyze", p, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // J against the study's (imported) gait, computed here from the library …
    let ev = Evaluator::new(&doc.gait.gait, &doc.design.linkage).unwrap();
    let j = evaluate(&ev, &doc.design.prepare(), 720).objective_j.unwrap();
    assert!(
        approx::abs_diff_eq!(v["objective_j"].as_f64().unwrap(), j, epsilon = 1e-12),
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
        approx::abs_diff_eq!(v["mass_kg"].as_f64().unwrap(), mass, epsilon = 1e-9),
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
    approx::assert_abs_diff_eq!(v["mass_kg"].as_f64().unwrap(), want, epsilon = 1e-9);
}

#[test]
fn bad_fields_are_named_and_nothing_is_half_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exoproj");
    exolink::io::project::save(&study(), &path).unwrap();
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
        (
            "\"codesign_evaluations\": 5000",
            "\"codesign_evaluations\": 5000000000000",
            "co-design evaluations",
        ),
    ];
    for (from, to, named) in cases {
        assert!(text.contains(from), "{from}");
        let bad = dir.path().join("bad.exoproj");
        std::fs::write(&bad, text.replacen(from, to, 1)).unwrap();
        let e = exolink::io::project::load(&bad).unwrap_err().to_string();
        assert!(e.contains(named) && e.contains("bad.exoproj"), "{to}: {e}");
    }
}

#[test]
fn a_design_file_opens_as_a_study_with_the_thesis_gait() {
    let doc =
        exolink::io::project::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/designs/thesis_d112.json"))
            .unwrap();
    assert_eq!(doc, Document::new(exolink::Design::thesis()));
}

#[test]
fn dynamics_of_a_study_reports_its_springs_as_the_full_inverse_dynamics_gives_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exoproj");
    let doc = study();
    exolink::io::project::save(&doc, &path).unwrap();
    let out = exolink(&["dynamics", path.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cases = &v["springs"]["energy_cases_j"];
    // Without springs: the command's own energy figure.
    approx::assert_abs_diff_eq!(
        cases["none"].as_f64().unwrap(),
        v["energy_j"].as_f64().unwrap(),
        epsilon = 1e-9
    );
    // With them: the spring study superposes spring torques on the springless motor
    // torque; the full inverse dynamics with the springs as joint torques is another
    // computation of the same thing.
    let settings = exolink::dynamics::DynamicsSettings {
        crank: exolink::dynamics::CrankMotion::Constant { speed_fraction: 0.5 },
        samples: 720,
        springs: doc.springs(),
        ..Default::default()
    };
    let mass = doc.mass_model().unwrap();
    let full = exolink::dynamics::inverse_dynamics(&doc.design.prepare(), &mass, &settings)
        .unwrap()
        .sizing();
    let both = cases["both"].as_f64().unwrap();
    assert!(
        approx::abs_diff_eq!(both / full.energy_j, 1.0, epsilon = 1e-6),
        "{both} vs {}",
        full.energy_j
    );
    approx::assert_abs_diff_eq!(
        v["springs"]["peak_torque_nm"].as_f64().unwrap() / full.peak_torque_nm,
        1.0,
        epsilon = 1e-6
    );
    assert_eq!(doc.springs().len(), 2);
    assert!(
        (both - cases["none"].as_f64().unwrap()).abs() > 1e-3,
        "the springs matter"
    );
}

#[test]
fn synthesis_of_a_study_takes_its_settings_as_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exoproj");
    let mut doc = study();
    doc.settings.synthesis.max_link_mm = 550.0;
    exolink::io::project::save(&doc, &path).unwrap();
    let run = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["synth", "--generations", "4", "--polish", "0", "--json", "--quiet"];
        args.extend_from_slice(extra);
        let out = exolink(&args);
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stderr)))
    };
    let from_study = run(&["--design", path.to_str().unwrap()]);
    let s = &from_study["settings"];
    assert_eq!(s["method"], "ga");
    assert_eq!(s["seed"], 42);
    assert_eq!(s["xi_mm"], 7.0);
    assert_eq!(s["min_transmission_deg"], 30.0);
    assert_eq!(s["max_link_mm"], 550.0);
    assert_eq!(s["budget_s"], doc.settings.synthesis.budget_s);
    // The same run spelled out on the command line, against the study's gait: the same
    // result.
    let gait = dir.path().join("g.json");
    let g = exolink::gait::import::GaitFile::new(&doc.gait.gait, Default::default(), doc.gait.report.clone());
    std::fs::write(&gait, g.to_json()).unwrap();
    let design = dir.path().join("d.json");
    std::fs::write(&design, doc.design.to_json()).unwrap();
    let spelled = run(&[
        "--design",
        design.to_str().unwrap(),
        "--method",
        "ga",
        "--seed",
        "42",
        "--xi",
        "7",
        "--min-transmission",
        "30",
        "--max-link",
        "550",
        "--gait",
        gait.to_str().unwrap(),
    ]);
    for k in ["method", "seed", "xi_mm", "min_transmission_deg", "max_link_mm"] {
        assert_eq!(spelled["settings"][k], from_study["settings"][k], "{k}");
    }
    assert_eq!(spelled["objective_j"], from_study["objective_j"]);
    assert_eq!(spelled["violation"], from_study["violation"]);
    // A flag still overrides the study.
    assert_eq!(
        run(&["--design", path.to_str().unwrap(), "--seed", "3"])["settings"]["seed"],
        3
    );
}

#[test]
fn a_normative_table_with_mean_and_sd_columns_loads_as_the_means_with_the_band() {
    // The usual layout of published normative data; the first column is the one the
    // thesis table uses too, which must not make the SD columns joints.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("normative.csv");
    let mut text = String::from(
        "gait_cycle_percent,hip_flexion_mean_deg,hip_flexion_sd_deg,knee_flexion_mean_deg,knee_flexion_sd_deg\n",
    );
    for k in 0..=50 {
        let u = k as f64 / 50.0;
        let a = 2.0 * std::f64::consts::PI * u;
        text += &format!(
            "{},{},{},{},{}\n",
            100.0 * u,
            10.0 + 25.0 * a.cos(),
            4.0,
            30.0 - 28.0 * (a + 0.5).cos(),
            5.0
        );
    }
    std::fs::write(&path, text).unwrap();
    let g = exolink::io::project::load_gait(&path).unwrap();
    let names: Vec<&str> = g.gait.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["hip", "knee"]);
    let hip = &g.gait.joints[0];
    assert!(
        approx::abs_diff_eq!(hip.values_rad[0], 35f64.to_radians(), epsilon = 1e-9),
        "{:?}",
        hip.values_rad
    );
    let sd = hip.sd_rad.as_ref().expect("the SD columns are the band");
    assert!(sd.iter().all(|s| (s - 4f64.to_radians()).abs() < 1e-9));
    assert!(g.report.is_some(), "read by the importer, with its report");
    // The thesis table itself still loads as it is.
    let thesis = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/gait_bovi2011.csv");
    let t = exolink::io::project::load_gait(&thesis).unwrap();
    assert_eq!(
        (&t.gait.phases, &t.gait.joints),
        (&exolink::Gait::thesis().phases, &exolink::Gait::thesis().joints)
    );
    assert!(t.report.is_none(), "taken as it is");
}

#[test]
fn a_broken_project_file_is_reported_as_a_project_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.exoproj");
    exolink::io::project::save(&study(), &path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    for (name, body) in [
        ("empty.exoproj", String::new()),
        ("cut.exoproj", text[..text.len() / 2].to_string()),
    ] {
        let bad = dir.path().join(name);
        std::fs::write(&bad, body).unwrap();
        let e = exolink::io::project::load(&bad).unwrap_err();
        assert!(
            matches!(e, exolink::io::project::ProjectError::Field { .. }),
            "{name}: {e}"
        );
        let msg = e.to_string();
        assert!(msg.contains(name) && msg.contains("line"), "{msg}");
        assert!(!msg.contains("design file"), "{msg}");
    }
}

#[test]
fn the_subject_a_gait_file_carries_comes_with_it_into_the_study() {
    let dir = tempfile::tempdir().unwrap();
    let gait = dir.path().join("patient.json");
    let out = exolink(&[
        "gait",
        "import",
        lab("normal_gait.mot").to_str().unwrap(),
        "--thigh",
        "400",
        "--body-mass",
        "72",
        "--height",
        "1.8",
        "--out",
        gait.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (doc, taken) = exolink::io::project::with_gait_file(&Document::new(exolink::Design::thesis()), &gait).unwrap();
    assert_eq!(taken.len(), 3, "{taken:?}");
    assert!(!doc.subject.thesis_masses);
    assert_eq!(doc.subject.body_mass_kg, 72.0);
    assert_eq!(doc.subject.height_m, Some(1.8));
    let thigh = exolink::io::project::thigh_param(&doc.design).unwrap();
    assert_eq!(doc.design.values[thigh], 400.0);
    // The command line designs for that thigh too.
    let out = exolink(&["analyze", "--gait", gait.to_str().unwrap(), "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ev = Evaluator::new(&doc.gait.gait, &doc.design.linkage).unwrap();
    let j = evaluate(&ev, &doc.design.prepare(), 720).objective_j.unwrap();
    assert!(
        approx::abs_diff_eq!(v["objective_j"].as_f64().unwrap(), j, epsilon = 1e-12),
        "{} vs {j}",
        v["objective_j"]
    );
}

/// The JSON pointers of every number in `v`, and of every object member (to delete).
fn leaves(v: &serde_json::Value, at: String, numbers: &mut Vec<String>, members: &mut Vec<String>) {
    match v {
        serde_json::Value::Number(_) => numbers.push(at),
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaves(x, format!("{at}/{i}"), numbers, members);
            }
        }
        serde_json::Value::Object(o) => {
            for (k, x) in o {
                let p = format!("{at}/{k}");
                members.push(p.clone());
                leaves(x, p, numbers, members);
            }
        }
        _ => {}
    }
}

/// Everything a study that loaded must mean: the gait passes the gait check again,
/// the settings and subject are in range, J is a finite number or none, and every
/// engineering figure is finite.
fn check_meaning(doc: &Document) -> Result<(), String> {
    let g = &doc.gait.gait;
    let pi = std::f64::consts::PI;
    for j in &g.joints {
        let (lo, hi) = j.limits_rad;
        if !(-pi <= lo && lo < hi && hi <= pi) || j.values_rad.iter().any(|v| !(v.abs() <= pi)) {
            return Err(format!(
                "joint {}: limits {:?} or values beyond ±π",
                j.name, j.limits_rad
            ));
        }
    }
    let last = g.phases[g.phases.len() - 1];
    let widest = g.phases.windows(2).map(|w| w[1] - w[0]).fold(1.0 - last, f64::max);
    if widest > 0.25 {
        return Err(format!("the gait has a gap of {widest} of the cycle"));
    }
    doc.settings.check()?;
    doc.subject.check()?;
    let ev = Evaluator::new(g, &doc.design.linkage).map_err(|e| e.to_string())?;
    let e = evaluate(&ev, &doc.design.prepare(), 180);
    if e.objective_j.is_some_and(|j| !(j.is_finite() && j >= 0.0)) {
        return Err(format!("J = {:?}", e.objective_j));
    }
    if let Ok(m) = doc.metrics() {
        let all = [
            m.energy_j,
            m.peak_torque_nm,
            m.mass_kg,
            m.extent_mm,
            // Every design here closes a loop: an unmeasured figure is an error too.
            m.min_transmission_deg.unwrap_or(f64::NAN),
        ];
        if !all.iter().all(|v| v.is_finite()) {
            return Err(format!("a figure is not finite: {m:?}"));
        }
    }
    Ok(())
}

use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// The audit's project-file fuzzer: one number set to a value without meaning, or
    /// one member deleted, anywhere in the thesis study. It loads to a study that
    /// means something, or fails with the file named.
    #[test]
    fn a_mutated_project_loads_to_a_meaningful_study_or_a_named_error(
        pick in any::<prop::sample::Index>(),
        delete in any::<bool>(),
        value in prop_oneof![
            Just(1e308), Just(-1e308), Just(1e-320), Just(0.0), Just(-1.0), Just(1e9), Just(7.0), -10.0f64..10.0
        ],
    ) {
        let doc = Document::new(exolink::Design::thesis());
        let mut v: serde_json::Value =
            serde_json::from_str(&exolink::io::project::ProjectFile::of(&doc).to_json()).unwrap();
        let (mut numbers, mut members) = (Vec::new(), Vec::new());
        leaves(&v, String::new(), &mut numbers, &mut members);
        if delete {
            let at = &members[pick.index(members.len())];
            let (parent, key) = at.rsplit_once('/').unwrap();
            v.pointer_mut(parent).and_then(|p| p.as_object_mut()).unwrap().remove(key);
        } else {
            let at = &numbers[pick.index(numbers.len())];
            *v.pointer_mut(at).unwrap() = serde_json::json!(value);
        }
        let path = Path::new("fuzzed.exoproj");
        match exolink::io::project::from_json(&v.to_string(), path) {
            Ok(doc) => prop_assert!(check_meaning(&doc).is_ok(), "{}", check_meaning(&doc).unwrap_err()),
            Err(e) => prop_assert!(e.to_string().contains("fuzzed.exoproj"), "{e}"),
        }
    }
}
