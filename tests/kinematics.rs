//! Kinematics against physics and the thesis: the published joint positions of D112,
//! loop closure on random linkages of many topologies, and analytic velocities and
//! accelerations against central finite differences.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use approx::assert_abs_diff_eq;
use exolink::analysis::evaluate::{Evaluator, Scratch, evaluate};
use exolink::linkage::groups::Dyad;
use exolink::linkage::kinematics::{KinematicsError, Motion};
use exolink::linkage::model::Unit;
use exolink::{Branch, Design, Gait, Linkage, LinkageBuilder, Vec2};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::sync::atomic::{AtomicUsize, Ordering};

#[test]
fn thesis_d112_joint_positions_match_spec_to_a_tenth_of_a_millimetre() {
    let d = Design::thesis();
    let pos = d.prepare().pose_at_phase(0.0).expect("D112 assembles at phase 0");
    let expected = [
        ("A", 0.0, 0.0),
        ("B", -22.5, -14.0),
        ("C", 96.2, 110.3),
        ("D", 62.0, 24.6),
        ("E", 81.5, -159.4),
        ("G", 152.3, -7.6),
        ("H", 144.2, 36.8),
        ("I", 188.5, 42.9),
        ("J", 286.5, -341.1),
        ("K", 346.5, -273.0),
    ];
    for (name, x, y) in expected {
        let j = d.linkage.joint_id(name).expect("joint exists");
        let p = pos[j];
        assert!(
            (p.x - x).abs() <= 0.05 + 1e-9 && (p.y - y).abs() <= 0.05 + 1e-9,
            "joint {name}: got ({:.3}, {:.3}), SPEC §3 gives ({x}, {y})",
            p.x,
            p.y
        );
    }
}

#[test]
fn thesis_d112_joints_and_angles_match_a_hand_solution_over_the_cycle() {
    let d = Design::thesis();
    let p = d.prepare();
    let mut out = vec![0.0; 2];
    for i in 0..72 {
        let s = i as f64 / 72.0;
        let pos = p.pose_at_phase(s).expect("assembles");
        for (name, (x, y)) in common::joints(s) {
            let q = pos[d.linkage.joint_id(name).expect("joint")];
            assert!(
                (q.x - x).abs() < 1e-9 && (q.y - y).abs() < 1e-9,
                "{name} at {s}: {q:?} vs ({x}, {y})"
            );
        }
        p.outputs(&pos, &mut out);
        let (hip, knee) = common::angles(s);
        assert!(common::wrap(out[0] - hip).abs() < 1e-12 && common::wrap(out[1] - knee).abs() < 1e-12);
    }
}

#[test]
fn thesis_d112_outputs_follow_the_spec_conventions() {
    // Hip = thigh H→K from straight down, flexion positive; knee = thigh minus shank
    // direction minus α5. Computed here from positions independently of `Output`.
    let d = Design::thesis();
    let p = d.prepare();
    let a5 = d.value("alpha5").expect("alpha5");
    let (h, k, j) = (
        d.linkage.joint_id("H").expect("H"),
        d.linkage.joint_id("K").expect("K"),
        d.linkage.joint_id("J").expect("J"),
    );
    let mut out = vec![0.0; 2];
    for i in 0..40 {
        let s = i as f64 / 40.0;
        let pos = p.pose_at_phase(s).expect("assembles");
        p.outputs(&pos, &mut out);
        let thigh = (pos[k] - pos[h]).angle();
        let hip = thigh + FRAC_PI_2;
        let shank = (pos[k] - pos[j]).angle();
        let knee = (pos[h] - pos[k]).angle() - shank - a5;
        let wrap = |a: f64| (a + PI).rem_euclid(TAU) - PI;
        assert_abs_diff_eq!(wrap(out[0] - hip), 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap(out[1] - knee), 0.0, epsilon = 1e-12);
    }
}

#[test]
fn thesis_d112_reproduces_the_reference_gait() {
    let d = Design::thesis();
    let gait = Gait::thesis();
    let ev = Evaluator::new(&gait, &d.linkage).expect("hip and knee are in the gait");
    let p = d.prepare();
    let j = ev
        .objective(&p, &mut Scratch::new(&d.linkage))
        .expect("closes at all 21 points");
    // J of the published (rounded) D112 parameters against Table 4.1, recomputed by
    // hand-written circle intersections and eq. 3.5 in `tests/common`.
    let hand = common::d112_j();
    assert!(approx::abs_diff_eq!(j, hand, epsilon = 1e-9), "J = {j}, by hand {hand}");
    let e = evaluate(&ev, &p, 720);
    assert_abs_diff_eq!(e.objective_j.unwrap(), j, epsilon = 1e-12);
    assert!(e.sweep.assembles());
    assert_eq!(e.samples.len(), 21);
    // The hip curve tracks within 4.6°, the knee within 6.1° (thesis Fig. 4.8 shape).
    let hip = &e.outputs[0];
    let knee = &e.outputs[1];
    assert_eq!((hip.name.as_str(), knee.name.as_str()), ("hip", "knee"));
    assert!(
        hip.max_error_rad < 0.08 && knee.max_error_rad < 0.11,
        "{hip:?} {knee:?}"
    );
    // Both curves peak where the reference does: knee flexion peak near 70 % of the cycle.
    let peak = e
        .samples
        .iter()
        .max_by(|a, b| a.exo_rad[1].total_cmp(&b.exo_rad[1]))
        .expect("samples");
    assert!(
        approx::abs_diff_eq!(peak.phase, 0.70, epsilon = 0.051),
        "knee peak at {}",
        peak.phase
    );
    // Periodic: 0 % and 100 % are the same pose.
    let first = &e.samples[0];
    let last = &e.samples[20];
    for k in 0..2 {
        assert_abs_diff_eq!(first.exo_rad[k], last.exo_rad[k], epsilon = 1e-9);
    }
    assert!(e.feasible(5.0));
    assert!(e.four_bars.len() == 2 && e.four_bars.iter().all(|f| f.crank_shortest_coupler_longest));
}

#[test]
fn a_dyad_that_cannot_close_is_named_with_its_phase() {
    let mut d = Design::thesis();
    // IJ + JK = 190 mm cannot reach from I to K (about 400 mm apart).
    let l10 = d.linkage.param_id("l10").expect("l10");
    d.set_value(l10, 100.0).expect("positive length");
    let err = d.prepare().pose_at_phase(0.37);
    match err {
        Err(KinematicsError::CannotAssemble { dyad, phase, .. }) => {
            assert_eq!(dyad, "I–J–K");
            assert_abs_diff_eq!(phase, 0.37);
        }
        other => panic!("expected I–J–K to fail, got {other:?}"),
    }
    let sw = exolink::linkage::sweep::sweep(&d.prepare(), 720);
    assert!(!sw.assembles());
    let msg = sw.first_failure.expect("fails").to_string();
    assert!(msg.contains("I–J–K") && msg.contains("% of the gait cycle"), "{msg}");
}

// ---- Random linkages of many topologies ----

/// splitmix64: a small deterministic generator for building test linkages.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn pick(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
    fn point(&mut self) -> Vec2 {
        Vec2::new(self.range(-300.0, 300.0), self.range(-300.0, 300.0))
    }
}

/// A random 1-DOF linkage built from chosen joint positions at crank angle `phi0`, so
/// it assembles there by construction: a crank, then `dyads` RRR dyads each joining two
/// already placed joints on different bodies, some of them with an extra point making a
/// ternary link. Returns the linkage, its values, `phi0` and the chosen positions.
struct RandomLinkage {
    linkage: Linkage,
    values: Vec<f64>,
    phi0: f64,
    chosen: Vec<(String, Vec2)>,
}

/// A deferred builder call (links must be declared before the steps that use them).
type BuildStep = Box<dyn FnOnce(&mut LinkageBuilder)>;

