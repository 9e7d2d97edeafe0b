//! Reference gait: joint angles over one stride, periodic interpolation, ranges of
//! motion and per-joint safety limits.
//!
//! The default is thesis Table 4.1 (Bovi et al. 2011), embedded from
//! `assets/gait_bovi2011.csv`, with the joint limits of thesis eq. 4.22 (hip corrected
//! to −0.52 < θ < 1.92 rad; the printed eq. 4.22 has a typo there).

pub mod c3d;
pub mod import;
pub mod set;

use std::f64::consts::PI;

/// The embedded thesis gait table (CSV).
pub const THESIS_GAIT_CSV: &str = include_str!("../../assets/gait_bovi2011.csv");

/// One joint's reference curve.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitJoint {
    /// Joint name, matched against a linkage's output names (`hip`, `knee`).
    pub name: String,
    /// Angle (rad) at each of [`Gait::phases`].
    pub values_rad: Vec<f64>,
    /// Safe range (rad) the exoskeleton must stay strictly inside over the whole cycle.
    pub limits_rad: (f64, f64),
    /// Standard deviation (rad) across strides at each phase, when the gait is a mean
    /// of several strides (the gait-lab band, mean ± SD).
    pub sd_rad: Option<Vec<f64>>,
}

/// A reference gait over one stride.
#[derive(Clone, Debug, PartialEq)]
pub struct Gait {
    /// Where it came from.
    pub source: String,
    /// Sample phases in [0, 1], strictly increasing, first 0. A last phase of exactly 1
    /// is the stride's end (the same instant as 0 of the next stride).
    pub phases: Vec<f64>,
    /// The joints.
    pub joints: Vec<GaitJoint>,
}

/// A malformed gait table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// A problem at a line (1-based) and column (1-based, 0 = whole line).
    #[error("gait table, line {line}, column {column}: {message}")]
    At {
        /// Line number.
        line: usize,
        /// Column number.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A problem with the table as a whole.
    #[error("gait table: {0}")]
    Table(String),
}

/// The largest gap between samples (as a fraction of the cycle, the wrap from the last
/// sample to the next cycle's 0 included) a gait may have: 2.5 median steps, and never
/// less than 10 % of the cycle (so a table that is dense in one part and coarse in the
/// rest still passes). The thesis table samples every 5 %.
fn largest_gap_allowed(median_step: f64) -> f64 {
    (2.5 * median_step).max(0.1)
}

/// `Ok` when sorted phases in [0, 1] starting at 0 cover the whole cycle: no gap (the
/// wrap from the last phase to 1 included) wider than 2.5 median steps or 10 % of the cycle, whichever is more. A table
/// of 0–30 % would otherwise be read periodically and scored on a third of the
/// stride.
pub fn check_coverage(phases: &[f64]) -> Result<(), GaitError> {
    let Some(&last) = phases.last() else {
        return Err(GaitError::Table("no samples".into()));
    };
    let mut steps: Vec<f64> = phases.windows(2).map(|w| w[1] - w[0]).collect();
    steps.push(1.0 - last);
    let (k, gap) = steps
        .iter()
        .copied()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, 0.0));
    let mut sorted: Vec<f64> = steps[..steps.len() - 1].to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(1.0);
    if gap > largest_gap_allowed(median) + 1e-9 {
        let from = phases[k];
        let to = phases.get(k + 1).copied().unwrap_or(1.0);
        return Err(GaitError::Table(format!(
            "the samples cover {:.1}–{:.1} % of the cycle with no sample between {:.1} % and {:.1} %: a gait must cover the whole cycle",
            100.0 * phases[0],
            100.0 * last,
            100.0 * from,
            100.0 * to
        )));
    }
    Ok(())
}

/// Thesis eq. 4.22 limits (rad), the hip corrected to −0.52 < θ < 1.92 (the printed
/// range is a typo).
pub fn thesis_limits(joint: &str) -> Option<(f64, f64)> {
    match joint {
        "hip" => Some((-0.52, 1.92)),
        "knee" => Some((0.09, 2.53)),
        _ => None,
    }
}

impl Gait {
    /// The thesis reference gait (Table 4.1) with the eq. 4.22 limits.
    pub fn thesis() -> Gait {
        // Invariant: the embedded asset is valid; `tests/gait.rs` parses it.
        match Gait::from_csv(THESIS_GAIT_CSV, "thesis Table 4.1 (Bovi et al. 2011)") {
            Ok(g) => g,
            Err(e) => unreachable!("embedded gait asset is invalid: {e}"),
        }
    }

