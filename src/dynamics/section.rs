//! Area properties of a link's real outline: the convex hull of its joints grown by
//! the bar's half-width (a stadium for two joints or joints in line, a rounded plate
//! otherwise — the outline every drawing and the DXF cut), less the bores at its
//! joints. Exact: the grown hull is the hull itself, a rectangle on each side and a
//! circular sector at each corner.

use crate::geom::Vec2;
use std::f64::consts::{PI, TAU};

/// Area, first and polar second moments of a plane region, all about the origin.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Section {
    /// Area (m²).
    pub area: f64,
    /// ∫ p dA (m³).
    pub first: Vec2,
    /// ∫ |p|² dA (m⁴).
    pub polar: f64,
}

impl Section {
    /// A region of area `area` with its centroid at `c` and polar second moment `own`
    /// about that centroid.
    fn at(area: f64, c: Vec2, own: f64) -> Section {
        Section {
            area,
            first: area * c,
            polar: own + area * c.norm2(),
        }
    }

    fn add(self, o: Section, sign: f64) -> Section {
        Section {
            area: self.area + sign * o.area,
            first: self.first + sign * o.first,
            polar: self.polar + sign * o.polar,
        }
    }

    /// The centroid; `None` for a region without area.
    pub fn centroid(&self) -> Option<Vec2> {
        (self.area > 0.0).then(|| (1.0 / self.area) * self.first)
    }

    /// Polar second moment about the centroid (m⁴); `None` without area.
    pub fn polar_at_centroid(&self) -> Option<f64> {
        self.centroid().map(|c| self.polar - self.area * c.norm2())
    }

    /// The outline of a link with joints `pts` (m): their convex hull grown by `r`
    /// (m), less a bore of diameter `bore` (m) at each joint.
    pub fn of_link(pts: &[Vec2], r: f64, bore: f64) -> Section {
        let grown = grown_hull(&crate::linkage::geometry::hull(pts.to_vec()), r);
        let hole = |&p: &Vec2| {
            let a = 0.25 * PI * bore * bore;
            Section::at(a, p, a * bore * bore / 8.0)
        };
        pts.iter().map(hole).fold(grown, |s, h| s.add(h, -1.0))
    }
}

/// The convex polygon `hull` (counter-clockwise; two points for a segment, one for a
/// point) grown by `r`.
fn grown_hull(hull: &[Vec2], r: f64) -> Section {
    let n = hull.len();
    if n == 0 {
        return Section::default();
    }
    if n == 1 {
        let a = PI * r * r;
        return Section::at(a, hull[0], 0.5 * a * r * r);
    }
    let mut s = Section::default();
    // The polygon itself (nothing for a segment: its two edges cancel).
    for i in 0..n {
        let (p, q) = (hull[i], hull[(i + 1) % n]);
        let cr = p.cross(q);
        s = s.add(
            Section {
                area: 0.5 * cr,
                first: (cr / 6.0) * (p + q),
                polar: cr / 12.0 * (p.norm2() + p.dot(q) + q.norm2()),
            },
            1.0,
        );
    }
    let normal = |i: usize| {
        let e = hull[(i + 1) % n] - hull[i];
        (1.0 / e.norm()) * Vec2::new(e.y, -e.x)
    };
    for i in 0..n {
        let (p, q) = (hull[i], hull[(i + 1) % n]);
        let len = (q - p).norm();
        let nrm = normal(i);
        // The rectangle on side i, outside the polygon.
        let a = len * r;
        s = s.add(
            Section::at(a, 0.5 * (p + q) + (0.5 * r) * nrm, a * (len * len + r * r) / 12.0),
            1.0,
        );
        // The sector at the corner q, from this side's normal to the next side's.
        let next = normal((i + 1) % n);
        let theta = (next.angle() - nrm.angle()).rem_euclid(TAU);
        s = s.add(sector(q, r, nrm, theta), 1.0);
    }
    s
}

/// A circular sector of radius `r` at `centre`, from direction `from` turning `theta`
/// counter-clockwise.
fn sector(centre: Vec2, r: f64, from: Vec2, theta: f64) -> Section {
    if !(theta > 0.0) {
        return Section::default();
    }
    let a = 0.5 * theta * r * r;
    let half = 0.5 * theta;
    let d = 4.0 * r * half.sin() / (3.0 * theta);
    let bisector = from.rotate_cs(half.cos(), half.sin());
    // About the centre θr⁴/4; moved to the sector's own centroid.
    let own = 0.25 * theta * r.powi(4) - a * d * d;
    Section::at(a, centre + d * bisector, own)
}
