//! Spring optimisation: the stiffness and engagement window of each spring that
//! minimise motor energy (a global search over windows, then the best stiffness).

use super::*;
use crate::linkage::kinematics::{Motion, Prepared};
use crate::linkage::leg::Role;
use serde::Serialize;

/// Motor torque with springs, decomposed for fast spring studies: with the motion
/// prescribed, τ(t) = τ₀(t) − Σ_s T_s(t)·θ̇_s(t)/ω(t) exactly (power balance: nothing else
/// in the equations depends on the springs), so a spring set is scored in O(samples).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpringStudy {
    /// Cycle duration (s).
    pub period_s: f64,
    /// Crank (or driven joint) speed at each sample (rad/s).
    pub omega: Vec<f64>,
    /// Motor torque without springs (N·m).
    pub tau0: Vec<f64>,
    /// Output names the springs may span.
    pub outputs: Vec<String>,
    /// The outputs that drive the user's hip and knee, by the linkage's leg roles.
    #[serde(skip)]
    pub roles: Vec<(Role, String)>,
    /// Per output: its angle at each sample (rad).
    pub theta: Vec<Vec<f64>>,
    /// Per output: θ̇/ω at each sample.
    pub ratio: Vec<Vec<f64>>,
}

/// One optimised spring.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpringChoice {
    /// The spring (stiffness, engagement).
    pub spring: Spring,
    /// Engagement and release as fractions of the cycle (clutched springs).
    pub t_on: Option<f64>,
    /// See `t_on`.
    pub t_off: Option<f64>,
}

/// Result of one spring case.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpringCase {
    /// `none`, `hip`, `knee` or `both`.
    pub case: String,
    /// Motor energy per cycle (J).
    pub energy_j: f64,
    /// Saving against no springs (%).
    pub saving_percent: f64,
    /// Peak |torque| (N·m).
    pub peak_torque_nm: f64,
    /// The springs.
    pub springs: Vec<SpringChoice>,
    /// For `both`: the energies reached from each start (they agree when the search is
    /// global).
    pub starts_energy_j: Vec<f64>,
}

/// How springs may engage in an optimisation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpringKind {
    /// One clutched window per cycle, released smoothly (thesis eq. 6.14) or exactly.
    Clutched {
        /// Smooth release sharpness (1/s), `None` for an exact step.
        smooth_per_s: Option<f64>,
    },
    /// Always engaged, rest angle optimised.
    Unclutched,
}

impl std::fmt::Display for SpringKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SpringKind::Clutched { smooth_per_s: Some(s) } => {
                write!(f, "clutched (released smoothly, sharpness {} /s)", crate::text::num(*s))
            }
            SpringKind::Clutched { smooth_per_s: None } => f.write_str("clutched (released at once)"),
            SpringKind::Unclutched => f.write_str("unclutched"),
        }
    }
}

impl SpringStudy {
    /// The study of a linkage with a mass model and a crank motion (no springs).
    pub fn of_linkage(
        p: &Prepared<'_>,
        mass: &MassModel,
        settings: &DynamicsSettings,
    ) -> Result<SpringStudy, DynamicsError> {
        let mut s = settings.clone();
        s.springs.clear();
        let cycle = inverse_dynamics(p, mass, &s)?;
        let lk = p.linkage();
        let n = cycle.samples.len();
        let no = lk.outputs.len();
        let mut theta = vec![Vec::with_capacity(n); no];
        let mut ratio = vec![Vec::with_capacity(n); no];
        let mut m = Motion::default();
        let mut prev: Option<Vec<f64>> = None;
        for (k, smp) in cycle.samples.iter().enumerate() {
            p.motion(smp.crank_rad, smp.crank_speed, 0.0, &mut m)
                .map_err(|f| p.describe(f, k as f64 / n as f64))?;
            let mut ang = vec![0.0; no];
            p.outputs(&m.pos, &mut ang);
            if let Some(pv) = &prev {
                for (v, &q) in ang.iter_mut().zip(pv) {
                    *v = crate::geom::unwrap_near(*v, q);
                }
            }
            let (mut rate, mut acc) = (vec![0.0; no], vec![0.0; no]);
            p.output_rates(&m, &mut rate, &mut acc);
            for o in 0..no {
                theta[o].push(ang[o]);
                ratio[o].push(if smp.crank_speed != 0.0 {
                    rate[o] / smp.crank_speed
                } else {
                    0.0
                });
            }
            prev = Some(ang);
        }
        Ok(SpringStudy {
            period_s: cycle.period_s,
            omega: cycle.samples.iter().map(|s| s.crank_speed).collect(),
            tau0: cycle.samples.iter().map(|s| s.torque_nm).collect(),
            outputs: lk.outputs.iter().map(|o| o.name.clone()).collect(),
            roles: Role::BOTH
                .into_iter()
                .filter_map(|r| lk.role_output(r).map(|n| (r, n.to_string())))
                .collect(),
            theta,
            ratio,
        })
    }

