//! A general group's closure in its joints' coordinates: the rows, their Jacobian, a
//! dense LU solve, Newton's method, the singular values and the joints' rates.

use super::{GeneralConst, MAX_JOINTS, MAX_ROWS, Topology, cmul};
use crate::geom::Vec2;

/// The joints of a group (placed, then known), mm.
pub(super) type Joints = [Vec2; MAX_JOINTS];

/// One row's gradient with respect to one joint: `(row, joint, ∂/∂x, ∂/∂y)`.
type Entry = (usize, usize, f64, f64);

/// The closure rows at `p` (mm): per link the base line's length error
/// (|p₁ − p₀|² − L²)/(2L), which is |p₁ − p₀| − L to first order, and for each further
/// joint the two coordinates of `p_k − p₀ − z_k·(p₁ − p₀)`, `z_k = c_k / L` its place
/// `c_k` on the link relative to the base line.
pub(super) fn rows(t: &Topology, c: &GeneralConst, p: &Joints) -> [f64; MAX_ROWS] {
    let mut r = [0.0; MAX_ROWS];
    for l in 0..t.links() {
        let (o, m, len) = (t.offset(l), t.members(l), c.base(t, l));
        let (p0, p1) = (p[m[0] as usize], p[m[1] as usize]);
        let base = p1 - p0;
        r[o] = (base.norm2() - len * len) / (2.0 * len);
        for k in 2..m.len() {
            let z = (1.0 / len) * c.local(t, l, k);
            let d = p[m[k] as usize] - p0 - cmul(z, base);
            (r[o + 2 * k - 3], r[o + 2 * k - 2]) = (d.x, d.y);
        }
    }
    r
}

/// Every nonzero gradient entry of the rows at `p`, for placed and known joints alike.
fn entries(t: &Topology, c: &GeneralConst, p: &Joints, mut f: impl FnMut(Entry)) {
    for l in 0..t.links() {
        let (o, m, len) = (t.offset(l), t.members(l), c.base(t, l));
        let (j0, j1) = (m[0] as usize, m[1] as usize);
        let g = (1.0 / len) * (p[j1] - p[j0]);
        f((o, j1, g.x, g.y));
        f((o, j0, -g.x, -g.y));
        for k in 2..m.len() {
            let z = (1.0 / len) * c.local(t, l, k);
            let (rx, ry) = (o + 2 * k - 3, o + 2 * k - 2);
            // d = p_k − p₀ − Z(p₁ − p₀), Z = [[zx, −zy], [zy, zx]].
            f((rx, m[k] as usize, 1.0, 0.0));
            f((ry, m[k] as usize, 0.0, 1.0));
            f((rx, j0, z.x - 1.0, -z.y));
            f((ry, j0, z.y, z.x - 1.0));
            f((rx, j1, -z.x, z.y));
            f((ry, j1, -z.y, -z.x));
        }
    }
}

/// The Jacobian of the rows in the placed joints' coordinates (x₀, y₀, x₁, …).
pub(super) fn jacobian(t: &Topology, c: &GeneralConst, p: &Joints) -> [[f64; MAX_ROWS]; MAX_ROWS] {
    let mut a = [[0.0; MAX_ROWS]; MAX_ROWS];
    entries(t, c, p, |(r, j, gx, gy)| {
        if j < t.placed() {
            a[r][2 * j] += gx;
            a[r][2 * j + 1] += gy;
        }
    });
    a
}

/// The rows' rate from the known joints' motion `v` (their gradient times `v`).
fn known_part(t: &Topology, c: &GeneralConst, p: &Joints, v: &Joints) -> [f64; MAX_ROWS] {
    let mut out = [0.0; MAX_ROWS];
    entries(t, c, p, |(r, j, gx, gy)| {
        if j >= t.placed() {
            out[r] += gx * v[j].x + gy * v[j].y;
        }
    });
    out
}

/// LU factors with partial pivoting of the leading `n`×`n` block.
pub(super) struct Lu {
    m: [[f64; MAX_ROWS]; MAX_ROWS],
    perm: [usize; MAX_ROWS],
    n: usize,
    /// The sign of the determinant.
    pub sign: f64,
}

