//! Inverse dynamics by Newton–Euler equations assembled from the topology.
//!
//! Every revolute pair (a joint shared by two bodies) carries an unknown reaction
//! force, the crank an unknown motor torque. Each moving link gives three equations
//! (force balance in x, y and moments about its frame origin), so a
//! one-degree-of-freedom linkage gives a square system (3n = 2j + 1), solved at each
//! instant by Gaussian elimination with partial pivoting — for any topology, not a
//! hand-written matrix. The pairs, and which links the outputs act on, depend on the
//! topology alone: a [`DynamicsPlan`] finds them once and serves every design of that
//! topology (co-design scores thousands).

use super::{
    CrankState, Cycle, DynSample, DynamicsError, DynamicsSettings, GRAVITY, MassElement, MassModel, OutputTrack,
    crank_samples, spring_torques,
};
use crate::geom::Vec2;
use crate::linkage::kinematics::{Motion, Prepared};
use crate::linkage::model::{Direction, JointId, LinkId, Linkage};
use nalgebra::{DMatrix, DVector};

/// A revolute pair: the joint and its two bodies (0 = the ground, 1 + link id); the
/// reaction is on the second body from the first.
type Pair = (JointId, usize, usize);

/// What inverse dynamics needs of a linkage's topology, found once and reused for
/// every design of that topology: its revolute pairs, its crank link and the links
/// each output measures and is measured from.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicsPlan {
    pairs: Vec<Pair>,
    crank_link: LinkId,
    /// Per output: the links of its measured direction and of its reference direction
    /// (`None` for the ground).
    output_links: Vec<[Option<LinkId>; 2]>,
    /// The topology the plan was made for: ground joints and each link's joints.
    topology: (Vec<JointId>, Vec<Vec<JointId>>),
}

impl DynamicsPlan {
    /// The plan of `lk`; an error when the equations cannot be square (the linkage is
    /// not one degree of freedom).
    pub fn new(lk: &Linkage) -> Result<DynamicsPlan, DynamicsError> {
        let bodies_of = |j: JointId| -> Vec<usize> {
            let ground = lk.ground_joints.contains(&j).then_some(0);
            let links = (0..lk.links.len())
                .filter(|&li| lk.links[li].joints.contains(&j))
                .map(|li| 1 + li);
            ground.into_iter().chain(links).collect()
        };
        let mut pairs = Vec::new();
        for j in 0..lk.joints.len() {
            let b = bodies_of(j);
            pairs.extend(b.iter().skip(1).map(|&other| (j, b[0], other)));
        }
        let unknowns = 2 * pairs.len() + 1;
        if unknowns != 3 * lk.links.len() {
            return Err(DynamicsError::MassModel(format!(
                "{unknowns} unknowns for {} equations: not a one-degree-of-freedom linkage",
                3 * lk.links.len()
            )));
        }
        let output_links = lk
            .outputs
            .iter()
            .map(|o| [link_of_direction(lk, o.direction), link_of_direction(lk, o.relative_to)])
            .collect();
        Ok(DynamicsPlan {
            pairs,
            crank_link: lk.crank().0,
            output_links,
            topology: topology(lk),
        })
    }