    /// Motor torque at each sample with `springs`.
    pub fn torque(&self, springs: &[Spring]) -> Vec<f64> {
        let mut tau = self.tau0.clone();
        for s in springs {
            let Some(o) = self.outputs.iter().position(|n| *n == s.output) else {
                continue;
            };
            let t = spring_torque_series(s, &self.theta[o], self.period_s);
            for k in 0..tau.len() {
                tau[k] -= t[k] * self.ratio[o][k];
            }
        }
        tau
    }

    /// Motor energy per cycle ∫|τω| dt (J) with `springs`.
    pub fn energy(&self, springs: &[Spring]) -> f64 {
        let dt = self.period_s / self.omega.len().max(1) as f64;
        self.torque(springs)
            .iter()
            .zip(&self.omega)
            .map(|(t, w)| (t * w).abs())
            .sum::<f64>()
            * dt
    }

    /// Motor energy per cycle (J) for the thesis's four spring cases made of `springs`:
    /// none, the hip's alone, the knee's alone, and all of them (the cases of thesis
    /// Table 7.4). The app's energy tab and `exolink dynamics` both show these.
    pub fn energy_cases(&self, springs: &[Spring]) -> Vec<(String, f64)> {
        let only = |role: Role| -> Vec<Spring> {
            let name = self.role_output(role);
            springs
                .iter()
                .filter(|s| Some(s.output.as_str()) == name)
                .cloned()
                .collect()
        };
        vec![
            ("none".to_string(), self.energy(&[])),
            ("hip".to_string(), self.energy(&only(Role::Hip))),
            ("knee".to_string(), self.energy(&only(Role::Knee))),
            ("both".to_string(), self.energy(springs)),
        ]
    }

    /// The output that drives `role`, if the study's linkage drives that joint.
    pub fn role_output(&self, role: Role) -> Option<&str> {
        self.roles.iter().find(|(r, _)| *r == role).map(|(_, n)| n.as_str())
    }

    /// The role the output named `name` drives, if any.
    pub fn role_of(&self, name: &str) -> Option<Role> {
        self.roles.iter().find(|(_, n)| n == name).map(|(r, _)| *r)
    }

    /// The outputs that drive `roles`, in order; an error names a joint the linkage
    /// does not drive.
    pub fn role_outputs(&self, roles: &[Role]) -> Result<Vec<&str>, DynamicsError> {
        roles
            .iter()
            .map(|&r| {
                self.role_output(r).ok_or_else(|| {
                    DynamicsError::Settings(format!(
                        "the linkage drives no {} (its leg roles name no {0} output)",
                        r.name()
                    ))
                })
            })
            .collect()
    }