fn random_linkage(seed: u64, dyads: usize) -> RandomLinkage {
    let mut rng = Rng(seed);
    let mut b = LinkageBuilder::new();
    let mut values = Vec::new();
    let mut chosen: Vec<(String, Vec2)> = Vec::new();
    // (joint name, position, body index; body 0 = ground), and per body its joints.
    let mut known: Vec<(String, Vec2, usize)> = Vec::new();
    let mut next_param = 0;
    let mut param = |b: &mut LinkageBuilder, values: &mut Vec<f64>, unit: Unit, v: f64| {
        let name = format!("p{next_param}");
        next_param += 1;
        let bounds = if unit == Unit::Millimetre {
            (0.0, 1e4)
        } else {
            (-10.0, 10.0)
        };
        b.param(&name, unit, "test", bounds, false).expect("param");
        values.push(v);
        name
    };
    let phi0 = rng.range(0.0, TAU);
    let beta = param(&mut b, &mut values, Unit::Radian, phi0);
    let crank_len = rng.range(15.0, 80.0);
    let l = param(&mut b, &mut values, Unit::Millimetre, crank_len);
    let a = Vec2::ZERO;
    let tip = crank_len * Vec2::from_angle(phi0);
    // Planned links: name → joints; built after the steps are known.
    let mut links: Vec<(String, Vec<String>)> = vec![("L0".into(), vec!["A".into(), "J0".into()])];
    let mut steps: Vec<BuildStep> = Vec::new();
    let (beta2, l2) = (beta.clone(), l.clone());
    steps.push(Box::new(move |b| b.ground_fixed("A", 0.0, 0.0).expect("A")));
    steps.push(Box::new(move |b| b.crank("L0", "A", "J0", &l2, &beta2).expect("crank")));
    known.push(("A".into(), a, 0));
    known.push(("J0".into(), tip, 1));
    chosen.push(("A".into(), a));
    chosen.push(("J0".into(), tip));
    let mut bodies = 2; // ground and crank
    let mut joint_no = 1;
    for _ in 0..dyads {
        // First joint: on a moving body. Second: on a different body; a new ground
        // pivot half of the time.
        let moving: Vec<usize> = (0..known.len()).filter(|&i| known[i].2 != 0).collect();
        let fi = moving[rng.pick(moving.len())];
        let (first, pf, bf) = known[fi].clone();
        let (second, ps) = if rng.next() < 0.5 {
            let name = format!("G{joint_no}");
            joint_no += 1;
            let p = pf + Vec2::new(rng.range(-250.0, 250.0), rng.range(-250.0, 250.0));
            let (px, py) = (p.x, p.y);
            let n2 = name.clone();
            steps.push(Box::new(move |b| b.ground_fixed(&n2, px, py).expect("ground")));
            known.push((name.clone(), p, 0));
            chosen.push((name.clone(), p));
            (name, p)
        } else {
            let others: Vec<usize> = (0..known.len())
                .filter(|&i| known[i].2 != bf && known[i].0 != first && (known[i].1 - pf).norm() > 20.0)
                .collect();
            if others.is_empty() {
                continue;
            }
            let si = others[rng.pick(others.len())];
            (known[si].0.clone(), known[si].1)
        };
        let name = format!("J{joint_no}");
        joint_no += 1;
        let q = 0.5 * (pf + ps) + rng.point();
        let (la, lb) = ((q - pf).norm(), (q - ps).norm());
        let branch = if (ps - pf).cross(q - pf) > 0.0 {
            Branch::Left
        } else {
            Branch::Right
        };
        let pa = param(&mut b, &mut values, Unit::Millimetre, la);
        let pb = param(&mut b, &mut values, Unit::Millimetre, lb);
        // The first link may already exist (a point on it becomes a ternary link);
        // here each dyad makes two new links.
        let (l1, l2) = (format!("L{bodies}"), format!("L{}", bodies + 1));
        let (b1, b2) = (bodies, bodies + 1);
        bodies += 2;
        links.push((l1.clone(), vec![first.clone(), name.clone()]));
        links.push((l2.clone(), vec![second.clone(), name.clone()]));
        {
            let (first, name, second, l1, l2) = (first.clone(), name.clone(), second.clone(), l1.clone(), l2.clone());
            steps.push(Box::new(move |b| {
                b.dyad(&first, &name, &second, &l1, &pa, &l2, &pb, branch)
                    .expect("dyad")
            }));
        }
        known.push((name.clone(), q, b1));
        chosen.push((name.clone(), q));
        // The new joint also belongs to the second link.
        known.push((name.clone(), q, b2));
        // Sometimes a third joint on one of the new links (a ternary link).
        if rng.next() < 0.6 {
            let on_first = rng.next() < 0.5;
            let (link, origin, po, other, pother, body) = if on_first {
                (l1.clone(), first.clone(), pf, name.clone(), q, b1)
            } else {
                (l2.clone(), name.clone(), q, second.clone(), ps, b2)
            };
            let pname = format!("J{joint_no}");
            joint_no += 1;
            let p = po + rng.range(40.0, 250.0) * Vec2::from_angle(rng.range(0.0, TAU));
            let dist = (p - po).norm();
            let ang = (p - po).angle() - (pother - po).angle();
            let pl = param(&mut b, &mut values, Unit::Millimetre, dist);
            let pa = param(&mut b, &mut values, Unit::Radian, ang);
            let idx = links.iter().position(|(n, _)| *n == link).expect("link");
            links[idx].1.push(pname.clone());
            let pn = pname.clone();
            steps.push(Box::new(move |b| {
                b.point(&pn, &link, &origin, (&origin, &other), &pl, Some(&pa), 0.0)
                    .expect("point")
            }));
            known.push((pname.clone(), p, body));
            chosen.push((pname, p));
        }
    }
    for (name, joints) in &links {
        let js: Vec<&str> = joints.iter().map(String::as_str).collect();
        b.link(name, &js).expect("link");
    }
    for s in steps {
        s(&mut b);
    }
    // One output per moving link after the crank: its frame angle from ground +x.
    let linkage_links = links.clone();
    for (name, joints) in &linkage_links {
        b.output(&format!("out_{name}"), (&joints[0], &joints[1]), None, 0.0, &[])
            .expect("output");
    }
    let linkage = b.build().expect("random linkage is well formed");
    RandomLinkage {
        linkage,
        values,
        phi0,
        chosen,
    }
}

/// Smallest |sin| of a dyad's transmission angle at `pos`: near 0 the linkage is close
/// to a singularity, where finite differences are meaningless.
fn min_transmission_sine(lk: &Linkage, pos: &[Vec2]) -> f64 {
    lk.dyad_steps()
        .filter_map(|(_, s)| s.as_dyad())
        .map(|d| {
            let (r1, r2) = (pos[d.joint] - pos[d.first], pos[d.joint] - pos[d.second]);
            (r1.cross(r2) / (r1.norm() * r2.norm())).abs()
        })
        .fold(1.0, f64::min)
}

/// Largest deviation (mm) of any pair of joints on one link from its distance at the
/// reference pose: the loop-closure residual (every dyad and point closes exactly).
fn rigidity_residual(lk: &Linkage, reference: &[Vec2], pos: &[Vec2]) -> f64 {
    let mut worst: f64 = 0.0;
    for l in &lk.links {
        for (i, &a) in l.joints.iter().enumerate() {
            for &b in &l.joints[i + 1..] {
                let d0 = (reference[b] - reference[a]).norm();
                let d = (pos[b] - pos[a]).norm();
                worst = worst.max((d - d0).abs());
            }
        }
    }
    for &g in &lk.ground_joints {
        worst = worst.max((pos[g] - reference[g]).norm());
    }
    worst
}

/// Joints whose rates the finite differences judged, and those they could not; cases
/// begun, and cases that got past every assumption.
static JUDGED_JOINTS: AtomicUsize = AtomicUsize::new(0);
static UNJUDGED_JOINTS: AtomicUsize = AtomicUsize::new(0);
static CASES_BEGUN: AtomicUsize = AtomicUsize::new(0);
static CASES_JUDGED: AtomicUsize = AtomicUsize::new(0);

