//! Predictive dynamics (thesis Chapters 6–7): the crank's motion as a clamped B-spline
//! of degree 4 with 21 control points, spring parameters alongside, motor energy as the
//! objective, solved by SQP (the `slsqp` crate) with multistart.
//!
//! A one-degree-of-freedom linkage's motor torque is exactly
//! τ = M(φ)·φ̈ + ½·M′(φ)·φ̇² + V′(φ) − Σ_s T_s·dθ_s/dφ, with M the generalised inertia and V
//! the potential energy, both read off the kinematics at φ ([`reduced_at`]); tests check
//! it against the Newton–Euler solution. With the thesis's equality constraints (the
//! crank at its constant-speed angle at every reference time) the spline is that motion
//! and PD reproduces inverse dynamics; [`PdSettings::timing_tolerance`] relaxes them to a
//! window on the hip/knee timing so a variable-speed motor profile can save energy.

use crate::dynamics::{DynamicsError, GRAVITY, MassModel, NORMAL_CYCLE_S};
use crate::linkage::kinematics::{Motion, Prepared};
use serde::Serialize;
use std::f64::consts::TAU;
use std::sync::atomic::{AtomicBool, Ordering};

/// A clamped B-spline basis on [t0, t1] with uniform interior knots.
#[derive(Clone, Debug, PartialEq)]
pub struct BSpline {
    /// Degree.
    pub degree: usize,
    /// Knot vector (length n + degree + 1).
    pub knots: Vec<f64>,
    /// Number of control points.
    pub n: usize,
}

impl BSpline {
    /// `n` control points, degree `p`, clamped, uniform interior knots on [t0, t1].
    pub fn clamped_uniform(n: usize, p: usize, t0: f64, t1: f64) -> BSpline {
        // Degree at least 1 and one more control point than the degree.
        let p = p.max(1);
        let n = n.max(p + 1);
        let inner = n.saturating_sub(p + 1);
        let mut knots = vec![t0; p + 1];
        for i in 1..=inner {
            knots.push(t0 + (t1 - t0) * i as f64 / (inner + 1) as f64);
        }
        knots.extend(std::iter::repeat_n(t1, p + 1));
        BSpline { degree: p, knots, n }
    }

    /// Values, first and second derivatives of every basis function at `t` (Cox–de
    /// Boor recursion, derivatives from the lower-degree functions).
    pub fn basis(&self, t: f64) -> Vec<[f64; 3]> {
        let (p, u) = (self.degree, &self.knots);
        let m = u.len() - 1;
        let t = t.clamp(u[0], u[m]);
        // Degree-0 functions; the last non-empty span is closed at t1.
        let last = (0..m).rev().find(|&i| u[i] < u[i + 1]).unwrap_or(0);
        let mut table: Vec<Vec<f64>> = Vec::with_capacity(p + 1);
        table.push(
            (0..m)
                .map(|i| {
                    let inside = u[i] <= t && t < u[i + 1];
                    if inside || (i == last && t == u[m]) { 1.0 } else { 0.0 }
                })
                .collect(),
        );
        let frac = |a: f64, b: f64| if b != 0.0 { a / b } else { 0.0 };
        for k in 1..=p {
            let prev = &table[k - 1];
            let row: Vec<f64> = (0..m - k)
                .map(|i| {
                    frac(t - u[i], u[i + k] - u[i]) * prev[i]
                        + frac(u[i + k + 1] - t, u[i + k + 1] - u[i + 1]) * prev[i + 1]
                })
                .collect();
            table.push(row);
        }
        // d/dt N_{i,k} = k/(u_{i+k}−u_i)·N_{i,k−1} − k/(u_{i+k+1}−u_{i+1})·N_{i+1,k−1}.
        let der = |lower: &[f64], k: usize, i: usize| {
            let kf = k as f64;
            frac(kf, u[i + k] - u[i]) * lower[i] - frac(kf, u[i + k + 1] - u[i + 1]) * lower[i + 1]
        };
        let d1_lower: Vec<f64> = (0..m - (p - 1))
            .map(|i| if p >= 2 { der(&table[p - 2], p - 1, i) } else { 0.0 })
            .collect();
        (0..self.n)
            .map(|i| {
                let v = table[p][i];
                let d1 = der(&table[p - 1], p, i);
                let d2 = if p >= 2 { der(&d1_lower, p, i) } else { 0.0 };
                [v, d1, d2]
            })
            .collect()
    }

