//! `exolink analyze`: evaluation of a study.

use super::*;

/// `exolink analyze` with its gait arguments: one gait as before, several (or a set
/// file, a long table, adjustable parameters, `--fit-phase`) over the set.
pub(crate) fn analyze_any(
    design: Option<&Path>,
    gaits: &[PathBuf],
    set_args: &SetArgs,
    fit_phase: bool,
    samples: usize,
    xi: Option<f64>,
    as_json: bool,
) -> Result<()> {
    let set = gait_set(gaits)?;
    match set {
        Some(set)
            if set.cases.len() > 1
                || fit_phase
                || !set_args.adjustable.is_empty()
                || gaits.iter().any(|g| exolink::io::project::is_gait_set_file(g)) =>
        {
            analyze_set(design, &set, set_args, xi, as_json)
        }
        None if fit_phase || !set_args.adjustable.is_empty() || !load_study(design)?.gait_set.is_single() => {
            let doc = load_study(design)?;
            let mut set_args = set_args.clone();
            if set_args.adjustable.is_empty() {
                set_args.adjustable.clone_from(&doc.gait_set.adjustable);
            }
            analyze_set(design, &doc.gait_set_cases(), &set_args, xi, as_json)
        }
        _ => analyze(design, gaits.first().map(PathBuf::as_path), samples, xi, as_json),
    }
}

/// `exolink analyze` over a gait set.
fn analyze_set(
    design: Option<&Path>,
    set: &exolink::gait::set::GaitSet,
    set_args: &SetArgs,
    xi: Option<f64>,
    as_json: bool,
) -> Result<()> {
    let mut doc = load_study(design)?;
    if let Some(xi) = xi {
        doc.settings.xi_mm = xi;
    }
    print_set(&doc, set, set_args, as_json)
}

/// `doc`'s design measured over `set` ([`exolink::study::Document::measure_set`]),
/// printed as a per-gait table with the worst and mean, or as JSON.
pub(crate) fn print_set(
    doc: &exolink::study::Document,
    set: &exolink::gait::set::GaitSet,
    set_args: &SetArgs,
    as_json: bool,
) -> Result<()> {
    let r = doc.measure_set(set, &set_args.adjustable).map_err(anyhow::Error::msg)?;
    if as_json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({
                "design": doc.design.name,
                "speed_fraction": doc.settings.speed_fraction,
                "adjustable": set_args.adjustable,
                "set": r,
            }))?
        );
        return Ok(());
    }
    println!("Design {} over {} gaits", doc.design.name, r.gaits.len());
    println!("(each gait's phase offset and adjustable settings fitted, shared dimensions held;");
    println!(
        " feasible: yes, no, or a violation under 0.01 mm-equivalent, from sampling at that gait's crank start)\n"
    );
    let names: Vec<String> = r
        .gaits
        .first()
        .map(|g| g.settings.iter().map(|s| s.0.clone()).collect())
        .unwrap_or_default();
    let width = r.gaits.iter().map(|g| g.name.chars().count()).max().unwrap_or(4).max(4);
    let unit = |n: &str| {
        let lk = &doc.design.linkage;
        let angle = lk
            .param_id(n)
            .is_some_and(|i| lk.params[i].unit == exolink::linkage::model::Unit::Radian);
        if angle { "deg" } else { "mm" }
    };
    let mut head = format!(
        "{:<width$} {:>10} {:>9} {:>8} {:>9} {:>10}",
        "gait", "J", "feasible", "cycle s", "energy J", "peak N·m"
    );
    for n in &names {
        head.push_str(&format!(" {:>12}", format!("{n} ({})", unit(n))));
    }
    println!("{head}");
    for g in &r.gaits {
        let mut line = format!(
            "{:<width$} {:>10.6} {:>9} {:>8.3} {:>9} {:>10}",
            g.name,
            g.objective_j,
            if g.feasible {
                "yes".to_string()
            } else if g.violation < 0.01 {
                format!("{:.0e}", g.violation)
            } else {
                "no".to_string()
            },
            g.cycle_s,
            g.energy_j.map_or("-".into(), |e| format!("{e:.3}")),
            g.peak_torque_nm.map_or("-".into(), |t| format!("{t:.3}")),
        );
        for (n, v) in &g.settings {
            let v = if unit(n) == "deg" { v.to_degrees() } else { *v };
            line.push_str(&format!(" {v:>12.3}"));
        }
        println!("{line}");
    }
    let opt = |v: Option<f64>| v.map_or("-".into(), |v| format!("{v:.3}"));
    println!(
        "\nJ: worst {:.6}, weighted mean {:.6}, median {:.6}",
        r.worst_j, r.mean_j, r.median_j
    );
    println!(
        "Energy per cycle (J): worst {}, mean {}; peak torque (N·m): worst {}, mean {}",
        opt(r.worst_energy_j),
        opt(r.mean_energy_j),
        opt(r.worst_peak_torque_nm),
        opt(r.mean_peak_torque_nm)
    );
    for g in r.gaits.iter().filter(|g| g.dynamics_error.is_some()) {
        eprintln!(
            "warning: gait `{}`: no dynamics: {}",
            g.name,
            g.dynamics_error.as_deref().unwrap_or("")
        );
    }
    Ok(())
}

