//! A leg's machines: the leg co-designed from its synthesised design under the
//! machine limits — J no worse than the study's design, a footprint within its own,
//! and the study's limits for every Assur group (transmission, hole spacing) — a
//! Pareto front over J, motor energy, peak torque and extent, of which the leg's best
//! machine is the least energy (peak torque breaks ties).

use super::{ScreenError, ScreenSettings};
use crate::Design;
use crate::analysis::metrics::Metrics;
use crate::study::Document;
use crate::synthesis::pareto::{self, CoDesignRequest, ParetoSettings, Point, SpringMode};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};

/// One design of a leg's front.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrontDesign {
    /// One value per parameter.
    pub values: Vec<f64>,
    /// J (rad²).
    pub objective_j: f64,
    /// Motor energy per cycle (J).
    pub energy_j: f64,
    /// Peak |motor torque| (N·m).
    pub peak_torque_nm: f64,
    /// Largest side of the footprint (mm).
    pub extent_mm: f64,
    /// Worst transmission angle over every Assur group (deg).
    pub min_transmission_deg: f64,
    /// Footprint width and height (mm).
    pub footprint_mm: [f64; 2],
}

impl FrontDesign {
    fn of(p: &Point) -> FrontDesign {
        FrontDesign {
            values: p.values.clone(),
            objective_j: p.objectives[0],
            energy_j: p.objectives[1],
            peak_torque_nm: p.objectives[2],
            extent_mm: p.objectives[3],
            min_transmission_deg: p.min_transmission_deg,
            footprint_mm: p.footprint_mm,
        }
    }
}

/// What co-designing one leg found: its front under the machine limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Machines {
    /// Evaluations of the co-design (population × (generations + 1), fixed by the
    /// settings).
    pub evaluations: u64,
    /// The front, by increasing J; every design meets the machine limits.
    pub front: Vec<FrontDesign>,
    /// The leg's best machine: the front's least motor energy, then least peak torque.
    pub best: Option<usize>,
    /// With an empty front: what the candidate closest to the limits still violates.
    pub diagnosis: Option<String>,
}

impl Machines {
    /// The leg's best machine, if any.
    pub fn best(&self) -> Option<&FrontDesign> {
        self.best.and_then(|i| self.front.get(i))
    }
}

/// The limits every machine is held to, the same for every leg and group: the study's
/// constraints (transmission of every Assur group, hole spacing, link bounds), a
/// footprint within the reference's own, and J no worse than the reference's. Returns
/// the constraints and the J limit (rad²).
pub fn machine_limits(
    doc: &Document,
    design: &Design,
    reference: &Metrics,
    s: &ScreenSettings,
) -> (crate::synthesis::ProblemSettings, f64) {
    (
        super::leg::screen_limits(doc, design, reference),
        s.max_j.min(reference.objective_j),
    )
}

/// The co-design of `design` for `doc`'s gait, subject and speed under the
/// [`machine_limits`] of `reference`, its springs off.
pub(super) fn machine_codesign(
    doc: &Document,
    design: &Design,
    reference: &Metrics,
    s: &ScreenSettings,
) -> Result<pareto::CoDesign, ScreenError> {
    let (limits, max_j) = machine_limits(doc, design, reference, s);
    let req = CoDesignRequest {
        limits,
        max_j,
        dominate: None,
        springs: SpringMode::None,
    };
    doc.codesign_of(design, req).map_err(ScreenError::Study)
}

/// Co-designs `design` (a leg's synthesised design, the search's start) for `doc`'s
/// gait, subject and speed under the [`machine_limits`] of `reference` (the study's
/// design weighed as every candidate is), with a fixed evaluation count.
pub fn codesign_leg(
    design: &Design,
    seed: u64,
    doc: &Document,
    reference: &Metrics,
    s: &ScreenSettings,
    cancel: &AtomicBool,
) -> Result<Machines, ScreenError> {
    let co = machine_codesign(doc, design, reference, s)?;
    let settings = ParetoSettings {
        seed,
        population: s.codesign_population,
        budget: None,
        generations: Some(s.codesign_generations),
        starts: vec![design.values.clone()],
        tracking_starts: 0,
        ..ParetoSettings::default()
    };
    let out = pareto::run(&co, &settings, cancel, |_, _| {});
    if cancel.load(Ordering::Relaxed) {
        return Err(ScreenError::Cancelled);
    }
    let front: Vec<FrontDesign> = out.front.iter().map(FrontDesign::of).collect();
    let best = (0..front.len()).min_by(|&a, &b| {
        (front[a].energy_j.total_cmp(&front[b].energy_j))
            .then(front[a].peak_torque_nm.total_cmp(&front[b].peak_torque_nm))
            .then(a.cmp(&b))
    });
    Ok(Machines {
        evaluations: out.evaluations,
        diagnosis: if front.is_empty() { out.diagnosis } else { None },
        front,
        best,
    })
}
