//! Everything the app shows about a document, computed in one go when it changes:
//! joint traces, output angles against the reference gait, per-dyad singularity margins
//! and transmission angles over the cycle, objective J, and motor torque, power and
//! energy with and without the document's springs. No egui here.

use crate::analysis::evaluate::{Evaluation, Evaluator, evaluate};
use crate::dynamics::{DynamicsSettings, SpringStudy};
use crate::geom::{Vec2, unwrap_near};
use crate::linkage::kinematics::dyad_joints;
use crate::render::Traces;
use crate::study::Document;

/// Samples per cycle of the plotted curves.
pub const PLOT_SAMPLES: usize = 360;
/// Samples per cycle of the motor torque and energy shown while editing.
pub const DRIVE_SAMPLES: usize = 360;

/// One output angle over the cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputCurve {
    /// Output name (`hip`, `knee`).
    pub name: String,
    /// Exoskeleton angle (rad) at each of [`Analysis::phases`].
    pub exo_rad: Vec<f64>,
    /// Reference angle (rad) at the same phases, when the gait has this joint.
    pub reference_rad: Option<Vec<f64>>,
    /// The reference gait's own samples (phase, rad).
    pub reference_points: Vec<[f64; 2]>,
    /// The reference's SD band (rad) at [`Analysis::phases`], when the gait is a mean
    /// of strides.
    pub reference_sd_rad: Option<Vec<f64>>,
}

/// One dyad over the cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct DyadCurve {
    /// Name, e.g. `I–J–K`.
    pub name: String,
    /// Singularity margin min(d − |a−b|, a + b − d) (mm) at each phase.
    pub margin_mm: Vec<f64>,
    /// Transmission angle (rad) at each phase.
    pub transmission_rad: Vec<f64>,
}

/// Motor figures over one cycle.
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    /// Phase of each sample.
    pub phases: Vec<f64>,
    /// Motor torque without springs (N·m).
    pub torque_nm: Vec<f64>,
    /// Motor torque with the document's springs (N·m).
    pub torque_springs_nm: Vec<f64>,
    /// Motor power without springs (W).
    pub power_w: Vec<f64>,
    /// Motor power with springs (W).
    pub power_springs_w: Vec<f64>,
    /// Motor energy per cycle (J): no springs, hip spring only, knee only, both — each
    /// with the document's spring settings (an inactive spring counts as off).
    pub energy_cases_j: Vec<(String, f64)>,
    /// Cycle duration (s).
    pub period_s: f64,
}

/// What the app draws for one document.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The phases of the curves, k / [`PLOT_SAMPLES`].
    pub phases: Vec<f64>,
    /// Joint paths for the canvas.
    pub traces: Traces,
    /// Per output.
    pub outputs: Vec<OutputCurve>,
    /// Per dyad.
    pub dyads: Vec<DyadCurve>,
    /// Objective, errors, limits, four-bars.
    pub evaluation: Evaluation,
    /// Motor torque and energy, or why they could not be computed.
    pub drive: Result<Drive, String>,
    /// The mass model used (for centre-of-mass markers), when there is one.
    pub mass: Option<crate::dynamics::MassModel>,
    /// The engineering figures (energy, torque, footprint, transmission) beside J.
    pub metrics: Option<crate::analysis::metrics::Metrics>,
    /// The thesis design's figures for the same study, for type-D designs.
    pub reference: Option<crate::analysis::metrics::Metrics>,
}