    /// Inverse dynamics over one cycle of the design `p` (whose linkage must be the
    /// plan's): motor torque, reactions and energies at every sample, with springs and
    /// friction.
    pub fn cycle(
        &self,
        p: &Prepared<'_>,
        mass: &MassModel,
        settings: &DynamicsSettings,
    ) -> Result<Cycle, DynamicsError> {
        let lk = p.linkage();
        let same = lk.ground_joints == self.topology.0
            && lk.links.len() == self.topology.1.len()
            && lk.links.iter().zip(&self.topology.1).all(|(l, j)| l.joints == *j);
        if !same {
            return Err(DynamicsError::Settings(
                "the dynamics plan was made for another linkage topology".into(),
            ));
        }
        check_mass(lk, mass)?;
        let out_index = spring_outputs(lk, settings)?;
        let (period, crank) = crank_samples(p, &settings.crank, settings.samples.max(8))?;
        let (motions, track) = track_cycle(p, &crank)?;
        let spring_tau = spring_torques(&settings.springs, &out_index, &track, period);
        let n = crank.len();
        let mut system = System::new(3 * lk.links.len());
        let mut samples = Vec::with_capacity(n);
        let mut springs: Vec<(usize, f64)> = Vec::with_capacity(out_index.len());
        for (k, m) in motions.iter().enumerate() {
            springs.clear();
            springs.extend(out_index.iter().enumerate().map(|(s, &o)| (o, spring_tau[s][k])));
            let (energy, spring_power) = self.assemble(&mut system, lk, m, mass, &springs, &track.rate[k]);
            let friction_power = self.friction(&mut system, m, settings);
            // Gait phase from the crank angle (differs from the time fraction when the
            // crank speed varies).
            let phase = p.phase_of(crank[k].0);
            let x = system.solve().ok_or(DynamicsError::Singular { phase })?;
            let (tau, omega) = (x[x.len() - 1], crank[k].1);
            samples.push(DynSample {
                time_s: period * k as f64 / n as f64,
                phase,
                crank_rad: crank[k].0,
                crank_speed: omega,
                torque_nm: tau,
                power_w: tau * omega,
                kinetic_j: energy.0,
                potential_j: energy.1,
                spring_power_w: spring_power,
                friction_power_w: friction_power,
                spring_torque_nm: springs.iter().map(|s| s.1).collect(),
                reactions_n: (0..self.pairs.len())
                    .map(|i| Vec2::new(x[2 * i], x[2 * i + 1]))
                    .collect(),
            });
        }
        let name = |b: usize| (b > 0).then(|| lk.links[b - 1].name.clone());
        Ok(Cycle {
            period_s: period,
            pairs: self
                .pairs
                .iter()
                .map(|&(j, b0, b1)| (lk.joints[j].clone(), name(b0), name(b1)))
                .collect(),
            samples,
        })
    }

    /// The equations at one instant `m`: the pairs' coefficients, the motor torque,
    /// inertia and gravity, and the springs (`(output, torque N·m)`, with the outputs'
    /// `rates`). Returns (kinetic, potential) energy (J) and the springs' power (W).
    fn assemble(
        &self,
        sys: &mut System,
        lk: &Linkage,
        m: &Motion,
        mass: &MassModel,
        springs: &[(usize, f64)],
        rates: &[f64],
    ) -> ((f64, f64), f64) {
        sys.a.fill(0.0);
        sys.b.fill(0.0);
        // SI positions; link L's equations are rows 3L (Fx), 3L+1 (Fy), 3L+2 (moment
        // about its frame origin O_L).
        let pos = |j: JointId| 1e-3 * m.pos[j];
        let origin = |l: usize| pos(lk.links[l].frame.0);
        for (pi, &(j, b0, b1)) in self.pairs.iter().enumerate() {
            let col = 2 * pi;
            // Force F on b1 from b0; −F on b0.
            for (body, sign) in [(b1, 1.0), (b0, -1.0)] {
                if body == 0 {
                    continue;
                }
                let l = body - 1;
                let r = pos(j) - origin(l);
                sys.a[(3 * l, col)] += sign;
                sys.a[(3 * l + 1, col + 1)] += sign;
                // r × F = r.x F.y − r.y F.x
                sys.a[(3 * l + 2, col)] += -sign * r.y;
                sys.a[(3 * l + 2, col + 1)] += sign * r.x;
            }
        }
        // Motor torque on the crank (reaction on the ground).
        let last = sys.a.ncols() - 1;
        sys.a[(3 * self.crank_link + 2, last)] = 1.0;
        let energy = inertia_and_gravity(sys, lk, m, mass);
        // Springs: torque T on the output's measured link, −T on its reference link.
        let mut power = 0.0;
        for &(o, t) in springs {
            power += t * rates[o];
            for (l, sign) in self.output_links[o].iter().zip([1.0, -1.0]) {
                if let Some(l) = *l {
                    sys.b[3 * l + 2] -= sign * t;
                }
            }
        }
        (energy, power)
    }