    /// Parses the compact table format of `assets/gait_bovi2011.csv`: `#` comments, a
    /// header `gait_cycle_percent,<joint>_<unit>,...` with unit `rad`, `deg` or
    /// `1e-2rad`, then one row per phase (percent, 0–100). Limits come from
    /// [`thesis_limits`] where the joint is known, else (−π, π).
    pub fn from_csv(text: &str, source: &str) -> Result<Gait, GaitError> {
        let mut rows = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
        let (hline, header) = rows.next().ok_or_else(|| GaitError::Table("no header row".into()))?;
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        if cols.first() != Some(&"gait_cycle_percent") {
            return Err(GaitError::At {
                line: hline,
                column: 1,
                message: format!("first column must be `gait_cycle_percent`, found {:?}", cols.first()),
            });
        }
        if cols.len() < 2 {
            return Err(GaitError::At {
                line: hline,
                column: 0,
                message: "need at least one joint column".into(),
            });
        }
        let mut joints = Vec::new();
        let mut scales = Vec::new();
        for (ci, c) in cols.iter().enumerate().skip(1) {
            let (name, scale) = if let Some(n) = c.strip_suffix("_1e-2rad") {
                (n, 0.01)
            } else if let Some(n) = c.strip_suffix("_rad") {
                (n, 1.0)
            } else if let Some(n) = c.strip_suffix("_deg") {
                (n, PI / 180.0)
            } else {
                return Err(GaitError::At {
                    line: hline,
                    column: ci + 1,
                    message: format!("column `{c}` must end in _rad, _deg or _1e-2rad"),
                });
            };
            if name.is_empty() || joints.iter().any(|j: &GaitJoint| j.name == name) {
                return Err(GaitError::At {
                    line: hline,
                    column: ci + 1,
                    message: format!("joint name `{name}` is empty or repeated"),
                });
            }
            joints.push(GaitJoint {
                name: name.into(),
                values_rad: Vec::new(),
                limits_rad: thesis_limits(name).unwrap_or((-PI, PI)),
                sd_rad: None,
            });
            scales.push(scale);
        }
        let mut phases = Vec::new();
        for (line, row) in rows {
            if phases.len() >= 100_000 {
                return Err(GaitError::Table("more than 100000 rows".into()));
            }
            let cells: Vec<&str> = row.split(',').map(str::trim).collect();
            if cells.len() != cols.len() {
                return Err(GaitError::At {
                    line,
                    column: 0,
                    message: format!("expected {} columns, found {}", cols.len(), cells.len()),
                });
            }
            let mut nums = Vec::with_capacity(cells.len());
            for (ci, cell) in cells.iter().enumerate() {
                let v: f64 = cell.parse().map_err(|_| GaitError::At {
                    line,
                    column: ci + 1,
                    message: format!("`{cell}` is not a number"),
                })?;
                if !v.is_finite() {
                    return Err(GaitError::At {
                        line,
                        column: ci + 1,
                        message: "value is not finite".into(),
                    });
                }
                nums.push(v);
            }
            let phase = nums[0] / 100.0;
            let ok = (0.0..=1.0).contains(&phase) && phases.last().is_none_or(|&p| phase > p);
            if !ok {
                return Err(GaitError::At {
                    line,
                    column: 1,
                    message: format!("phase {}% must be in 0–100 and increasing", nums[0]),
                });
            }
            phases.push(phase);
            for ((j, v), s) in joints.iter_mut().zip(&nums[1..]).zip(&scales) {
                j.values_rad.push(v * s);
            }
        }
        Gait::new(source, phases, joints)
    }

    /// Builds and checks a gait, the one check every gait passes wherever it enters
    /// (import, `--gait`, a project file, the app): at least 4 samples, first phase 0,
    /// increasing in [0, 1] and covering the whole cycle ([`check_coverage`]); per
    /// joint a finite value per phase within ±180°, limits inside ±180°, and an SD ≥ 0
    /// per phase when there is a band.
    pub fn new(source: &str, phases: Vec<f64>, joints: Vec<GaitJoint>) -> Result<Gait, GaitError> {
        if phases.len() < 4 {
            return Err(GaitError::Table(format!(
                "need at least 4 samples, found {}",
                phases.len()
            )));
        }
        if phases[0] != 0.0 {
            return Err(GaitError::Table("the first sample must be at phase 0".into()));
        }
        if phases.windows(2).any(|w| w[1] <= w[0]) || phases.iter().any(|p| !(0.0..=1.0).contains(p)) {
            return Err(GaitError::Table("phases must increase within [0, 1]".into()));
        }
        check_coverage(&phases)?;
        if joints.is_empty() {
            return Err(GaitError::Table("a gait needs at least one joint".into()));
        }
        for (i, j) in joints.iter().enumerate() {
            if joints[..i].iter().any(|o| o.name == j.name) {
                return Err(GaitError::Table(format!("joint `{}` appears twice", j.name)));
            }
            let (lo, hi) = j.limits_rad;
            if !(lo.is_finite() && hi.is_finite() && lo < hi && lo >= -PI && hi <= PI) {
                return Err(GaitError::Table(format!(
                    "joint `{}`: limits [{}, {}] rad are not a range within ±π (±180°)",
                    j.name,
                    crate::text::num(lo),
                    crate::text::num(hi)
                )));
            }
        }
        for j in &joints {
            if j.values_rad.len() != phases.len() || j.values_rad.iter().any(|v| !v.is_finite()) {
                return Err(GaitError::Table(format!(
                    "joint `{}` needs one finite value per phase",
                    j.name
                )));
            }
            // No hip or knee moves beyond ±180°: a value past it is corrupt or in the
            // wrong unit, and would make any design look perfect or fail.
            if let Some(k) = j.values_rad.iter().position(|v| v.abs() > std::f64::consts::PI) {
                return Err(GaitError::Table(format!(
                    "joint `{}` reaches {:.4e} rad at {:.1} % of the cycle: no joint angle lies beyond ±180° (a corrupt value or the wrong unit?)",
                    j.name,
                    j.values_rad[k],
                    100.0 * phases[k]
                )));
            }
            let bad_sd = |sd: &Vec<f64>| sd.len() != phases.len() || sd.iter().any(|v| !(v.is_finite() && *v >= 0.0));
            if j.sd_rad.as_ref().is_some_and(bad_sd) {
                return Err(GaitError::Table(format!(
                    "joint `{}` needs one finite SD ≥ 0 per phase",
                    j.name
                )));
            }
        }
        Ok(Gait {
            source: source.into(),
            phases,
            joints,
        })
    }

