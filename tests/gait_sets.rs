//! Gait sets: one machine for several gaits. The set objective and each gait's own
//! phase offset against J computed by hand (D112 solved in closed form in the test),
//! the fitted phase against a brute-force scan, adjustable parameters on their holes,
//! long tables split by subject, and the command line over the normative data.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{angles_at, normative, wrap};
use exolink::gait::set::{GaitCase, GaitSet};
use exolink::io::project::load_gait_cases;
use exolink::synthesis::{Adjustable, Problem, ProblemSettings, SetObjective, fit_gait};
use exolink::{Design, Gait};

fn schwartz(speed: &str) -> GaitCase {
    let mut c = load_gait_cases(&normative(&format!("schwartz2008_{speed}_sagittal_hip_knee.csv"))).unwrap();
    assert_eq!(c.len(), 1);
    let mut c = c.remove(0);
    c.name = speed.into();
    c
}

/// J of D112 with crank start `beta` against `gait`, by hand: eq. 3.5 with weights from
/// the reference's ranges of motion and D112 solved in closed form at each phase.
fn hand_j(gait: &Gait, beta: f64) -> f64 {
    let range = |v: &[f64]| v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min);
    let (hip, knee) = (&gait.joints[0], &gait.joints[1]);
    assert_eq!((hip.name.as_str(), knee.name.as_str()), ("hip", "knee"));
    let (rh, rk) = (range(&hip.values_rad), range(&knee.values_rad));
    let (wh, wk) = (rh / (rh + rk), rk / (rh + rk));
    gait.phases
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            let (h, k) = angles_at(beta, s);
            wh * wrap(hip.values_rad[i] - h).powi(2) + wk * wrap(knee.values_rad[i] - k).powi(2)
        })
        .sum()
}