    /// Value, first and second derivative of the spline with control points `q` at `t`.
    pub fn eval(&self, q: &[f64], t: f64) -> [f64; 3] {
        let b = self.basis(t);
        let mut out = [0.0; 3];
        for (bi, qi) in b.iter().zip(q) {
            for d in 0..3 {
                out[d] += bi[d] * qi;
            }
        }
        out
    }

    /// Greville abscissae: control points there reproduce a linear function exactly.
    pub fn greville(&self) -> Vec<f64> {
        (0..self.n)
            .map(|i| self.knots[i + 1..=i + self.degree].iter().sum::<f64>() / self.degree as f64)
            .collect()
    }
}

/// Generalised inertia M (kg·m²), its derivative dM/dφ and dV/dφ (N·m) of a
/// one-degree-of-freedom linkage at crank angle φ, and each output's angle and dθ/dφ.
#[derive(Clone, Debug, PartialEq)]
pub struct Reduced {
    /// M(φ).
    pub m: f64,
    /// dM/dφ.
    pub dm: f64,
    /// dV/dφ (gravity).
    pub dv: f64,
    /// Output angles (rad).
    pub theta: Vec<f64>,
    /// dθ/dφ per output.
    pub ratio: Vec<f64>,
}

/// [`Reduced`] at crank angle `phi`: from one kinematic solve with unit crank speed, so
/// joint velocities are d/dφ and accelerations d²/dφ².
pub fn reduced_at(p: &Prepared<'_>, mass: &MassModel, phi: f64, motion: &mut Motion) -> Result<Reduced, DynamicsError> {
    let lk = p.linkage();
    p.motion(phi, 1.0, 0.0, motion)
        .map_err(|f| p.describe(f, p.phase_of(phi)))?;
    let (mut m, mut dm, mut dv) = (0.0, 0.0, 0.0);
    for e in &mass.elements {
        let (pf, pt) = (1e-3 * motion.pos[e.com.from], 1e-3 * motion.pos[e.com.toward]);
        let d = pt - pf;
        let u = (1.0 / d.norm()) * d;
        let r = e.com.r_m * u.rotate_cs(e.com.gamma_rad.cos(), e.com.gamma_rad.sin());
        let (w, al) = (motion.omega[e.link], motion.alpha[e.link]);
        let v = 1e-3 * motion.vel[e.com.from] + w * r.perp();
        let a = 1e-3 * motion.acc[e.com.from] + al * r.perp() - (w * w) * r;
        m += e.mass_kg * v.norm2() + e.inertia_kgm2 * w * w;
        dm += 2.0 * (e.mass_kg * v.dot(a) + e.inertia_kgm2 * w * al);
        dv += e.mass_kg * GRAVITY * v.y;
    }
    let no = lk.outputs.len();
    let mut theta = vec![0.0; no];
    p.outputs(&motion.pos, &mut theta);
    let (mut ratio, mut acc) = (vec![0.0; no], vec![0.0; no]);
    p.output_rates(motion, &mut ratio, &mut acc);
    Ok(Reduced {
        m,
        dm,
        dv,
        theta,
        ratio,
    })
}

