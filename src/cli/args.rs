//! Parsers for every numeric command-line argument, in one place. Each value is a
//! finite number inside its stated range and unit, so nothing reaches the library that
//! could abort on an allocation, run for hours, or give an answer without meaning
//! (negative friction, a NaN limit that turns a constraint off). clap names the
//! argument in the error: `invalid value 'nan' for '--viscous <VISCOUS>': …`.

/// A parser for a real number in `[lo, hi]` (or `(lo, hi]` when `lo_open`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Real {
    lo: f64,
    hi: f64,
    lo_open: bool,
    unit: &'static str,
}

impl Real {
    fn parse(&self, s: &str) -> Result<f64, String> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| format!("`{s}` is not a number; {}", self.range()))?;
        let above = if self.lo_open { v > self.lo } else { v >= self.lo };
        if v.is_finite() && above && v <= self.hi {
            Ok(v)
        } else {
            Err(self.range())
        }
    }

    fn range(&self) -> String {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        if self.lo_open {
            format!("give a number above {} and at most {}{unit}", self.lo, self.hi)
        } else {
            format!("give a number from {} to {}{unit}", self.lo, self.hi)
        }
    }
}

/// A real number in `[lo, hi]` `unit`.
pub(crate) fn real(lo: f64, hi: f64, unit: &'static str) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    let r = Real {
        lo,
        hi,
        lo_open: false,
        unit,
    };
    move |s: &str| r.parse(s)
}

/// A real number in `(0, hi]` `unit`.
pub(crate) fn positive(hi: f64, unit: &'static str) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync {
    let r = Real {
        lo: 0.0,
        hi,
        lo_open: true,
        unit,
    };
    move |s: &str| r.parse(s)
}

/// A whole number in `lo..=hi`.
pub(crate) fn count(lo: usize, hi: usize) -> impl Fn(&str) -> Result<usize, String> + Clone + Send + Sync {
    move |s: &str| {
        let range = || format!("give a whole number from {lo} to {hi}");
        let v: usize = s
            .trim()
            .parse()
            .map_err(|_| format!("`{s}` is not a whole number; {}", range()))?;
        if (lo..=hi).contains(&v) { Ok(v) } else { Err(range()) }
    }
}

/// Gait speed as a fraction of normal walking (normal cycle 1.074 s), in the range
/// every study takes ([`exolink::dynamics::SPEED_FRACTION_RANGE`]).
pub(crate) fn speed(s: &str) -> Result<f64, String> {
    let (lo, hi) = exolink::dynamics::SPEED_FRACTION_RANGE;
    real(lo, hi, "× normal walking speed")(s)
}

/// A length in millimetres, from 1 mm (no part is smaller) to 10 m.
pub(crate) fn length_mm(s: &str) -> Result<f64, String> {
    real(1.0, 10_000.0, "mm")(s)
}

/// The singularity margin ξ (mm).
pub(crate) fn xi_mm(s: &str) -> Result<f64, String> {
    real(0.0, 1000.0, "mm")(s)
}

/// A transmission-angle limit min(μ, 180° − μ) (deg).
pub(crate) fn transmission_deg(s: &str) -> Result<f64, String> {
    real(0.0, 89.0, "deg")(s)
}

/// An image size `WIDTHxHEIGHT` in pixels, each side in `lo..=hi`.
pub(crate) fn pixels(lo: u32, hi: u32) -> impl Fn(&str) -> Result<(u32, u32), String> + Clone + Send + Sync {
    move |s: &str| {
        let bad = || format!("`{s}` is not WIDTHxHEIGHT with each side from {lo} to {hi} pixels");
        let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(bad)?;
        let side = |t: &str| t.trim().parse::<u32>().ok().filter(|v| (lo..=hi).contains(v));
        Ok((side(w).ok_or_else(bad)?, side(h).ok_or_else(bad)?))
    }
}

/// The longest time budget any command takes: a week.
pub(crate) const MAX_BUDGET_S: f64 = 7.0 * 24.0 * 3600.0;

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn reals_refuse_what_has_no_meaning() {
        let p = real(0.0, 10.0, "N·m");
        for bad in ["nan", "NaN", "inf", "-inf", "-1", "10.5", "1e300", "x", ""] {
            assert!(p(bad).is_err(), "{bad}");
        }
        assert_eq!(p("0"), Ok(0.0));
        assert_eq!(p(" 10 "), Ok(10.0));
        assert!(positive(1.0, "")("0").is_err());
        assert_eq!(positive(1.0, "")("1"), Ok(1.0));
        assert!(p("-1").unwrap_err().contains("from 0 to 10 N·m"));
    }

    #[test]
    fn counts_and_sizes_are_bounded() {
        let c = count(8, 100);
        for bad in ["7", "101", "-1", "1e3", "100000000000000000000000", "2.5"] {
            assert!(c(bad).is_err(), "{bad}");
        }
        assert_eq!(c("8"), Ok(8));
        let px = pixels(16, 4000);
        assert_eq!(px("480x400"), Ok((480, 400)));
        for bad in ["4001x10", "0x10", "10", "axb", "10x10x10"] {
            assert!(px(bad).is_err(), "{bad}");
        }
    }
}