/// One case of the random-linkage property.
fn random_linkage_case(seed: u64, dyads: usize, dphi: f64, omega: f64, alpha: f64) -> Result<(), TestCaseError> {
    CASES_BEGUN.fetch_add(1, Ordering::Relaxed);
    // Near a singularity finite differences judge nothing: draw linkages from this seed
    // until one is clear of it, rather than discarding the case.
    let transmission_at = |r: &RandomLinkage| {
        let p = r.linkage.prepare(&r.values).expect("values fit");
        let mut q = vec![Vec2::ZERO; r.linkage.joints.len()];
        p.positions_at(r.phi0, &mut q).expect("assembles where it was built");
        min_transmission_sine(&r.linkage, &q)
    };
    let r = (0..64u64)
        .map(|k| random_linkage(seed.wrapping_add(k.wrapping_mul(0x9e37_79b9_7f4a_7c15)), dyads))
        .find(|r| transmission_at(r) > 0.15);
    prop_assume!(r.is_some());
    let r = r.expect("just checked");
    let lk = &r.linkage;
    let p = lk.prepare(&r.values).expect("values fit");
    let mut pos0 = vec![Vec2::ZERO; lk.joints.len()];
    p.positions_at(r.phi0, &mut pos0).expect("assembles where it was built");
    // The solver puts every joint where it was chosen: branches mean what they say.
    for (name, at) in &r.chosen {
        let q = pos0[lk.joint_id(name).expect("joint")];
        prop_assert!((q - *at).norm() < 1e-8, "{name}: {q:?} vs {at:?}");
    }
    // A crank step that leaves the clear region is halved until it stays in it.
    let mut pos = vec![Vec2::ZERO; lk.joints.len()];
    let step = (0..8)
        .map(|k| dphi / f64::from(1u32 << k))
        .find(|&d| p.positions_at(r.phi0 + d, &mut pos).is_ok() && min_transmission_sine(lk, &pos) > 0.15);
    prop_assume!(step.is_some());
    let phi = r.phi0 + step.expect("just checked");
    p.positions_at(phi, &mut pos).expect("closed there a moment ago");
    // The branch is explicit, so a small crank motion moves every joint a little:
    // the solver never jumps to the other assembly.
    let mut m = Motion::default();
    p.motion(phi, omega, alpha, &mut m).expect("motion");
    // The batched solver gives the same positions as the one-at-a-time one.
    let mut batch = exolink::linkage::kinematics::Batch::new();
    let phis = [phi, r.phi0, 0.5 * (phi + r.phi0)];
    let (dx, dy): (Vec<f64>, Vec<f64>) = phis.iter().map(|f| (f.cos(), f.sin())).unzip();
    p.positions_batch(&dx, &dy, &mut batch).expect("batch assembles");
    for (k, &f) in phis.iter().enumerate() {
        let mut q = vec![Vec2::ZERO; lk.joints.len()];
        // The batch closed at every sample, so the scalar solver must too.
        prop_assert!(p.positions_at(f, &mut q).is_ok());
        for (jn, qj) in q.iter().enumerate() {
            prop_assert!((p.batch_joint(&batch, jn, k) - *qj).norm() < 1e-9);
        }
    }
    prop_assert!(
        rigidity_residual(lk, &pos0, &m.pos) < 1e-9,
        "residual {}",
        rigidity_residual(lk, &pos0, &m.pos)
    );

    // Central differences in φ: v = P'·ω, a = P''·ω² + P'·α. Fourth-order stencils
    // at steps h and h/2; their disagreement estimates the truncation error, which
    // grows along long chains of dyads.
    let at = |f: f64| {
        let mut q = vec![Vec2::ZERO; lk.joints.len()];
        p.positions_at(f, &mut q).map(|_| q)
    };
    let stencil = |h: f64| -> Option<[Vec<Vec2>; 4]> {
        Some([
            at(phi - 2.0 * h).ok()?,
            at(phi - h).ok()?,
            at(phi + h).ok()?,
            at(phi + 2.0 * h).ok()?,
        ])
    };
    let h = 1e-3;
    let (Some(s1), Some(s2)) = (stencil(h), stencil(h / 2.0)) else {
        return Err(TestCaseError::reject("no room for finite differences"));
    };
    let d = |s: &[Vec<Vec2>; 4], h: f64, j: usize| {
        let [m2, m1, p1, p2] = [s[0][j], s[1][j], s[2][j], s[3][j]];
        let d1 = (1.0 / (12.0 * h)) * (m2 - p2 + 8.0 * (p1 - m1));
        let d2 = (1.0 / (12.0 * h * h)) * (-1.0 * p2 + 16.0 * p1 - 30.0 * m.pos[j] + 16.0 * m1 - m2);
        (d1, d2)
    };
    let pscale = m.pos.iter().map(|q| q.norm()).fold(1.0, f64::max);
    for j in 0..lk.joints.len() {
        let ((d1, d2), (e1, e2)) = (d(&s2, h / 2.0, j), d(&s1, h, j));
        let v_fd = omega * d1;
        let a_fd = (omega * omega) * d2 + alpha * d1;
        let v_err = omega.abs() * (d1 - e1).norm();
        let a_err = omega * omega * (d2 - e2).norm() + alpha.abs() * (d1 - e1).norm();
        let vs = 1.0 + d1.norm() * omega.abs();
        // Round-off of the second difference grows as ε·|P|/h².
        let as_ = 1.0 + d2.norm() * omega * omega + d1.norm() * alpha.abs() + 0.1 * pscale * omega * omega;
        // Where the two step sizes disagree, differences cannot judge the analytic
        // rates of this joint (a chain of dyads close to a singularity): skip the
        // joint, not the case, and count it.
        if !(v_err <= 1e-4 * vs && a_err <= 1e-2 * as_) {
            UNJUDGED_JOINTS.fetch_add(1, Ordering::Relaxed);
            continue;
        }
        JUDGED_JOINTS.fetch_add(1, Ordering::Relaxed);
        prop_assert!(
            (m.vel[j] - v_fd).norm() <= 1e-8 * vs + 2.0 * v_err,
            "joint {} vel {:?} vs fd {:?}",
            lk.joints[j],
            m.vel[j],
            v_fd
        );
        prop_assert!(
            (m.acc[j] - a_fd).norm() <= 1e-6 * as_ + 2.0 * a_err,
            "joint {} acc {:?} vs fd {:?}",
            lk.joints[j],
            m.acc[j],
            a_fd
        );
    }
    // Link angular rates against differences of link angles.
    let unwrap = |a: f64, near: f64| near + (a - near + PI).rem_euclid(TAU) - PI;
    for (li, _) in lk.links.iter().enumerate() {
        let a0 = p.link_angle(&m.pos, li);
        let da = |s: &[Vec<Vec2>; 4], h: f64| {
            let [am2, am1, ap1, ap2] = [0, 1, 2, 3].map(|k| unwrap(p.link_angle(&s[k], li), a0));
            (
                (am2 - ap2 + 8.0 * (ap1 - am1)) / (12.0 * h),
                (-ap2 + 16.0 * ap1 - 30.0 * a0 + 16.0 * am1 - am2) / (12.0 * h * h),
            )
        };
        let ((d1, d2), (e1, e2)) = (da(&s2, h / 2.0), da(&s1, h));
        let w_fd = omega * d1;
        let al_fd = omega * omega * d2 + alpha * d1;
        let w_err = omega.abs() * (d1 - e1).abs();
        let al_err = omega * omega * (d2 - e2).abs() + alpha.abs() * (d1 - e1).abs();
        prop_assert!(
            (m.omega[li] - w_fd).abs() <= 1e-8 * (1.0 + w_fd.abs()) + 2.0 * w_err,
            "link {li} ω {} vs {}",
            m.omega[li],
            w_fd
        );
        prop_assert!(
            (m.alpha[li] - al_fd).abs() <= 1e-5 * (1.0 + al_fd.abs() + omega * omega) + 2.0 * al_err,
            "link {li} α {} vs {}",
            m.alpha[li],
            al_fd
        );
    }
    // Output k is link k's first-to-second-joint direction from ground +x, so its
    // rates are that link's (already checked against differences above).
    let n = lk.outputs.len();
    let (mut rate, mut acc) = (vec![0.0; n], vec![0.0; n]);
    p.output_rates(&m, &mut rate, &mut acc);
    prop_assert_eq!(n, lk.links.len());
    for k in 0..n {
        prop_assert!((rate[k] - m.omega[k]).abs() <= 1e-9 * (1.0 + m.omega[k].abs()));
        prop_assert!((acc[k] - m.alpha[k]).abs() <= 1e-9 * (1.0 + m.alpha[k].abs()));
    }
    // Points fixed on a link move with it.
    for (li, l) in lk.links.iter().enumerate() {
        let local = Vec2::new(31.0, -17.0);
        let (x, v, a) = p.link_point(&m, li, local);
        prop_assert!(x.is_finite() && v.is_finite() && a.is_finite());
        let (o, t) = l.frame;
        let e = (m.pos[t] - m.pos[o]).norm();
        prop_assert!(((x - m.pos[o]).norm() - local.norm()).abs() < 1e-9 * (1.0 + e));
    }
    CASES_JUDGED.fetch_add(1, Ordering::Relaxed);
    Ok(())
}

