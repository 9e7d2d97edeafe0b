//! The pendulum-leg study (thesis Chapter 6).

use super::*;
use crate::linkage::kinematics::{Motion, Prepared};
use crate::linkage::leg::Role;
use serde::Serialize;
use std::f64::consts::TAU;

/// The thesis's pendulum leg (Table 6.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Pendulum {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Moment of inertia about the hip (kg·m²).
    pub inertia_kgm2: f64,
    /// Length (m); the COM is at half of it.
    pub length_m: f64,
}

impl Default for Pendulum {
    fn default() -> Self {
        Self {
            mass_kg: 11.916,
            inertia_kgm2: 0.6677,
            length_m: 0.82,
        }
    }
}

/// The pendulum following the exoskeleton's thigh angle q (= φ3, from +x) at speed
/// fraction `speed`: τ = I q̈ + m g (l/2) cos q (+ spring), eq. 6.8.
pub fn pendulum_study(
    p: &Prepared<'_>,
    pend: &Pendulum,
    speed: f64,
    samples: usize,
) -> Result<SpringStudy, DynamicsError> {
    let lk = p.linkage();
    let hip = lk
        .leg
        .and_then(|l| l.output(Role::Hip))
        .ok_or_else(|| DynamicsError::Settings("the pendulum study needs a linkage that drives a hip".into()))?;
    check_speed_fraction(speed)?;
    let n = samples.max(8);
    let period = NORMAL_CYCLE_S / speed;
    let omega = -TAU / period;
    let mut m = Motion::default();
    let (mut q, mut qd, mut tau0) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    let mut prev: Option<f64> = None;
    for k in 0..n {
        let phase = k as f64 / n as f64;
        p.motion(p.crank_angle(phase), omega, 0.0, &mut m)
            .map_err(|f| p.describe(f, phase))?;
        let mut ang = vec![0.0; lk.outputs.len()];
        p.outputs(&m.pos, &mut ang);
        let (mut rate, mut acc) = (vec![0.0; lk.outputs.len()], vec![0.0; lk.outputs.len()]);
        p.output_rates(&m, &mut rate, &mut acc);
        // q = φ3 = θ_hip − π/2.
        let mut qi = ang[hip] - std::f64::consts::FRAC_PI_2;
        if let Some(pq) = prev {
            qi = crate::geom::unwrap_near(qi, pq);
        }
        prev = Some(qi);
        q.push(qi);
        qd.push(rate[hip]);
        tau0.push(pend.inertia_kgm2 * acc[hip] + pend.mass_kg * GRAVITY * 0.5 * pend.length_m * qi.cos());
    }
    Ok(SpringStudy {
        period_s: period,
        omega: qd,
        tau0,
        outputs: vec![lk.outputs[hip].name.clone()],
        roles: vec![(Role::Hip, lk.outputs[hip].name.clone())],
        theta: vec![q],
        ratio: vec![vec![1.0; n]],
    })
}