impl Lu {
    /// `None` where a pivot is below 1e-13 of the largest entry (singular to rounding).
    pub fn new(mut m: [[f64; MAX_ROWS]; MAX_ROWS], n: usize) -> Option<Self> {
        let mut scale = 0.0f64;
        for row in &m[..n] {
            for x in &row[..n] {
                scale = scale.max(x.abs());
            }
        }
        let mut perm = std::array::from_fn(|i| i);
        let mut sign = 1.0;
        for k in 0..n {
            let mut piv = k;
            for i in k + 1..n {
                if m[i][k].abs() > m[piv][k].abs() {
                    piv = i;
                }
            }
            if !(m[piv][k].abs() > 1e-13 * scale) {
                return None;
            }
            if piv != k {
                // Only the leading n columns: a whole row is mostly padding.
                for j in 0..n {
                    (m[piv][j], m[k][j]) = (m[k][j], m[piv][j]);
                }
                perm.swap(piv, k);
                sign = -sign;
            }
            if m[k][k] < 0.0 {
                sign = -sign;
            }
            let pivot = m[k];
            for row in &mut m[k + 1..n] {
                // The Jacobian is sparse (at most six entries a row): most rows need
                // no elimination.
                if row[k] == 0.0 {
                    continue;
                }
                let f = row[k] / pivot[k];
                row[k] = f;
                for j in k + 1..n {
                    row[j] -= f * pivot[j];
                }
            }
        }
        Some(Self { m, perm, n, sign })
    }

    /// x with Aᵀ x = b (A = Pᵀ L U, so Uᵀ Lᵀ (P x) = b).
    pub fn solve_transposed(&self, b: &[f64; MAX_ROWS]) -> [f64; MAX_ROWS] {
        let n = self.n;
        let mut w = [0.0; MAX_ROWS];
        for i in 0..n {
            w[i] = (b[i] - (0..i).map(|j| self.m[j][i] * w[j]).sum::<f64>()) / self.m[i][i];
        }
        for i in (0..n).rev() {
            w[i] -= (i + 1..n).map(|j| self.m[j][i] * w[j]).sum::<f64>();
        }
        let mut x = [0.0; MAX_ROWS];
        for i in 0..n {
            x[self.perm[i]] = w[i];
        }
        x
    }

    /// x with A x = b.
    pub fn solve(&self, b: &[f64; MAX_ROWS]) -> [f64; MAX_ROWS] {
        let n = self.n;
        let mut x = [0.0; MAX_ROWS];
        for i in 0..n {
            x[i] = b[self.perm[i]] - (0..i).map(|j| self.m[i][j] * x[j]).sum::<f64>();
        }
        for i in (0..n).rev() {
            x[i] = (x[i] - (i + 1..n).map(|j| self.m[i][j] * x[j]).sum::<f64>()) / self.m[i][i];
        }
        x
    }
}

/// The largest row error (mm); infinite where a joint is not a number (a pose not yet
/// solved), which `f64::max` would skip.
pub(super) fn error(t: &Topology, c: &GeneralConst, p: &Joints) -> f64 {
    rows(t, c, p)[..t.rows()]
        .iter()
        .fold(0.0f64, |m, x| if x.is_nan() { f64::INFINITY } else { m.max(x.abs()) })
}

/// True when `p` closes the group to 1e-9 of its size.
pub(super) fn closes(t: &Topology, c: &GeneralConst, p: &Joints) -> bool {
    error(t, c, p) <= 1e-9 * (1.0 + c.size)
}