    /// A line per joint whose reference leaves its safety limits: how far, and where.
    /// Such a gait is valid (a device may be held safer than the recording), but no
    /// design that stays inside the limits can follow it there.
    pub fn limit_excursions(&self) -> Vec<String> {
        let mut out = Vec::new();
        for j in &self.joints {
            let (lo, hi) = j.limits_rad;
            let worst = j
                .values_rad
                .iter()
                .enumerate()
                .map(|(k, &v)| (k, v, (lo - v).max(v - hi)))
                .max_by(|a, b| a.2.total_cmp(&b.2));
            if let Some((k, v, by)) = worst
                && by > 0.0
            {
                out.push(format!(
                    "the {} reaches {v:.3} rad ({:.1}°) at {:.0} % of the cycle, {by:.3} rad outside its safety limits {lo:.2}–{hi:.2} rad: designs are kept inside the limits, so none can follow the gait there",
                    j.name,
                    v.to_degrees(),
                    100.0 * self.phases[k]
                ));
            }
        }
        out
    }

    /// Index of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Range of motion (rad) of joint `j`: max − min of its samples.
    pub fn range_of_motion(&self, j: usize) -> f64 {
        let v = &self.joints[j].values_rad;
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        hi - lo
    }

    /// True when the table's last sample is the stride's end (phase exactly 1).
    fn closes(&self) -> bool {
        self.phases.last() == Some(&1.0)
    }

    /// Difference (rad) between the stride's end and start values of joint `j`, when the
    /// table has both; real gait data rarely closes exactly (Table 4.1's hip: −0.0167).
    pub fn periodicity_gap(&self, j: usize) -> Option<f64> {
        let v = &self.joints[j].values_rad;
        self.closes().then(|| v[v.len() - 1] - v[0])
    }

    /// Sample `k` (any integer) of the table's periodic extension: (phase, value).
    /// Indices 0..n are the table itself; beyond it the stride repeats, and where the
    /// table closes (last phase = 1) its phase-1 row is not repeated as a second phase 0.
    fn extended(&self, j: usize, k: isize) -> (f64, f64) {
        let n = self.phases.len() as isize;
        let v = &self.joints[j].values_rad;
        let at = |i: isize, shift: f64| (self.phases[i as usize] + shift, v[i as usize]);
        let closes = isize::from(self.closes());
        if (0..n).contains(&k) {
            at(k, 0.0)
        } else if k >= n {
            at(k - n + closes, 1.0)
        } else {
            at(n + k - closes, -1.0)
        }
    }

    /// Angle (rad) of joint `j` at any phase (taken modulo 1): a cubic Hermite
    /// (Catmull–Rom) curve through every table sample, with tangents from the periodic
    /// extension so the curve wraps round the stride. Where the table closes (last
    /// phase = 1) the curve ends on the table's last value; [`Gait::periodicity_gap`] is
    /// the step the data itself has at the wrap.
    pub fn interpolate(&self, j: usize, phase: f64) -> f64 {
        let s = phase.rem_euclid(1.0);
        let i = self.phases.partition_point(|&p| p <= s).saturating_sub(1) as isize;
        let (tm, ym) = self.extended(j, i - 1);
        let (t0, y0) = self.extended(j, i);
        let (t1, y1) = self.extended(j, i + 1);
        let (tp, yp) = self.extended(j, i + 2);
        let m0 = (y1 - ym) / (t1 - tm);
        let m1 = (yp - y0) / (tp - t0);
        let h = t1 - t0;
        let u = (s - t0) / h;
        let (u2, u3) = (u * u, u * u * u);
        (2.0 * u3 - 3.0 * u2 + 1.0) * y0
            + (u3 - 2.0 * u2 + u) * h * m0
            + (-2.0 * u3 + 3.0 * u2) * y1
            + (u3 - u2) * h * m1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_samples() {
        let g = Gait::thesis();
        for j in 0..g.joints.len() {
            for (i, &p) in g.phases.iter().enumerate().take(g.phases.len() - 1) {
                assert!((g.interpolate(j, p) - g.joints[j].values_rad[i]).abs() < 1e-12);
            }
        }
    }
}