#[test]
fn random_linkages_close_and_their_rates_match_finite_differences() {
    use proptest::test_runner::{Config, RngSeed, TestRunner};
    let mut runner = TestRunner::new(Config {
        cases: 300,
        max_global_rejects: 15,
        rng_seed: RngSeed::Fixed(0x00e0_1111),
        ..Config::default()
    });
    let strategy = (any::<u64>(), 1usize..=5, -0.3f64..0.3, -8.0f64..8.0, -20.0f64..20.0);
    let result = runner.run(&strategy, |(seed, dyads, dphi, omega, alpha)| {
        random_linkage_case(seed, dyads, dphi, omega, alpha)
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    // A property that discards most of its cases proves little: say how many were
    // judged, and fail when more than a few percent were not.
    let (begun, judged) = (
        CASES_BEGUN.load(Ordering::Relaxed),
        CASES_JUDGED.load(Ordering::Relaxed),
    );
    let (ok, skipped) = (
        JUDGED_JOINTS.load(Ordering::Relaxed),
        UNJUDGED_JOINTS.load(Ordering::Relaxed),
    );
    eprintln!("cases judged {judged} of {begun}; joint rates judged {ok}, not judgeable {skipped}");
    assert!(judged >= 300);
    assert!(
        begun - judged <= begun / 20,
        "{} of {begun} cases discarded",
        begun - judged
    );
    assert!(
        skipped <= (ok + skipped) / 50,
        "{skipped} of {} joints not judged",
        ok + skipped
    );
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        max_global_rejects: 15, // 5 % of the cases: a property that skips most of them proves little
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x00e0_1111),
        ..ProptestConfig::default()
    })]

    #[test]
    fn perturbed_thesis_designs_assemble_or_name_the_failing_dyad(
        scale in proptest::collection::vec(0.8f64..1.2, 18),
        phase in 0.0f64..1.0,
    ) {
        let mut d = Design::thesis();
        for (i, s) in scale.iter().enumerate() {
            let v = d.values[i] * s;
            d.set_value(i, v).expect("finite positive values");
        }
        let p = d.prepare();
        // The batched objective agrees with the sample-by-sample evaluation, whether the
        // errors are small (series) or large (atan2), and fails where it fails.
        let gait = Gait::thesis();
        let ev = Evaluator::new(&gait, &d.linkage).unwrap();
        let fast = ev.objective(&p, &mut Scratch::new(&d.linkage));
        let full = evaluate(&ev, &p, 90);
        match (fast, full.objective_j) {
            (Ok(a), Some(b)) => prop_assert!((a - b).abs() <= 1e-12 * (1.0 + b), "{a} vs {b}"),
            (Err(f), None) => prop_assert!(f.sample < 21),
            (a, b) => prop_assert!(false, "objective {a:?} but evaluate {b:?}"),
        }
        match p.pose_at_phase(phase) {
            Ok(pos) => {
                // Closure: every dyad's links have their lengths.
                for (st, s) in d.linkage.dyad_steps() {
                    let Some(&Dyad { first, joint, second, .. }) = s.as_dyad() else { continue };
                    let (a, b) = p.dyad_lengths(st).expect("dyad");
                    prop_assert!(((pos[joint] - pos[first]).norm() - a).abs() < 1e-9);
                    prop_assert!(((pos[joint] - pos[second]).norm() - b).abs() < 1e-9);
                }
                prop_assert!(pos.iter().all(|q| q.is_finite()));
            }
            Err(KinematicsError::CannotAssemble { dyad, phase: ph, span_mm, .. }) => {
                prop_assert!(["B–C–H", "D–E–G", "I–J–K"].contains(&dyad.as_str()));
                prop_assert_eq!(ph, phase);
                prop_assert!(span_mm.is_finite());
            }
            Err(e) => prop_assert!(false, "unexpected {e}"),
        }
    }
}

#[test]
fn a_sampled_minimum_is_refined_between_samples() {
    use exolink::linkage::kinematics::parabola_min;
    // (x − 0.3)² sampled at −1, 0, 1: its minimum 0 lies between the samples.
    let f = |x: f64| (x - 0.3) * (x - 0.3);
    assert_abs_diff_eq!(parabola_min(f(-1.0), f(0.0), f(1.0)), 0.0, epsilon = 1e-12);
    // Not a minimum at the middle sample: unchanged.
    assert_eq!(parabola_min(0.0, 1.0, 2.0), 1.0);
}

mod triads {
    use exolink::Vec2;
    use exolink::linkage::groups::Step;
    use exolink::linkage::kinematics::Motion;
    use exolink::structure::atlas::{assignments, chains, compile::compile};
    use exolink::structure::find_assembling_values;

    /// The six-link legs that need a triad (or, with `four_loop`, also the one that
    /// needs a four-loop group), with dimensions that assemble.
    fn cut_legs(four_loop: bool) -> Vec<(exolink::Linkage, Vec<f64>)> {
        let chains = chains(6, false).unwrap();
        assignments(6)
            .unwrap()
            .iter()
            .filter(|a| a.needs() == "1 triad" || (four_loop && a.needs() == "1 four-loop"))
            .map(|a| {
                let lk = compile(&chains[a.chain], a).unwrap();
                let v = find_assembling_values(&lk, 3, 20_000, 360, 1.0).expect("assembling dimensions");
                (lk, v)
            })
            .collect()
    }

    /// The eight-link legs with a six-link group (the general solver's), the first of
    /// each chain, with dimensions that assemble.
    fn general_legs() -> Vec<(exolink::Linkage, Vec<f64>)> {
        let chains = chains(8, false).unwrap();
        let mut seen = std::collections::BTreeSet::new();
        assignments(8)
            .unwrap()
            .iter()
            .filter(|a| a.needs() == "1 6-link group" && seen.insert(a.chain))
            .map(|a| {
                let lk = compile(&chains[a.chain], a).unwrap();
                let v = find_assembling_values(&lk, 3, 20_000, 360, 1.0).expect("assembling dimensions");
                (lk, v)
            })
            .collect()
    }

    /// Loop closure and finite differences: through the whole cycle (each position
    /// continued from the last) every link keeps its joint distances, and the triad's
    /// and the four-loop group's joint velocities and accelerations (from their 6×6 and
    /// 8×8 solves) match central differences of the positions.
    #[test]
    fn triad_and_four_loop_legs_close_and_their_rates_match_finite_differences() {
        let legs = cut_legs(true);
        assert_eq!(legs.len(), 3);
        assert!(
            legs.iter()
                .any(|(lk, _)| lk.steps.iter().any(|s| s.kind() == "four-loop"))
        );
        closes_and_rates_match(&legs);
    }

    /// The same on the legs with a six-link group, whose joints' rates come from the
    /// general group's closure rows (a 12×12 solve).
    #[test]
    fn legs_with_a_six_link_group_close_and_their_rates_match_finite_differences() {
        let legs = general_legs();
        assert!(legs.len() >= 5, "{} chains", legs.len());
        assert!(
            legs.iter()
                .all(|(lk, _)| lk.steps.iter().any(|s| s.kind() == "general"))
        );
        closes_and_rates_match(&legs);
    }