pub(crate) fn analyze(
    design: Option<&Path>,
    gait: Option<&Path>,
    samples: usize,
    xi: Option<f64>,
    as_json: bool,
) -> Result<()> {
    let doc = load_study_with_gait(design, gait)?;
    let xi = xi.unwrap_or(doc.settings.xi_mm);
    let (design, gait) = (&doc.design, &doc.gait.gait);
    let ev = Evaluator::new(gait, &design.linkage)?;
    let result = evaluate(&ev, &design.prepare(), samples);
    let metrics = doc.metrics();
    if let Err(e) = &metrics {
        eprintln!("warning: no dynamics or engineering figures for this design: {e}");
    }
    if as_json {
        let m = metrics.as_ref().map_err(String::as_str);
        println!(
            "{}",
            serde_json::to_string_pretty(&report_json(design, gait, &result, m))?
        );
    } else {
        print!("{}", report_text(design, gait, &result, xi));
        if let Ok(m) = &metrics {
            print_limits(&doc, m);
        }
    }
    Ok(())
}

/// The study's engineering limits and what the design leaves short of them.
fn print_limits(doc: &exolink::study::Document, m: &exolink::analysis::metrics::Metrics) {
    let l = doc.settings.problem_settings();
    let set: Vec<String> = [
        l.min_transmission_deg
            .map(|mu| format!("transmission ≥ {}°", exolink::text::num(mu))),
        l.min_hole_distance_mm
            .map(|d| format!("hole centres ≥ {} mm apart", exolink::text::num(d))),
    ]
    .into_iter()
    .flatten()
    .collect();
    if set.is_empty() {
        println!("\nBuildable limits: none (this study is the thesis's problem)");
        return;
    }
    let short: Vec<String> = doc.short_of_limits(m).into_iter().flatten().collect();
    println!(
        "\nBuildable limits, this study's on top of the thesis's problem ({}): {}",
        set.join(", "),
        if short.is_empty() {
            "met".to_string()
        } else {
            format!("not met — {}", short.join("; "))
        }
    );
}

/// `exolink analyze --modes`: every assembly at the design's crank angle at phase 0.
pub(crate) fn analyze_modes(design: Option<&Path>, as_json: bool) -> Result<()> {
    let doc = load_study(design)?;
    let d = &doc.design;
    let lk = &d.linkage;
    let phi = d.prepare().crank_angle(0.0);
    let all = lk.assemblies(&d.values, phi)?;
    let current = lk.configuration_code();
    if as_json {
        let modes: Vec<Value> = all
            .iter()
            .map(|a| {
                let joints: serde_json::Map<String, Value> = lk
                    .joints
                    .iter()
                    .zip(&a.joints)
                    .map(|(n, p)| (n.clone(), json!([p.x, p.y])))
                    .collect();
                json!({ "configuration": a.configuration, "current": a.configuration == current, "joints": joints })
            })
            .collect();
        let out = json!({ "design": d.name, "crank_angle_rad": phi, "configuration": current, "modes": modes });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "{}: {} assembly mode(s) at crank angle {:.2}° (phase 0); the design is in {current}",
        d.name,
        all.len(),
        phi.to_degrees()
    );
    for a in &all {
        let mark = if a.configuration == current { " (current)" } else { "" };
        println!("configuration {}{mark}", a.configuration);
        for (n, p) in lk.joints.iter().zip(&a.joints) {
            println!("  {n:<4} {:>10.3} {:>10.3}", p.x, p.y);
        }
    }
    Ok(())
}
