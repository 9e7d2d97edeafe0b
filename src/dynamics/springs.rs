//! Torsional springs at the outputs (clutched or not, thesis Chapter 7.2): their
//! engagement, geometry and torque over a cycle.

use super::*;
use serde::Serialize;

/// How a torsional spring engages.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Engagement {
    /// Always on: torque −k·(θ − θ_rest).
    Unclutched {
        /// Rest angle (rad).
        rest_rad: f64,
    },
    /// Clutched: on in each window [t_on, t_off] (fractions of the cycle; a window may
    /// wrap past the cycle's end), storing from the angle at engagement.
    Clutched {
        /// Engagement windows.
        windows: Vec<(f64, f64)>,
        /// Release: `Some(s)` smooths switching off as 1/(1 + e^{s·(t − t_off)}) with t in
        /// seconds (thesis eq. 6.14, s = 300/s); `None` is an exact step.
        smooth_per_s: Option<f64>,
    },
}

/// A torsional spring acting across a named output angle (`hip`: ground–thigh,
/// `knee`: thigh–shank).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spring {
    /// The output it spans.
    pub output: String,
    /// Stiffness: N·m/rad for a torsional spring, N/m for a linear one.
    pub k_nm_per_rad: f64,
    /// When it acts.
    pub engagement: Engagement,
    /// Torsional, or a linear extension spring on a strap-on frame.
    pub geometry: SpringGeometry,
}

/// How a spring turns the joint angle into torque.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum SpringGeometry {
    /// Torque −k·Δθ.
    Torsional,
    /// An extension spring between points at `r1_m` and `r2_m` from the joint on the
    /// two segments (thesis Chapter 5, Fig. 5.1): its length is
    /// d(θ) = √(r1² + r2² − 2·r1·r2·cos(c0 + sense·θ)) (the thesis's eqs. 5.3–5.5 with
    /// their missing square root); it pulls only while stretched beyond its length at
    /// engagement, with torque −k·Δl·dd/dθ.
    Linear {
        /// Arm on the proximal segment (m).
        r1_m: f64,
        /// Arm on the distal segment (m).
        r2_m: f64,
        /// Angle offset (rad).
        c0_rad: f64,
        /// +1 or −1: how the joint angle opens the spring's angle.
        sense: f64,
    },
}

impl SpringGeometry {
    /// Thesis Table 5.1 hip spring: l1 = 172.62 mm, l2 = 244.00 mm, α1 = 1.40,
    /// α2 = 0.36 (eq. 5.5: cos(π − θ_hip − α1 − α2)).
    pub const THESIS_HIP: SpringGeometry = SpringGeometry::Linear {
        r1_m: 0.17262,
        r2_m: 0.244,
        c0_rad: std::f64::consts::PI - 1.40 - 0.36,
        sense: -1.0,
    };
    /// Thesis Table 5.1 knee spring: l3 = 242.00 mm, l4 = 150.91 mm, α3 = 0.51,
    /// α4 = 0.58 (eq. 5.4: cos(π + θ_knee − α3 − α4)).
    pub const THESIS_KNEE: SpringGeometry = SpringGeometry::Linear {
        r1_m: 0.242,
        r2_m: 0.15091,
        c0_rad: std::f64::consts::PI - 0.51 - 0.58,
        sense: 1.0,
    };

    /// Spring length (m) at joint angle θ (linear springs; θ itself for torsional).
    pub fn length(&self, theta: f64) -> f64 {
        match *self {
            SpringGeometry::Torsional => theta,
            SpringGeometry::Linear {
                r1_m,
                r2_m,
                c0_rad,
                sense,
            } => (r1_m * r1_m + r2_m * r2_m - 2.0 * r1_m * r2_m * (c0_rad + sense * theta).cos())
                .max(0.0)
                .sqrt(),
        }
    }

    /// Torque per unit stiffness at θ for a spring engaged at θ_ref.
    pub fn unit_torque(&self, theta: f64, theta_ref: f64) -> f64 {
        match *self {
            SpringGeometry::Torsional => -(theta - theta_ref),
            SpringGeometry::Linear {
                r1_m,
                r2_m,
                c0_rad,
                sense,
            } => {
                let d = self.length(theta);
                let stretch = (d - self.length(theta_ref)).max(0.0);
                if d <= 0.0 || stretch == 0.0 {
                    return 0.0;
                }
                let dd = r1_m * r2_m * sense * (c0_rad + sense * theta).sin() / d;
                -stretch * dd
            }
        }
    }
}

/// Spring torques (N·m) at every sample, from the output angle histories.
pub(super) fn spring_torques(
    springs: &[Spring],
    out_index: &[usize],
    track: &OutputTrack,
    period: f64,
) -> Vec<Vec<f64>> {
    let n = track.angle.len();
    springs
        .iter()
        .zip(out_index)
        .map(|(s, &oi)| {
            let theta: Vec<f64> = (0..n).map(|k| track.angle[k][oi]).collect();
            spring_torque_series(s, &theta, period)
        })
        .collect()
}

/// Torque (N·m, in the output's positive sense) of spring `s` at each of `theta.len()`
/// evenly spaced instants of a cycle of `period` seconds.
pub fn spring_torque_series(s: &Spring, theta: &[f64], period: f64) -> Vec<f64> {
    (0..theta.len())
        .map(|k| spring_torque_at(s, theta, period, k))
        .collect()
}

/// [`spring_torque_series`] at sample `k` only.
pub fn spring_torque_at(s: &Spring, theta: &[f64], period: f64, k: usize) -> f64 {
    let n = theta.len();
    match &s.engagement {
        Engagement::Unclutched { rest_rad } => s.k_nm_per_rad * s.geometry.unit_torque(theta[k], *rest_rad),
        Engagement::Clutched { windows, smooth_per_s } => {
            let mut tau = 0.0;
            let t = k as f64 / n as f64;
            for &(on, off) in windows {
                let len = (off - on).rem_euclid(1.0);
                let k_on = ((on.rem_euclid(1.0)) * n as f64).round() as usize % n.max(1);
                // Time since engagement, within [0, 1).
                let since = (t - on).rem_euclid(1.0);
                let gate = match smooth_per_s {
                    // On from t_on; released by the sigmoid around t_off (eq. 6.14).
                    Some(sharp) => {
                        if since > len + 0.5 * (1.0 - len) {
                            0.0
                        } else {
                            1.0 / (1.0 + (sharp * period * (since - len)).exp())
                        }
                    }
                    None => {
                        if since < len {
                            1.0
                        } else {
                            0.0
                        }
                    }
                };
                if gate > 0.0 {
                    // Stored from the angle at engagement. The angle history is periodic,
                    // so a window that wraps past the cycle's end measures its deflection
                    // the same way.
                    tau += s.k_nm_per_rad * s.geometry.unit_torque(theta[k], theta[k_on]) * gate;
                }
            }
            tau
        }
    }
}
