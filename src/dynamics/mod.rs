//! Dynamics: mass model, inverse dynamics by Newton–Euler equations assembled from the
//! topology, motor energy and sizing, clutched torsional springs (CSMs) and their
//! global optimisation, and the thesis's pendulum-leg study (Chapters 4.4, 6, 7).
//!
//! Units: SI (m, kg, s, N, N·m) throughout; lengths from the kinematics (mm) are
//! converted here, once. Gravity 9.81 m/s² along −y.
//!
//! Inverse dynamics: Newton–Euler equations assembled from any topology (see
//! [`DynamicsPlan`]).

use crate::geom::Vec2;
use crate::linkage::kinematics::{KinematicsError, Prepared};
use crate::linkage::model::Linkage;
use serde::Serialize;
use std::f64::consts::TAU;

mod hardware;
mod inverse;
mod mass;
mod pendulum;
pub mod predictive;
pub mod section;
mod spring_study;
mod springs;
pub use hardware::Hardware;
pub use inverse::{DynamicsPlan, inverse_dynamics};
pub use mass::*;
pub use pendulum::*;
pub use spring_study::*;
pub use springs::*;

/// The index of each named output of `lk`; an error names the first it lacks.
pub(crate) fn output_indices<'a>(
    lk: &Linkage,
    names: impl IntoIterator<Item = &'a str>,
) -> Result<Vec<usize>, DynamicsError> {
    names
        .into_iter()
        .map(|n| {
            lk.outputs
                .iter()
                .position(|o| o.name == n)
                .ok_or_else(|| DynamicsError::Settings(format!("no output `{n}` for a spring")))
        })
        .collect()
}

/// Gravitational acceleration (m/s²), along −y.
pub const GRAVITY: f64 = 9.81;
/// Duration (s) of the normal gait cycle (thesis: 1.074 s).
pub const NORMAL_CYCLE_S: f64 = 1.074;
/// Default speed: a quarter of normal walking, as the thesis's prototype.
pub const DEFAULT_SPEED_FRACTION: f64 = 0.25;
/// The speeds (fraction of normal walking) a study and the command line take: from a
/// hundredth of normal walking (a 107 s cycle) to twice it.
pub const SPEED_FRACTION_RANGE: (f64, f64) = (0.01, 2.0);

/// `Ok` for a speed fraction the dynamics can compute with: positive, with a finite
/// cycle time and a crank speed whose square is a normal number (a subnormal speed such
/// as 1e-320 would give an infinite cycle and NaN figures). Studies are held to the
/// narrower [`SPEED_FRACTION_RANGE`]; the library also takes quasi-static speeds.
pub fn check_speed_fraction(f: f64) -> Result<(), DynamicsError> {
    let omega = TAU * f / NORMAL_CYCLE_S;
    if f.is_finite() && f > 0.0 && (NORMAL_CYCLE_S / f).is_finite() && (omega * omega).is_normal() {
        Ok(())
    } else {
        Err(DynamicsError::Settings(format!(
            "speed fraction {} gives no finite cycle time and crank speed",
            crate::text::num(f)
        )))
    }
}

/// The thesis's switching sharpness (eq. 6.14), per second.
pub const THESIS_RELEASE_SHARPNESS: f64 = 300.0;

/// The thesis's Table 7.2 (type D link masses with thigh and shank included).
pub const THESIS_MASS_CSV: &str = include_str!("../../assets/link_mass_table7_2.csv");

/// Why dynamics cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// The mass model names a link or joint the linkage lacks.
    #[error("mass model: {0}")]
    MassModel(String),
    /// The linkage does not assemble somewhere in the cycle.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// The equations are singular at an instant (the linkage is at a singularity).
    #[error("the equations of motion are singular at {percent:.1} % of the cycle", percent = phase * 100.0)]
    Singular {
        /// Gait phase.
        phase: f64,
    },
    /// A setting out of range.
    #[error("dynamics settings: {0}")]
    Settings(String),
    /// The computation was cancelled before it finished.
    #[error("cancelled")]
    Cancelled,
}

/// Joint friction, the same at every revolute pair (default: none).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Friction {
    /// Viscous torque per relative angular speed (N·m·s/rad).
    pub viscous_nms: f64,
    /// Coulomb torque magnitude (N·m), smoothed near zero speed.
    pub coulomb_nm: f64,
}

/// The crank's motion over one cycle.
#[derive(Clone, Debug, PartialEq)]
pub enum CrankMotion {
    /// Constant speed at this fraction of normal walking (cycle T/f).
    Constant {
        /// Speed fraction f.
        speed_fraction: f64,
    },
    /// Any prescribed motion: crank angle (rad), speed (rad/s) and acceleration
    /// (rad/s²) at each sample; `period_s` is the cycle's duration.
    Prescribed {
        /// Cycle duration (s).
        period_s: f64,
        /// (φ, φ̇, φ̈) at times k·period/n.
        samples: Vec<(f64, f64, f64)>,
    },
}

/// Dynamics settings.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicsSettings {
    /// The crank's motion.
    pub crank: CrankMotion,
    /// Samples per cycle (for constant speed).
    pub samples: usize,
    /// Springs.
    pub springs: Vec<Spring>,
    /// Joint friction.
    pub friction: Friction,
}