    fn closes_and_rates_match(legs: &[(exolink::Linkage, Vec<f64>)]) {
        for (lk, v) in legs {
            let p = lk.prepare(v).unwrap();
            let n = lk.joints.len();
            let mut pos = vec![Vec2::ZERO; n];
            p.positions_at(p.crank_angle(0.0), &mut pos).unwrap();
            let reference = pos.clone();
            let (omega, h) = (1.3, 1e-5);
            let mut m = Motion::default();
            for k in 0..360 {
                let phi = p.crank_angle(k as f64 / 360.0);
                p.positions_at(phi, &mut pos).unwrap();
                for l in &lk.links {
                    for (i, &a) in l.joints.iter().enumerate() {
                        for &b in &l.joints[i + 1..] {
                            let (d0, d1) = ((reference[a] - reference[b]).norm(), (pos[a] - pos[b]).norm());
                            assert!((d0 - d1).abs() < 1e-8 * (1.0 + d0), "link {} at {k}", l.name);
                        }
                    }
                }
                let at = |dphi: f64| {
                    let mut q = pos.clone();
                    p.positions_at(phi + dphi, &mut q).unwrap();
                    q
                };
                let (plus, minus) = (at(h), at(-h));
                // Second differences at steps 1e-3 and 2e-3, Richardson-extrapolated.
                let second = |s: f64| {
                    let (u, w) = (at(s), at(-s));
                    (0..n)
                        .map(|j| (1.0 / (s * s)) * (u[j] - 2.0 * pos[j] + w[j]))
                        .collect::<Vec<_>>()
                };
                let (s1, s2) = (second(1e-3), second(2e-3));
                p.motion(phi, omega, 0.0, &mut m).unwrap();
                // Every link's angular velocity against the rate of its frame's angle.
                for (li, l) in lk.links.iter().enumerate() {
                    let ang = |q: &[Vec2]| (q[l.frame.1] - q[l.frame.0]).angle();
                    let d = exolink::geom::wrap_pi(ang(&plus) - ang(&minus));
                    let fd_w = omega * d / (2.0 * h);
                    assert!(
                        (fd_w - m.omega[li]).abs() < 1e-5 * (1.0 + fd_w.abs()),
                        "ω of link {} at {k}: {fd_w} vs {}",
                        l.name,
                        m.omega[li]
                    );
                }
                for j in 0..n {
                    let fd_v = (omega / (2.0 * h)) * (plus[j] - minus[j]);
                    let fd_a = (omega * omega / 3.0) * (4.0 * s1[j] - s2[j]);
                    let scale = 1.0 + m.vel[j].norm();
                    assert!(
                        (fd_v - m.vel[j]).norm() < 1e-5 * scale,
                        "velocity of {} at {k}",
                        lk.joints[j]
                    );
                    assert!(
                        (fd_a - m.acc[j]).norm() < 1e-3 * (1.0 + m.acc[j].norm()),
                        "acceleration of {} at {k}: {:?} vs {:?} (placed by {})",
                        lk.joints[j],
                        fd_a,
                        m.acc[j],
                        lk.steps.iter().find(|s| s.placed().contains(&j)).unwrap().kind()
                    );
                }
            }
        }
    }

    /// A relaxed sweep (what synthesis measures feasibility by) and the exact sweep
    /// agree on the verdict: over random variations of the six-link cut legs'
    /// dimensions, at 720 crank positions, an exact sweep that fails leaves a negative
    /// margin in the relaxed one, and a relaxed sweep with none assembles exactly. The
    /// relaxed solve's shortcuts (a coarser scan, a quick look while a group cannot
    /// close) may change how far from feasible it says a design is, never whether it is.
    #[test]
    fn a_relaxed_sweep_of_a_cut_leg_agrees_with_the_exact_sweep_on_feasibility() {
        relaxed_agrees(cut_legs(true), 150);
    }

    /// The same for the legs with a six-link group.
    #[test]
    fn a_relaxed_sweep_of_a_leg_with_a_six_link_group_agrees_with_the_exact_sweep() {
        relaxed_agrees(general_legs(), 40);
    }

    fn relaxed_agrees(legs: Vec<(exolink::Linkage, Vec<f64>)>, tries: usize) {
        let mut rng = exolink::rng::Rng::new(0x2545_f491_4f6c_dd1d);
        let mut rnd = || rng.uniform();
        let (mut feasible, mut infeasible, mut other_mode) = (0, 0, 0);
        for (leg, (lk, v)) in legs.into_iter().enumerate() {
            for _ in 0..tries {
                let w: Vec<f64> = v.iter().map(|x| x * (1.0 + 0.3 * (rnd() - 0.5))).collect();
                let Ok(p) = lk.prepare(&w) else { continue };
                let (dx, dy): (Vec<f64>, Vec<f64>) = (0..720)
                    .map(|k| {
                        let u = Vec2::from_angle(p.crank_angle(k as f64 / 720.0));
                        (u.x, u.y)
                    })
                    .unzip();
                let mut b = exolink::linkage::kinematics::Batch::new();
                let exact = p.positions_batch(&dx, &dy, &mut b);
                let joints = |b: &exolink::linkage::kinematics::Batch| -> Vec<Vec2> {
                    (0..lk.joints.len()).map(|j| p.batch_joint(b, j, 0)).collect()
                };
                let start = p.positions_batch(&dx[..1], &dy[..1], &mut b).ok().map(|_| joints(&b));
                let mut margins = Vec::new();
                p.positions_batch_relaxed(&dx, &dy, &mut b, &mut margins);
                let relaxed_start = joints(&b);
                let same_start =
                    start.is_none_or(|s| s.iter().zip(&relaxed_start).all(|(a, b)| (*a - *b).norm() < 1e-6));
                if !same_start {
                    // The coarser scan numbered the first position's assemblies
                    // differently (a close pair it did not see): another mode.
                    other_mode += 1;
                    continue;
                }
                let relaxed_ok = margins.iter().all(|&m| m >= 0.0);
                assert!(
                    exact.is_ok() || !relaxed_ok,
                    "leg {leg}: the exact sweep fails ({:?}) but every relaxed margin is non-negative: {margins:?}",
                    exact.err()
                );
                if relaxed_ok {
                    feasible += 1;
                } else {
                    infeasible += 1;
                }
            }
        }
        assert!(
            feasible >= 20 && infeasible >= 20,
            "{feasible} feasible, {infeasible} infeasible"
        );
        assert!(
            other_mode * 20 < feasible + infeasible,
            "{other_mode} started in another mode"
        );
        println!("{feasible} feasible, {infeasible} infeasible, {other_mode} in another mode");
    }

    /// Every assembly mode: at the first crank position, the distinct assemblies the
    /// triad's modes give are exactly the solutions a dense brute-force scan written
    /// here finds (the ternary link placed by the law of cosines from P1 and A2, closure
    /// by the third arm), and each is a true assembly.
    #[test]
    fn every_assembly_mode_of_a_triad_is_found() {
        for (lk, v) in cut_legs(false) {
            let Some(Step::Triad(t)) = lk.steps.iter().find(|s| s.kind() == "triad").copied() else {
                panic!("a triad leg has a triad");
            };
            let p = lk.prepare(&v).unwrap();
            let pos = p.pose_at_phase(0.0).unwrap();
            let a = t.known.map(|j| pos[j]);
            let l = t.arms.map(|q| v[q]);
            let (d12, d13, gamma) = (v[t.sides[0]], v[t.sides[1]], v[t.angle]);
            // Brute force: P1 on its circle, P2 by the law of cosines on both sides.
            let mut brute = 0;
            let steps = 200_000;
            for side in [1.0, -1.0] {
                let residual = |phi: f64| -> Option<f64> {
                    let p1 = a[0] + l[0] * Vec2::new(phi.cos(), phi.sin());
                    let d = (a[1] - p1).norm();
                    let cos = (d12 * d12 + d * d - l[1] * l[1]) / (2.0 * d12 * d);
                    if cos.abs() > 1.0 {
                        return None;
                    }
                    let ang = (a[1] - p1).angle() + side * cos.acos();
                    let p3 = p1 + d13 * Vec2::new((ang + gamma).cos(), (ang + gamma).sin());
                    Some((p3 - a[2]).norm() - l[2])
                };
                let mut prev = residual(0.0);
                for k in 1..=steps {
                    let cur = residual(std::f64::consts::TAU * k as f64 / steps as f64);
                    if let (Some(x), Some(y)) = (prev, cur)
                        && x * y < 0.0
                    {
                        brute += 1;
                    }
                    prev = cur;
                }
            }
            let mut modes: Vec<Vec<Vec2>> = Vec::new();
            for mode in 1..=6 {
                let code: String = lk
                    .configuration_code()
                    .chars()
                    .zip(lk.steps.iter().filter(|s| s.modes() > 1))
                    .map(|(c, s)| {
                        if s.kind() == "triad" {
                            char::from_digit(mode, 10).unwrap()
                        } else {
                            c
                        }
                    })
                    .collect();
                let other = lk.with_configuration(&code).unwrap();
                let Ok(q) = other.prepare(&v).unwrap().pose_at_phase(0.0) else {
                    continue;
                };
                for i in 0..3 {
                    let arm = (q[t.joints[i]] - q[t.known[i]]).norm();
                    assert!((arm - l[i]).abs() < 1e-7 * l[i], "mode {mode}: arm {i} has its length");
                }
                if !modes
                    .iter()
                    .any(|m| (0..3).all(|i| (m[t.joints[i]] - q[t.joints[i]]).norm() < 1e-6))
                {
                    modes.push(q);
                }
            }
            assert!(
                brute >= 2 && brute % 2 == 0,
                "assemblies come in even numbers, found {brute}"
            );
            assert_eq!(modes.len(), brute, "the modes are every assembly");
        }
    }
}

