//! Co-design: masses that follow the dimensions, engineering constraints, metrics and
//! the Pareto search.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use exolink::Design;
use exolink::dynamics::{Hardware, LinkMaterial, MassModel, Subject};
use exolink::study::{Document, SubjectSetting, mass_model};
use exolink::synthesis::pareto::{CoDesign, ParetoSettings, Point, hypervolume, run};
use exolink::synthesis::{Problem, ProblemSettings};
use std::process::Command;

fn element<'a>(m: &'a MassModel, name: &str) -> &'a exolink::dynamics::MassElement {
    m.elements.iter().find(|e| e.name == name).unwrap()
}

#[test]
fn table_7_2_is_used_exactly_at_the_thesis_dimensions_only() {
    let d = Design::thesis();
    let table = MassModel::thesis_d112(&d.linkage).unwrap();
    assert_eq!(
        mass_model(&d, &SubjectSetting::default(), &Hardware::default()).unwrap(),
        table
    );
    // Any other dimensions: links from their geometry.
    let mut longer = d.clone();
    let i = longer.linkage.param_id("l10").unwrap();
    longer.set_value(i, 420.0).unwrap();
    let m = mass_model(&longer, &SubjectSetting::default(), &Hardware::default()).unwrap();
    assert_ne!(m, table);
    assert!(
        m.elements.iter().any(|e| e.name == "thigh"),
        "the subject's thigh rides on the material model"
    );
}

#[test]
fn a_longer_link_is_heavier_and_its_centre_of_mass_moves() {
    let d = Design::thesis();
    let material = LinkMaterial::default();
    let base = MassModel::of_material(&d.linkage, &d.prepare(), &material, &Hardware::none(), None).unwrap();
    let mut longer = d.clone();
    let i = longer.linkage.param_id("l10").unwrap();
    longer.set_value(i, 420.0).unwrap();
    let m = MassModel::of_material(&longer.linkage, &longer.prepare(), &material, &Hardware::none(), None).unwrap();
    let (a, b) = (element(&base, "link IJ"), element(&m, "link IJ"));
    // A stadium of width w and length L: ρ t (L w + π w²/4); 23.65 mm more bar.
    let per_mm = material.density_kg_m3 * 1e-9 * material.thickness_mm * material.width_mm;
    assert!(
        (b.mass_kg - a.mass_kg - 23.65 * per_mm).abs() < 1e-9,
        "{} → {}",
        a.mass_kg,
        b.mass_kg
    );
    // Its centre of mass stays at mid-length: half the extra length further from I.
    approx::assert_abs_diff_eq!(1e3 * (b.com.r_m - a.com.r_m), 23.65 / 2.0, epsilon = 1e-6);
    // The straight bar IJ: L = 396.35 mm at 0.27 kg/m plus its round ends.
    let expected =
        material.density_kg_m3 * 1e-9 * material.thickness_mm * (396.35 * 20.0 + std::f64::consts::PI * 100.0);
    approx::assert_abs_diff_eq!(a.mass_kg, expected, epsilon = 1e-9);
}

#[test]
fn material_model_at_the_thesis_dimensions_is_near_table_7_2() {
    // A measurement (Table 7.2) against a model: the binary links within 25 %.
    let d = Design::thesis();
    let table = MassModel::thesis_d112(&d.linkage).unwrap();
    let m = MassModel::of_material(
        &d.linkage,
        &d.prepare(),
        &LinkMaterial::default(),
        &Hardware::none(),
        None,
    )
    .unwrap();
    for name in ["link BC", "link EG", "link IJ"] {
        let (t, x) = (element(&table, name).mass_kg, element(&m, name).mass_kg);
        assert!(
            approx::abs_diff_eq!(x / t, 1.0, epsilon = 0.25),
            "{name}: Table 7.2 {t} kg, material {x} kg"
        );
    }
}