impl Default for DynamicsSettings {
    fn default() -> Self {
        Self {
            crank: CrankMotion::Constant {
                speed_fraction: DEFAULT_SPEED_FRACTION,
            },
            samples: 720,
            springs: Vec::new(),
            friction: Friction::default(),
        }
    }
}

/// One instant of an inverse-dynamics cycle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DynSample {
    /// Time (s) from the cycle's start.
    pub time_s: f64,
    /// Gait phase.
    pub phase: f64,
    /// Crank angle (rad).
    pub crank_rad: f64,
    /// Crank speed (rad/s).
    pub crank_speed: f64,
    /// Motor torque on the crank (N·m).
    pub torque_nm: f64,
    /// Motor power τ·ω (W).
    pub power_w: f64,
    /// Kinetic energy (J).
    pub kinetic_j: f64,
    /// Gravitational potential energy (J), zero at y = 0.
    pub potential_j: f64,
    /// Power the springs put into the linkage (W).
    pub spring_power_w: f64,
    /// Power lost in joint friction (W, ≥ 0).
    pub friction_power_w: f64,
    /// Torque of each spring (N·m), in spring order.
    pub spring_torque_nm: Vec<f64>,
    /// Reaction force at each revolute pair (N): on the pair's second body from its
    /// first, in [`Cycle::pairs`] order.
    pub reactions_n: Vec<Vec2>,
}

/// Result of one inverse-dynamics cycle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Cycle {
    /// Cycle duration (s).
    pub period_s: f64,
    /// Revolute pairs: (joint, first body, second body); body `None` is the ground.
    pub pairs: Vec<(String, Option<String>, Option<String>)>,
    /// The samples, evenly spaced in time.
    pub samples: Vec<DynSample>,
}

/// Energy and sizing figures of a cycle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Sizing {
    /// Motor mechanical energy per cycle ∫|τ·ω| dt (J).
    pub energy_j: f64,
    /// Net motor work ∫τ·ω dt (J).
    pub net_work_j: f64,
    /// Peak |torque| (N·m).
    pub peak_torque_nm: f64,
    /// RMS torque (N·m).
    pub rms_torque_nm: f64,
    /// Peak |power| (W).
    pub peak_power_w: f64,
    /// Mean crank speed (RPM).
    pub crank_rpm: f64,
    /// Cycle duration (s).
    pub period_s: f64,
}

impl Cycle {
    /// Energy and sizing figures (trapezoid rule over the periodic samples).
    pub fn sizing(&self) -> Sizing {
        let n = self.samples.len().max(1);
        let dt = self.period_s / n as f64;
        let energy: f64 = self.samples.iter().map(|s| s.power_w.abs()).sum::<f64>() * dt;
        let net: f64 = self.samples.iter().map(|s| s.power_w).sum::<f64>() * dt;
        Sizing {
            energy_j: energy,
            net_work_j: net,
            peak_torque_nm: self.samples.iter().map(|s| s.torque_nm.abs()).fold(0.0, f64::max),
            rms_torque_nm: (self.samples.iter().map(|s| s.torque_nm * s.torque_nm).sum::<f64>() / n as f64).sqrt(),
            peak_power_w: self.samples.iter().map(|s| s.power_w.abs()).fold(0.0, f64::max),
            crank_rpm: 60.0 / self.period_s,
            period_s: self.period_s,
        }
    }

    /// Hours a battery of `capacity_wh` lasts, with a drivetrain of `efficiency`
    /// (0–1] that cannot recover energy (motor energy per cycle / efficiency).
    pub fn battery_hours(&self, capacity_wh: f64, efficiency: f64) -> Option<f64> {
        let s = self.sizing();
        if !(efficiency > 0.0 && efficiency <= 1.0 && capacity_wh > 0.0) || s.energy_j <= 0.0 {
            return None;
        }
        let watts = s.energy_j / efficiency / s.period_s;
        Some(capacity_wh / watts)
    }
}

/// Crank angle (rad), speed (rad/s) and acceleration (rad/s²).
type CrankState = (f64, f64, f64);

/// Crank angle, speed and acceleration at each sample.
fn crank_samples(p: &Prepared<'_>, crank: &CrankMotion, n: usize) -> Result<(f64, Vec<CrankState>), DynamicsError> {
    match crank {
        CrankMotion::Constant { speed_fraction } => {
            check_speed_fraction(*speed_fraction)?;
            let period = NORMAL_CYCLE_S / speed_fraction;
            // Clockwise crank: φ = β − 2π·t/T.
            let omega = -TAU / period;
            Ok((
                period,
                (0..n)
                    .map(|k| (p.crank_angle(k as f64 / n as f64), omega, 0.0))
                    .collect(),
            ))
        }
        CrankMotion::Prescribed { period_s, samples } => {
            if !(period_s.is_finite() && *period_s > 0.0) || samples.is_empty() {
                return Err(DynamicsError::Settings(
                    "a prescribed crank motion needs a positive period and samples".into(),
                ));
            }
            Ok((*period_s, samples.clone()))
        }
    }
}

/// Per-sample output angles, unwrapped through the cycle, and their rates.
struct OutputTrack {
    angle: Vec<Vec<f64>>,
    rate: Vec<Vec<f64>>,
}