    /// Joint friction: a torque opposing each pair's relative rotation. Returns the power
    /// lost (W, ≥ 0).
    fn friction(&self, sys: &mut System, m: &Motion, settings: &DynamicsSettings) -> f64 {
        let fr = settings.friction;
        if fr.viscous_nms == 0.0 && fr.coulomb_nm == 0.0 {
            return 0.0;
        }
        let w = |b: usize| if b == 0 { 0.0 } else { m.omega[b - 1] };
        let mut lost = 0.0;
        for &(_, b0, b1) in &self.pairs {
            let rel = w(b1) - w(b0);
            let t = -(fr.viscous_nms * rel + fr.coulomb_nm * (rel / 1e-3).tanh());
            lost -= t * rel;
            if b1 != 0 {
                sys.b[3 * (b1 - 1) + 2] -= t;
            }
            if b0 != 0 {
                sys.b[3 * (b0 - 1) + 2] += t;
            }
        }
        lost
    }
}

/// Inverse dynamics over one cycle: motor torque, reactions and energies at every
/// sample, for any linkage, with springs and friction. Prepares the linkage's
/// [`DynamicsPlan`] each call: hold one to score many designs of one topology.
pub fn inverse_dynamics(
    p: &Prepared<'_>,
    mass: &MassModel,
    settings: &DynamicsSettings,
) -> Result<Cycle, DynamicsError> {
    DynamicsPlan::new(p.linkage())?.cycle(p, mass, settings)
}

/// Ground joints and every link's joints: what a plan depends on.
fn topology(lk: &Linkage) -> (Vec<JointId>, Vec<Vec<JointId>>) {
    (
        lk.ground_joints.clone(),
        lk.links.iter().map(|l| l.joints.clone()).collect(),
    )
}

/// Every mass element on a link and joints the linkage has, with a usable COM, mass
/// and inertia.
fn check_mass(lk: &Linkage, mass: &MassModel) -> Result<(), DynamicsError> {
    for e in &mass.elements {
        let bad = |what: &str| Err(DynamicsError::MassModel(format!("element `{}` {what}", e.name)));
        if e.link >= lk.links.len() || e.com.from >= lk.joints.len() || e.com.toward >= lk.joints.len() {
            return bad("refers to a link or joint the linkage lacks");
        }
        if e.com.from == e.com.toward || !(e.com.r_m.is_finite() && e.com.gamma_rad.is_finite()) {
            return bad("has a COM that needs two different joints and a finite arm");
        }
        if !(e.mass_kg.is_finite() && e.mass_kg >= 0.0 && e.inertia_kgm2.is_finite() && e.inertia_kgm2 >= 0.0) {
            return bad("has a negative or non-finite mass or inertia");
        }
    }
    Ok(())
}

/// The output each spring acts on.
fn spring_outputs(lk: &Linkage, settings: &DynamicsSettings) -> Result<Vec<usize>, DynamicsError> {
    super::output_indices(lk, settings.springs.iter().map(|s| s.output.as_str()))
}

/// Kinematics at every crank state, and the output angles followed continuously with
/// their rates.
fn track_cycle(p: &Prepared<'_>, crank: &[CrankState]) -> Result<(Vec<Motion>, OutputTrack), DynamicsError> {
    let n = crank.len();
    let no = p.linkage().outputs.len();
    let mut motions = Vec::with_capacity(n);
    let mut track = OutputTrack {
        angle: Vec::with_capacity(n),
        rate: Vec::with_capacity(n),
    };
    let mut acc = vec![0.0; no];
    for (k, &(phi, w, a)) in crank.iter().enumerate() {
        // Each sample starts from the last one's pose: groups with several assembly
        // modes (triads) follow their mode by continuity through the cycle.
        let mut m = motions.last().cloned().unwrap_or_default();
        p.motion(phi, w, a, &mut m)
            .map_err(|f| p.describe(f, k as f64 / n as f64))?;
        let mut ang = vec![0.0; no];
        p.outputs(&m.pos, &mut ang);
        if let Some(prev) = track.angle.last() {
            for (v, &q) in ang.iter_mut().zip(prev) {
                *v = crate::geom::unwrap_near(*v, q);
            }
        }
        let mut rate = vec![0.0; no];
        p.output_rates(&m, &mut rate, &mut acc);
        track.angle.push(ang);
        track.rate.push(rate);
        motions.push(m);
    }
    Ok((motions, track))
}