#[test]
fn d112_metrics_match_the_thesis_figures() {
    // Worst transmission 27.6° in dyad D–E–G and a 417 × 481 mm footprint (the SPEC's
    // figures, from the thesis design's geometry).
    let m = Document::new(Design::thesis()).metrics().unwrap();
    assert!(
        m.min_transmission_deg
            .is_some_and(|t| approx::abs_diff_eq!(t, 27.6, epsilon = 0.05)),
        "{:?}",
        m.min_transmission_deg
    );
    assert_eq!(m.worst_group, "D–E–G");
    assert!(
        (m.footprint_mm[0] - 417.0).abs() < 1.0 && (m.footprint_mm[1] - 481.0).abs() < 1.0,
        "{:?}",
        m.footprint_mm
    );
    approx::assert_abs_diff_eq!(m.objective_j, common::d112_j(), epsilon = 1e-9);
}

#[test]
fn the_transmission_angle_is_the_angle_at_the_middle_joint() {
    // Recompute D–E–G's worst transmission from joint positions by the law of cosines.
    let d = Design::thesis();
    let p = d.prepare();
    let lk = &d.linkage;
    let (e, dj, g) = (
        lk.joint_id("E").unwrap(),
        lk.joint_id("D").unwrap(),
        lk.joint_id("G").unwrap(),
    );
    let mut worst = f64::INFINITY;
    for k in 0..720 {
        let pos = p.pose_at_phase(k as f64 / 720.0).unwrap();
        let (u, v) = (pos[dj] - pos[e], pos[g] - pos[e]);
        let mu = (u.dot(v) / (u.norm() * v.norm())).acos();
        worst = worst.min(mu.min(std::f64::consts::PI - mu));
    }
    let f = exolink::analysis::metrics::feasibility(&d, &exolink::Gait::thesis()).unwrap();
    let (deg, name) = exolink::analysis::metrics::worst_transmission(&d, &f).unwrap();
    assert_eq!(name, "D–E–G");
    assert!(
        approx::abs_diff_eq!(deg, worst.to_degrees(), epsilon = 1e-9),
        "{deg} vs {}",
        worst.to_degrees()
    );
}

#[test]
fn engineering_constraints_are_named_when_violated() {
    let out = Command::new(env!("CARGO_BIN_EXE_exolink"))
        .args([
            "synth",
            "--generations",
            "3",
            "--budget",
            "5s",
            "--min-transmission",
            "80",
            "--json",
            "--quiet",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(text.contains("transmission angle falls to"), "{text}");
    let e = Problem::new(
        &Design::thesis(),
        &exolink::Gait::thesis(),
        ProblemSettings {
            max_footprint_mm: Some((f64::NAN, 400.0)),
            ..ProblemSettings::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("footprint"), "{e}");
}

use common::exolink_json as json_of;

fn small_codesign() -> CoDesign {
    let problem = Problem::new(&Design::thesis(), &exolink::Gait::thesis(), ProblemSettings::default()).unwrap();
    CoDesign {
        dynamics: exolink::dynamics::DynamicsPlan::new(&problem.linkage).unwrap(),
        problem,
        material: LinkMaterial::default(),
        hardware: Hardware::default(),
        subject: Subject::default(),
        speed_fraction: 0.25,
        dynamics_samples: exolink::synthesis::pareto::SEARCH_DYNAMICS_SAMPLES,
        max_j: 0.5,
        caps: None,
        springs: exolink::synthesis::pareto::SpringMode::None,
        set_loads: Vec::new(),
    }
}

fn small_settings() -> ParetoSettings {
    ParetoSettings {
        seed: 7,
        population: 24,
        budget: None,
        generations: Some(15),
        tracking_starts: 1,
        tracking_generations: 40,
        ..ParetoSettings::default()
    }
}

#[test]
fn the_front_is_the_same_for_a_seed_on_one_and_two_threads() {
    let co = small_codesign();
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| run(&co, &small_settings(), &Default::default(), |_, _| {}))
    };
    let (a, b) = (go(1), go(2));
    assert!(!a.front.is_empty());
    assert_eq!(a.front, b.front);
    // Nothing on the front dominates anything else on it.
    for p in &a.front {
        assert!(p.feasible());
        assert!(!a.front.iter().any(|q| q.dominates(p)));
    }
}

#[test]
fn caps_and_springs_keep_the_front_the_same_on_one_and_two_threads() {
    // Caps on energy and torque (the ε schedule relaxes them at first) and the spring
    // stage (springs optimised in parallel): still one front per seed.
    let mut co = small_codesign();
    co.caps = Some(exolink::synthesis::pareto::Caps {
        energy_j: 12.0,
        peak_torque_nm: 4.0,
    });
    co.springs = exolink::synthesis::pareto::SpringMode::Both;
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| run(&co, &small_settings(), &Default::default(), |_, _| {}))
    };
    let (a, b) = (go(1), go(2));
    assert_eq!(a.front, b.front);
    assert_eq!(a.diagnosis, b.diagnosis);
    assert!(!a.front.is_empty(), "{:?}", a.diagnosis);
    for p in &a.front {
        assert!(p.springs.is_some(), "every front design has its springs");
        // Within the cap bare (at the search's samples, with its 1 % slack), and optimal
        // springs (stiffness 0 allowed) never need more energy than none.
        assert!(p.objectives[1] <= 12.0 * 1.01 + 1e-9, "{}", p.objectives[1]);
    }
}