/// Newton's method on the closure from `p` (placed joints moved, known ones kept), at
/// most `iterations` steps, each at most a fifth of the group's size per joint, until
/// the rows are at rounding or stop shrinking (or, still far from closing, stop halving
/// in four steps). The sign of the Jacobian's determinant at
/// the closed pose, or `None` when it does not converge to 1e-9 of the group's size or
/// a step is singular.
pub(super) fn newton(t: &Topology, c: &GeneralConst, p: &mut Joints, iterations: usize) -> Option<f64> {
    let (n, done) = (t.rows(), 1e-14 * (1.0 + c.size));
    let mut last = f64::INFINITY;
    // The errors of the last four iterations: an iterate still far from closing that
    // has not halved its error in four steps is wandering (there is no root near, or
    // the start is past a fold), and is given up.
    let mut recent = [f64::INFINITY; 4];
    for i in 0..iterations {
        let r = rows(t, c, p);
        let err = r[..n].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if err <= done || (err >= 0.5 * last && err <= 1e-9 * (1.0 + c.size)) {
            break;
        }
        if i >= 8 && err > 0.5 * recent[i % 4] && err > 1e-3 * (1.0 + c.size) {
            return None;
        }
        recent[i % 4] = err;
        last = err;
        let lu = Lu::new(jacobian(t, c, p), n)?;
        let dx = lu.solve(&r);
        let big = (0..t.placed()).map(|j| dx[2 * j].hypot(dx[2 * j + 1])).fold(0.0, f64::max);
        let damp = if big > 0.2 * c.size { 0.2 * c.size / big } else { 1.0 };
        for j in 0..t.placed() {
            p[j] = p[j] - damp * Vec2::new(dx[2 * j], dx[2 * j + 1]);
        }
    }
    if closes(t, c, p) {
        Lu::new(jacobian(t, c, p), n).map(|lu| lu.sign)
    } else {
        None
    }
}

