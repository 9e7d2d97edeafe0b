//! A candidate design solved for the canvas: the synthesis's best so far, or the
//! co-design point under the pointer.

use crate::linkage::design::Design;
use crate::render::Traces;

/// A candidate as a design with its joint paths, drawn over the current design.
#[derive(Clone, Debug)]
pub struct Preview {
    /// The values that identify the candidate shown (re-solved only when they change).
    key: Vec<f64>,
    /// The candidate as a design.
    pub design: Design,
    /// Its joint paths.
    pub traces: Traces,
    /// What it is, as the canvas labels it (e.g. `synthesis best so far`).
    pub what: String,
}

impl Preview {
    /// A design solved for the canvas (`None` when it does not close).
    pub fn of(design: Design) -> Option<Preview> {
        Preview::keyed(design.values.clone(), design)
    }

    /// A design solved for the canvas, identified by `key` (the candidate's values).
    pub fn keyed(key: Vec<f64>, design: Design) -> Option<Preview> {
        let traces = Traces::of(&design, 120).ok()?;
        Some(Preview {
            key,
            design,
            traces,
            what: "synthesis best so far".into(),
        })
    }

    /// True when this preview shows the candidate identified by `key`.
    pub fn shows(&self, key: &[f64]) -> bool {
        self.key == key
    }
}