/// Settings of a predictive-dynamics solve.
#[derive(Clone, Debug, PartialEq)]
pub struct PdSettings {
    /// Speed as a fraction of normal walking.
    pub speed_fraction: f64,
    /// B-spline control points (thesis: 21).
    pub control_points: usize,
    /// Time samples for the energy integral.
    pub samples: usize,
    /// Outputs carrying a clutched torsional spring (thesis cases: none, hip, knee, both).
    pub springs: Vec<String>,
    /// Largest stiffness (N·m/rad), eq. 7.12.
    pub k_max: f64,
    /// `None`: the thesis's equality constraints (crank at its constant-speed angle at
    /// every reference time). `Some(δ)`: the linkage may run ahead or behind the
    /// reference timing by up to δ (fraction of the cycle) at each reference time.
    pub timing_tolerance: Option<f64>,
    /// Multistart count.
    pub starts: usize,
    /// Evaluations per SQP run.
    pub max_evaluations: usize,
    /// Seed of the starts.
    pub seed: u64,
    /// Extra starts for the spring parameters: [t_on, t_off, k] per spring, e.g. the
    /// single-spring optima when solving for both.
    pub spring_starts: Vec<Vec<f64>>,
}

impl Default for PdSettings {
    fn default() -> Self {
        Self {
            speed_fraction: crate::dynamics::DEFAULT_SPEED_FRACTION,
            control_points: 21,
            samples: 240,
            springs: Vec::new(),
            k_max: 100.0,
            timing_tolerance: None,
            starts: 6,
            max_evaluations: 400,
            seed: 1,
            spring_starts: Vec::new(),
        }
    }
}

/// A PD result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PdResult {
    /// Motor energy per cycle ∫|τφ̇| dt (J), exact |·| at the solution.
    pub energy_j: f64,
    /// Crank B-spline control points (rad).
    pub control_points: Vec<f64>,
    /// Per spring: (output, t_on, t_off as fractions of the cycle, k N·m/rad).
    pub springs: Vec<(String, f64, f64, f64)>,
    /// Energies reached from each start (J).
    pub starts_energy_j: Vec<f64>,
    /// Largest timing error of the outputs against the reference (fraction of cycle).
    pub max_timing_error: f64,
    /// (t, φ, φ̇, τ) at the samples.
    pub trajectory: Vec<[f64; 4]>,
}

/// Everything one evaluation needs.
struct Pd<'a> {
    p: &'a Prepared<'a>,
    mass: &'a MassModel,
    spline: BSpline,
    period: f64,
    times: Vec<f64>,
    basis: Vec<Vec<[f64; 3]>>,
    q0: Vec<f64>,
    null: Vec<Vec<f64>>,
    spring_out: Vec<usize>,
}