/// The smallest singular value of the Jacobian at `p` by inverse iteration on JᵀJ
/// (x ← J⁻¹J⁻ᵀx from a fixed start, each step an LU solve each way, until the growth
/// settles to 1e-4, at most 40 steps): a fraction of [`sigma_min`]'s cost per sample.
/// 0 where the Jacobian is singular.
pub(super) fn sigma_min_fast(t: &Topology, c: &GeneralConst, p: &Joints) -> f64 {
    let n = t.rows();
    let Some(lu) = Lu::new(jacobian(t, c, p), n) else { return 0.0 };
    let mut x = [0.0; MAX_ROWS];
    for (i, v) in x.iter_mut().take(n).enumerate() {
        *v = 1.0 + 0.1 * i as f64;
    }
    let mut grow = 0.0f64;
    for _ in 0..40 {
        let norm = x[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
        for v in x.iter_mut().take(n) {
            *v /= norm;
        }
        x = lu.solve(&lu.solve_transposed(&x));
        let before = grow;
        grow = x[..n].iter().map(|v| v * v).sum::<f64>().sqrt();
        if (grow - before).abs() <= 1e-4 * grow {
            break;
        }
    }
    if grow > 0.0 && grow.is_finite() { 1.0 / grow.sqrt() } else { 0.0 }
}

/// The smallest singular value of the Jacobian at `p` (one-sided Jacobi rotations on
/// its columns until they are orthogonal to 1e-15): the reference the tests hold
/// [`sigma_min_fast`] to.
#[cfg(test)]
pub(super) fn sigma_min(t: &Topology, c: &GeneralConst, p: &Joints) -> f64 {
    let n = t.rows();
    let mut a = jacobian(t, c, p);
    for _ in 0..30 {
        let mut rotated = false;
        for i in 0..n {
            for j in i + 1..n {
                let (mut aa, mut bb, mut ab) = (0.0, 0.0, 0.0);
                for r in 0..n {
                    aa += a[r][i] * a[r][i];
                    bb += a[r][j] * a[r][j];
                    ab += a[r][i] * a[r][j];
                }
                if ab.abs() <= 1e-15 * (aa * bb).sqrt() {
                    continue;
                }
                rotated = true;
                let zeta = (bb - aa) / (2.0 * ab);
                let tn = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let cs = 1.0 / (1.0 + tn * tn).sqrt();
                let sn = cs * tn;
                for r in 0..n {
                    let (x, y) = (a[r][i], a[r][j]);
                    a[r][i] = cs * x - sn * y;
                    a[r][j] = sn * x + cs * y;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    (0..n)
        .map(|i| (0..n).map(|r| a[r][i] * a[r][i]).sum::<f64>().sqrt())
        .fold(f64::INFINITY, f64::min)
}

/// Velocities and accelerations (mm/s, mm/s²) of the placed joints at a closed pose
/// `p` whose known joints move with `v` and `a` (the placed entries ignored): the rows
/// stay zero, so J·v = −(known part), and J·a = −(known part of a) − h, h the rows'
/// second derivative along the motion (|v₁ − v₀|²/L on a base row; the other rows are
/// linear). `None` where the Jacobian is singular.
pub(super) fn rates(t: &Topology, c: &GeneralConst, p: &Joints, v: &Joints, a: &Joints) -> Option<(Joints, Joints)> {
    let lu = Lu::new(jacobian(t, c, p), t.rows())?;
    let rhs = known_part(t, c, p, v).map(|x| -x);
    let x = lu.solve(&rhs);
    let mut vel = *v;
    for j in 0..t.placed() {
        vel[j] = Vec2::new(x[2 * j], x[2 * j + 1]);
    }
    let mut rhs = known_part(t, c, p, a).map(|x| -x);
    for l in 0..t.links() {
        let m = t.members(l);
        let dv = vel[m[1] as usize] - vel[m[0] as usize];
        rhs[t.offset(l)] -= dv.norm2() / c.base(t, l);
    }
    let y = lu.solve(&rhs);
    let mut acc = *a;
    for j in 0..t.placed() {
        acc[j] = Vec2::new(y[2 * j], y[2 * j + 1]);
    }
    Some((vel, acc))
}

/// The transmission index at a closed pose (see [`crate::linkage::groups::Group::transmission`]):
/// over the group's binary links, the two-force members, the smallest cos α, α the angle
/// between a member's line and the relative velocity of its ends in the motion the group
/// gains when that member alone stretches (its base row driven at unit rate, the others
/// held). 0 where the closure is singular; `None` where `p` does not close or the group
/// has no binary link.
pub(super) fn transmission(t: &Topology, c: &GeneralConst, p: &Joints) -> Option<f64> {
    if !closes(t, c, p) {
        return None;
    }
    let members: Vec<usize> = (0..t.links()).filter(|&l| t.members(l).len() == 2).collect();
    if members.is_empty() {
        return None;
    }
    let Some(lu) = Lu::new(jacobian(t, c, p), t.rows()) else {
        return Some(0.0);
    };
    let speed = |x: &[f64; MAX_ROWS], j: usize| {
        if j < t.placed() {
            Vec2::new(x[2 * j], x[2 * j + 1])
        } else {
            Vec2::ZERO
        }
    };
    let mut worst = 1.0f64;
    for l in members {
        let mut e = [0.0; MAX_ROWS];
        e[t.offset(l)] = 1.0;
        let x = lu.solve(&e);
        let m = t.members(l);
        let (i, j) = (m[0] as usize, m[1] as usize);
        let (d, w) = (p[j] - p[i], speed(&x, j) - speed(&x, i));
        let (nd, nw) = (d.norm(), w.norm());
        if nd > 0.0 && nw > 0.0 {
            worst = worst.min((d.dot(w) / (nd * nw)).abs());
        }
    }
    Some(worst)
}

/// The singularity margin (mm) at a closed pose: no pose of the placed joints within
/// this distance of `p` (Euclidean over all of them) has a singular closure. The rows'
/// Jacobian changes by at most 2√2/L_min (spectral norm) per mm the joints move: only
/// the base rows are not linear, each changes by (δ₁ − δ₀)/L, and a joint lies on at
/// most two links. So the margin is σ_min·L_min/(2√2), σ_min the Jacobian's smallest
/// singular value: a bound that holds for every way the joints may move, so it is
/// cautious where the group can move only one way.
pub(super) fn margin(t: &Topology, c: &GeneralConst, p: &Joints) -> f64 {
    let shortest = (0..t.links()).map(|l| c.base(t, l)).fold(f64::INFINITY, f64::min);
    sigma_min_fast(t, c, p) * shortest / (2.0 * std::f64::consts::SQRT_2)
}
