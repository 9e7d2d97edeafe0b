//! Link geometry shared by every drawing and the mass model: which links carry an
//! output, a link's plate (the convex hull of its joints when it has an area).

use crate::geom::Vec2;
use crate::linkage::model::{Direction, Linkage};

/// Links an output angle is measured on (highlighted as output links).
pub fn output_links(linkage: &Linkage) -> Vec<usize> {
    let mut out = Vec::new();
    for o in &linkage.outputs {
        for d in [o.direction, o.relative_to] {
            if let Direction::Joints(a, b) = d
                && let Some(l) = linkage
                    .links
                    .iter()
                    .position(|l| l.joints.contains(&a) && l.joints.contains(&b))
                && !out.contains(&l)
            {
                out.push(l);
            }
        }
    }
    out
}

/// Convex hull (counter-clockwise) of a few points.
pub fn hull(mut pts: Vec<Vec2>) -> Vec<Vec2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    if pts.len() < 3 {
        return pts;
    }
    let mut h: Vec<Vec2> = Vec::new();
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &Vec2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while h.len() >= start + 2 && (h[h.len() - 1] - h[h.len() - 2]).cross(p - h[h.len() - 2]) <= 0.0 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
    }
    h
}

/// The plate of a link with joints `pts`: their convex hull when it has an area worth
/// filling (at least 1e-6 of its perimeter squared), else `None` — a link whose joints
/// are (nearly) in line is its bars. Every drawing (renderer, SVG, GIF, DXF) draws a
/// link as this plate, if any, plus a bar between each pair of its joints: the hull of
/// the joints grown by the bar's half-width.
pub fn plate(pts: &[Vec2]) -> Option<Vec<Vec2>> {
    let h = hull(pts.to_vec());
    if h.len() < 3 {
        return None;
    }
    let n = h.len();
    let area2: f64 = (0..n).map(|i| h[i].cross(h[(i + 1) % n])).sum();
    let perimeter: f64 = (0..n).map(|i| (h[(i + 1) % n] - h[i]).norm()).sum();
    (area2.abs() >= 2e-6 * perimeter * perimeter).then_some(h)
}

/// The two hole centres closest together on one part — a moving link, or the ground
/// frame's pivots — with joint `j` at `pos(j)` (mm): their distance (mm) and joints.
/// Links are rigid, so any pose gives the same answer. `None` when no part has two
/// joints.
pub fn closest_holes(linkage: &Linkage, pos: impl Fn(usize) -> Vec2) -> Option<(f64, usize, usize)> {
    let parts = linkage
        .links
        .iter()
        .map(|l| l.joints.as_slice())
        .chain(std::iter::once(linkage.ground_joints.as_slice()));
    let mut best: Option<(f64, usize, usize)> = None;
    for joints in parts {
        for (k, &a) in joints.iter().enumerate() {
            for &b in &joints[k + 1..] {
                let d = (pos(b) - pos(a)).norm();
                // NaN (a pose that did not close) counts as coincident holes.
                let d = if d.is_nan() { 0.0 } else { d };
                if best.is_none_or(|x| d < x.0) {
                    best = Some((d, a, b));
                }
            }
        }
    }
    best
}
