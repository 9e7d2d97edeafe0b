//! A leg's stored result checked against the physics it claims: its J stage's best
//! design and its best machine evaluated again (one evaluation each), so that a leg
//! file edited by hand, half-synced or written by another build cannot become the
//! answer of a merge or a resume.

use super::{Figures, LegResult, ScreenError, ScreenSettings, leg_design};
use crate::study::Document;
use crate::synthesis::Problem;

/// Relative tolerance of a re-evaluated figure: the same build gives the same bits; a
/// build on another CPU may differ in the last digits of its libm.
const SAME: f64 = 1e-9;

/// True when `a` and `b` agree to [`SAME`] (both absent, or both present and close).
fn close(a: Option<f64>, b: Option<f64>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => a == b || (a - b).abs() <= SAME * a.abs().max(b.abs()).max(1e-300),
        (None, None) => true,
        _ => false,
    }
}

/// A difference between what a leg file says and what its design gives, in words.
fn differs(what: &str, stored: Option<f64>, found: Option<f64>) -> Option<String> {
    let show = |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{v:.9e}"));
    (!close(stored, found)).then(|| {
        format!(
            "{what}: the file says {}, the design gives {}",
            show(stored),
            show(found)
        )
    })
}

/// Checks `leg` against its designs: the J stage's best design's J, feasibility and
/// figures, and the best machine's J, energy, peak torque, extent and transmission,
/// each evaluated again for `doc` under the screen's limits. `Err` names the first
/// figure that differs.
pub fn verify_leg(leg: &LegResult, doc: &Document, s: &ScreenSettings) -> Result<(), ScreenError> {
    let Some(best) = &leg.best else {
        return match &leg.machines {
            Some(_) => Err(ScreenError::Study("a machine but no design".into())),
            None => Ok(()),
        };
    };
    let id = leg.id.parse().map_err(ScreenError::Settings)?;
    let design = leg_design(id, &best.mode, best.values.clone())?;
    let reference = doc
        .candidate_metrics()
        .map_err(|e| ScreenError::Study(format!("the study's design: {e}")))?;
    let problem = Problem::new(
        &design,
        &doc.gait.gait,
        super::leg::screen_limits(doc, &design, &reference),
    )
    .map_err(|e| ScreenError::Study(e.to_string()))?;
    let fit = problem
        .fitness_of(&best.values)
        .ok_or_else(|| ScreenError::Study("its design's values are not its leg's".into()))?;
    let mismatch = |m: String| Err(ScreenError::Study(m));
    if fit.feasible() != best.feasible {
        return mismatch(format!(
            "feasible: the file says {}, the design gives {}",
            best.feasible,
            fit.feasible()
        ));
    }
    let j = Some(fit.j).filter(|j| j.is_finite());
    if let Some(m) = differs("J (rad²)", best.objective_j, j) {
        return mismatch(m);
    }
    if let Some(f) = &best.figures {
        let m = crate::study::mass_model(&design, &doc.subject, &doc.settings.hardware)
            .and_then(|mass| {
                crate::analysis::metrics::metrics(&design, &doc.gait.gait, &mass, doc.settings.speed_fraction)
            })
            .map_err(ScreenError::Study)?;
        if let Some(d) = figures_differ(f, &Figures::of(&m)) {
            return mismatch(d);
        }
    }
    verify_machine(leg, &design, doc, &reference, s)
}

/// The first figure of `stored` that `found` does not repeat.
fn figures_differ(stored: &Figures, found: &Figures) -> Option<String> {
    [
        ("energy (J)", Some(stored.energy_j), Some(found.energy_j)),
        (
            "peak torque (N·m)",
            Some(stored.peak_torque_nm),
            Some(found.peak_torque_nm),
        ),
        (
            "transmission (°)",
            stored.min_transmission_deg,
            found.min_transmission_deg,
        ),
        (
            "footprint width (mm)",
            Some(stored.footprint_mm[0]),
            Some(found.footprint_mm[0]),
        ),
        (
            "footprint height (mm)",
            Some(stored.footprint_mm[1]),
            Some(found.footprint_mm[1]),
        ),
        ("moving mass (kg)", Some(stored.mass_kg), Some(found.mass_kg)),
    ]
    .into_iter()
    .find_map(|(w, a, b)| differs(w, a, b))
}

/// The best machine's figures evaluated again under the machine limits.
fn verify_machine(
    leg: &LegResult,
    design: &crate::Design,
    doc: &Document,
    reference: &crate::analysis::metrics::Metrics,
    s: &ScreenSettings,
) -> Result<(), ScreenError> {
    let Some(m) = leg.machines.as_ref() else {
        return Ok(());
    };
    if m.best.is_some_and(|i| i >= m.front.len()) {
        return Err(ScreenError::Study("its best machine is not on its front".into()));
    }
    let Some(b) = m.best() else { return Ok(()) };
    let co = super::codesign::machine_codesign(doc, design, reference, s)?;
    let mut scratch = co.problem.scratch();
    let p = co.evaluate(&co.problem.genes(&b.values), &mut scratch);
    if !p.feasible() {
        return Err(ScreenError::Study("its best machine breaks the machine limits".into()));
    }
    let found = [
        ("machine J (rad²)", b.objective_j, p.objectives[0]),
        ("machine energy (J)", b.energy_j, p.objectives[1]),
        ("machine peak torque (N·m)", b.peak_torque_nm, p.objectives[2]),
        ("machine extent (mm)", b.extent_mm, p.objectives[3]),
        (
            "machine transmission (°)",
            b.min_transmission_deg,
            p.min_transmission_deg,
        ),
        ("machine footprint width (mm)", b.footprint_mm[0], p.footprint_mm[0]),
        ("machine footprint height (mm)", b.footprint_mm[1], p.footprint_mm[1]),
    ];
    match found.into_iter().find_map(|(w, a, b)| differs(w, Some(a), Some(b))) {
        Some(d) => Err(ScreenError::Study(d)),
        None => Ok(()),
    }
}