    /// The best spring on output `o` given a fixed background torque `base` (N·m):
    /// exhaustive over engagement windows on a grid of `grid` steps per cycle, then
    /// refined on the sample grid; the stiffness for each window is the exact
    /// minimiser (a weighted median, E being convex and piecewise linear in k).
    pub(super) fn best_single(
        &self,
        o: usize,
        base: &[f64],
        kind: SpringKind,
        geometry: SpringGeometry,
        k_max: f64,
        grid: usize,
    ) -> (Spring, f64, Option<(f64, f64)>) {
        let n = self.omega.len();
        let dt = self.period_s / n as f64;
        let w: Vec<f64> = self.omega.iter().map(|x| x.abs() * dt).collect();
        let name = self.outputs[o].clone();
        // E(k) = Σ w_i |base_i + k·h_i| with h_i the torque change per unit stiffness.
        let solve = |h: &[f64], step: usize| -> (f64, f64) {
            let mut pts: Vec<(f64, f64)> = Vec::new();
            for i in (0..n).step_by(step) {
                if h[i] != 0.0 {
                    pts.push((-base[i] / h[i], w[i] * h[i].abs()));
                }
            }
            let k = weighted_median(&mut pts).clamp(0.0, k_max);
            let e: f64 = (0..n)
                .step_by(step)
                .map(|i| w[i] * (base[i] + k * h[i]).abs())
                .sum::<f64>()
                * step as f64;
            (k, e)
        };
        // Torque change per unit stiffness, at every `step`-th sample (others 0).
        let h_step = |sp: &Spring, step: usize| -> Vec<f64> {
            let unit = Spring {
                k_nm_per_rad: 1.0,
                ..sp.clone()
            };
            let mut h = vec![0.0; n];
            for i in (0..n).step_by(step) {
                h[i] = -spring_torque_at(&unit, &self.theta[o], self.period_s, i) * self.ratio[o][i];
            }
            h
        };
        let h_for = |sp: &Spring| h_step(sp, 1);
        match kind {
            SpringKind::Unclutched => {
                let (lo, hi) = self.theta[o]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| (a.min(t), b.max(t)));
                let mut best = (f64::INFINITY, 0.0, lo);
                for g in 0..=grid {
                    let rest = lo + (hi - lo) * g as f64 / grid as f64;
                    let sp = Spring {
                        output: name.clone(),
                        k_nm_per_rad: 1.0,
                        engagement: Engagement::Unclutched { rest_rad: rest },
                        geometry,
                    };
                    let (k, e) = solve(&h_for(&sp), 1);
                    if e < best.0 {
                        best = (e, k, rest);
                    }
                }
                (
                    Spring {
                        output: name,
                        k_nm_per_rad: best.1,
                        engagement: Engagement::Unclutched { rest_rad: best.2 },
                        geometry,
                    },
                    best.0,
                    None,
                )
            }
            SpringKind::Clutched { smooth_per_s } => {
                let make = |on: f64, off: f64| Spring {
                    output: name.clone(),
                    k_nm_per_rad: 1.0,
                    engagement: Engagement::Clutched {
                        windows: vec![(on, off)],
                        smooth_per_s,
                    },
                    geometry,
                };
                let coarse = (n / grid).max(1);
                let mut best = (f64::INFINITY, 0.0, 0usize, 1usize);
                for a in 0..grid {
                    for len in 1..grid {
                        let (on, off) = (a as f64 / grid as f64, ((a + len) % grid) as f64 / grid as f64);
                        let (k, e) = solve(&h_step(&make(on, off), coarse), coarse);
                        if e < best.0 {
                            // The grid step's sample on the full grid (rounded).
                            let on_i = (a * n + grid / 2) / grid % n;
                            let len_i = ((len * n + grid / 2) / grid).clamp(1, n - 1);
                            best = (e, k, on_i, len_i);
                        }
                    }
                }
                // Refine on the sample grid: pattern search over (on, length).
                let (mut on_i, mut len_i) = (best.2, best.3);
                let eval = |on_i: usize, len_i: usize| {
                    let (on, off) = (on_i as f64 / n as f64, ((on_i + len_i) % n) as f64 / n as f64);
                    solve(&h_for(&make(on, off)), 1)
                };
                let (mut k_best, mut e_best) = eval(on_i, len_i);
                let mut step = (n / grid).max(1);
                while step >= 1 {
                    let mut moved = false;
                    for (d_on, d_len) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)] {
                        let no = (on_i as i64 + d_on * step as i64).rem_euclid(n as i64) as usize;
                        let nl = len_i as i64 + d_len * step as i64;
                        if nl < 1 || nl >= n as i64 {
                            continue;
                        }
                        let (k, e) = eval(no, nl as usize);
                        if e < e_best - 1e-15 {
                            (on_i, len_i, k_best, e_best) = (no, nl as usize, k, e);
                            moved = true;
                        }
                    }
                    if !moved {
                        step /= 2;
                    }
                }
                let (on, off) = (on_i as f64 / n as f64, ((on_i + len_i) % n) as f64 / n as f64);
                let mut sp = make(on, off);
                sp.k_nm_per_rad = k_best;
                (sp, e_best, Some((on, off)))
            }
        }
    }

    /// Optimises springs on `outputs` (empty: no springs) for minimum motor energy.
    /// One spring: exhaustive window search with exact stiffness. Several: block
    /// coordinate descent, each block that exhaustive search, from several starts; the
    /// energies from every start are reported.
    pub fn optimise(
        &self,
        case: &str,
        outputs: &[&str],
        kind: SpringKind,
        k_max: f64,
    ) -> Result<SpringCase, DynamicsError> {
        self.optimise_with(case, outputs, kind, &|_| SpringGeometry::Torsional, k_max)
    }

    /// [`SpringStudy::optimise`] with each output's spring geometry (e.g. the thesis's
    /// strap-on linear springs, [`SpringGeometry::THESIS_HIP`]). An output named twice
    /// gets two springs (two engagement windows per cycle).
    pub fn optimise_with(
        &self,
        case: &str,
        outputs: &[&str],
        kind: SpringKind,
        geometry: &dyn Fn(&str) -> SpringGeometry,
        k_max: f64,
    ) -> Result<SpringCase, DynamicsError> {
        if !(k_max.is_finite() && k_max > 0.0) {
            return Err(DynamicsError::Settings(format!(
                "largest stiffness must be positive, got {}",
                crate::text::num(k_max)
            )));
        }
        let idx: Vec<usize> = outputs
            .iter()
            .map(|n| {
                self.outputs
                    .iter()
                    .position(|o| o == n)
                    .ok_or_else(|| DynamicsError::Settings(format!("no output `{n}`")))
            })
            .collect::<Result<_, _>>()?;
        let e0 = self.energy(&[]);
        let grid = 90;
        let finish = |springs: Vec<Spring>, starts: Vec<f64>| {
            let tau = self.torque(&springs);
            let e = self.energy(&springs);
            SpringCase {
                case: case.into(),
                energy_j: e,
                saving_percent: if e0 > 0.0 { 100.0 * (e0 - e) / e0 } else { 0.0 },
                peak_torque_nm: tau.iter().map(|t| t.abs()).fold(0.0, f64::max),
                springs: springs
                    .into_iter()
                    .map(|s| {
                        let (t_on, t_off) = match &s.engagement {
                            Engagement::Clutched { windows, .. } => (Some(windows[0].0), Some(windows[0].1)),
                            Engagement::Unclutched { .. } => (None, None),
                        };
                        SpringChoice { spring: s, t_on, t_off }
                    })
                    .collect(),
                starts_energy_j: starts,
            }
        };
        match idx.len() {
            0 => Ok(finish(Vec::new(), Vec::new())),
            1 => {
                let (s, _, _) = self.best_single(idx[0], &self.tau0, kind, geometry(outputs[0]), k_max, grid);
                Ok(finish(vec![s], Vec::new()))
            }
            _ => {
                // Starts: each spring alone first, in each order, and no springs.
                let mut results: Vec<(f64, Vec<Spring>)> = Vec::new();
                let orders: Vec<Vec<usize>> = vec![(0..idx.len()).collect(), (0..idx.len()).rev().collect()];
                for order in orders {
                    let mut springs: Vec<Option<Spring>> = vec![None; idx.len()];
                    let mut last = f64::INFINITY;
                    for _round in 0..8 {
                        for &b in &order {
                            let others: Vec<Spring> = springs
                                .iter()
                                .enumerate()
                                .filter(|(i, _)| *i != b)
                                .filter_map(|(_, s)| s.clone())
                                .collect();
                            let base = self.torque(&others);
                            let (s, _, _) = self.best_single(idx[b], &base, kind, geometry(outputs[b]), k_max, grid);
                            springs[b] = Some(s);
                        }
                        let all: Vec<Spring> = springs.iter().flatten().cloned().collect();
                        let e = self.energy(&all);
                        if e >= last - 1e-9 * last.abs() {
                            break;
                        }
                        last = e;
                    }
                    let all: Vec<Spring> = springs.into_iter().flatten().collect();
                    results.push((self.energy(&all), all));
                }
                let starts = results.iter().map(|r| r.0).collect();
                let best = results
                    .into_iter()
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|r| r.1)
                    .unwrap_or_default();
                Ok(finish(best, starts))
            }
        }
    }
}