/// Inertia and gravity on the right-hand side, Σ m (a_c − g) and
/// Σ [I α + (c − O) × m (a_c − g)]; returns (kinetic, potential) energy (J).
fn inertia_and_gravity(sys: &mut System, lk: &Linkage, m: &Motion, mass: &MassModel) -> (f64, f64) {
    let g = Vec2::new(0.0, -GRAVITY);
    let (mut kinetic, mut potential) = (0.0, 0.0);
    for e in &mass.elements {
        let l = e.link;
        let (c, v, acc) = com_state(m, e);
        let f = e.mass_kg * (acc - g);
        let r = c - 1e-3 * m.pos[lk.links[l].frame.0];
        sys.b[3 * l] += f.x;
        sys.b[3 * l + 1] += f.y;
        sys.b[3 * l + 2] += e.inertia_kgm2 * m.alpha[l] + r.cross(f);
        kinetic += 0.5 * e.mass_kg * v.norm2() + 0.5 * e.inertia_kgm2 * m.omega[l] * m.omega[l];
        potential += e.mass_kg * GRAVITY * c.y;
    }
    (kinetic, potential)
}

/// The link a direction lies on (`None` for the ground's axis).
fn link_of_direction(lk: &Linkage, d: Direction) -> Option<LinkId> {
    match d {
        Direction::GroundX => None,
        Direction::Joints(a, b) => lk
            .links
            .iter()
            .position(|l| l.joints.contains(&a) && l.joints.contains(&b)),
    }
}

/// Position, velocity and acceleration (SI) of a mass element's COM.
fn com_state(m: &Motion, e: &MassElement) -> (Vec2, Vec2, Vec2) {
    let (pf, pt) = (1e-3 * m.pos[e.com.from], 1e-3 * m.pos[e.com.toward]);
    let d = pt - pf;
    let u = (1.0 / d.norm()) * d;
    let r = e.com.r_m * u.rotate_cs(e.com.gamma_rad.cos(), e.com.gamma_rad.sin());
    let (w, al) = (m.omega[e.link], m.alpha[e.link]);
    let c = pf + r;
    let v = 1e-3 * m.vel[e.com.from] + w * r.perp();
    let a = 1e-3 * m.acc[e.com.from] + al * r.perp() - (w * w) * r;
    (c, v, a)
}

/// The square system `a·x = b` of one instant, its storage reused from sample to
/// sample.
struct System {
    a: DMatrix<f64>,
    b: DVector<f64>,
}

impl System {
    fn new(n: usize) -> System {
        System {
            a: DMatrix::zeros(n, n),
            b: DVector::zeros(n),
        }
    }

    /// Solves in place by Gaussian elimination with partial pivoting (the system is
    /// overwritten); `None` when it is singular or the solution is not finite.
    fn solve(&mut self) -> Option<&DVector<f64>> {
        let (a, b) = (&mut self.a, &mut self.b);
        let n = b.len();
        for c in 0..n {
            let p = (c..n).max_by(|&i, &j| a[(i, c)].abs().total_cmp(&a[(j, c)].abs()))?;
            if a[(p, c)] == 0.0 {
                return None;
            }
            if p != c {
                a.swap_rows(p, c);
                b.swap_rows(p, c);
            }
            for r in c + 1..n {
                let f = a[(r, c)] / a[(c, c)];
                if f != 0.0 {
                    for k in c..n {
                        a[(r, k)] -= f * a[(c, k)];
                    }
                    b[r] -= f * b[c];
                }
            }
        }
        for c in (0..n).rev() {
            let s: f64 = (c + 1..n).map(|k| a[(c, k)] * b[k]).sum();
            b[c] = (b[c] - s) / a[(c, c)];
        }
        b.iter().all(|v| v.is_finite()).then_some(&*b)
    }
}
