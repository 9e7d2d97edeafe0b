//! Reports of a design's evaluation, shared by `exolink analyze` and the tests: the JSON
//! object (`analyze --json`) and the readable text.

use crate::analysis::evaluate::Evaluation;
use crate::analysis::metrics::Metrics;
use crate::gait::Gait;
use crate::linkage::design::Design;
use serde_json::{Map, Value, json};

/// The `analyze --json` object. With the design's [`Metrics`] it also carries
/// `min_transmission_deg` (the worst transmission angle over every closing group and
/// the cycle; `null` for a linkage that closes no loop), `worst_transmission_group`, `extent_mm` (largest side of the bounding box of every
/// joint over the cycle), `footprint_mm` ([width, height]), and the study's
/// `energy_j`, `peak_torque_nm` and `mass_kg` (no springs). When they cannot be
/// computed, those fields are `null` and `metrics_error` says why: a figure is never
/// left out without a word.
pub fn report_json(design: &Design, gait: &Gait, e: &Evaluation, m: Result<&Metrics, &str>) -> Value {
    let per_output = |f: fn(&crate::analysis::evaluate::OutputFit) -> f64| {
        Value::Object(
            e.outputs
                .iter()
                .map(|o| (o.name.clone(), json!(f(o))))
                .collect::<Map<_, _>>(),
        )
    };
    let names: Vec<&str> = design.linkage.outputs.iter().map(|o| o.name.as_str()).collect();
    let samples: Vec<Value> = e
        .samples
        .iter()
        .map(|s| {
            let mut m = Map::new();
            m.insert("phase".into(), json!(s.phase));
            for (k, n) in names.iter().enumerate() {
                m.insert(format!("{n}_rad"), json!(s.exo_rad[k]));
                m.insert(format!("{n}_reference_rad"), json!(s.reference_rad[k]));
            }
            Value::Object(m)
        })
        .collect();
    let margin = e.sweep.min_margin_mm();
    let mut v = json!({
        "design": design.name,
        "type": design.type_name,
        "configuration": design.linkage.configuration_code(),
        "branches": design.linkage.branch_code(),
        "gait": gait.source,
        "objective_j": e.objective_j,
        "max_error_rad": per_output(|o| o.max_error_rad),
        "rms_error_rad": per_output(|o| o.rms_error_rad),
        "outputs": e.outputs,
        "assembles": e.sweep.assembles(),
        "sweep_samples": e.sweep.samples,
        "assembled_samples": e.sweep.assembled,
        "first_failure": e.sweep.first_failure.as_ref().map(|f| f.to_string()),
        "min_singularity_margin_mm": margin.is_finite().then_some(margin),
        "dyads": e.sweep.dyads,
        "grashof": e.four_bars,
        "samples": samples,
    });
    let figures = [
        "min_transmission_deg",
        "worst_transmission_group",
        "extent_mm",
        "footprint_mm",
        "energy_j",
        "peak_torque_nm",
        "mass_kg",
    ];
    let values = match m {
        Ok(m) => [
            json!(m.min_transmission_deg),
            json!(m.worst_group),
            json!(m.extent_mm),
            json!(m.footprint_mm),
            json!(m.energy_j),
            json!(m.peak_torque_nm),
            json!(m.mass_kg),
        ],
        Err(_) => std::array::from_fn(|_| Value::Null),
    };
    if let Some(o) = v.as_object_mut() {
        for (k, x) in figures.into_iter().zip(values) {
            o.insert(k.into(), x);
        }
        o.insert("metrics_error".into(), m.err().map_or(Value::Null, |e| json!(e)));
    }
    v
}

