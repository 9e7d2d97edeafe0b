//! Schematic drawings of linkages as SVG: ground pivots hatched, output links
//! highlighted, ternary links as plates, joint letters. Used for the type catalogue
//! (`exolink types --svg DIR`) and as the GUI's type thumbnails.

use crate::geom::Vec2;
use crate::linkage::geometry::{output_links, plate};
use crate::linkage::kinematics::KinematicsError;
use crate::linkage::model::Linkage;
use std::fmt::Write;

/// Size and look of a schematic.
#[derive(Clone, Debug)]
pub struct Style {
    /// Canvas width (SVG user units ≈ px).
    pub width: f64,
    /// Canvas height.
    pub height: f64,
    /// Show joint letters.
    pub labels: bool,
}

impl Default for Style {
    fn default() -> Self {
        Self {
            width: 320.0,
            height: 260.0,
            labels: true,
        }
    }
}

pub use crate::text::xml_escape;

/// Greedy word wrap to lines of at most `width` characters.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for w in text.split_whitespace() {
        if !cur.is_empty() && cur.chars().count() + 1 + w.chars().count() > width {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur.push_str(w);
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

/// Height (px) of a drawing's title block.
pub const HEADER: f64 = 50.0;

/// The map from linkage coordinates (mm, y up) to drawing coordinates (px, y down) that
/// fits `pos` into `style`'s canvas below a title block of height `header`.
pub fn fit(pos: &[Vec2], style: &Style, header: f64) -> impl Fn(Vec2) -> Vec2 + use<> {
    let (mut lo, mut hi) = (
        Vec2::new(f64::INFINITY, f64::INFINITY),
        Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for q in pos {
        lo = Vec2::new(lo.x.min(q.x), lo.y.min(q.y));
        hi = Vec2::new(hi.x.max(q.x), hi.y.max(q.y));
    }
    let margin = 22.0;
    let span = Vec2::new((hi.x - lo.x).max(1.0), (hi.y - lo.y).max(1.0));
    let scale = ((style.width - 2.0 * margin) / span.x).min((style.height - header - 2.0 * margin) / span.y);
    let cx = 0.5 * (style.width - scale * span.x);
    let cy = header + 0.5 * (style.height - header - scale * span.y);
    move |q: Vec2| Vec2::new(cx + scale * (q.x - lo.x), cy + scale * (hi.y - q.y))
}

/// Draws `linkage` with `values` at gait `phase` as a standalone SVG document.
pub fn svg(
    linkage: &Linkage,
    values: &[f64],
    phase: f64,
    title: &str,
    subtitle: &str,
    style: &Style,
) -> Result<String, String> {
    let p = linkage.prepare(values).map_err(|e| e.to_string())?;
    let pos = p.pose_at_phase(phase).map_err(|e: KinematicsError| e.to_string())?;
    let header = if title.is_empty() { 0.0 } else { HEADER };
    let to = fit(&pos, style, header);
    let highlight = output_links(linkage);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif">"#,
        w = style.width,
        h = style.height
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    if !title.is_empty() {
        let _ = writeln!(
            s,
            r##"<text x="10" y="18" font-size="15" font-weight="bold" fill="#222">{}</text>"##,
            xml_escape(title)
        );
        for (i, line) in wrap(subtitle, (style.width / 5.6) as usize).iter().take(2).enumerate() {
            let _ = writeln!(
                s,
                r##"<text x="10" y="{}" font-size="10" fill="#555">{}</text>"##,
                31 + 12 * i,
                xml_escape(line)
            );
        }
    }
    // Ground pivots: a triangle on hatching.
    for &g in &linkage.ground_joints {
        let c = to(pos[g]);
        let (w, h) = (9.0, 11.0);
        let _ = writeln!(
            s,
            r##"<path d="M{:.1},{:.1} L{:.1},{:.1} L{:.1},{:.1} Z" fill="#dddddd" stroke="#333" stroke-width="1.2"/>"##,
            c.x,
            c.y,
            c.x - w,
            c.y + h,
            c.x + w,
            c.y + h
        );
        let base = c.y + h;
        let _ = writeln!(
            s,
            r##"<line x1="{:.1}" y1="{base:.1}" x2="{:.1}" y2="{base:.1}" stroke="#333" stroke-width="1.2"/>"##,
            c.x - w - 3.0,
            c.x + w + 3.0
        );
        for k in 0..5 {
            let x = c.x - w - 1.0 + 5.0 * f64::from(k);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{base:.1}" x2="{:.1}" y2="{:.1}" stroke="#333" stroke-width="0.8"/>"##,
                x - 4.0,
                base + 4.5
            );
        }
    }
    // Links: plates for ternary and larger, bars for binary; output links in colour.
    for (li, l) in linkage.links.iter().enumerate() {
        let out = highlight.contains(&li);
        let crank = li == linkage.crank().0;
        let (fill, stroke) = if out {
            ("#f2b872", "#c0661a")
        } else if crank {
            ("#9fd3a8", "#2e7d3a")
        } else {
            ("#c9d3de", "#5a6b7d")
        };
        let pts: Vec<Vec2> = l.joints.iter().map(|&j| to(pos[j])).collect();
        if let Some(hp) = plate(&pts) {
            let d: Vec<String> = hp.iter().map(|q| format!("{:.1},{:.1}", q.x, q.y)).collect();
            let _ = writeln!(
                s,
                r#"<polygon points="{}" fill="{fill}" fill-opacity="0.75" stroke="{stroke}" stroke-width="5" stroke-linejoin="round"/>"#,
                d.join(" ")
            );
        } else {
            for (i, a) in pts.iter().enumerate() {
                for b in &pts[i + 1..] {
                    let _ = writeln!(
                        s,
                        r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{stroke}" stroke-width="6" stroke-linecap="round"/>"#,
                        a.x, a.y, b.x, b.y
                    );
                }
            }
        }
    }
    // Joints with letters, labels pushed away from the drawing's centre.
    let centre = pos.iter().fold(Vec2::ZERO, |a, &b| a + b);
    let centre = (1.0 / pos.len().max(1) as f64) * centre;
    for (j, q) in pos.iter().enumerate() {
        let c = to(*q);
        let _ = writeln!(
            s,
            r##"<circle cx="{:.1}" cy="{:.1}" r="3.6" fill="#ffffff" stroke="#222" stroke-width="1.4"/>"##,
            c.x, c.y
        );
        if style.labels {
            let away = *q - centre;
            let n = away.norm();
            let dir = if n > 0.0 { (1.0 / n) * away } else { Vec2::new(0.0, 1.0) };
            let t = Vec2::new(c.x + 9.0 * dir.x - 4.0, c.y - 9.0 * dir.y + 4.0);
            let _ = writeln!(
                s,
                r##"<text x="{:.1}" y="{:.1}" font-size="11" fill="#111">{}</text>"##,
                t.x,
                t.y,
                xml_escape(&linkage.joints[j])
            );
        }
    }
    s.push_str("</svg>\n");
    Ok(s)
}