/// The groups solved by cutting them open at one angle (triad, class IV order-2 group)
/// against a brute-force solver written here: over 1,000 random dimension sets each, the
/// solver's assembly modes are exactly the assemblies a dense scan of a different cut
/// finds, to 1e-9 mm.
mod cut_groups {
    use exolink::linkage::groups::four_loop::FourLoopEntry;
    use exolink::linkage::groups::triad::TriadEntry;
    use exolink::linkage::model::Unit;
    use exolink::{Linkage, LinkageBuilder, Vec2};
    use std::f64::consts::TAU;

    /// Deterministic uniform numbers (SplitMix64).
    struct Rand(u64);
    impl Rand {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn point(&mut self, half: f64) -> Vec2 {
            Vec2::new(half * (2.0 * self.next() - 1.0), half * (2.0 * self.next() - 1.0))
        }
    }

    fn dir(a: f64) -> Vec2 {
        Vec2::new(a.cos(), a.sin())
    }

    /// The point at `r1` from `c1` and `r2` from `c2` on side `s` of c1→c2, by the law
    /// of cosines at c1.
    fn circles(c1: Vec2, r1: f64, c2: Vec2, r2: f64, s: f64) -> Option<Vec2> {
        let d = (c2 - c1).norm();
        let cos = (r1 * r1 + d * d - r2 * r2) / (2.0 * r1 * d);
        (cos.abs() <= 1.0).then(|| c1 + r1 * dir((c2 - c1).angle() + s * cos.acos()))
    }

