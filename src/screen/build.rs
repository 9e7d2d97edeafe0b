//! The machine to build: the ranking's best machine re-measured at the reported
//! resolution beside the study's design weighed the same way (material links, the
//! study's subject, hardware and speed), both bare and with optimal clutched springs
//! at hip and knee, and beside the prototype's measured figures (thesis Table 7.2).

use super::{LegResult, ScreenError, leg_design};
use crate::Design;
use crate::study::Document;
use crate::synthesis::pareto::{CoDesignRequest, SpringMode};
use serde::{Deserialize, Serialize};

/// A machine's figures, measured as every candidate is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineFigures {
    /// J (rad²).
    pub objective_j: f64,
    /// Motor energy per cycle (J), no springs.
    pub energy_j: f64,
    /// Peak |motor torque| (N·m), no springs.
    pub peak_torque_nm: f64,
    /// Worst transmission angle over every closing group (deg); `None` where no group
    /// closes a loop.
    pub min_transmission_deg: Option<f64>,
    /// Footprint width and height (mm).
    pub footprint_mm: [f64; 2],
    /// Moving mass (kg).
    pub mass_kg: f64,
    /// Motor energy per cycle with optimal clutched springs at hip and knee (J);
    /// `None` where the springs could not be optimised.
    pub springs_energy_j: Option<f64>,
    /// Peak |motor torque| with those springs (N·m).
    pub springs_peak_torque_nm: Option<f64>,
}

/// The prototype's measured figures (thesis Table 7.2, at the thesis's subject).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prototype {
    /// Motor energy per cycle (J).
    pub energy_j: f64,
    /// Peak |motor torque| (N·m).
    pub peak_torque_nm: f64,
}

/// The machine to build and what it is compared with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineToBuild {
    /// The leg's id.
    pub id: String,
    /// Its configuration code.
    pub mode: String,
    /// Its groups beyond dyads, in words.
    pub needs: String,
    /// One value per parameter of the leg's linkage.
    pub values: Vec<f64>,
    /// Its figures.
    pub figures: MachineFigures,
    /// The study's design's figures in the same model.
    pub reference: MachineFigures,
    /// The study's design's name.
    pub reference_name: String,
    /// The prototype's measured figures, where the study's design is the thesis's.
    pub table_7_2: Option<Prototype>,
}

impl MachineToBuild {
    /// The first machine of `ranked` (ranked by [`super::rank`]), measured; `None`
    /// when no leg has a machine.
    pub fn of(ranked: &[LegResult], doc: &Document) -> Result<Option<MachineToBuild>, ScreenError> {
        let Some((leg, m)) = ranked.iter().find_map(|l| l.machine().map(|m| (l, m))) else {
            return Ok(None);
        };
        let best = leg
            .best
            .as_ref()
            .ok_or_else(|| ScreenError::Study(format!("leg {} has a machine but no design", leg.id)))?;
        let id = leg.id.parse().map_err(ScreenError::Settings)?;
        let design = leg_design(id, &best.mode, m.values.clone())?;
        Ok(Some(MachineToBuild {
            id: leg.id.clone(),
            mode: best.mode.clone(),
            needs: leg.needs.clone(),
            values: m.values.clone(),
            figures: measure(doc, &design)?,
            reference: measure(doc, &doc.design)?,
            reference_name: doc.design.name.clone(),
            table_7_2: is_thesis_design(&doc.design)
                .then(|| doc.thesis_reference())
                .flatten()
                .map(|t| Prototype {
                    energy_j: t.table_7_2.energy_j,
                    peak_torque_nm: t.table_7_2.peak_torque_nm,
                }),
        }))
    }
}

/// The thesis's design at its own dimensions: the one whose prototype Table 7.2 measured.
fn is_thesis_design(design: &Design) -> bool {
    let thesis = Design::thesis();
    design.values == thesis.values && design.linkage.same_structure(&thesis.linkage).is_ok()
}

/// `design`'s figures under `doc`'s subject, hardware and speed with material links
/// ([`Document::candidate_metrics`]), and with its optimal springs.
pub fn measure(doc: &Document, design: &Design) -> Result<MachineFigures, ScreenError> {
    let mut d = doc.clone();
    d.design = design.clone();
    let study = |e: String| ScreenError::Study(format!("{}: {e}", design.name));
    let m = d.candidate_metrics().map_err(study)?;
    let req = CoDesignRequest {
        limits: super::leg::limits(doc, design),
        max_j: f64::INFINITY,
        dominate: None,
        springs: SpringMode::None,
    };
    let mut co = doc.codesign_of(design, req).map_err(study)?;
    co.dynamics_samples = crate::analysis::metrics::METRIC_SAMPLES;
    let springs = co.optimal_springs(&design.values);
    Ok(MachineFigures {
        objective_j: m.objective_j,
        energy_j: m.energy_j,
        peak_torque_nm: m.peak_torque_nm,
        min_transmission_deg: m.min_transmission_deg,
        footprint_mm: m.footprint_mm,
        mass_kg: m.mass_kg,
        springs_energy_j: springs.as_ref().map(|s| s.energy_j),
        springs_peak_torque_nm: springs.as_ref().map(|s| s.peak_torque_nm),
    })
}

/// The change from `reference` to `value` (%), negative when smaller.
pub fn change_percent(value: f64, reference: f64) -> f64 {
    100.0 * (value / reference - 1.0)
}