/// The readable `analyze` report.
pub fn report_text(design: &Design, gait: &Gait, e: &Evaluation, xi: f64) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let deg = |r: f64| r.to_degrees();
    let _ = writeln!(
        s,
        "Design {} (type {}, configuration {}; dyad branches {})",
        design.name,
        if design.type_name.is_empty() {
            "-"
        } else {
            &design.type_name
        },
        design.linkage.configuration_code(),
        design.linkage.branch_code()
    );
    let _ = writeln!(s, "Gait   {} ({} reference points)", gait.source, gait.phases.len());
    match e.objective_j {
        Some(j) => {
            let _ = writeln!(s, "\nObjective J = {j:.6} rad²");
        }
        None => {
            let _ = writeln!(
                s,
                "\nObjective J unavailable: the linkage does not close at every reference point"
            );
        }
    }
    if !e.outputs.is_empty() {
        let _ = writeln!(
            s,
            "\n{:<8} {:>7} {:>16} {:>16} {:>22} {:>20}",
            "output", "weight", "max error", "RMS error", "range over cycle", "limits"
        );
        for o in &e.outputs {
            let range = o
                .range_rad
                .map_or("-".to_string(), |r| format!("{:.3} … {:.3} rad", r[0], r[1]));
            let _ = writeln!(
                s,
                "{:<8} {:>7.4} {:>7.4} rad {:>4.1}° {:>7.4} rad {:>4.1}° {:>22} {:>6.2} … {:.2} {}",
                o.name,
                o.weight,
                o.max_error_rad,
                deg(o.max_error_rad),
                o.rms_error_rad,
                deg(o.rms_error_rad),
                range,
                o.limits_rad[0],
                o.limits_rad[1],
                if o.within_limits { "ok" } else { "VIOLATED" }
            );
        }
    }
    let sw = &e.sweep;
    let _ = writeln!(
        s,
        "\nAssembly: {} of {} crank positions close{}",
        sw.assembled,
        sw.samples,
        sw.first_failure
            .as_ref()
            .map_or(String::new(), |f| format!(" — first failure: {f}"))
    );
    let _ = writeln!(
        s,
        "{:<16} {:>16} {:>20} {:>18} {:>26}",
        "group", "min margin", "worst transmission", "span range", "angle at middle joint"
    );
    for d in &sw.dyads {
        let worst = d.min_transmission_rad.map_or("not closed".to_string(), |t| {
            format!("{:.1}° @{:>3.0}%", deg(t), d.min_transmission_phase * 100.0)
        });
        let head = format!(
            "{:<16} {:>8.2} mm @{:>3.0}% {:>20}",
            d.dyad,
            d.min_margin_mm,
            d.min_margin_phase * 100.0,
            worst
        );
        if !d.is_dyad() {
            // A higher group: span and the angle at a middle joint are a dyad's notions.
            let _ = writeln!(s, "{head}");
            continue;
        }
        let _ = writeln!(
            s,
            "{head} {:>7.1} … {:<7.1} mm {:>8.1}° … {:.1}°",
            d.span_range_mm[0],
            d.span_range_mm[1],
            deg(d.transmission_angle_range_rad[0]),
            deg(d.transmission_angle_range_rad[1])
        );
    }
    if !e.four_bars.is_empty() {
        let _ = writeln!(s, "\nFour-bar loops (ground, input, coupler, output in mm):");
        for f in &e.four_bars {
            let _ = writeln!(
                s,
                "  {:<12} {:>7.2} {:>7.2} {:>7.2} {:>7.2}  {}{}",
                f.name,
                f.ground_mm,
                f.input_mm,
                f.coupler_mm,
                f.output_mm,
                f.class,
                if f.crank_shortest_coupler_longest {
                    ", crank shortest and coupler longest"
                } else {
                    ""
                }
            );
        }
    }
    if !e.samples.is_empty() {
        let _ = write!(s, "\n{:>6}", "phase");
        for o in &design.linkage.outputs {
            let _ = write!(s, " {:>10} {:>10}", format!("{} exo", o.name), "reference");
        }
        let _ = writeln!(s, "   (rad)");
        for p in &e.samples {
            let _ = write!(s, "{:>5.0}%", p.phase * 100.0);
            for (x, r) in p.exo_rad.iter().zip(&p.reference_rad) {
                let _ = write!(s, " {x:>10.4} {r:>10.4}");
            }
            let _ = writeln!(s);
        }
    }
    let _ = writeln!(
        s,
        "\nFeasible for the thesis's problem (closes everywhere, margin ≥ {xi} mm, crank-rocker loops, joints within limits): {}",
        if e.feasible(xi) { "yes" } else { "no" }
    );
    s
}
