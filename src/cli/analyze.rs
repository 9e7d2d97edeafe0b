//! `exolink analyze`: evaluation of a study.

use super::*;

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
        println!("\nLimits: the thesis's problem (no transmission or hole limit)");
        return;
    }
    let short: Vec<String> = doc.short_of_limits(m).into_iter().flatten().collect();
    println!(
        "\nLimits: {} — {}",
        set.join(", "),
        if short.is_empty() {
            "met".to_string()
        } else {
            short.join("; ")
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
