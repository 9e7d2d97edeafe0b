//! The general solver against an independent one written here: every six-link Assur
//! group class, enumerated from the counting conditions, with random shapes; the
//! oracle solves each link as a rigid body (x, y, θ) by Newton's method from many
//! random starts. Each group is drawn as a random pose whose link shapes it takes, so
//! that pose is an assembly the solver must find.

use super::closure::{self, Joints};
use super::plan::plan;
use super::scan::{Root, Scan};
use super::*;
use crate::rng::Rng;

/// Every Assur group of `n` links up to isomorphism: a simple graph of inner joints
/// plus at most one outer joint per link, with 2·(joints) = 3n, every link on two
/// joints or more, every proper subset of links less constrained than rigid
/// (2·joints < 3·links), so no smaller group sits inside it, and no rigid sub-chain
/// (2·inner joints < 3·links − 3 on every subset of two links or more).
fn assur_classes(n: usize) -> Vec<(Vec<(usize, usize)>, u32)> {
    let pairs: Vec<(usize, usize)> = (0..n).flat_map(|a| (a + 1..n).map(move |b| (a, b))).collect();
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::new();
    for outer in 1u32..1 << n {
        let o = outer.count_ones() as usize;
        if 3 * n < 2 * o || !(3 * n - 2 * o).is_multiple_of(2) {
            continue;
        }
        let i = (3 * n - 2 * o) / 2;
        for edges in combinations(pairs.len(), i) {
            let e: Vec<(usize, usize)> = edges.iter().map(|&k| pairs[k]).collect();
            if !is_assur(n, &e, outer) {
                continue;
            }
            let key = canonical(n, &e, outer);
            if seen.insert(key) {
                out.push((e, outer));
            }
        }
    }
    out
}

fn combinations(n: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut pick = Vec::new();
    fn go(start: usize, n: usize, k: usize, pick: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if pick.len() == k {
            out.push(pick.clone());
            return;
        }
        for x in start..n {
            pick.push(x);
            go(x + 1, n, k, pick, out);
            pick.pop();
        }
    }
    go(0, n, k, &mut pick, &mut out);
    out
}

fn is_assur(n: usize, e: &[(usize, usize)], outer: u32) -> bool {
    let degree = |v: usize| e.iter().filter(|&&(a, b)| a == v || b == v).count() + (outer >> v & 1) as usize;
    if (0..n).any(|v| degree(v) < 2) {
        return false;
    }
    let inside = |s: u32| e.iter().filter(|&&(a, b)| s >> a & 1 == 1 && s >> b & 1 == 1).count();
    let minimal = (1u32..(1 << n) - 1).all(|s| 2 * (inside(s) + (s & outer).count_ones() as usize) < 3 * s.count_ones() as usize);
    let no_rigid = (1u32..1 << n)
        .filter(|s| s.count_ones() >= 2)
        .all(|s| 2 * inside(s) + 3 < 3 * s.count_ones() as usize);
    minimal && no_rigid
}

fn canonical(n: usize, e: &[(usize, usize)], outer: u32) -> Vec<u32> {
    let mut best: Option<Vec<u32>> = None;
    let mut perm: Vec<usize> = (0..n).collect();
    permute(&mut perm, 0, &mut |p| {
        let mut adj = vec![0u32; n];
        for &(a, b) in e {
            adj[p[a]] |= 1 << p[b];
            adj[p[b]] |= 1 << p[a];
        }
        let out = (0..n).filter(|&v| outer >> v & 1 == 1).fold(0u32, |m, v| m | 1 << p[v]);
        adj.push(out);
        if best.as_ref().is_none_or(|b| adj < *b) {
            best = Some(adj);
        }
    });
    best.unwrap_or_default()
}

fn permute(p: &mut Vec<usize>, k: usize, f: &mut dyn FnMut(&[usize])) {
    if k == p.len() {
        f(p);
        return;
    }
    for i in k..p.len() {
        p.swap(k, i);
        permute(p, k + 1, f);
        p.swap(k, i);
    }
}