impl Pd<'_> {
    fn control_points(&self, z: &[f64]) -> Vec<f64> {
        let mut q = self.q0.clone();
        for (zk, nk) in z.iter().zip(&self.null) {
            for (qi, ni) in q.iter_mut().zip(nk) {
                *qi += zk * ni;
            }
        }
        q
    }

    /// Motor power at each sample and the torque, for control points `q` and spring
    /// parameters `sp` = [t_on, t_off, k] per spring (times as cycle fractions).
    fn powers(&self, q: &[f64], sp: &[f64]) -> Result<Vec<(f64, f64, f64, f64)>, DynamicsError> {
        let mut motion = Motion::default();
        let mut out = Vec::with_capacity(self.times.len());
        // Output angles at each spring's engagement.
        let mut theta_on = Vec::with_capacity(self.spring_out.len());
        for (s, &o) in self.spring_out.iter().enumerate() {
            let t_on = sp[3 * s] * self.period;
            let [phi, _, _] = self.spline.eval(q, t_on);
            theta_on.push(reduced_at(self.p, self.mass, phi, &mut motion)?.theta[o]);
        }
        let mut prev: Option<Vec<f64>> = None;
        for (k, &t) in self.times.iter().enumerate() {
            let b = &self.basis[k];
            let (mut phi, mut w, mut a) = (0.0, 0.0, 0.0);
            for (bi, qi) in b.iter().zip(q) {
                phi += bi[0] * qi;
                w += bi[1] * qi;
                a += bi[2] * qi;
            }
            let mut r = reduced_at(self.p, self.mass, phi, &mut motion)?;
            if let Some(pv) = &prev {
                for (v, &q) in r.theta.iter_mut().zip(pv) {
                    *v = crate::geom::unwrap_near(*v, q);
                }
            }
            let mut tau = r.m * a + 0.5 * r.dm * w * w + r.dv;
            for (s, &o) in self.spring_out.iter().enumerate() {
                let (on, off, kk) = (sp[3 * s] * self.period, sp[3 * s + 1] * self.period, sp[3 * s + 2]);
                if t >= on {
                    let gate = 1.0 / (1.0 + (crate::dynamics::THESIS_RELEASE_SHARPNESS * (t - off)).exp());
                    let torque = -kk * (r.theta[o] - crate::geom::unwrap_near(theta_on[s], r.theta[o])) * gate;
                    tau -= torque * r.ratio[o];
                }
            }
            prev = Some(r.theta.clone());
            out.push((t, phi, w, tau));
        }
        Ok(out)
    }

    /// Trapezoid weights of the samples.
    fn weight(&self, k: usize) -> f64 {
        let n = self.times.len();
        let dt = self.period / (n - 1) as f64;
        if k == 0 || k == n - 1 { 0.5 * dt } else { dt }
    }

    fn energy(&self, q: &[f64], sp: &[f64], eps: f64) -> f64 {
        match self.powers(q, sp) {
            Ok(ps) => ps
                .iter()
                .enumerate()
                .map(|(k, &(_, _, w, tau))| self.weight(k) * ((tau * w).powi(2) + eps * eps).sqrt())
                .sum(),
            Err(_) => 1e9,
        }
    }
}

/// An SQP inequality constraint c(x) ≤ 0 with its gradient.
type Constraint<'a> = Box<dyn Fn(&[f64], Option<&mut [f64]>, &mut ()) -> f64 + 'a>;