#[test]
fn search_dynamics_are_close_to_the_reported_ones() {
    // The search's 180-sample dynamics against 720 samples, on the front of a short run.
    let co = small_codesign();
    let out = run(&co, &small_settings(), &Default::default(), |_, _| {});
    for p in out.front.iter().take(5) {
        let design = co.problem.design(&p.values, "front");
        let mass = MassModel::of_material(
            &design.linkage,
            &design.prepare(),
            &co.material,
            &co.hardware,
            Some(&co.subject),
        )
        .unwrap();
        let m = exolink::analysis::metrics::metrics(&design, &exolink::Gait::thesis(), &mass, 0.25).unwrap();
        assert!(
            approx::abs_diff_eq!(p.objectives[1] / m.energy_j, 1.0, epsilon = 0.01),
            "energy {} vs {}",
            p.objectives[1],
            m.energy_j
        );
        assert!(
            approx::abs_diff_eq!(p.objectives[2] / m.peak_torque_nm, 1.0, epsilon = 0.01),
            "torque {} vs {}",
            p.objectives[2],
            m.peak_torque_nm
        );
        approx::assert_abs_diff_eq!(p.objectives[0], m.objective_j, epsilon = 1e-12);
    }
}

#[test]
fn hypervolume_of_known_fronts() {
    let ideal = [0.0; 4];
    let reference = [1.0; 4];
    // One point at the middle of every axis dominates 1/16 of the box.
    let hv = hypervolume(&[[0.5; 4]], ideal, reference, 20_000);
    assert!(approx::abs_diff_eq!(hv, 1.0 / 16.0, epsilon = 0.005), "{hv}");
    // A point at the ideal dominates everything; one beyond the reference nothing.
    approx::assert_abs_diff_eq!(hypervolume(&[[0.0; 4]], ideal, reference, 1000), 1.0, epsilon = 1e-12);
    assert_eq!(hypervolume(&[[1.5, 0.0, 0.0, 0.0]], ideal, reference, 1000), 0.0);
}

#[test]
fn constrained_domination_follows_debs_rules() {
    let p = |o: [f64; 4], v: f64| Point {
        values: Vec::new(),
        genes: Vec::new(),
        objectives: o,
        violation: v,
        geometric_violation: v,
        j_rad2: o[0],
        min_transmission_deg: 40.0,
        footprint_mm: [1.0, 1.0],
        springs: None,
    };
    let (a, b) = (p([1.0, 1.0, 1.0, 1.0], 0.0), p([2.0, 1.0, 1.0, 1.0], 0.0));
    assert!(a.dominates(&b) && !b.dominates(&a));
    let c = p([0.5, 2.0, 1.0, 1.0], 0.0);
    assert!(!a.dominates(&c) && !c.dominates(&a), "a trade-off");
    let bad = p([f64::INFINITY; 4], 3.0);
    assert!(b.dominates(&bad) && p([f64::INFINITY; 4], 1.0).dominates(&bad));
}