/// A group of a class: its topology (links' joints, the outer one first) and one pose
/// drawn at random in a 200 mm box, whose link shapes it takes. Returns the topology,
/// the shapes' parameter values and the drawn pose.
fn random_group(class: &(Vec<(usize, usize)>, u32), n: usize, r: &mut Rng) -> (Topology, Vec<f64>, Joints) {
    let (e, outer) = class;
    let placed = e.len();
    let mut links: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut known = 0;
    for v in 0..n {
        if outer >> v & 1 == 1 {
            links[v].push(placed + known);
            known += 1;
        }
    }
    for (j, &(a, b)) in e.iter().enumerate() {
        links[a].push(j);
        links[b].push(j);
    }
    let t = Topology::new(placed, known, &links).expect("an enumerated class is a valid topology");
    let mut p = [Vec2::ZERO; MAX_JOINTS];
    for q in p.iter_mut().take(placed + known) {
        *q = Vec2::new(r.range(-100.0, 100.0), r.range(-100.0, 100.0));
    }
    let mut values = vec![0.0; t.rows()];
    for l in 0..t.links() {
        let (o, m) = (t.offset(l), t.members(l));
        let (p0, p1) = (p[m[0] as usize], p[m[1] as usize]);
        values[o] = (p1 - p0).norm();
        for k in 2..m.len() {
            let d = p[m[k] as usize] - p0;
            values[o + 2 * k - 3] = d.norm();
            values[o + 2 * k - 2] = d.angle() - (p1 - p0).angle();
        }
    }
    (t, values, p)
}

/// The oracle: each link a rigid body at (x, y) turned by θ, its joints at
/// (x, y) + R(θ)·c; each placed joint's two links agree on it and each known joint's
/// link puts it there (3 unknowns and 2 equations per joint end: square). Newton's
/// method from `starts` random poses; the distinct closed poses found, as joints.
fn oracle(t: &Topology, c: &GeneralConst, known: &[Vec2], starts: usize, r: &mut Rng) -> Vec<Joints> {
    let n = t.links();
    let local: Vec<Vec<Vec2>> = (0..n)
        .map(|l| (0..t.members(l).len()).map(|k| c.local(t, l, k)).collect())
        .collect();
    let mut found: Vec<Joints> = Vec::new();
    for _ in 0..starts {
        let mut x: Vec<f64> = (0..n)
            .flat_map(|_| [r.range(-150.0, 150.0), r.range(-150.0, 150.0), r.range(-3.2, 3.2)])
            .collect();
        if !rigid_newton(t, &local, known, &mut x) {
            continue;
        }
        let mut p = [Vec2::ZERO; MAX_JOINTS];
        for (l, loc) in local.iter().enumerate() {
            let rot = Vec2::from_angle(x[3 * l + 2]);
            for (k, &m) in t.members(l).iter().enumerate() {
                p[m as usize] = Vec2::new(x[3 * l], x[3 * l + 1]) + cmul(rot, loc[k]);
            }
        }
        for (i, &a) in known.iter().enumerate() {
            p[t.placed() + i] = a;
        }
        if !found.iter().any(|q| (0..t.placed()).all(|j| (q[j] - p[j]).norm() < 1e-6)) {
            found.push(p);
        }
    }
    found
}