/// Orthonormal basis of the null space of the rows `a` (each of length n).
fn null_space(a: &[Vec<f64>], n: usize) -> Vec<Vec<f64>> {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for r in a {
        let mut v = r.clone();
        for b in &rows {
            let d: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
            for (x, y) in v.iter_mut().zip(b) {
                *x -= d * y;
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 1e-10 {
            rows.push(v.iter().map(|x| x / norm).collect());
        }
    }
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for i in 0..n {
        let mut v = vec![0.0; n];
        v[i] = 1.0;
        for b in rows.iter().chain(basis.iter()) {
            let d: f64 = v.iter().zip(b).map(|(x, y)| x * y).sum();
            for (x, y) in v.iter_mut().zip(b) {
                *x -= d * y;
            }
        }
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm > 1e-8 {
            basis.push(v.iter().map(|x| x / norm).collect());
        }
    }
    basis
}

/// Solves the PD problem for `p` with `mass`.
pub fn predictive_dynamics(
    p: &Prepared<'_>,
    mass: &MassModel,
    settings: &PdSettings,
) -> Result<PdResult, DynamicsError> {
    predictive_dynamics_until(p, mass, settings, &AtomicBool::new(false))
}

/// [`predictive_dynamics`] that stops when `cancel` is set: each start's SQP then runs
/// out on evaluations that cost nothing, no further start begins, and the result is
/// [`DynamicsError::Cancelled`].
pub fn predictive_dynamics_until(
    p: &Prepared<'_>,
    mass: &MassModel,
    settings: &PdSettings,
    cancel: &AtomicBool,
) -> Result<PdResult, DynamicsError> {
    let cancelled = || cancel.load(Ordering::Relaxed);
    crate::dynamics::check_speed_fraction(settings.speed_fraction)?;
    if settings.control_points < 6 || settings.samples < 20 {
        return Err(DynamicsError::Settings(
            "at least 6 control points and 20 samples".into(),
        ));
    }
    let (pd, timing) = Pd::new(p, mass, settings)?;
    let nz = pd.null.len();
    let ns = pd.spring_out.len();
    // Smoothing of |P| (W): small against the power scale.
    let p_scale = pd
        .powers(&pd.q0, &vec![0.0; 3 * ns])?
        .iter()
        .map(|x| (x.3 * x.2).abs())
        .fold(0.0, f64::max)
        .max(1e-6);
    let eps = 1e-3 * p_scale;
    let objective = |x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
        if cancelled() {
            if let Some(g) = grad {
                g.fill(0.0);
            }
            return f64::INFINITY;
        }
        let (z, sp) = x.split_at(nz);
        let f = pd.energy(&pd.control_points(z), sp, eps);
        if let Some(g) = grad {
            // Forward differences (the model is cheap: one kinematic solve per sample).
            for i in 0..x.len() {
                let h = if i < nz { 1e-6 } else { 1e-6 * (1.0 + x[i].abs()) };
                let mut xp = x.to_vec();
                xp[i] += h;
                let (zp, spp) = xp.split_at(nz);
                g[i] = (pd.energy(&pd.control_points(zp), spp, eps) - f) / h;
            }
        }
        f
    };
    let cons = constraints(&pd, &timing, settings);
    let mut bounds = vec![(-4.0, 4.0); nz];
    for _ in 0..ns {
        bounds.extend([(0.0, 1.0), (0.0, 1.0), (0.0, settings.k_max)]);
    }
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut starts_energy = Vec::new();
    for x0 in starts(&pd, mass, settings, cancel)? {
        if cancelled() {
            return Err(DynamicsError::Cancelled);
        }
        let stop = slsqp::StopTols {
            ftol_rel: 1e-10,
            ..slsqp::StopTols::default()
        };
        let res = slsqp::minimize(objective, &x0, &bounds, &cons, (), settings.max_evaluations, Some(stop));
        let (x, _) = match res {
            Ok((_, x, f)) => (x, f),
            Err((_, x, f)) => (x, f),
        };
        // Exact energy (no smoothing) of a point that satisfies the constraints.
        let feasible = cons.iter().all(|c| c(&x, None, &mut ()) <= 1e-6);
        let (z, sp) = x.split_at(nz);
        let e = if feasible {
            pd.energy(&pd.control_points(z), sp, 0.0)
        } else {
            f64::INFINITY
        };
        starts_energy.push(e);
        if best.as_ref().is_none_or(|b| e < b.0) {
            best = Some((e, x));
        }
    }
    if cancelled() {
        return Err(DynamicsError::Cancelled);
    }
    let (energy, x) = best.ok_or_else(|| DynamicsError::Settings("no start".into()))?;
    if !energy.is_finite() {
        return Err(DynamicsError::Settings("no start satisfied the constraints".into()));
    }
    pd.result(&timing, settings, energy, &x, starts_energy)
}

/// The reference timing a motion is held to: the constant-speed crank angle at each
/// reference time.
struct Timing {
    beta: f64,
    omega: f64,
    ref_times: Vec<f64>,
}

impl Timing {
    /// The constant-speed crank angle at `t` (rad).
    fn reference(&self, t: f64) -> f64 {
        self.beta + self.omega * t
    }
}

impl<'a> Pd<'a> {
    /// The problem for `p`: the spline, its null space under the timing equalities
    /// (every reference time, or only periodicity with a timing tolerance), the samples.
    fn new(p: &'a Prepared<'a>, mass: &'a MassModel, settings: &PdSettings) -> Result<(Self, Timing), DynamicsError> {
        let lk = p.linkage();
        let spring_out = crate::dynamics::output_indices(lk, settings.springs.iter().map(String::as_str))?;
        let period = NORMAL_CYCLE_S / settings.speed_fraction;
        let spline = BSpline::clamped_uniform(settings.control_points, 4, 0.0, period);
        let n = spline.n;
        let beta = p.crank_angle(0.0);
        let omega = -TAU / period;
        let reference = |t: f64| beta + omega * t;
        // The constant-speed motion: control points at the Greville abscissae.
        let q0: Vec<f64> = spline.greville().iter().map(|&t| reference(t)).collect();
        let ref_times: Vec<f64> = (0..=20).map(|i| period * i as f64 / 20.0).collect();
        let rows = |t: f64, d: usize| -> Vec<f64> { spline.basis(t).iter().map(|b| b[d]).collect() };
        let equalities: Vec<Vec<f64>> = match settings.timing_tolerance {
            None => ref_times.iter().map(|&t| rows(t, 0)).collect(),
            Some(_) => {
                let (a0, a1) = (rows(0.0, 0), rows(period, 0));
                let (v0, v1) = (rows(0.0, 1), rows(period, 1));
                let (c0, c1) = (rows(0.0, 2), rows(period, 2));
                vec![
                    a0,
                    a1,
                    v0.iter().zip(&v1).map(|(x, y)| x - y).collect(),
                    c0.iter().zip(&c1).map(|(x, y)| x - y).collect(),
                ]
            }
        };
        let null = null_space(&equalities, n);
        let times: Vec<f64> = (0..settings.samples)
            .map(|k| period * k as f64 / (settings.samples - 1) as f64)
            .collect();
        let basis: Vec<Vec<[f64; 3]>> = times.iter().map(|&t| spline.basis(t)).collect();
        let pd = Pd {
            p,
            mass,
            spline: spline.clone(),
            period,
            times,
            basis,
            q0,
            null,
            spring_out,
        };
        let timing = Timing { beta, omega, ref_times };
        Ok((pd, timing))
    }

    /// The result at the best point `x`: its trajectory and timing error.
    fn result(
        &self,
        timing: &Timing,
        settings: &PdSettings,
        energy: f64,
        x: &[f64],
        starts_energy: Vec<f64>,
    ) -> Result<PdResult, DynamicsError> {
        let (z, sp) = x.split_at(self.null.len());
        let q = self.control_points(z);
        let traj = self.powers(&q, sp)?;
        let max_timing_error = timing
            .ref_times
            .iter()
            .map(|&t| ((self.spline.eval(&q, t)[0] - timing.reference(t)) / TAU).abs())
            .fold(0.0, f64::max);
        Ok(PdResult {
            energy_j: energy,
            control_points: q,
            springs: settings
                .springs
                .iter()
                .enumerate()
                .map(|(s, n)| (n.clone(), sp[3 * s], sp[3 * s + 1], sp[3 * s + 2]))
                .collect(),
            starts_energy_j: starts_energy,
            max_timing_error,
            trajectory: traj.iter().map(|&(t, phi, w, tau)| [t, phi, w, tau]).collect(),
        })
    }
}

/// The inequalities c(x) ≤ 0: each spring's window (eq. 7.11) and, with a timing
/// tolerance, the timing window at each reference time and a crank that keeps turning.
fn constraints<'a>(pd: &'a Pd<'a>, timing: &Timing, settings: &PdSettings) -> Vec<Constraint<'a>> {
    let (nz, ns, omega) = (pd.null.len(), pd.spring_out.len(), timing.omega);
    let ref_times = &timing.ref_times;
    let reference = |t: f64| timing.reference(t);
    let rows = |t: f64, d: usize| -> Vec<f64> { pd.spline.basis(t).iter().map(|b| b[d]).collect() };
    let mut cons: Vec<Constraint<'_>> = Vec::new();
    for s in 0..ns {
        // t_on ≤ t_off − 1 % (eq. 7.11).
        cons.push(Box::new(move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
            if let Some(g) = g {
                g.fill(0.0);
                g[nz + 3 * s] = 1.0;
                g[nz + 3 * s + 1] = -1.0;
            }
            x[nz + 3 * s] - x[nz + 3 * s + 1] + 0.01
        }));
    }
    if let Some(delta) = settings.timing_tolerance {
        let window = TAU * delta;
        for &t in &ref_times[1..ref_times.len() - 1] {
            let r = rows(t, 0);
            let nr: Vec<f64> = pd
                .null
                .iter()
                .map(|nk| nk.iter().zip(&r).map(|(a, b)| a * b).sum())
                .collect();
            let base: f64 = pd.q0.iter().zip(&r).map(|(a, b)| a * b).sum::<f64>() - reference(t);
            for sign in [1.0, -1.0] {
                let nr = nr.clone();
                cons.push(Box::new(move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                    if let Some(g) = g {
                        g.fill(0.0);
                        for k in 0..nz {
                            g[k] = sign * nr[k];
                        }
                    }
                    sign * (base + (0..nz).map(|k| nr[k] * x[k]).sum::<f64>()) - window
                }));
            }
        }
        // The crank keeps turning one way: φ̇ ≤ ω/4 at the samples (ω < 0).
        for k in (0..pd.times.len()).step_by(8) {
            let r: Vec<f64> = pd.basis[k].iter().map(|b| b[1]).collect();
            let nr: Vec<f64> = pd
                .null
                .iter()
                .map(|nk| nk.iter().zip(&r).map(|(a, b)| a * b).sum())
                .collect();
            let base: f64 = pd.q0.iter().zip(&r).map(|(a, b)| a * b).sum();
            cons.push(Box::new(move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                if let Some(g) = g {
                    g.fill(0.0);
                    g[..nz].copy_from_slice(&nr);
                }
                base + (0..nz).map(|k| nr[k] * x[k]).sum::<f64>() - 0.25 * omega
            }));
        }
    }
    cons
}