/// Weighted median of (value, weight ≥ 0) pairs: a minimiser of Σ wᵢ|k − vᵢ|.
pub(super) fn weighted_median(pts: &mut [(f64, f64)]) -> f64 {
    if pts.is_empty() {
        return 0.0;
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = pts.iter().map(|p| p.1).sum();
    let mut acc = 0.0;
    for p in pts.iter() {
        acc += p.1;
        if acc >= 0.5 * total {
            return p.0;
        }
    }
    pts[pts.len() - 1].0
}

/// The four thesis cases (none, hip, knee, both) with clutched springs.
pub fn thesis_cases(study: &SpringStudy, kind: SpringKind, k_max: f64) -> Result<Vec<SpringCase>, DynamicsError> {
    thesis_cases_with(study, kind, &|_| SpringGeometry::Torsional, k_max)
}

/// [`thesis_cases`] with each output's spring geometry.
pub fn thesis_cases_with(
    study: &SpringStudy,
    kind: SpringKind,
    geometry: &dyn Fn(&str) -> SpringGeometry,
    k_max: f64,
) -> Result<Vec<SpringCase>, DynamicsError> {
    let mut out = Vec::new();
    for (case, roles) in [
        ("none", &[][..]),
        ("hip", &[Role::Hip][..]),
        ("knee", &[Role::Knee][..]),
        ("both", &Role::BOTH[..]),
    ] {
        out.push(study.optimise_with(case, &study.role_outputs(roles)?, kind, geometry, k_max)?);
    }
    Ok(out)
}
