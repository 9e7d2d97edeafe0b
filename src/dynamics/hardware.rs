//! The hardware a built leg carries besides its cut links — a pin at every pinned
//! joint, a bushing in every hole of a moving link, a cuff with straps on the thigh and
//! on the shank — and the smallest hole-centre distance it allows. One description for
//! the mass model, the bill of materials, the drawings' bores and the synthesis limit.

use super::DynamicsError;
use serde::{Deserialize, Serialize};

/// Pins, bushings and cuffs: sizes (mm) and masses (kg). The defaults are a 6 mm steel
/// shoulder pin (ISO 7379 shoulder screw Ø6 × 20 with its nut and washer: about 12 g
/// of steel at 7850 kg/m³), a flanged sintered-bronze bushing 6/8 × 6 mm with a
/// Ø12 × 1 mm flange (217 mm³ at 8.8 g/cm³: about 2 g) pressed into an 8 mm bore, and a
/// padded thermoplastic cuff with two hook-and-loop straps at thigh and shank (0.25 kg
/// each: an assumption, weigh yours).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hardware {
    /// Pin diameter (mm).
    pub pin_diameter_mm: f64,
    /// The bore drilled in a link at each joint: the bushing's outer diameter (mm).
    pub bore_mm: f64,
    /// The least material between two bores of one link (mm).
    pub min_web_mm: f64,
    /// One pin with its nut and washer (kg).
    pub pin_kg: f64,
    /// One bushing (kg).
    pub bushing_kg: f64,
    /// The thigh cuff with its straps (kg).
    pub thigh_cuff_kg: f64,
    /// The shank cuff with its straps (kg).
    pub shank_cuff_kg: f64,
}

impl Default for Hardware {
    fn default() -> Self {
        Hardware {
            pin_diameter_mm: 6.0,
            bore_mm: 8.0,
            min_web_mm: 3.0,
            pin_kg: 0.012,
            bushing_kg: 0.002,
            thigh_cuff_kg: 0.25,
            shank_cuff_kg: 0.25,
        }
    }
}

impl Hardware {
    /// No hardware and no bores: the cut links alone as solid outlines (for comparing
    /// with models that weigh links only).
    pub fn none() -> Hardware {
        Hardware {
            bore_mm: 0.0,
            pin_kg: 0.0,
            bushing_kg: 0.0,
            thigh_cuff_kg: 0.0,
            shank_cuff_kg: 0.0,
            ..Hardware::default()
        }
    }

    /// The smallest distance between two hole centres on one link (mm): a bore, and a
    /// web on each side of the material between the bores (the bore plus two webs), so
    /// that the link can be drilled and the bushings pressed in.
    pub fn min_hole_distance_mm(&self) -> f64 {
        self.bore_mm + 2.0 * self.min_web_mm
    }

    /// Checks the ranges for links `width_mm` wide; the message names the field.
    pub fn check(&self, width_mm: f64) -> Result<(), DynamicsError> {
        for (name, v, lo, hi) in [
            ("pin diameter (mm)", self.pin_diameter_mm, 0.5, 100.0),
            ("bore (mm)", self.bore_mm, 0.0, 100.0),
            ("least web (mm)", self.min_web_mm, 0.0, 100.0),
            ("pin mass (kg)", self.pin_kg, 0.0, 5.0),
            ("bushing mass (kg)", self.bushing_kg, 0.0, 5.0),
            ("thigh cuff mass (kg)", self.thigh_cuff_kg, 0.0, 20.0),
            ("shank cuff mass (kg)", self.shank_cuff_kg, 0.0, 20.0),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return Err(DynamicsError::MassModel(format!(
                    "hardware {name} must be {lo}–{hi}, got {}",
                    crate::text::num(v)
                )));
            }
        }
        if self.bore_mm >= width_mm {
            return Err(DynamicsError::MassModel(format!(
                "hardware bore Ø{} mm must be narrower than the links ({} mm wide)",
                crate::text::num(self.bore_mm),
                crate::text::num(width_mm)
            )));
        }
        if self.bore_mm > 0.0 && self.bore_mm < self.pin_diameter_mm {
            return Err(DynamicsError::MassModel(format!(
                "hardware bore Ø{} mm must be at least the pin's Ø{} mm",
                crate::text::num(self.bore_mm),
                crate::text::num(self.pin_diameter_mm)
            )));
        }
        Ok(())
    }

    /// [`Hardware::check`] for a machine to build, as a study holds it: a bore of 0 (no
    /// bushing, the links-only model of [`Hardware::none`]) or a web of 0 (bores that
    /// touch) cannot be drilled, and the bill of materials and drawings would refuse
    /// them; a study refuses them when it is loaded or edited instead.
    pub fn check_buildable(&self, width_mm: f64) -> Result<(), DynamicsError> {
        self.check(width_mm)?;
        if self.bore_mm < self.pin_diameter_mm {
            return Err(DynamicsError::MassModel(format!(
                "hardware bore Ø{} mm must be at least the pin's Ø{} mm (a bore of 0 leaves no hole to drill)",
                crate::text::num(self.bore_mm),
                crate::text::num(self.pin_diameter_mm)
            )));
        }
        if self.min_web_mm <= 0.0 {
            return Err(DynamicsError::MassModel(format!(
                "hardware least web must be more than 0 mm, got {} (bores would touch)",
                crate::text::num(self.min_web_mm)
            )));
        }
        Ok(())
    }
}