impl Analysis {
    /// Analyses `doc` against its gait at its speed (fraction of normal walking). Fails,
    /// naming the dyad and the gait phase, when the linkage does not close somewhere in
    /// the cycle.
    pub fn of(doc: &Document) -> Result<Analysis, String> {
        let (gait, speed) = (&doc.gait.gait, doc.settings.speed_fraction);
        let d = &doc.design;
        let lk = &d.linkage;
        let p = d.prepare();
        // The whole-revolution sweep first: it names the dyad and phase of a failure.
        let evaluation = match Evaluator::new(gait, lk) {
            Ok(ev) => evaluate(&ev, &p, crate::linkage::sweep::DEFAULT_SWEEP_SAMPLES),
            Err(e) => return Err(e.to_string()),
        };
        if let Some(e) = &evaluation.sweep.first_failure {
            return Err(crate::linkage::design::DesignError::Assembly {
                design: d.name.clone(),
                error: e.clone(),
            }
            .to_string());
        }
        let n = PLOT_SAMPLES;
        let phases: Vec<f64> = (0..=n).map(|k| k as f64 / n as f64).collect();
        let mut exo = vec![Vec::with_capacity(n + 1); lk.outputs.len()];
        let dyad_steps: Vec<usize> = lk.dyad_steps().map(|(i, _)| i).collect();
        let mut dyads: Vec<DyadCurve> = dyad_steps
            .iter()
            .map(|&i| DyadCurve {
                name: lk.dyad_name(i),
                margin_mm: Vec::with_capacity(n + 1),
                transmission_rad: Vec::with_capacity(n + 1),
            })
            .collect();
        let mut out = vec![0.0; lk.outputs.len()];
        for &s in &phases {
            let pose = p.pose_at_phase(s % 1.0).map_err(|e| e.to_string())?;
            p.outputs(&pose, &mut out);
            for (o, &v) in out.iter().enumerate() {
                let v = exo[o].last().map_or(v, |&prev| unwrap_near(v, prev));
                exo[o].push(v);
            }
            for (c, &i) in dyads.iter_mut().zip(&dyad_steps) {
                let (Some((f, j, g)), Some((a, b))) = (dyad_joints(&lk.steps[i]), p.dyad_lengths(i)) else {
                    continue;
                };
                let dist = (pose[g] - pose[f]).norm();
                c.margin_mm.push((dist - (a - b).abs()).min(a + b - dist));
                let (u, w) = (pose[f] - pose[j], pose[g] - pose[j]);
                c.transmission_rad.push(angle_between(u, w));
            }
        }
        let outputs = lk
            .outputs
            .iter()
            .zip(exo)
            .map(|(o, exo_rad)| {
                let gj = gait.joint_index(&o.name);
                let reference_rad = gj.map(|g| {
                    let mut r: Vec<f64> = phases.iter().map(|&s| gait.interpolate(g, s % 1.0)).collect();
                    // Show the reference in the same 2π branch as the exoskeleton.
                    for (v, e) in r.iter_mut().zip(&exo_rad) {
                        *v = unwrap_near(*v, *e);
                    }
                    r
                });
                let reference_points = gj
                    .map(|g| {
                        gait.phases
                            .iter()
                            .zip(&gait.joints[g].values_rad)
                            .map(|(&s, &v)| [s, v])
                            .collect()
                    })
                    .unwrap_or_default();
                let reference_sd_rad = gj.and_then(|g| {
                    let sd = gait.joints[g].sd_rad.as_ref()?;
                    Some(
                        phases
                            .iter()
                            .map(|&s| linear_periodic(&gait.phases, sd, s % 1.0))
                            .collect(),
                    )
                });
                OutputCurve {
                    name: o.name.clone(),
                    exo_rad,
                    reference_rad,
                    reference_points,
                    reference_sd_rad,
                }
            })
            .collect();
        let traces = Traces::of(d, crate::render::scene::TRACE_SAMPLES).map_err(|e| e.to_string())?;
        let mass = doc.mass_model();
        let drive = match &mass {
            Ok(m) => drive(doc, m, speed),
            Err(e) => Err(e.clone()),
        };
        let mass = mass.ok();
        Ok(Analysis {
            phases,
            traces,
            outputs,
            dyads,
            evaluation,
            drive,
            mass,
            metrics: doc.metrics().ok(),
            reference: doc.reference_for_design(),
        })
    }
}

fn angle_between(u: Vec2, w: Vec2) -> f64 {
    u.cross(w).abs().atan2(u.dot(w))
}

/// Motor torque and energy of the document's design carrying the leg.
fn drive(doc: &Document, mass: &crate::dynamics::MassModel, speed: f64) -> Result<Drive, String> {
    let d = &doc.design;
    let settings = DynamicsSettings {
        crank: crate::dynamics::CrankMotion::Constant { speed_fraction: speed },
        // Half a degree of crank per sample is plenty for plots and the energy figures
        // shown while editing; the spring optimisation job uses the full 720.
        samples: DRIVE_SAMPLES,
        ..DynamicsSettings::default()
    };
    let p = d.prepare();
    let study = SpringStudy::of_linkage(&p, mass, &settings).map_err(|e| e.to_string())?;
    let springs = doc.springs();
    let with = study.torque(&springs);
    let n = study.omega.len();
    let phases: Vec<f64> = (0..n).map(|k| k as f64 / n as f64).collect();
    let power = |t: &[f64]| -> Vec<f64> { t.iter().zip(&study.omega).map(|(a, w)| a * w).collect() };
    let energy_cases_j = study.energy_cases(&springs);
    Ok(Drive {
        power_w: power(&study.tau0),
        power_springs_w: power(&with),
        torque_nm: study.tau0.clone(),
        torque_springs_nm: with,
        phases,
        energy_cases_j,
        period_s: study.period_s,
    })
}

/// Linear interpolation of samples `v` at `phases` (increasing, from 0) at phase `s`,
/// wrapping from the last sample to the first.
fn linear_periodic(phases: &[f64], v: &[f64], s: f64) -> f64 {
    let n = phases.len();
    let i = phases.partition_point(|&p| p <= s).clamp(1, n);
    let (p0, v0) = (phases[i - 1], v[i - 1]);
    let (p1, v1) = if i < n {
        (phases[i], v[i])
    } else {
        (phases[0] + 1.0, v[0])
    };
    if p1 > p0 {
        v0 + (s - p0) / (p1 - p0) * (v1 - v0)
    } else {
        v0
    }
}