    /// Roots of `f` over a full turn: 40,000 samples, sign changes and the ends of the
    /// domain (where `f` stops being defined) bisected to rounding.
    fn brute_roots(f: &dyn Fn(f64) -> Option<f64>) -> Vec<f64> {
        let n = 40_000;
        let x = |k: usize| TAU * k as f64 / n as f64;
        let bis = |mut lo: f64, mut hi: f64| {
            let flo = f(lo).unwrap();
            for _ in 0..100 {
                let m = 0.5 * (lo + hi);
                match f(m) {
                    Some(v) if (v < 0.0) == (flo < 0.0) => lo = m,
                    Some(_) => hi = m,
                    None => return m,
                }
            }
            0.5 * (lo + hi)
        };
        let end = |mut inside: f64, mut outside: f64| {
            for _ in 0..100 {
                let m = 0.5 * (inside + outside);
                if f(m).is_some() { inside = m } else { outside = m }
            }
            inside
        };
        // Where |f| has a local minimum between samples without a sign change, the
        // smallest |f| by ternary search: a pair of roots closer than the sampling.
        let pair = |lo: f64, hi: f64, s: f64| -> Option<f64> {
            let (mut l, mut h) = (lo, hi);
            let v = |t: f64| f(t).map_or(f64::INFINITY, |y| s * y);
            for _ in 0..200 {
                let (m1, m2) = (l + (h - l) / 3.0, h - (h - l) / 3.0);
                if v(m1) < v(m2) { h = m2 } else { l = m1 }
            }
            (v(0.5 * (l + h)) < 0.0).then_some(0.5 * (l + h))
        };
        let mut out = Vec::new();
        for k in 0..n {
            if let (Some(a), Some(b), Some(c)) = (f(x(k)), f(x(k + 1)), f(x(k + 2)))
                && a * b > 0.0
                && b * c > 0.0
                && b.abs() < a.abs()
                && b.abs() <= c.abs()
                && let Some(m) = pair(x(k), x(k + 2), b.signum())
            {
                out.push(bis(x(k), m));
                out.push(bis(m, x(k + 2)));
            }
            match (f(x(k)), f(x(k + 1))) {
                (Some(a), Some(b)) if a * b < 0.0 || a == 0.0 => out.push(bis(x(k), x(k + 1))),
                (Some(a), None) => {
                    let e = end(x(k), x(k + 1));
                    if a * f(e).unwrap() < 0.0 {
                        out.push(bis(x(k), e));
                    }
                }
                (None, Some(b)) => {
                    let e = end(x(k + 1), x(k));
                    if b * f(e).unwrap() < 0.0 {
                        out.push(bis(e, x(k + 1)));
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// A linkage holding only the group on ground joints (and an idle crank), with the
    /// outputs the builder needs.
    fn base(b: &mut LinkageBuilder, grounds: &[(&str, Vec2)], params: &[(&str, f64, Unit)]) -> Vec<f64> {
        let mut v = Vec::new();
        for &(name, value, unit) in params {
            let bounds = if unit == Unit::Radian {
                (-10.0, 10.0)
            } else {
                (0.0, 1e4)
            };
            b.param(name, unit, name, bounds, false).unwrap();
            v.push(value);
        }
        b.param("crank", Unit::Millimetre, "crank", (1.0, 100.0), false)
            .unwrap();
        b.param("beta", Unit::Radian, "beta", (-10.0, 10.0), false).unwrap();
        v.extend([20.0, 0.0]);
        for &(name, p) in grounds {
            b.ground_fixed(name, p.x, p.y).unwrap();
        }
        b.ground_fixed("O", -500.0, -500.0).unwrap();
        b.link("OC", &["O", "C"]).unwrap();
        b.crank("OC", "O", "C", "crank", "beta").unwrap();
        v
    }

    /// Every distinct assembly the solver's modes give at the (idle) crank's start.
    fn solver_assemblies(lk: &Linkage, v: &[f64], joints: &[&str]) -> Vec<Vec<Vec2>> {
        let ids: Vec<usize> = joints.iter().map(|j| lk.joint_id(j).unwrap()).collect();
        let mut out: Vec<Vec<Vec2>> = Vec::new();
        for mode in 1..=6 {
            let other = lk.with_configuration(&mode.to_string()).unwrap();
            let p = other.prepare(v).unwrap();
            let mut pos = vec![Vec2::new(f64::NAN, f64::NAN); lk.joints.len()];
            if p.positions_at(0.0, &mut pos).is_ok() {
                out.push(ids.iter().map(|&j| pos[j]).collect());
            }
        }
        out
    }

    /// Compares the two sets of assemblies: same count, each brute-force one matched by
    /// a solver one to `tol` mm; returns false (the set skipped) when two brute-force
    /// assemblies lie within 1e-4 rad of each other, where counting is ill-posed.
    fn agree(found: &[Vec<Vec2>], brute: &[(f64, Vec<Vec2>, f64)], tol: f64, what: &str, loose: &mut usize) -> bool {
        let close_pair = brute.iter().enumerate().any(|(i, a)| {
            brute[i + 1..]
                .iter()
                .any(|b| (a.0 - b.0).abs() < 1e-4 && (a.1[0] - b.1[0]).norm() < 1e-2)
        });
        if close_pair {
            return false;
        }
        assert_eq!(
            found.len(),
            brute.len(),
            "{what}: assembly modes; found {found:?}, brute force {brute:?}"
        );
        for (_, b, slope) in brute {
            // Near a turning point (|f′| below 1 mm/rad: two assemblies close to
            // meeting) the constraints barely fix the joints, and rounding moves either
            // solver's answer by ~1e-12 mm / |f′|; above 1e4 mm/rad the brute force's
            // own inner circles are nearly tangent and its joints move ~1e4 times its
            // angle's rounding. Both compared to 1e-7 mm, and counted.
            let tol = if !(1.0..1e4).contains(&slope.abs()) {
                *loose += 1;
                1e-7
            } else {
                tol
            };
            let best = found
                .iter()
                .map(|f| (0..b.len()).map(|i| (f[i] - b[i]).norm()).fold(0.0, f64::max))
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < tol,
                "{what}: a brute-force assembly is {best:e} mm from every mode (slope {slope} mm/rad): {b:?} vs {found:?}"
            );
        }
        true
    }

    #[test]
    fn every_assembly_of_1000_random_triads_matches_a_brute_force_solver() {
        let mut rng = Rand(7);
        let (mut compared, mut assemblies, mut loose) = (0, 0, 0);
        for set in 0..1000 {
            // A random pose: the lengths follow from it, so at least one assembly exists.
            let a = [rng.point(150.0), rng.point(150.0), rng.point(150.0)];
            let p = [rng.point(100.0), rng.point(100.0), rng.point(100.0)];
            let l: [f64; 3] = std::array::from_fn(|i| (p[i] - a[i]).norm());
            let (d12, d13) = ((p[1] - p[0]).norm(), (p[2] - p[0]).norm());
            let gamma = (p[2] - p[0]).angle() - (p[1] - p[0]).angle();
            let mut b = LinkageBuilder::new();
            let mm = Unit::Millimetre;
            let params = [
                ("l1", l[0], mm),
                ("l2", l[1], mm),
                ("l3", l[2], mm),
                ("d12", d12, mm),
                ("d13", d13, mm),
                ("g", gamma, Unit::Radian),
            ];
            let v = base(&mut b, &[("A1", a[0]), ("A2", a[1]), ("A3", a[2])], &params);
            for (n, js) in [("B1", ["A1", "P1"]), ("B2", ["A2", "P2"]), ("B3", ["A3", "P3"])] {
                b.link(n, &js).unwrap();
            }
            b.link("T", &["P1", "P2", "P3"]).unwrap();
            let s = |x: &str| x.to_string();
            b.triad(&TriadEntry {
                joints: [s("P1"), s("P2"), s("P3")],
                known: [s("A1"), s("A2"), s("A3")],
                ternary: s("T"),
                binaries: [s("B1"), s("B2"), s("B3")],
                arms: [s("l1"), s("l2"), s("l3")],
                sides: [s("d12"), s("d13")],
                angle: s("g"),
                mode: 0,
            })
            .unwrap();
            b.output("o", ("P1", "P2"), None, 0.0, &[]).unwrap();
            let lk = b.build().unwrap();
            // Brute force on another cut: the third arm's angle ψ puts P3 on its circle,
            // P1 follows at d13 from P3 and l1 from A1, P2 from the ternary shape;
            // closure by the second arm.
            let mut brute = Vec::new();
            for side in [1.0, -1.0] {
                let pose = |psi: f64| -> Option<Vec<Vec2>> {
                    let p3 = a[2] + l[2] * dir(psi);
                    let p1 = circles(p3, d13, a[0], l[0], side)?;
                    let p2 = p1 + d12 * dir((p3 - p1).angle() - gamma);
                    Some(vec![p1, p2, p3])
                };
                let f = |psi: f64| pose(psi).map(|q| (q[1] - a[1]).norm() - l[1]);
                for psi in brute_roots(&f) {
                    let slope = (f(psi + 1e-6).unwrap_or(0.0) - f(psi - 1e-6).unwrap_or(0.0)) / 2e-6;
                    brute.push((psi + 10.0 * side, pose(psi).unwrap(), slope));
                }
            }
            let found = solver_assemblies(&lk, &v, &["P1", "P2", "P3"]);
            let drawn = |q: &Vec<Vec2>| (0..3).all(|i| (q[i] - p[i]).norm() < 1e-6);
            assert!(
                found.iter().any(drawn),
                "set {set}: the drawn pose; brute force {brute:?}, found {found:?}"
            );
            if agree(&found, &brute, 1e-9, &format!("triad set {set}"), &mut loose) {
                compared += 1;
                assemblies += brute.len();
            }
        }
        assert!(
            compared >= 980,
            "{compared} of 1000 sets compared (the rest are within 1e-4 rad of a turning point)"
        );
        assert!(
            assemblies >= 2 * compared,
            "assemblies come in pairs at least: {assemblies}"
        );
        assert!(
            loose * 50 < assemblies,
            "{loose} of {assemblies} assemblies near a turning point"
        );
        println!("triads: {compared} sets, {assemblies} assemblies, {loose} near a turning point");
    }

    #[test]
    fn every_assembly_of_1000_random_four_loop_groups_matches_a_brute_force_solver() {
        let mut rng = Rand(11);
        let (mut compared, mut assemblies, mut six, mut loose) = (0, 0, 0, 0);
        for set in 0..1000 {
            let (a, bb) = (rng.point(150.0), rng.point(150.0));
            let [p, q, r, s] = [rng.point(120.0), rng.point(120.0), rng.point(120.0), rng.point(120.0)];
            let (ap, aq, br, bs, pr, qs) = (
                (p - a).norm(),
                (q - a).norm(),
                (r - bb).norm(),
                (s - bb).norm(),
                (r - p).norm(),
                (s - q).norm(),
            );
            let ax = (q - a).angle() - (p - a).angle();
            let az = (s - bb).angle() - (r - bb).angle();
            let mut b = LinkageBuilder::new();
            let (mm, rad) = (Unit::Millimetre, Unit::Radian);
            let params = [
                ("ap", ap, mm),
                ("aq", aq, mm),
                ("ax", ax, rad),
                ("br", br, mm),
                ("bs", bs, mm),
                ("az", az, rad),
                ("pr", pr, mm),
                ("qs", qs, mm),
            ];
            let v = base(&mut b, &[("A", a), ("B", bb)], &params);
            for (n, js) in [
                ("X", &["A", "P", "Q"][..]),
                ("Z", &["B", "R", "S"]),
                ("Y", &["P", "R"]),
                ("W", &["Q", "S"]),
            ] {
                b.link(n, js).unwrap();
            }
            let st = |x: &str| x.to_string();
            b.four_loop(&FourLoopEntry {
                joints: [st("P"), st("Q"), st("R"), st("S")],
                known: [st("A"), st("B")],
                links: [st("X"), st("Z"), st("Y"), st("W")],
                x_sides: [st("ap"), st("aq")],
                x_angle: st("ax"),
                z_sides: [st("br"), st("bs")],
                z_angle: st("az"),
                couplers: [st("pr"), st("qs")],
                mode: 0,
            })
            .unwrap();
            b.output("o", ("P", "Q"), None, 0.0, &[]).unwrap();
            let lk = b.build().unwrap();
            // Brute force on the other ternary link: Z's angle ψ about B gives R and S,
            // P follows at |PR| from R and |AP| from A, Q from X's shape; closure by W.
            let mut brute = Vec::new();
            for side in [1.0, -1.0] {
                let pose = |psi: f64| -> Option<Vec<Vec2>> {
                    let r1 = bb + br * dir(psi);
                    let s1 = bb + bs * dir(psi + az);
                    let p1 = circles(r1, pr, a, ap, side)?;
                    let q1 = a + aq * dir((p1 - a).angle() + ax);
                    Some(vec![p1, q1, r1, s1])
                };
                let f = |psi: f64| pose(psi).map(|x| (x[3] - x[1]).norm() - qs);
                for psi in brute_roots(&f) {
                    let slope = (f(psi + 1e-6).unwrap_or(0.0) - f(psi - 1e-6).unwrap_or(0.0)) / 2e-6;
                    brute.push((psi + 10.0 * side, pose(psi).unwrap(), slope));
                }
            }
            let found = solver_assemblies(&lk, &v, &["P", "Q", "R", "S"]);
            let drawn = [p, q, r, s];
            assert!(
                found.iter().any(|x| (0..4).all(|i| (x[i] - drawn[i]).norm() < 1e-6)),
                "set {set}: the drawn pose"
            );
            if agree(&found, &brute, 1e-9, &format!("four-loop set {set}"), &mut loose) {
                compared += 1;
                assemblies += brute.len();
                six += usize::from(brute.len() == 6);
            }
        }
        assert!(compared >= 980, "{compared} of 1000 sets compared");
        assert!(
            assemblies >= 2 * compared,
            "assemblies come in pairs at least: {assemblies}"
        );
        assert!(
            loose * 50 < assemblies,
            "{loose} of {assemblies} assemblies near a turning point"
        );
        assert!(six > 0, "some sets have all six assembly modes");
        println!(
            "four-loop groups: {compared} sets, {assemblies} assemblies ({six} sets with six), {loose} near a turning point"
        );
    }
}

/// One assembly for every figure: every 8-link atlas leg with a triad or a four-loop
/// group, at the dimensions `atlas design` gives it for seeds 1 and 5. J is defined at
/// the thesis gait's reference points exactly where the whole-revolution sweep closes,
/// and the output angles J measures there are the ones found by following the linkage
/// through the sweep's 720 crank positions from phase 0, as the sweep does (the thesis
/// gait's 21 phases lie on that grid).
#[test]
fn a_cut_group_legs_angles_at_the_gait_phases_are_the_sweeps() {
    use exolink::structure::atlas::{GroupClass, assignments, describe};
    let gait = Gait::thesis();
    let never = std::sync::atomic::AtomicBool::new(false);
    let legs = assignments(8).unwrap();
    let (mut compared, mut both_fail) = (0usize, 0usize);
    let mut disagree = Vec::new();
    for (index, a) in legs.iter().enumerate() {
        let classes: Vec<GroupClass> = a.groups.iter().map(|g| g.class).collect();
        let cut = classes
            .iter()
            .any(|c| matches!(c.name().as_str(), "triad" | "four-loop"));
        if !cut || classes.iter().any(|c| !c.solvable()) {
            continue;
        }
        for seed in [1, 5] {
            let id = describe::LegId { links: 8, index };
            let Ok(d) = describe::design(id, seed..=seed, 20_000, &never) else {
                continue;
            };
            let p = d.prepare();
            let ev = Evaluator::new(&gait, &d.linkage).unwrap();
            let e = evaluate(&ev, &p, 720);
            // The sweep's way: each crank position continued from the one before.
            let n = 720;
            let mut pos = vec![Vec2::ZERO; d.linkage.joints.len()];
            let mut out = vec![0.0; d.linkage.outputs.len()];
            let mut at_phases = Vec::new();
            let mut closed = true;
            for k in 0..n {
                if p.positions_at(p.crank_angle(k as f64 / n as f64), &mut pos).is_err() {
                    closed = false;
                    break;
                }
                if k % 36 == 0 {
                    p.outputs(&pos, &mut out);
                    at_phases.push(out.clone());
                }
            }
            assert_eq!(
                closed,
                e.sweep.assembled == e.sweep.samples,
                "{id} seed {seed}: the sweep"
            );
            match (closed, e.objective_j) {
                (true, Some(_)) => {
                    for (s, want) in e.samples.iter().zip(&at_phases) {
                        for (x, w) in s.exo_rad.iter().zip(want) {
                            let diff = (x - w).rem_euclid(TAU);
                            assert!(
                                diff.min(TAU - diff) < 1e-6,
                                "{id} seed {seed} at {}: {x} against the sweep's {w}",
                                s.phase
                            );
                        }
                    }
                    compared += 1;
                }
                (false, None) => both_fail += 1,
                _ => disagree.push(format!(
                    "{id} seed {seed}: sweep closes {closed}, J {:?}",
                    e.objective_j
                )),
            }
        }
    }
    assert!(disagree.is_empty(), "{disagree:?}");
    assert!(compared > 50, "{compared} compared, {both_fail} closing at neither");
}

/// Atlas leg 6-4 at the dimensions `atlas design 6-4 --seed 5` gave it when the issue
/// on four-loop margins was measured (l1 … alpha4, mm and rad; the generator's poses
/// since depend on the solver, so they are kept here as the test's input).
fn leg_6_4_of_the_issue() -> Design {
    use exolink::structure::atlas::describe;
    let never = std::sync::atomic::AtomicBool::new(false);
    let base = describe::design("6-4".parse().unwrap(), 5..=5, 20_000, &never).unwrap();
    let values = vec![
        103.51107496162996,
        2.035738420949141,
        33.79407033458823,
        4.681798834821404,
        370.0,
        42.2984693085512,
        0.21953135636919652,
        83.26735660839186,
        46.67326286955746,
        4.807730484320244,
        296.0036073330755,
        71.88788693007835,
        std::f64::consts::PI,
    ];
    let names: Vec<&str> = base.linkage.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "l1", "alpha1", "l2", "beta", "l3", "l4", "alpha2", "l5", "l6", "alpha3", "l7", "l8", "alpha4"
        ]
    );
    Design::new("6-4", "atlas6-4", "", base.linkage, values).unwrap()
}

/// A four-loop group carried across the end of its cut's inner-dyad branch: atlas leg
/// 6-4 (the issue's dimensions) with KD 11.9–12 % longer, where the cut's inner dyad folds near 1–2 % of
/// the cycle but the group itself does not. It closes at every crank position, J is
/// defined and moves smoothly with the length, and the group's own closure stays
/// regular: at every sample of the sweep its distance constraints hold (loop closure,
/// checked here from the joints) and its transmission index stays well above 0; its
/// joints move continuously from sample to sample, and its margin stays above 1 mm.
/// Before, 11.95 % and 12 % were refused as locking ("reaches a turning point at
/// 2.5 %") and 11.9 % read a margin of 0.00 mm (the inner dyad's).
#[test]
fn a_four_loop_group_is_followed_across_its_inner_dyads_fold() {
    let base = leg_6_4_of_the_issue();
    let l7 = base.linkage.param_id("l7").unwrap();
    let gait = Gait::thesis();
    let mut js = Vec::new();
    for f in [1.1190, 1.1195, 1.1200] {
        let mut values = base.values.clone();
        values[l7] *= f;
        let d =
            Design::new("6-4", "atlas6-4", "", base.linkage.clone(), values).unwrap_or_else(|e| panic!("×{f}: {e}"));
        let p = d.prepare();
        let e = evaluate(&Evaluator::new(&gait, &d.linkage).unwrap(), &p, 720);
        assert!(e.sweep.assembles(), "×{f}: {:?}", e.sweep.first_failure);
        js.push(e.objective_j.unwrap_or_else(|| panic!("×{f}: J undefined")));
        // The group's own margin: not the inner dyad's 0 where it folds.
        let four = e.sweep.dyads.iter().find(|g| g.dyad.starts_with("four-loop")).unwrap();
        assert!(four.min_margin_mm > 1.0, "×{f}: margin {} mm", four.min_margin_mm);
        let (st, _) = d.linkage.dyad_steps().find(|(_, s)| s.kind() == "four-loop").unwrap();
        let lengths = d.linkage.steps[st].lengths();
        let mut pos = vec![Vec2::ZERO; d.linkage.joints.len()];
        let mut last: Option<Vec<Vec2>> = None;
        for k in 0..720 {
            p.positions_at(p.crank_angle(k as f64 / 720.0), &mut pos).unwrap();
            for &(a, b, prm) in &lengths {
                assert!(
                    ((pos[a] - pos[b]).norm() - d.values[prm]).abs() < 1e-6,
                    "×{f} at {k}: a constraint is off"
                );
            }
            let t = p.group_transmission(st, &pos).unwrap();
            assert!(t > 0.05, "×{f} at {k}: transmission index {t}");
            if let Some(q) = &last {
                let jump = (0..pos.len()).map(|j| (pos[j] - q[j]).norm()).fold(0.0, f64::max);
                assert!(jump < 10.0, "×{f} at {k}: a joint jumps {jump} mm");
            }
            last = Some(pos.clone());
        }
    }
    // J changes smoothly with the length: no other assembly was taken.
    assert!((js[0] - js[1]).abs() < 0.01 && (js[1] - js[2]).abs() < 0.01, "{js:?}");
}

/// Where the group itself folds, the design is refused, and only there: atlas leg 6-4
/// (the issue's dimensions) closes with KD at 0.8 of its length and not at 0.7. Between them, found by
/// bisection to 1e-6, the last length that closes brings the four-loop group to a
/// turning point of its own: its worst transmission angle and its margin go to 0 there
/// (under 2° and 1 mm), and the first that does not close is refused naming the group.
#[test]
fn a_four_loop_group_is_refused_where_its_own_closure_folds() {
    let base = leg_6_4_of_the_issue();
    let l7 = base.linkage.param_id("l7").unwrap();
    let gait = Gait::thesis();
    let at = |f: f64| {
        let mut values = base.values.clone();
        values[l7] *= f;
        let lk = base.linkage.clone();
        let d = exolink::linkage::design::Design {
            values,
            ..Design::new("6-4", "atlas6-4", "", lk, base.values.clone()).unwrap()
        };
        let e = evaluate(&Evaluator::new(&gait, &d.linkage).unwrap(), &d.prepare(), 720);
        (e.sweep.assembled == e.sweep.samples, e)
    };
    assert!(at(0.8).0 && !at(0.7).0);
    let (mut lo, mut hi) = (0.7, 0.8);
    while hi - lo > 1e-6 {
        let mid = 0.5 * (lo + hi);
        if at(mid).0 { hi = mid } else { lo = mid }
    }
    let (closes, e) = at(hi);
    assert!(closes);
    let group = e.sweep.dyads.iter().find(|d| d.dyad.starts_with("four-loop")).unwrap();
    let mu = group.min_transmission_rad.unwrap().to_degrees();
    assert!(
        mu < 2.0 && group.min_margin_mm < 1.0,
        "at the fold: {mu}°, margin {} mm",
        group.min_margin_mm
    );
    let (closes, e) = at(lo);
    assert!(!closes);
    let failure = e.sweep.first_failure.unwrap().to_string();
    assert!(failure.contains("four-loop"), "{failure}");
}
