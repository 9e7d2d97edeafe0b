//! The engineering figures of a design, computed the same way for every design so that
//! they can stand beside each other: tracking (J), motor energy per cycle and peak
//! motor torque (inverse dynamics with the study's mass model, at the study's speed,
//! without springs), footprint (the bounding box of every joint over the revolution)
//! and the worst transmission angle of any Assur group.

use crate::analysis::evaluate::{Evaluator, Feasibility, Scratch};
use crate::dynamics::{CrankMotion, DynamicsSettings, MassModel, inverse_dynamics};
use crate::gait::Gait;
use crate::linkage::design::Design;
use serde::Serialize;

/// Samples per cycle of the dynamics in [`Metrics`] (as `exolink dynamics`).
pub const METRIC_SAMPLES: usize = 720;

/// What a design is worth building for.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Objective J (rad², thesis eq. 3.5).
    pub objective_j: f64,
    /// Motor energy per cycle ∫|τω| dt (J), no springs.
    pub energy_j: f64,
    /// Peak |motor torque| (N·m), no springs.
    pub peak_torque_nm: f64,
    /// Moving mass (kg): links, their hardware and the human segments they carry.
    pub mass_kg: f64,
    /// Footprint: width and height of the bounding box of every joint (mm).
    pub footprint_mm: [f64; 2],
    /// Largest side of the footprint (mm).
    pub extent_mm: f64,
    /// Worst transmission angle over every closing group and the cycle (deg): on a
    /// dyad min(μ, 180° − μ); on a higher group asin of its transmission index
    /// ([`crate::linkage::groups::Group::transmission`]). `None` only for a linkage that
    /// closes no loop.
    pub min_transmission_deg: Option<f64>,
    /// The group where it occurs, e.g. `D–E–G` (empty when there is none).
    pub worst_group: String,
    /// The smallest distance between two hole centres on one part (mm).
    pub closest_holes_mm: f64,
    /// Those two holes, e.g. `A–B`.
    pub closest_holes: String,
}

/// Footprint and per-dyad transmission over the revolution (no dynamics).
pub fn feasibility(design: &Design, gait: &Gait) -> Result<Feasibility, String> {
    let ev = Evaluator::new(gait, &design.linkage).map_err(|e| e.to_string())?;
    let p = design.linkage.prepare(&design.values).map_err(|e| e.to_string())?;
    let mut scratch = Scratch::new(&design.linkage);
    let mut f = Feasibility::default();
    ev.feasibility(&p, &mut scratch, &mut f);
    Ok(f)
}

/// The worst transmission angle (deg) over every closing group and the cycle, and that
/// group's name; `None` for a linkage that closes no loop (nothing transmits force
/// through a group, so there is nothing to measure).
pub fn worst_transmission(design: &Design, f: &Feasibility) -> Option<(f64, String)> {
    let lk = &design.linkage;
    lk.dyad_steps()
        .zip(&f.transmission_rad)
        .map(|((i, _), &t)| (t.to_degrees(), lk.dyad_name(i)))
        .min_by(|a, b| a.0.total_cmp(&b.0))
}

/// Every figure of `design` for `gait`, with `mass` at `speed` (fraction of normal
/// walking). Fails, saying why, when the design does not close or J is undefined.
pub fn metrics(design: &Design, gait: &Gait, mass: &MassModel, speed: f64) -> Result<Metrics, String> {
    let ev = Evaluator::new(gait, &design.linkage).map_err(|e| e.to_string())?;
    let p = design.linkage.prepare(&design.values).map_err(|e| e.to_string())?;
    let mut scratch = Scratch::new(&design.linkage);
    let j = ev
        .objective(&p, &mut scratch)
        .map_err(|e| format!("J is undefined: {:?} at phase {}", e.failure, e.phase))?;
    let mut f = Feasibility::default();
    ev.feasibility(&p, &mut scratch, &mut f);
    if let Some(m) = f.dyad_margins_mm.iter().copied().reduce(f64::min)
        && m < 0.0
    {
        return Err("the linkage does not close over the whole revolution".into());
    }
    let settings = DynamicsSettings {
        crank: CrankMotion::Constant { speed_fraction: speed },
        samples: METRIC_SAMPLES,
        ..DynamicsSettings::default()
    };
    let z = inverse_dynamics(&p, mass, &settings)
        .map_err(|e| e.to_string())?
        .sizing();
    let (min_transmission_deg, worst_group) = worst_transmission(design, &f).unzip();
    let pose = p.pose_at_phase(0.0).map_err(|e| e.to_string())?;
    let lk = &design.linkage;
    let (closest_holes_mm, closest_holes) = crate::linkage::geometry::closest_holes(lk, |j| pose[j])
        .map_or((f64::INFINITY, String::new()), |(d, a, b)| {
            (d, format!("{}–{}", lk.joints[a], lk.joints[b]))
        });
    Ok(Metrics {
        objective_j: j,
        energy_j: z.energy_j,
        peak_torque_nm: z.peak_torque_nm,
        mass_kg: mass.total_kg(),
        footprint_mm: f.footprint_mm,
        extent_mm: f.extent_mm,
        min_transmission_deg,
        worst_group: worst_group.unwrap_or_default(),
        closest_holes_mm,
        closest_holes,
    })
}