/// Newton's method (with step limits) on the rigid-body equations; true when every
/// equation holds to 1e-11 mm.
fn rigid_newton(t: &Topology, local: &[Vec<Vec2>], known: &[Vec2], x: &mut [f64]) -> bool {
    const N: usize = 3 * MAX_LINKS;
    let n = 3 * t.links();
    // Each joint's ends: (link, place on it), two for a placed joint, one for a known.
    let ends: Vec<Vec<(usize, usize)>> = (0..t.placed() + t.known())
        .map(|j| {
            (0..t.links())
                .filter_map(|l| t.members(l).iter().position(|&m| m as usize == j).map(|k| (l, k)))
                .collect()
        })
        .collect();
    for _ in 0..60 {
        let mut f = [0.0; N];
        let mut jac = [[0.0; N]; N];
        for (j, e) in ends.iter().enumerate() {
            let row = 2 * j;
            for (i, &(l, k)) in e.iter().enumerate() {
                let s = if i == 0 { 1.0 } else { -1.0 };
                let rot = Vec2::from_angle(x[3 * l + 2]);
                let (q, dq) = (Vec2::new(x[3 * l], x[3 * l + 1]) + cmul(rot, local[l][k]), cmul(rot.perp(), local[l][k]));
                f[row] += s * q.x;
                f[row + 1] += s * q.y;
                jac[row][3 * l] += s;
                jac[row + 1][3 * l + 1] += s;
                jac[row][3 * l + 2] += s * dq.x;
                jac[row + 1][3 * l + 2] += s * dq.y;
            }
            if j >= t.placed() {
                f[row] -= known[j - t.placed()].x;
                f[row + 1] -= known[j - t.placed()].y;
            }
        }
        let err = f[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if err < 1e-11 {
            return true;
        }
        // A start that wanders off.
        if err > 1e4 {
            return false;
        }
        let Some(dx) = gauss(&mut jac, &mut f, n) else { return false };
        let big = dx[..n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let s = if big > 50.0 { 50.0 / big } else { 1.0 };
        for (xi, d) in x.iter_mut().zip(dx) {
            *xi -= s * d;
        }
    }
    false
}

fn gauss<const N: usize>(a: &mut [[f64; N]; N], b: &mut [f64; N], n: usize) -> Option<[f64; N]> {
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if a[p][k].abs() < 1e-14 {
            return None;
        }
        a.swap(p, k);
        b.swap(p, k);
        for i in k + 1..n {
            let f = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= f * a[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut x = [0.0; N];
    for i in (0..n).rev() {
        x[i] = (b[i] - (i + 1..n).map(|j| a[i][j] * x[j]).sum::<f64>()) / a[i][i];
    }
    Some(x)
}

fn solver_roots(t: &Topology, c: &GeneralConst, known: &[Vec2]) -> Vec<Root> {
    let plan = plan(t).expect("every Assur class has a plan");
    Scan {
        t,
        c,
        plan: &plan,
        known,
    }
    .roots()
}

#[test]
fn every_six_link_assur_class_can_be_cut_open() {
    let classes = assur_classes(6);
    // The 4-link count (triad and four-loop group) checks the enumeration itself.
    assert_eq!(assur_classes(4).len(), 2);
    assert_eq!(assur_classes(2).len(), 1);
    for (k, class) in classes.iter().enumerate() {
        let (t, _, _) = random_group(class, 6, &mut Rng::new(k as u64));
        let p = plan(&t).unwrap_or_else(|| panic!("class {k} {class:?} has no plan"));
        eprintln!("class {k}: {} outer joints, {} cuts, {} dyads", t.known(), p.cuts, p.dyads);
    }
    assert!(!classes.is_empty());
}

#[test]
fn every_assembly_of_random_six_link_groups_is_the_oracles() {
    let classes = assur_classes(6);
    let mut r = Rng::new(20261224);
    // 200 groups per class here (about a minute); GENERAL_GROUPS=1000 for the full
    // check (4.5 min on one core), GENERAL_STARTS for the oracle's starts.
    let groups: usize = std::env::var("GENERAL_GROUPS").ok().and_then(|v| v.parse().ok()).unwrap_or(200);
    for (k, class) in classes.iter().enumerate() {
        let (mut same_count, mut missed_by_oracle, mut total) = (0, 0, 0);
        let clock = std::time::Instant::now();
        for _ in 0..groups {
            let (t, values, drawn) = random_group(class, 6, &mut r);
            let c = GeneralConst::new(&t, &values);
            let known = drawn[t.placed()..t.placed() + t.known()].to_vec();
            let roots = solver_roots(&t, &c, &known);
            let starts: usize = std::env::var("GENERAL_STARTS").ok().and_then(|v| v.parse().ok()).unwrap_or(250);
            let truth = oracle(&t, &c, &known, starts, &mut r);
            for q in &roots {
                assert!(closure::closes(&t, &c, &q.joints), "class {k}: a root that does not close");
            }
            let tol = agreement(&t, &c, &drawn);
            if !roots.iter().any(|q| (0..t.placed()).all(|j| (q.joints[j] - drawn[j]).norm() <= tol)) {
                explain(&t, &c, &known, &drawn, &roots);
            }
            assert!(
                roots.iter().any(|q| (0..t.placed()).all(|j| (q.joints[j] - drawn[j]).norm() <= tol)),
                "class {k}: the drawn pose is not among the solver's {} roots",
                roots.len()
            );
            for o in &truth {
                let tol = agreement(&t, &c, o);
                if !roots.iter().any(|q| (0..t.placed()).all(|j| (q.joints[j] - o[j]).norm() <= tol)) {
                    explain(&t, &c, &known, o, &roots);
                }
                assert!(
                    roots.iter().any(|q| (0..t.placed()).all(|j| (q.joints[j] - o[j]).norm() <= tol)),
                    "class {k}: the oracle's assembly is not among the solver's {} (oracle {})",
                    roots.len(),
                    truth.len()
                );
            }
            total += roots.len();
            if truth.len() == roots.len() {
                same_count += 1;
            } else {
                missed_by_oracle += roots.len() - truth.len();
            }
        }
        eprintln!(
            "class {k}: {groups} groups, {total} assemblies; same count in {same_count}, {missed_by_oracle} found by the solver alone ({:.1} s)",
            clock.elapsed().as_secs_f64()
        );
    }
}

/// How closely two solvers can agree on an assembly (mm): 1e-9 mm where the closure is
/// well conditioned; near a turning point rounding in the rows (1e-12 mm on a 200 mm
/// group) moves the joints by that over the Jacobian's smallest singular value.
fn agreement(t: &Topology, c: &GeneralConst, p: &Joints) -> f64 {
    1e-9f64.max(1e-12 * 200.0 / closure::sigma_min(t, c, p))
}

fn explain(t: &Topology, c: &GeneralConst, known: &[Vec2], o: &Joints, roots: &[Root]) {
    let pl = plan(t).unwrap();
    let (phis, signs) = pl.cut_of(t, o);
    eprintln!("missed: cut {:?} signs {signs} sigma {} plan {:?}", phis, closure::sigma_min(t, c, o), pl);
    for q in roots {
        let (p2, s2) = pl.cut_of(t, &q.joints);
        eprintln!("  have: cut {:?} signs {s2}", p2);
    }
    let s0 = (known[1] - known[0]).angle();
    if pl.cuts == 2 {
        let h = std::f64::consts::TAU / 96.0;
        let i1 = ((phis[0] - s0).rem_euclid(std::f64::consts::TAU) / h).floor();
        let i2 = ((phis[1] - s0).rem_euclid(std::f64::consts::TAU) / h).floor();
        eprintln!("  in cell at +({:.4}, {:.4}) of h", ((phis[0] - s0).rem_euclid(std::f64::consts::TAU) / h) - i1, ((phis[1] - s0).rem_euclid(std::f64::consts::TAU) / h) - i2);
        for d1 in -1..=2 {
            for d2 in -1..=2 {
                let x = [s0 + h * (i1 + d1 as f64), s0 + h * (i2 + d2 as f64)];
                let v = pl.open(t, c, known, &x, signs).map(|o| (o.residuals[0], o.residuals[1], o.miss, o.slack[0]));
                eprintln!("   corner ({d1},{d2}): {v:?}");
            }
        }
        return;
    }
    let h = std::f64::consts::TAU / 720.0;
    let k0 = ((phis[0] - s0).rem_euclid(std::f64::consts::TAU) / h).floor();
    for dk in -2..=2 {
        let x = s0 + h * (k0 + dk as f64);
        let v = pl.open(t, c, known, &[x, 0.0], signs).map(|o| (o.residuals[0], o.miss));
        eprintln!("   node {dk}: at {:.6} (root +{:.6}) {v:?}", x, x - phis[0]);
    }
    for d in [-2e-2, -1e-2, -5e-3, -2e-3, -1e-3, -1e-4, 0.0, 1e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2] {
        let v = pl.open(t, c, known, &[phis[0] + d, phis[1]], signs).map(|o| (o.residuals[0], o.miss));
        eprintln!("   f({d}) = {v:?}");
    }
}

/// The margin's fast smallest singular value (inverse iteration) against the Jacobi
/// one, at random poses of every class: within 2 % at every one.
#[test]
fn the_fast_smallest_singular_value_is_the_jacobi_one() {
    let classes = assur_classes(6);
    let mut r = Rng::new(7);
    let (mut close, mut total, mut worst) = (0, 0, 0.0f64);
    for class in &classes {
        for _ in 0..100 {
            let (t, values, drawn) = random_group(class, 6, &mut r);
            let c = GeneralConst::new(&t, &values);
            let (fast, exact) = (closure::sigma_min_fast(&t, &c, &drawn), closure::sigma_min(&t, &c, &drawn));
            let rel = (fast - exact) / exact;
            worst = worst.max(rel);
            total += 1;
            if rel.abs() <= 0.02 {
                close += 1;
            }
        }
    }
    eprintln!("{close} of {total} within 2 %, worst {:.2} % above", 100.0 * worst);
    assert_eq!(close, total, "{close} of {total} within 2 %");
}