/// The crank start in [lo, hi] that minimises the hand J, by golden sections.
fn golden(gait: &Gait, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..60 {
        let (m1, m2) = (lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo));
        if hand_j(gait, m1) < hand_j(gait, m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn a_sets_objective_is_the_worst_or_mean_of_each_gaits_j_at_its_own_phase_offset() {
    let set = GaitSet {
        cases: vec![schwartz("Slow"), schwartz("Free"), schwartz("Fast")],
    };
    let d112 = Design::thesis();
    let betas = [3.70, 3.90, 3.40];
    for objective in [SetObjective::Worst, SetObjective::Mean] {
        let settings = ProblemSettings {
            set_objective: objective,
            ..ProblemSettings::default()
        };
        let problem = Problem::for_set(&d112, &set, settings).unwrap();
        let start = d112.linkage.crank().4;
        assert_eq!(problem.per_gait_params(), vec![d112.linkage.params[start].name.clone()]);
        let nf = problem.free.len();
        assert_eq!(
            problem.dimension(),
            nf + 2,
            "one more phase gene per gait after the first"
        );
        let mut x = problem.genes(&d112.values);
        let k0 = problem.free.iter().position(|&f| f == start).unwrap();
        x[k0] = betas[0];
        x[nf] = betas[1];
        x[nf + 1] = betas[2];
        let (f, full) = problem.evaluate(&x, None, &mut problem.scratch());
        assert!(full);
        let js: Vec<f64> = set.cases.iter().zip(betas).map(|(c, b)| hand_j(&c.gait, b)).collect();
        let expected = match objective {
            SetObjective::Worst => js.iter().copied().fold(0.0, f64::max),
            SetObjective::Mean => js.iter().sum::<f64>() / 3.0,
        };
        assert!(
            (f.j - expected).abs() <= 1e-9 * expected,
            "{objective:?}: {} against {expected}",
            f.j
        );
        // The per-gait report: each gait's J at its own crank start.
        let out = problem.case_outcomes(&x);
        for ((o, j), b) in out.iter().zip(&js).zip(betas) {
            assert!((o.j - j).abs() <= 1e-9 * j, "{}: {} against {j}", o.name, o.j);
            assert_eq!(o.settings.len(), 1);
            assert!((o.settings[0].1 - b).abs() < 1e-12);
        }
        // The phases matter: the gaits' J differ by more than a rounding.
        assert!(js.iter().copied().fold(0.0, f64::max) > 1.5 * js.iter().copied().fold(f64::MAX, f64::min));
    }
}

#[test]
fn a_gaits_fitted_phase_offset_is_the_brute_force_minimum() {
    // The thesis gait with its phase shifted by 0.13 of a cycle (interpolated), so the
    // best crank start is no longer D112's own.
    let thesis = Gait::thesis();
    let mut rows = String::from("gait_cycle_percent,hip_rad,knee_rad\n");
    for k in 0..=40 {
        let s = k as f64 / 40.0;
        let t = (s + 0.13).fract();
        rows.push_str(&format!(
            "{},{},{}\n",
            100.0 * s,
            thesis.interpolate(0, t),
            thesis.interpolate(1, t)
        ));
    }
    let gait = Gait::from_csv(&rows, "shifted").unwrap();
    let case = GaitCase::new("shifted", gait.clone());
    let fit = fit_gait(&Design::thesis(), &case, &ProblemSettings::default()).unwrap();
    // Brute force: every 0.001 rad of crank start, then a golden-section refinement.
    let n = 6284;
    let (mut best, mut jb) = (0.0, f64::INFINITY);
    for i in 0..n {
        let b = i as f64 * std::f64::consts::TAU / n as f64;
        let j = hand_j(&gait, b);
        if j < jb {
            (best, jb) = (b, j);
        }
    }
    let b_star = golden(&gait, best - 0.002, best + 0.002);
    let j_star = hand_j(&gait, b_star);
    let fitted = fit.settings[0].1;
    assert!(wrap(fitted - b_star).abs() < 1e-3, "fitted {fitted} against {b_star}");
    assert!(fit.j <= j_star * (1.0 + 1e-6), "fitted J {} against {j_star}", fit.j);
    // And the shift is what moved it: about 2π·0.13 before D112's own 3.70 rad (the
    // crank turns clockwise).
    assert!(
        wrap(b_star - (3.70 - std::f64::consts::TAU * 0.13)).abs() < 0.15,
        "{b_star}"
    );
}

#[test]
fn adjustable_settings_sit_on_their_holes_within_their_range() {
    let a = Adjustable::parse("l12=300..420/10").unwrap();
    assert_eq!((a.lower, a.upper, a.step), (300.0, 420.0, Some(10.0)));
    assert_eq!(a.settle(333.0), 330.0);
    assert_eq!(a.settle(336.0), 340.0);
    assert_eq!(a.settle(1000.0), 420.0);
    assert_eq!(a.settle(-5.0), 300.0);
    let slot = Adjustable::parse("l12=300..420").unwrap();
    assert_eq!(slot.settle(333.3), 333.3);
    for bad in ["l12", "l12=300", "l12=a..b", "l12=300..420/x", "=1..2/"] {
        assert!(Adjustable::parse(bad).is_err(), "{bad}");
    }
    let set = GaitSet {
        cases: vec![schwartz("Slow"), schwartz("Fast")],
    };
    let d112 = Design::thesis();
    let l = &d112.linkage;
    // The thigh l12 is a measured input: it cannot be adjustable.
    let settings = |adj: Vec<Adjustable>| ProblemSettings {
        adjustable: adj,
        ..ProblemSettings::default()
    };
    let err = Problem::for_set(&d112, &set, settings(vec![Adjustable::parse("l12=300..420").unwrap()])).unwrap_err();
    assert!(err.to_string().contains("fixed"), "{err}");
    // The shank link I–J (l10) on a row of holes every 5 mm.
    let name = &l.params[l.param_id("l10").unwrap()].name;
    let adj = Adjustable::parse(&format!("{name}=380..420/5")).unwrap();
    let problem = Problem::for_set(&d112, &set, settings(vec![adj.clone()])).unwrap();
    assert_eq!(problem.per_gait_params().len(), 2);
    let out = exolink::synthesis::run(
        &problem,
        &exolink::synthesis::Settings {
            population: 24,
            generations: Some(40),
            budget: None,
            polish_evaluations: 200,
            hints: d112
                .linkage
                .params
                .iter()
                .zip(&d112.values)
                .filter(|(p, _)| !p.fixed)
                .map(|(p, &v)| (p.name.clone(), v))
                .collect(),
            ..Default::default()
        },
        &std::sync::atomic::AtomicBool::new(false),
        |_, _| {},
    );
    assert_eq!(out.gaits.len(), 2);
    let i = l.param_id(name).unwrap();
    for g in &out.gaits {
        let v = g.values[i];
        assert!((380.0..=420.0).contains(&v), "{v}");
        assert!(
            ((v - 380.0) / 5.0 - ((v - 380.0) / 5.0).round()).abs() < 1e-9,
            "{v} not on a hole"
        );
        // The gait's J by its own single-gait problem at its values.
        let single = Problem::new(
            &d112,
            &set.cases.iter().find(|c| c.name == g.name).unwrap().gait,
            ProblemSettings::default(),
        )
        .unwrap();
        let f = single.fitness_of(&g.values).unwrap();
        assert!((f.j - g.j).abs() <= 1e-9 * g.j, "{}: {} against {}", g.name, f.j, g.j);
        assert_eq!(f.violation == 0.0, g.violation == 0.0);
    }
    let worst = out.gaits.iter().map(|g| g.j).fold(0.0, f64::max);
    assert!((out.best.fitness.j - worst).abs() <= 1e-12 * worst);
}

#[test]
fn a_long_table_is_one_gait_per_subject() {
    let cases = load_gait_cases(&normative("fda_gait_39boys_long.csv")).unwrap();
    assert_eq!(cases.len(), 39);
    assert_eq!(cases[0].name, "boy1");
    assert_eq!(cases[38].name, "boy39");
    // The mean over the boys at each tabulated phase is the published mean table's
    // (the importer reads both as one cycle at the same phases).
    let mean = load_gait_cases(&normative("fda_gait_39boys_mean.csv"))
        .unwrap()
        .remove(0)
        .gait;
    for (i, &s) in mean.phases.iter().enumerate() {
        for j in 0..2 {
            let m: f64 = cases.iter().map(|c| c.gait.interpolate(j, s)).sum::<f64>() / 39.0;
            assert!(
                (m - mean.joints[j].values_rad[i]).abs() < 1e-4,
                "phase {s} joint {j}: {m} against {}",
                mean.joints[j].values_rad[i]
            );
        }
    }
    let set = GaitSet { cases };
    set.check().unwrap();
    let mut twice = set.clone();
    twice.cases[1].name = "boy1".into();
    assert!(twice.check().unwrap_err().to_string().contains("named twice"));
    let mut heavy = set.clone();
    heavy.cases[0].weight = -1.0;
    assert!(heavy.check().unwrap_err().to_string().contains("weight"));
}

#[test]
fn a_gaits_subject_sets_the_thigh_and_its_speed_and_body_mass_the_dynamics() {
    use exolink::study::{Document, SubjectSetting};
    let mut short = schwartz("Free");
    short.name = "short".into();
    short.subject.thigh_mm = Some(340.0);
    short.subject.body_mass_kg = Some(50.0);
    short.cycle_s = Some(1.2);
    let mut tall = schwartz("Free");
    tall.name = "tall".into();
    tall.subject.thigh_mm = Some(390.0);
    tall.subject.body_mass_kg = Some(90.0);
    tall.subject.shank_mm = Some(480.0);
    let set = GaitSet {
        cases: vec![short, tall],
    };
    let d112 = Design::thesis();
    let problem = Problem::for_set(&d112, &set, ProblemSettings::default()).unwrap();
    let out = problem.case_outcomes(&problem.genes(&d112.values));
    let t = d112.linkage.thigh_param().unwrap();
    assert_eq!((out[0].values[t], out[1].values[t]), (340.0, 390.0));
    for (o, thigh) in out.iter().zip([340.0, 390.0]) {
        // The same as one gait's problem for a user with that thigh.
        let single = Problem::new(
            &d112,
            &set.cases[0].gait,
            ProblemSettings {
                thigh_mm: Some(thigh),
                ..ProblemSettings::default()
            },
        )
        .unwrap();
        let f = single.fitness_of(&o.values).unwrap();
        assert!((f.j - o.j).abs() <= 1e-9 * o.j, "{}: {} against {}", o.name, f.j, o.j);
    }
    assert!(
        (out[0].j - out[1].j).abs() > 1e-3 * out[0].j,
        "the thigh moves the knee"
    );
    // Dynamics at each gait's own speed (the study's ¼ scaled by 1.074 s over its
    // cycle) with its own body mass (de Leva segments) and, where given, shank.
    let doc = Document::new(d112.clone());
    let r = doc.measure_set(&set, &[]).unwrap();
    let speeds = [0.25 * 1.074 / 1.2, 0.25];
    for ((g, speed), (mass, o)) in r.gaits.iter().zip(speeds).zip([50.0, 90.0].iter().zip(&out)) {
        assert!(
            (g.speed_fraction - speed).abs() < 1e-12,
            "{}: {}",
            g.name,
            g.speed_fraction
        );
        let mut design = d112.clone();
        design.values.clone_from(&g.values);
        assert_eq!(design.values[t], o.values[t]);
        let subject = SubjectSetting {
            thesis_masses: false,
            body_mass_kg: *mass,
            height_m: None,
        };
        let m = exolink::study::mass_model(&design, &subject, &doc.settings.hardware).unwrap();
        let plain = exolink::analysis::metrics::metrics(&design, &set.cases[0].gait, &m, speed).unwrap();
        let mut person = exolink::dynamics::Subject::of_body_mass(*mass);
        if g.name == "tall" {
            person.shank_length_m = 0.48;
        }
        let p = design.prepare();
        let m = exolink::dynamics::MassModel::of_material(
            &design.linkage,
            &p,
            &Default::default(),
            &doc.settings.hardware,
            Some(&person),
        )
        .unwrap();
        let direct = exolink::analysis::metrics::metrics(&design, &set.cases[0].gait, &m, speed).unwrap();
        assert!((g.energy_j.unwrap() - direct.energy_j).abs() < 1e-9 * direct.energy_j);
        assert!((g.peak_torque_nm.unwrap() - direct.peak_torque_nm).abs() < 1e-9 * direct.peak_torque_nm);
        // The longer shank moves its mass farther from the knee: other figures.
        let moved = (direct.energy_j - plain.energy_j).abs() > 1e-6 * plain.energy_j;
        assert_eq!(moved, g.name == "tall", "{}", g.name);
    }
    // The heavier user at the faster cycle costs the motor more.
    assert!(r.gaits[1].energy_j.unwrap() > r.gaits[0].energy_j.unwrap());
    assert_eq!(r.worst_energy_j, r.gaits[1].energy_j);
}

fn path(speed: &str) -> String {
    normative(&format!("schwartz2008_{speed}_sagittal_hip_knee.csv"))
        .display()
        .to_string()
}

#[test]
fn the_command_line_synthesises_and_measures_a_gait_set_and_refuses_bad_sets() {
    use common::{exolink, exolink_json};
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("settings.csv");
    let (slow, fast) = (path("Slow"), path("Fast"));
    let csv_arg = csv.display().to_string();
    let r = exolink_json(&[
        "synth",
        "--gait",
        &slow,
        "--gait",
        &fast,
        "--generations",
        "4",
        "--population",
        "16",
        "--polish",
        "0",
        "--json",
        "--settings-out",
        &csv_arg,
    ]);
    let gaits = r["gaits"].as_array().unwrap();
    assert_eq!(gaits.len(), 2);
    let worst = gaits
        .iter()
        .map(|g| g["objective_j"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!((r["objective_j"].as_f64().unwrap() - worst).abs() <= 1e-12 * worst);
    let table = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines[0], "gait,j_rad2,feasible,beta_deg");
    assert_eq!(lines.len(), 3, "{table}");
    assert!(lines[1].starts_with("schwartz2008_Slow_sagittal_hip_knee,"));
    // analyze over a set file: per-gait figures at each gait's own speed.
    let set = dir.path().join("set.json");
    std::fs::write(
        &set,
        format!(
            r#"{{"format": "exolink-gait-set", "schema_version": 1, "gaits": [
                {{"file": "{slow}", "name": "slow", "cycle_s": 1.3}},
                {{"file": "{fast}", "name": "fast", "cycle_s": 0.95, "weight": 3}}]}}"#
        ),
    )
    .unwrap();
    let set_arg = set.display().to_string();
    let r = exolink_json(&["analyze", "--gait", &set_arg, "--json"]);
    let g = r["set"]["gaits"].as_array().unwrap();
    assert_eq!(g[0]["name"], "slow");
    assert!((g[0]["speed_fraction"].as_f64().unwrap() - 0.25 * 1.074 / 1.3).abs() < 1e-12);
    let (j0, j1) = (
        g[0]["objective_j"].as_f64().unwrap(),
        g[1]["objective_j"].as_f64().unwrap(),
    );
    assert!((r["set"]["mean_j"].as_f64().unwrap() - (0.25 * j0 + 0.75 * j1)).abs() < 1e-12);
    assert_eq!(r["set"]["worst_j"].as_f64().unwrap(), j0.max(j1));
    // dynamics over the same set names each gait's energy.
    let d = exolink_json(&["dynamics", "--gait", &set_arg, "--json"]);
    assert_eq!(d["set"]["gaits"][1]["energy_j"], g[1]["energy_j"]);
    // Bad sets are refused, saying what and where; nothing is written.
    let bad = dir.path().join("bad.json");
    for (text, says) in [
        (
            r#"{"format": "exolink-gait-set", "schema_version": 2, "gaits": []}"#.to_string(),
            "version 2",
        ),
        (
            r#"{"format": "exolink-gait-set", "schema_version": 1, "gaits": []}"#.to_string(),
            "no gaits",
        ),
        (
            r#"{"format": "exolink-gait-set", "schema_version": 1, "gaits": [{"file": "missing.csv"}]}"#.to_string(),
            "missing.csv",
        ),
        (
            format!(
                r#"{{"format": "exolink-gait-set", "schema_version": 1, "gaits": [{{"file": "{slow}", "weight": -2}}]}}"#
            ),
            "weight",
        ),
        (
            format!(
                r#"{{"format": "exolink-gait-set", "schema_version": 1, "gaits": [{{"file": "{slow}", "cycle_s": 0}}]}}"#
            ),
            "cycle time",
        ),
        (
            format!(
                r#"{{"format": "exolink-gait-set", "schema_version": 1, "gaits": [{{"file": "{slow}", "thigh": 400}}]}}"#
            ),
            "thigh",
        ),
    ] {
        std::fs::write(&bad, &text).unwrap();
        let out = exolink(&["analyze", "--gait", bad.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(says), "{text}: {err}");
    }
    let out = exolink(&["springs", "--gait", &slow]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("gait set"));
    // A set's result does not replace a file it cannot score.
    let existing = dir.path().join("kept.json");
    std::fs::write(&existing, "keep me").unwrap();
    let out = exolink(&[
        "synth",
        "--gait",
        &slow,
        "--gait",
        &fast,
        "--generations",
        "1",
        "--population",
        "16",
        "--out",
        existing.to_str().unwrap(),
    ]);
    assert!(!out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_to_string(&existing).unwrap(), "keep me");
}

#[test]
fn a_studys_gait_set_survives_its_project_file_and_a_bad_one_is_refused_by_field() {
    use exolink::study::{Command, Document, GaitSetSetting, OwnGait, apply};
    let doc = Document::new(Design::thesis());
    // The study's own gait named, weighted, timed and sized as a member of the set.
    let own = OwnGait {
        name: "thesis".into(),
        weight: 2.0,
        cycle_s: Some(1.2),
        subject: exolink::gait::set::CaseSubject {
            body_mass_kg: Some(80.0),
            ..Default::default()
        },
    };
    let setting = GaitSetSetting {
        others: vec![schwartz("Slow"), schwartz("Fast")],
        adjustable: vec![Adjustable::parse("l10=380..420/5").unwrap()],
        objective: SetObjective::Mean,
        own: own.clone(),
    };
    let doc = apply(&doc, &Command::SetGaitSet(Box::new(setting))).unwrap();
    let cases = doc.gait_set_cases();
    assert_eq!((cases.cases[0].name.as_str(), cases.cases[0].weight), ("thesis", 2.0));
    assert_eq!(cases.cases[0].cycle_s, Some(1.2));
    // Its load: the study's speed over its cycle, its body mass.
    let (speed, subject) = doc.gait_load(&cases.cases[0]);
    assert!((speed - 0.25 * 1.074 / 1.2).abs() < 1e-12 && subject.body_mass_kg == 80.0);
    // A name used twice in the set is refused.
    let twice = GaitSetSetting {
        own: OwnGait {
            name: "Slow".into(),
            ..own
        },
        ..doc.gait_set.clone()
    };
    assert!(apply(&doc, &Command::SetGaitSet(Box::new(twice))).is_err());
    // An adjustable the design does not have is refused, and nothing changes.
    let bad = GaitSetSetting {
        adjustable: vec![Adjustable::parse("l99=1..2").unwrap()],
        ..doc.gait_set.clone()
    };
    assert!(
        apply(&doc, &Command::SetGaitSet(Box::new(bad)))
            .unwrap_err()
            .to_string()
            .contains("l99")
    );
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("set.exoproj");
    exolink::io::project::save(&doc, &p).unwrap();
    let back = exolink::io::project::load(&p).unwrap();
    assert_eq!(back, doc);
    // The study's synthesis problem is the set's: three gaits, the phase and l10 per gait.
    let problem = back.synthesis_problem().unwrap();
    assert_eq!(problem.gait_count(), 3);
    assert_eq!(problem.per_gait_params(), ["beta", "l10"]);
    // The bill of materials lists the adjustable and each gait's settings.
    let bom = dir.path().join("bom.csv");
    let out = common::exolink(&[
        "export",
        p.to_str().unwrap(),
        "--format",
        "bom",
        "--out",
        bom.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bom = std::fs::read_to_string(&bom).unwrap();
    let adjustable: Vec<&str> = bom.lines().filter(|l| l.starts_with("adjustable,")).collect();
    assert_eq!(adjustable.len(), 1, "{bom}");
    assert!(
        adjustable[0]
            .contains("\"l10 380 … 420 mm, row of holes every 5 mm, cut as one slot (Ø8 mm holes would overlap)\",9,"),
        "{}",
        adjustable[0]
    );
    let settings: Vec<&str> = bom.lines().filter(|l| l.starts_with("setting,")).collect();
    assert_eq!(settings.len(), 6, "{bom}");
    for l in settings.iter().filter(|l| l.contains(": l10 (mm)")) {
        let v: f64 = l.split(',').nth(3).unwrap().parse().unwrap();
        assert!(
            (380.0..=420.0).contains(&v) && ((v - 380.0) / 5.0).fract().abs() < 1e-9,
            "{l}"
        );
    }
    // A bad weight in the file is refused naming the section.
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replacen("\"weight\": 1.0", "\"weight\": -1.0", 1);
    std::fs::write(&p, text).unwrap();
    let err = exolink::io::project::load(&p).unwrap_err().to_string();
    assert!(err.contains("gait_set") && err.contains("weight"), "{err}");
}

#[test]
fn a_set_synthesis_started_from_an_earlier_result_is_no_worse_than_it() {
    use common::exolink;
    let dir = tempfile::tempdir().unwrap();
    let (slow, fast) = (path("Slow"), path("Fast"));
    let run = |extra: &[&str]| {
        let mut args = vec![
            "synth",
            "--gait",
            &slow,
            "--gait",
            &fast,
            "--population",
            "16",
            "--polish",
            "0",
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = exolink(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        out.stdout
    };
    let first = run(&["--generations", "30", "--seed", "3"]);
    let prev = dir.path().join("prev.json");
    std::fs::write(&prev, &first).unwrap();
    let a: serde_json::Value = serde_json::from_slice(&first).unwrap();
    let b: serde_json::Value = serde_json::from_slice(&run(&[
        "--generations",
        "1",
        "--seed",
        "9",
        "--start",
        prev.to_str().unwrap(),
    ]))
    .unwrap();
    let (ja, jb) = (a["objective_j"].as_f64().unwrap(), b["objective_j"].as_f64().unwrap());
    assert!(jb <= ja * (1.0 + 1e-12), "{jb} after starting from {ja}");
    // Another type's result is refused by name.
    let other = dir.path().join("other.json");
    let out = exolink(&[
        "synth",
        "--design",
        "A11",
        "--generations",
        "1",
        "--population",
        "16",
        "--polish",
        "0",
        "--out",
        other.to_str().unwrap(),
        "--force",
        "--quiet",
    ]);
    assert!(other.exists(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = exolink(&[
        "synth",
        "--gait",
        &slow,
        "--gait",
        &fast,
        "--generations",
        "1",
        "--start",
        other.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("not a result of this design's type"),
        "{err}"
    );
}

#[test]
fn each_adjustable_added_to_the_curve_starts_where_fewer_ended_and_does_no_worse() {
    let set = GaitSet {
        cases: vec![schwartz("VerySlow"), schwartz("Free"), schwartz("VeryFast")],
    };
    let d112 = Design::thesis();
    // Slots around D112's own values, so each start is a machine the next run can be.
    let problem = ProblemSettings {
        adjustable: vec![
            Adjustable::parse("l10=370..420").unwrap(),
            Adjustable::parse("l11=80..100").unwrap(),
        ],
        ..ProblemSettings::default()
    };
    let run = exolink::synthesis::Settings {
        population: 16,
        generations: Some(15),
        budget: None,
        polish_evaluations: 100,
        ..Default::default()
    };
    let mut seen = 0;
    let points = exolink::synthesis::adjustables_curve(
        &d112,
        &set,
        &problem,
        &run,
        &std::sync::atomic::AtomicBool::new(false),
        |_| seen += 1,
    )
    .unwrap();
    assert_eq!((points.len(), seen), (3, 3));
    assert_eq!(points[2].adjustable, ["l10", "l11"]);
    // The first run starts from D112 itself: no worse than D112 with each gait's phase
    // set by the search (D112's worst J at its own crank start, by hand, bounds it).
    let d112_worst = set.cases.iter().map(|c| hand_j(&c.gait, 3.70)).fold(0.0, f64::max);
    assert!(
        points[0].worst_j <= d112_worst,
        "{} against D112's {d112_worst}",
        points[0].worst_j
    );
    for w in points.windows(2) {
        assert!(
            w[1].worst_j <= w[0].worst_j * (1.0 + 1e-12),
            "{} after {}",
            w[1].worst_j,
            w[0].worst_j
        );
    }
    for p in &points {
        let worst = p.gaits.iter().map(|g| g.j).fold(0.0, f64::max);
        assert_eq!(p.worst_j, worst);
        assert_eq!(p.gaits.len(), 3);
    }
}

#[test]
fn a_per_gait_refit_finds_each_gaits_own_best_phase_with_the_machine_held() {
    let set = GaitSet {
        cases: vec![schwartz("Slow"), schwartz("Free"), schwartz("Fast")],
    };
    let d112 = Design::thesis();
    let problem = Problem::for_set(&d112, &set, ProblemSettings::default()).unwrap();
    let x = problem.genes(&d112.values);
    let (f, _) = problem.evaluate(&x, None, &mut problem.scratch());
    let (y, fy, evals) = problem.refit_gaits(&x, f, 300, &std::sync::atomic::AtomicBool::new(false));
    assert!(evals > 3 && fy.j < f.j, "{} from {}", fy.j, f.j);
    let start = d112.linkage.crank().4;
    let k0 = problem.free.iter().position(|&g| g == start).unwrap();
    let nf = problem.free.len();
    // The shared dimensions are held.
    for k in (0..nf).filter(|&k| k != k0) {
        assert_eq!(y[k], x[k]);
    }
    // Each gait's crank start is the brute-force best near D112's own (a 0.0005 rad
    // scan over ±0.6 rad, then golden sections), by hand.
    let mut worst: f64 = 0.0;
    for (case, gene) in set.cases.iter().zip([k0, nf, nf + 1]) {
        let (mut b, mut jb) = (0.0, f64::INFINITY);
        for i in 0..=2400 {
            let beta = 3.1 + i as f64 * 0.0005;
            let j = hand_j(&case.gait, beta);
            if j < jb {
                (b, jb) = (beta, j);
            }
        }
        let best = golden(&case.gait, b - 0.001, b + 0.001);
        assert!(
            (y[gene] - best).abs() < 1e-4,
            "{}: {} against {best}",
            case.name,
            y[gene]
        );
        worst = worst.max(hand_j(&case.gait, best));
    }
    assert!((fy.j - worst).abs() <= 1e-6 * worst, "{} against {worst}", fy.j);
}

/// Each gait's best crank start and J for D112 by hand: a scan every 0.001 rad, then
/// golden sections.
fn best_phase(gait: &Gait) -> (f64, f64) {
    let n = 6284;
    let (mut best, mut jb) = (0.0, f64::INFINITY);
    for i in 0..n {
        let b = i as f64 * std::f64::consts::TAU / n as f64;
        let j = hand_j(gait, b);
        if j < jb {
            (best, jb) = (b, j);
        }
    }
    let b = golden(gait, best - 0.002, best + 0.002);
    (b, hand_j(gait, b))
}

/// Energy per cycle (J) and peak |torque| (N·m) of `p` worn as `mass` at the cycle's
/// crank angles and speed, by the power balance τ = dE/dφ of the mechanical energy
/// (central differences of the hand-placed poses), not the program's inverse dynamics.
fn power_balance(
    p: &exolink::linkage::kinematics::Prepared<'_>,
    mass: &exolink::dynamics::MassModel,
    cycle: &exolink::dynamics::Cycle,
) -> (f64, f64) {
    let dt = cycle.period_s / cycle.samples.len() as f64;
    let (mut energy, mut peak) = (0.0, 0.0_f64);
    for sm in &cycle.samples {
        let (w, h) = (sm.crank_speed, 1e-3);
        let tau = (common::mechanical_energy(p, mass, sm.crank_rad + h, w)
            - common::mechanical_energy(p, mass, sm.crank_rad - h, w))
            / (2.0 * h);
        energy += (tau * w).abs() * dt;
        peak = peak.max(tau.abs());
    }
    (energy, peak)
}

#[test]
fn a_co_design_over_a_set_scores_the_worst_gait_at_its_own_phase_speed_and_mass() {
    use exolink::dynamics::{MassModel, Subject};
    use exolink::synthesis::pareto::{CoDesign, CoDesignRequest, GaitLoad, ParetoSettings, SpringMode, run};
    // D112's dimensions held and only each gait's crank start free: the gaits then
    // separate, and the set's worst J is the largest of each gait's own best, found by
    // brute force with D112 solved by hand.
    let mut cases = Vec::new();
    for (speed, cycle, kg) in [("VerySlow", 1.6, 50.0), ("Free", 1.074, 75.0), ("VeryFast", 0.85, 95.0)] {
        let mut c = schwartz(speed);
        c.cycle_s = Some(cycle);
        c.subject.body_mass_kg = Some(kg);
        cases.push(c);
    }
    let set = GaitSet { cases };
    let d = Design::thesis();
    let (_, _, _, _, start) = d.linkage.crank();
    let fixed = (d.linkage.params.iter().zip(&d.values).enumerate())
        .filter(|(i, (p, _))| !p.fixed && *i != start)
        .map(|(_, (p, &v))| (p.name.clone(), v))
        .collect();
    // Segment masses from the body mass (de Leva), each gait's own.
    let loads: Vec<GaitLoad> = (set.cases.iter())
        .map(|c| GaitLoad {
            subject: Subject {
                body_mass_kg: c.subject.body_mass_kg.unwrap(),
                thigh_kg: None,
                shank_kg: None,
                ..Subject::default()
            },
            speed_fraction: 0.25 * 1.074 / c.cycle_s.unwrap(),
        })
        .collect();
    let req = CoDesignRequest {
        limits: ProblemSettings {
            fixed,
            ..ProblemSettings::default()
        },
        max_j: 1.0,
        dominate: None,
        springs: SpringMode::None,
    };
    let co = CoDesign::for_set(&d, &set, loads.clone(), req.clone()).unwrap();
    assert_eq!(co.problem.dimension(), 3, "one crank start per gait");
    let settings = ParetoSettings {
        seed: 3,
        population: 16,
        budget: None,
        generations: Some(30),
        tracking_starts: 1,
        tracking_generations: 60,
        ..ParetoSettings::default()
    };
    let out = run(&co, &settings, &Default::default(), |_, _| {});
    let p = out.front.first().expect("a front");
    let best: Vec<(f64, f64)> = set.cases.iter().map(|c| best_phase(&c.gait)).collect();
    let worst = best.iter().map(|b| b.1).fold(0.0, f64::max);
    assert!(
        p.objectives[0] >= worst * (1.0 - 1e-6) && p.objectives[0] <= worst * (1.0 + 1e-3),
        "the set's J {} against the brute-force min–max {worst}",
        p.objectives[0]
    );
    // Each gait's part: its own J by hand at its own crank start; the gait that sets
    // the worst J sits at its brute-force best start.
    let outcomes = co.problem.case_outcomes(&p.genes);
    let (mut energy, mut torque) = (Vec::new(), Vec::new());
    for (k, o) in outcomes.iter().enumerate() {
        let beta = o.values[start];
        let j = hand_j(&set.cases[k].gait, beta);
        assert!(
            (o.j - j).abs() < 1e-9 * (1.0 + j),
            "gait {}: J {} against {j} by hand",
            o.name,
            o.j
        );
        if best[k].1 == worst {
            assert!(
                wrap(beta - best[k].0).abs() < 0.02,
                "gait {}: start {beta} against {}",
                o.name,
                best[k].0
            );
        }
        let design = Design {
            values: o.values.clone(),
            ..d.clone()
        };
        let prepared = design.prepare();
        let mass = MassModel::of_material(
            &d.linkage,
            &prepared,
            &co.material,
            &co.hardware,
            Some(&loads[k].subject),
        )
        .unwrap();
        let dynamics = exolink::dynamics::DynamicsSettings {
            crank: exolink::dynamics::CrankMotion::Constant {
                speed_fraction: loads[k].speed_fraction,
            },
            samples: co.dynamics_samples,
            ..Default::default()
        };
        let cycle = exolink::dynamics::inverse_dynamics(&prepared, &mass, &dynamics).unwrap();
        let (e, t) = power_balance(&prepared, &mass, &cycle);
        energy.push(e);
        torque.push(t);
    }
    // The heavier subject needs more energy: each gait's own mass is in its figures.
    assert!(energy[2] > energy[0] * 1.2, "{energy:?}");
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    for (what, search, hand) in [
        ("energy", p.objectives[1], max(&energy)),
        ("peak torque", p.objectives[2], max(&torque)),
    ] {
        assert!(
            (search / hand - 1.0).abs() < 1e-5,
            "{what}: {search} against the worst gait's {hand}"
        );
    }
    // The weighted mean instead: the same machine's energy is the mean of the gaits'.
    let mean = CoDesign::for_set(
        &d,
        &set,
        loads,
        CoDesignRequest {
            limits: ProblemSettings {
                set_objective: SetObjective::Mean,
                ..req.limits.clone()
            },
            ..req.clone()
        },
    )
    .unwrap();
    let q = mean.evaluate(&p.genes, &mut mean.problem.scratch());
    let avg = energy.iter().sum::<f64>() / 3.0;
    assert!(
        (q.objectives[1] / avg - 1.0).abs() < 1e-5,
        "{} against {avg}",
        q.objectives[1]
    );
    // Springs over a set are refused by name.
    let err = CoDesign::for_set(
        &d,
        &set,
        loads_of(&set),
        CoDesignRequest {
            springs: SpringMode::Both,
            ..req
        },
    )
    .unwrap_err();
    assert!(err.contains("springs"), "{err}");
}

/// Each gait's load: the thesis's speed over its cycle, the default subject.
fn loads_of(set: &GaitSet) -> Vec<exolink::synthesis::pareto::GaitLoad> {
    (set.cases.iter())
        .map(|c| exolink::synthesis::pareto::GaitLoad {
            subject: exolink::dynamics::Subject::default(),
            speed_fraction: 0.25 * 1.074 / c.cycle_s.unwrap_or(1.074),
        })
        .collect()
}

#[test]
fn the_design_procedure_over_a_set_ranks_each_candidate_by_its_worst_gait() {
    use exolink::synthesis::procedure::{Candidates, ProcedureSettings, run_procedure};
    let set = GaitSet {
        cases: vec![schwartz("Slow"), schwartz("Fast")],
    };
    let settings = ProcedureSettings {
        generations: Some((80, 80)),
        candidates: Candidates::Thesis,
        stop_at_first_acceptable: true,
        max_error_rad: vec![("hip".into(), 0.3), ("knee".into(), 0.4)],
        ..ProcedureSettings::default()
    };
    let r = run_procedure(&set, &settings, &Default::default(), |_| {}).unwrap();
    for row in std::iter::once(&r.hip).chain(&r.table) {
        // Each gait at its own settings: the row's J is the worst gait's, each output's
        // error its worst gait's, recomputed here gait by gait.
        assert_eq!(row.gaits.len(), 2, "{}", row.design);
        let mut worst_j = 0.0_f64;
        let mut worst_err = std::collections::BTreeMap::<String, f64>::new();
        for (case, g) in set.cases.iter().zip(&row.gaits) {
            let d = Design {
                values: g.values.clone(),
                ..row.result.clone()
            };
            let ev = exolink::analysis::evaluate::Evaluator::new(&case.gait, &d.linkage).unwrap();
            let e = exolink::analysis::evaluate::evaluate(&ev, &d.prepare(), 720);
            let j = e.objective_j.unwrap();
            assert!(
                (j - g.j).abs() < 1e-9 * (1.0 + j),
                "{}: {j} against {}",
                row.design,
                g.j
            );
            worst_j = worst_j.max(j);
            for o in &e.outputs {
                let w = worst_err.entry(o.name.clone()).or_default();
                *w = w.max(o.max_error_rad);
            }
        }
        let j = row.objective_j.unwrap();
        assert!(
            (j - worst_j).abs() < 1e-9 * (1.0 + j),
            "{}: {j} against {worst_j}",
            row.design
        );
        for o in &row.errors {
            assert!((o.max_rad - worst_err[&o.name]).abs() < 1e-9, "{}: {o:?}", row.design);
        }
        // The first gait's settings are the row's design.
        assert_eq!(row.gaits[0].values, row.result.values);
    }
    // The phase is per gait: some row runs its gaits from different crank starts.
    let starts = |row: &exolink::synthesis::procedure::Row| {
        let (_, _, _, _, s) = row.result.linkage.crank();
        wrap(row.gaits[0].values[s] - row.gaits[1].values[s]).abs()
    };
    assert!(r.table.iter().any(|row| starts(row) > 1e-3));
    assert!(r.table.iter().any(|row| row.acceptable));
}

#[test]
fn the_command_line_co_designs_and_runs_the_procedure_over_a_set() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("front");
    let (slow, fast) = (path("Slow"), path("Fast"));
    let mut args = vec![
        "pareto",
        "--gait",
        &slow,
        "--gait",
        &fast,
        "--evaluations",
        "8000",
        "--population",
        "16",
        "--tracking-starts",
        "1",
        "--max-j",
        "1",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    let run = common::exolink(&args);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let v: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let front = v["front"].as_array().unwrap();
    assert!(!front.is_empty());
    assert_eq!(v["set_objective"], "worst");
    for f in front {
        // Every figure is the worst gait's.
        let gaits = f["gaits"].as_array().unwrap();
        assert_eq!(gaits.len(), 2);
        for (key, per) in [
            ("objective_j", "objective_j"),
            ("energy_j", "energy_j"),
            ("peak_torque_nm", "peak_torque_nm"),
        ] {
            let worst = gaits.iter().map(|g| g[per].as_f64().unwrap()).fold(0.0, f64::max);
            assert_eq!(f[key].as_f64().unwrap(), worst, "{key}");
        }
    }
    // One row per design and gait, with each gait's crank start.
    let table = std::fs::read_to_string(out.join("gaits.csv")).unwrap();
    assert!(table.lines().next().unwrap().ends_with(",beta"), "{table}");
    assert_eq!(table.lines().count(), 1 + 2 * front.len());
    // The front's project files keep the set: analyze measures them over it.
    let first = out.join("front_001.exoproj");
    let a = common::exolink(&["analyze", first.to_str().unwrap(), "--json"]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let m: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    assert_eq!(m["set"]["gaits"].as_array().unwrap().len(), 2);
    // Springs over a set are refused by name; the front is left as it was.
    args.extend(["--springs", "both"]);
    let bad = common::exolink(&args);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("springs"));
    assert!(first.exists());
    // The procedure's hip four-bar over the set: one crank start per gait.
    let p = common::exolink(&[
        "procedure",
        "--gait",
        &slow,
        "--gait",
        &fast,
        "--outputs",
        "hip",
        "--hip-budget",
        "1s",
        "--json",
    ]);
    assert!(p.status.success(), "{}", String::from_utf8_lossy(&p.stderr));
    let r: serde_json::Value = serde_json::from_slice(&p.stdout).unwrap();
    let names: Vec<&str> = (r["hip"]["gaits"].as_array().unwrap().iter())
        .map(|g| g["name"].as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}