impl Metrics {
    /// At least as good as `r` on J, energy, peak torque, both footprint sides and the
    /// worst transmission angle.
    pub fn at_least_as_good_as(&self, r: &Metrics) -> bool {
        self.objective_j <= r.objective_j
            && self.energy_j <= r.energy_j
            && self.peak_torque_nm <= r.peak_torque_nm
            && self.footprint_mm[0] <= r.footprint_mm[0]
            && self.footprint_mm[1] <= r.footprint_mm[1]
            // A linkage that closes no loop loses no force in a group: no limit to compare.
            && self.min_transmission_deg.unwrap_or(f64::INFINITY) >= r.min_transmission_deg.unwrap_or(f64::INFINITY)
    }
}

/// The thesis design D112 as a reference, measured as every candidate of a study is.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ThesisReference {
    /// The reference every comparison uses: D112 in the mass model every candidate is
    /// weighed in ([`crate::dynamics::MassModel::of_material`], carrying the study's
    /// hardware and subject) at the study's gait and speed.
    pub same_model: Metrics,
    /// Beside it, never compared with: D112 with the prototype's measured masses
    /// (thesis Table 7.2, which carry the thesis's subject whatever the study's) at the
    /// study's gait and speed.
    pub table_7_2: Metrics,
}

/// D112's figures for `gait` at `speed`: in the material model carrying `hardware` and
/// `subject` (the candidates' model), and with Table 7.2's prototype masses.
pub fn thesis_reference(
    gait: &Gait,
    subject: &crate::dynamics::Subject,
    hardware: &crate::dynamics::Hardware,
    speed: f64,
) -> Result<ThesisReference, String> {
    let d = Design::thesis();
    let table = MassModel::thesis_d112(&d.linkage).map_err(|e| e.to_string())?;
    let material = MassModel::of_material(
        &d.linkage,
        &d.prepare(),
        &crate::dynamics::LinkMaterial::default(),
        hardware,
        Some(subject),
    )
    .map_err(|e| e.to_string())?;
    Ok(ThesisReference {
        same_model: metrics(&d, gait, &material, speed)?,
        table_7_2: metrics(&d, gait, &table, speed)?,
    })
}

/// Motor energy per cycle (J) and peak |torque| (N·m) of `design` with `springs`,
/// carried by `mass` at `speed_fraction` of normal walking speed, at [`METRIC_SAMPLES`]
/// (as `exolink dynamics` reports them under `springs`); `None` without springs.
pub fn with_springs(
    design: &Design,
    mass: &MassModel,
    speed_fraction: f64,
    springs: &[crate::dynamics::Spring],
) -> Result<Option<(f64, f64)>, String> {
    if springs.is_empty() {
        return Ok(None);
    }
    let settings = DynamicsSettings {
        crank: CrankMotion::Constant { speed_fraction },
        samples: METRIC_SAMPLES,
        ..DynamicsSettings::default()
    };
    let study =
        crate::dynamics::SpringStudy::of_linkage(&design.prepare(), mass, &settings).map_err(|e| e.to_string())?;
    let peak = study.torque(springs).iter().fold(0.0_f64, |m, t| m.max(t.abs()));
    Ok(Some((study.energy(springs), peak)))
}