/// The starts: given spring parameters, each spring's own optimum combined (several
/// springs), the constant-speed motion with spread spring parameters.
fn starts(
    pd: &Pd<'_>,
    mass: &MassModel,
    settings: &PdSettings,
    cancel: &AtomicBool,
) -> Result<Vec<Vec<f64>>, DynamicsError> {
    let (nz, ns) = (pd.null.len(), pd.spring_out.len());
    let dim = nz + 3 * ns;
    let mut rng = crate::rng::Rng::new(settings.seed);
    // Several springs: each one's own optimum, combined, is a start too.
    let mut spring_starts = settings.spring_starts.clone();
    if ns >= 2 && spring_starts.is_empty() {
        let mut combined = Vec::with_capacity(3 * ns);
        for name in &settings.springs {
            let single = predictive_dynamics_until(
                pd.p,
                mass,
                &PdSettings {
                    springs: vec![name.clone()],
                    ..settings.clone()
                },
                cancel,
            )?;
            let (_, on, off, k) = &single.springs[0];
            combined.extend([*on, *off, *k]);
        }
        spring_starts.push(combined);
    }
    let given = spring_starts.iter().filter(|v| v.len() == 3 * ns);
    let mut x0s: Vec<Vec<f64>> = given
        .map(|v| {
            let mut x = vec![0.0; nz];
            x.extend(v);
            x
        })
        .collect();
    for s in 0..settings.starts.max(1) {
        let mut x0 = vec![0.0; dim];
        for j in 0..ns {
            let on = if s == 0 { 0.05 } else { 0.9 * rng.uniform() };
            let off = on + (0.98 - on) * (0.2 + 0.8 * rng.uniform());
            x0[nz + 3 * j] = on;
            x0[nz + 3 * j + 1] = off.min(0.99);
            x0[nz + 3 * j + 2] = if s == 0 { 10.0 } else { settings.k_max * rng.uniform() };
        }
        x0s.push(x0);
    }
    Ok(x0s)
}