#[test]
fn a_front_points_figures_are_those_analyze_and_dynamics_give_for_its_file() {
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_exolink");
    let out = Command::new(exe)
        .args(["pareto", "--budget", "4s", "--population", "16", "--json", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let front = v["front"].as_array().unwrap();
    assert!(!front.is_empty());
    assert!(dir.path().join("front.csv").exists());
    for p in front.iter().take(3) {
        let file = p["file"].as_str().unwrap();
        let (a, d) = (
            json_of(&["analyze", file, "--json"]),
            json_of(&["dynamics", file, "--json"]),
        );
        let close =
            |x: &serde_json::Value, y: &serde_json::Value| (x.as_f64().unwrap() - y.as_f64().unwrap()).abs() < 1e-9;
        assert!(close(&p["objective_j"], &a["objective_j"]));
        assert!(close(&p["min_transmission_deg"], &a["min_transmission_deg"]));
        assert!(close(&p["extent_mm"], &a["extent_mm"]));
        assert!(
            close(&p["energy_j"], &d["energy_j"]),
            "{} vs {}",
            p["energy_j"],
            d["energy_j"]
        );
        assert!(close(&p["peak_torque_nm"], &d["peak_torque_nm"]));
    }
}

#[test]
fn the_shipped_co_design_is_at_least_as_good_as_d112_on_every_figure() {
    // assets/designs/codesign_d_5min.exoproj came from a 5-minute `exolink pareto` run
    // from random starts; re-measure it and D112 here, nothing taken from the run.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/designs/codesign_d_5min.exoproj");
    let doc = exolink::io::project::load(&path).unwrap();
    let m = doc.metrics().unwrap();
    let r = exolink::analysis::metrics::thesis_reference(
        &doc.gait.gait,
        &doc.subject.subject(),
        &doc.settings.hardware,
        doc.settings.speed_fraction,
    )
    .unwrap();
    assert!(m.at_least_as_good_as(&r.same_model), "{m:?}\nvs\n{:?}", r.same_model);
    // Against the Table 7.2 figures too (with the above: the better of the two).
    assert!(m.energy_j <= r.table_7_2.energy_j && m.peak_torque_nm <= r.table_7_2.peak_torque_nm);
    let e = exolink::analysis::evaluate::evaluate(
        &exolink::analysis::evaluate::Evaluator::new(&doc.gait.gait, &doc.design.linkage).unwrap(),
        &doc.design.prepare(),
        720,
    );
    assert!(
        e.feasible(5.0),
        "the co-design must meet the thesis constraints at ξ = 5 mm"
    );
}

/// `exolink pareto` started from the shipped co-design for six generations of 16
/// (no tracking starts), with `extra` options, into `dir`: its JSON.
fn pareto_from_the_shipped_co_design(extra: &[&str], dir: &std::path::Path) -> serde_json::Value {
    let start = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/designs/codesign_d_5min.exoproj");
    let out = Command::new(env!("CARGO_BIN_EXE_exolink"))
        .args([
            "pareto",
            "--from",
            start.to_str().unwrap(),
            "--generations",
            "6",
            "--population",
            "16",
        ])
        .args(["--tracking-starts", "0", "--json"])
        .args(extra)
        .arg("--out")
        .arg(dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Whether the design in `file`, re-measured by `analyze` and `dynamics` at their own
/// sample counts, is at least as good as `r` (a front's `thesis_design.same_model`) on every
/// figure; also its worst transmission angle (deg).
fn as_good_as(file: &str, r: &serde_json::Value) -> (bool, f64) {
    let f = |x: &serde_json::Value| x.as_f64().unwrap();
    let (a, d) = (
        json_of(&["analyze", file, "--json"]),
        json_of(&["dynamics", file, "--json"]),
    );
    let good = f(&a["objective_j"]) <= f(&r["objective_j"])
        && f(&d["energy_j"]) <= f(&r["energy_j"])
        && f(&d["peak_torque_nm"]) <= f(&r["peak_torque_nm"])
        && f(&a["min_transmission_deg"]) >= f(&r["min_transmission_deg"])
        && (0..2).all(|k| f(&a["footprint_mm"][k]) <= f(&r["footprint_mm"][k]));
    (good, f(&a["min_transmission_deg"]))
}

#[test]
fn a_front_that_must_dominate_a_reference_holds_only_designs_that_do() {
    // Started from the shipped co-design (which beats D112, see above): every design the
    // front holds is at least as good as D112 on every figure.
    let dir = tempfile::tempdir().unwrap();
    let v = pareto_from_the_shipped_co_design(&["--dominate", "thesis"], dir.path());
    let front = v["front"].as_array().unwrap();
    assert!(!front.is_empty());
    for p in front {
        let file = p["file"].as_str().unwrap();
        assert!(as_good_as(file, &v["thesis_design"]["same_model"]).0, "{file}");
        assert_eq!(p["beats_thesis_design"], true);
    }
}

#[test]
fn a_plain_front_of_d112s_type_keeps_designs_at_least_as_good_as_d112_within_the_buildable_limits() {
    // No flags but the start: the front of a new study's plain co-design holds at least
    // one design as good as D112 on every figure, and every design on it keeps the
    // default limits (transmission ≥ 30°, hole centres ≥ 14 mm apart).
    let dir = tempfile::tempdir().unwrap();
    let v = pareto_from_the_shipped_co_design(&[], dir.path());
    let mut beating = 0;
    for p in v["front"].as_array().unwrap() {
        let file = p["file"].as_str().unwrap();
        let (good, mu) = as_good_as(file, &v["thesis_design"]["same_model"]);
        assert!(mu >= 30.0 - 1e-9, "{file}: {mu}°");
        assert_eq!(p["beats_thesis_design"], good, "{file}");
        beating += usize::from(good);
        let doc = exolink::io::project::load(std::path::Path::new(file)).unwrap();
        let pose = doc.design.prepare().pose_at_phase(0.0).unwrap();
        let (d, ..) = exolink::linkage::geometry::closest_holes(&doc.design.linkage, |j| pose[j]).unwrap();
        assert!(d >= 14.0 - 1e-9, "{file}: holes {d} mm apart");
    }
    assert!(beating >= 1, "no design on the plain front is as good as D112");
}

#[test]
fn a_search_that_finds_nothing_within_the_caps_says_what_the_closest_violates() {
    // Half of D112's energy and torque in two generations from random starts: nothing.
    let mut co = small_codesign();
    co.caps = Some(exolink::synthesis::pareto::Caps {
        energy_j: 4.5,
        peak_torque_nm: 1.4,
    });
    co.max_j = 0.001;
    let settings = ParetoSettings {
        generations: Some(2),
        tracking_starts: 0,
        ..small_settings()
    };
    let out = run(&co, &settings, &Default::default(), |_, _| {});
    assert!(out.front.is_empty());
    let d = out.diagnosis.expect("a diagnosis");
    assert!(
        d.contains("J = ") || d.contains("above the cap") || d.contains("violates"),
        "{d}"
    );
    // The caps themselves: zero within, in proportion to the excess over.
    let c = co.caps.unwrap();
    assert_eq!(c.violation(4.5, 1.0), 0.0);
    assert!(
        approx::abs_diff_eq!(c.violation(4.95, 1.0), 10.0, epsilon = 1e-9),
        "10 % over counts 10 mm"
    );
}

#[test]
fn a_front_with_springs_carries_them_in_its_files_and_dynamics_agrees() {
    let dir = tempfile::tempdir().unwrap();
    let exe = env!("CARGO_BIN_EXE_exolink");
    let out = Command::new(exe)
        .args([
            "pareto",
            "--springs",
            "both",
            "--generations",
            "8",
            "--population",
            "16",
            "--tracking-starts",
            "1",
            "--json",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let front = v["front"].as_array().unwrap();
    assert!(!front.is_empty());
    let f = |x: &serde_json::Value| x.as_f64().unwrap();
    for p in front.iter().take(4) {
        let file = p["file"].as_str().unwrap();
        let d = json_of(&["dynamics", file, "--json"]);
        assert!(p["springs"].as_array().is_some_and(|s| !s.is_empty()), "{p}");
        let both = f(&d["springs"]["energy_cases_j"]["both"]);
        assert!(
            approx::abs_diff_eq!(f(&p["energy_j"]), both, epsilon = 1e-9),
            "{} vs {both}",
            p["energy_j"]
        );
        approx::assert_abs_diff_eq!(
            f(&p["peak_torque_nm"]),
            f(&d["springs"]["peak_torque_nm"]),
            epsilon = 1e-9
        );
        approx::assert_abs_diff_eq!(f(&p["energy_without_springs_j"]), f(&d["energy_j"]), epsilon = 1e-9);
        // Optimal springs (stiffness 0 allowed) never cost energy; they were chosen on
        // the search's coarser samples, hence the 1 %.
        assert!(both <= 1.01 * f(&d["energy_j"]), "{both} vs {}", d["energy_j"]);
    }
    // --dominate compares bare machines: it refuses --springs.
    let e = Command::new(exe)
        .args(["pareto", "--springs", "both", "--dominate", "thesis", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!e.status.success());
    assert!(String::from_utf8_lossy(&e.stderr).contains("--dominate"));
}

/// A clock the test sets by hand (ms).
struct HandClock(std::sync::atomic::AtomicU64);

impl exolink::job::Clock for HandClock {
    fn elapsed(&self) -> std::time::Duration {
        std::time::Duration::from_millis(self.0.load(std::sync::atomic::Ordering::Relaxed))
    }
}

#[test]
fn a_co_design_paused_keeps_its_budget_and_runs_on_a_named_thread() {
    // Paused after generation 3 of a 1 s budget while 5 s pass on the clock: resumed,
    // it still reaches its generation limit instead of ending on the spent budget.
    use exolink::synthesis::StopReason;
    use exolink::synthesis::pareto::Job;
    let settings = ParetoSettings {
        budget: Some(std::time::Duration::from_secs(1)),
        generations: Some(8),
        tracking_starts: 0,
        ..small_settings()
    };
    let clock = std::sync::Arc::new(HandClock(std::sync::atomic::AtomicU64::new(0)));
    let job = Job::spawn_with_clock(small_codesign(), settings, Some(3), clock.clone());
    assert_eq!(job.title(), "co-design");
    let t = std::time::Instant::now();
    while !job.is_paused() {
        assert!(t.elapsed() < std::time::Duration::from_secs(120), "never paused");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    assert_eq!(job.progress().map(|p| p.generation), Some(3));
    clock.0.store(5_000, std::sync::atomic::Ordering::Relaxed);
    job.resume();
    let out = job.join().unwrap();
    assert_eq!(out.stopped, StopReason::Generations);
    assert_eq!(out.generations, 8);
    assert!(out.elapsed_s < 1.0, "{} s of budget counted", out.elapsed_s);
}

#[test]
fn a_co_design_candidates_energy_and_torque_are_the_power_balance() {
    // A design on the front of a short run (the material model with its hardware and
    // the subject); at a constant crank speed τ·ω = dE/dt, so τ = dE/dφ.
    let co = small_codesign();
    let out = run(&co, &small_settings(), &Default::default(), |_, _| {});
    let point = out.front.first().unwrap();
    assert!(point.objectives[1].is_finite(), "{point:?}");
    let d = co.problem.design(&point.values, "front");
    let p = d.prepare();
    let mass = MassModel::of_material(&d.linkage, &p, &co.material, &co.hardware, Some(&co.subject)).unwrap();
    assert!(mass.elements.iter().any(|e| e.name.starts_with("hardware on")));
    assert!(mass.elements.iter().any(|e| e.name == "thigh cuff"));
    let settings = exolink::dynamics::DynamicsSettings {
        crank: exolink::dynamics::CrankMotion::Constant { speed_fraction: 0.25 },
        samples: co.dynamics_samples,
        ..Default::default()
    };
    let cycle = exolink::dynamics::inverse_dynamics(&p, &mass, &settings).unwrap();
    let dt = cycle.period_s / cycle.samples.len() as f64;
    let (mut energy, mut peak, mut worst) = (0.0, 0.0_f64, 0.0_f64);
    for sm in &cycle.samples {
        let w = sm.crank_speed;
        let hh = 1e-3;
        let tau = (common::mechanical_energy(&p, &mass, sm.crank_rad + hh, w)
            - common::mechanical_energy(&p, &mass, sm.crank_rad - hh, w))
            / (2.0 * hh);
        worst = worst.max((tau - sm.torque_nm).abs());
        energy += (tau * w).abs() * dt;
        peak = peak.max(tau.abs());
    }
    let z = cycle.sizing();
    assert!(
        worst < 1e-4 * z.peak_torque_nm,
        "torque off by {worst} N·m (peak {})",
        z.peak_torque_nm
    );
    for (what, search, balance) in [
        ("energy", point.objectives[1], energy),
        ("peak torque", point.objectives[2], peak),
    ] {
        assert!(
            (search / balance - 1.0).abs() < 1e-5,
            "{what}: co-design {search}, power balance {balance}"
        );
    }
}

#[test]
fn d112_as_a_reference_is_measured_with_the_studys_subject_in_the_candidates_model() {
    // An 80-kg study of the unchanged thesis design: the reference every comparison
    // uses is D112 weighed as the candidates are (the material model carrying this
    // subject), which is exactly the study's own D112; Table 7.2 (the prototype's
    // masses at the thesis's subject) stays beside it, whatever the study's subject.
    let mut heavy = Document::new(Design::thesis());
    heavy.subject.thesis_masses = false;
    heavy.subject.body_mass_kg = 80.0;
    let r = heavy.thesis_reference().unwrap();
    let own = heavy.metrics().unwrap();
    assert_eq!(r.same_model, heavy.candidate_metrics().unwrap());
    assert_eq!(r.same_model.energy_j, own.energy_j);
    assert_eq!(r.same_model.peak_torque_nm, own.peak_torque_nm);
    assert_eq!(heavy.reference_for_design().unwrap(), own);
    // So D112 is not worse than itself, and the co-design's bar is the study's D112.
    assert!(own.at_least_as_good_as(&r.same_model) && r.same_model.at_least_as_good_as(&own));

    let thesis = Document::new(Design::thesis());
    let t = thesis.thesis_reference().unwrap();
    assert_eq!(
        t.table_7_2, r.table_7_2,
        "Table 7.2 does not follow the study's subject"
    );
    // The thesis subject's design is weighed with Table 7.2 and compared with it; its
    // candidates (and the screen's and co-design's reference) with the material model.
    assert_eq!(thesis.reference_for_design().unwrap(), thesis.metrics().unwrap());
    assert_eq!(t.same_model, thesis.candidate_metrics().unwrap());
    assert_ne!(t.same_model.energy_j, t.table_7_2.energy_j);
    // A heavier subject costs the motor more on the same machine.
    assert!(r.same_model.energy_j > t.same_model.energy_j && r.same_model.peak_torque_nm > t.same_model.peak_torque_nm);
}

/// A project's co-design evaluation count is the run's stop, with no time budget: the
/// command line's co-design of that project stops at the generation that reaches it,
/// and two runs give the same front.
#[test]
fn a_projects_co_design_evaluation_count_stops_the_run_the_same_way_twice() {
    let dir = tempfile::tempdir().unwrap();
    let mut doc = exolink::study::Document::new(exolink::Design::thesis());
    doc.settings.synthesis.codesign_evaluations = 30_000;
    let s = doc.settings.pareto_settings(false, Vec::new());
    assert_eq!((s.budget, s.evaluations), (None, Some(30_000)));
    let project = dir.path().join("p.exoproj");
    exolink::io::project::save(&doc, &project).unwrap();
    let run = |k: usize| -> serde_json::Value {
        let out = Command::new(env!("CARGO_BIN_EXE_exolink"))
            .args([
                "pareto",
                "--design",
                project.to_str().unwrap(),
                "--population",
                "16",
                "--json",
                "--out",
            ])
            .arg(dir.path().join(format!("front{k}")))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (a, b) = (run(1), run(2));
    let evaluations = a["evaluations"].as_u64().unwrap();
    // The generation that reaches the count is finished (its offspring and repairs, a
    // few hundred evaluations at most), and none after it.
    assert!((30_000..30_500).contains(&evaluations), "{evaluations}");
    assert_eq!(b["evaluations"], a["evaluations"]);
    let figures = |v: &serde_json::Value| -> Vec<String> {
        v["front"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| format!("{} {}", p["objective_j"], p["energy_j"]))
            .collect()
    };
    assert_eq!(figures(&a), figures(&b));
}
