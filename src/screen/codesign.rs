//! A surviving leg co-designed: a Pareto front over J, motor energy, peak torque and
//! extent, held to the study's design where it can be ("at least as good as it on
//! every figure"), otherwise the plain front.

use super::{LegResult, ScreenError, ScreenSettings, derive_seed, leg_design};
use crate::analysis::metrics::Metrics;
use crate::structure::atlas::describe::LegId;
use crate::study::Document;
use crate::synthesis::pareto::{self, CoDesignRequest, ParetoSettings, Point, SpringMode};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};

/// One design of a survivor's front.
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

/// What co-designing one surviving leg found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurvivorResult {
    /// The leg's id.
    pub id: String,
    /// Its configuration code.
    pub mode: String,
    /// The front holds designs at least as good as the study's design on every figure
    /// (J, energy, peak torque, footprint, transmission); otherwise it is the plain
    /// front under the study's limits.
    pub dominates_reference: bool,
    /// The front, by increasing J.
    pub front: Vec<FrontDesign>,
    /// The design picked for the survivor's project: the front's least motor energy.
    pub pick: Option<usize>,
    /// Evaluations of the co-design runs.
    pub evaluations: u64,
    /// With an empty front: what the candidate closest to feasible still violates.
    pub diagnosis: Option<String>,
    /// Seconds it took (not part of the ranking, which leaves it out).
    #[serde(default)]
    pub seconds: f64,
}

impl SurvivorResult {
    /// The picked design, if any.
    pub fn picked(&self) -> Option<&FrontDesign> {
        self.pick.and_then(|i| self.front.get(i))
    }
}

/// Co-designs `leg` (a feasible leg of a ranking) for `doc`'s gait, subject and speed,
/// starting from its synthesised design; `reference` is the figures of the study's own
/// design, which the first run must match or beat on every figure.
pub fn codesign_survivor(
    leg: &LegResult,
    doc: &Document,
    reference: &Metrics,
    s: &ScreenSettings,
    cancel: &AtomicBool,
) -> Result<SurvivorResult, ScreenError> {
    let start = std::time::Instant::now();
    let best = leg
        .best
        .as_ref()
        .ok_or_else(|| ScreenError::Settings(format!("leg {} has no design to co-design", leg.id)))?;
    let id: LegId = leg.id.parse().map_err(ScreenError::Settings)?;
    let design = leg_design(id, &best.mode, best.values.clone())?;
    let seed = derive_seed(s.seed, &[id.links as u64, id.index as u64, u64::MAX]);
    let mut evaluations = 0;
    let mut last_diagnosis = None;
    for dominate in [Some(reference.clone()), None] {
        let dominating = dominate.is_some();
        let req = CoDesignRequest {
            limits: super::leg::limits(doc, &design),
            max_j: s.max_j,
            dominate,
            springs: SpringMode::None,
        };
        let co = doc.codesign_of(&design, req).map_err(ScreenError::Study)?;
        let settings = ParetoSettings {
            seed,
            population: s.codesign_population,
            budget: None,
            generations: Some(s.codesign_generations),
            starts: vec![best.values.clone()],
            tracking_starts: 0,
            ..ParetoSettings::default()
        };
        let out = pareto::run(&co, &settings, cancel, |_, _| {});
        if cancel.load(Ordering::Relaxed) {
            return Err(ScreenError::Cancelled);
        }
        evaluations += out.evaluations;
        if !out.front.is_empty() {
            let front: Vec<FrontDesign> = out.front.iter().map(FrontDesign::of).collect();
            let pick = (0..front.len()).min_by(|&a, &b| front[a].energy_j.total_cmp(&front[b].energy_j));
            return Ok(SurvivorResult {
                id: leg.id.clone(),
                mode: best.mode.clone(),
                dominates_reference: dominating,
                front,
                pick,
                evaluations,
                diagnosis: None,
                seconds: start.elapsed().as_secs_f64(),
            });
        }
        last_diagnosis = out.diagnosis;
    }
    Ok(SurvivorResult {
        id: leg.id.clone(),
        mode: best.mode.clone(),
        dominates_reference: false,
        front: Vec::new(),
        pick: None,
        evaluations,
        diagnosis: last_diagnosis,
        seconds: start.elapsed().as_secs_f64(),
    })
}
