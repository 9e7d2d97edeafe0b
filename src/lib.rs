//! exolink — design of one-degree-of-freedom planar linkages that drive several joints
//! from one motor, above all leg exoskeletons moving hip and knee through a human gait.
//!
//! The numerical core (this crate without the `gui` feature) has no GUI dependencies:
//! - [`linkage`]: a linkage topology as data — ground pivots, one crank, points on links
//!   and Assur groups (one file per kind) with explicit assembly modes — compiled into
//!   ordered solve steps over one flat, named parameter vector, its exact positions,
//!   velocities and accelerations, its leg roles, and designs with their JSON files;
//! - [`gait`]: reference gaits (thesis Table 4.1 embedded), interpolation and lab-file import;
//! - [`structure`]: linkage types and the leg atlas (type synthesis);
//! - [`dynamics`]: mass model, inverse and predictive dynamics, springs;
//! - [`analysis`]: objective J, errors, limits, engineering figures, the `analyze` report;
//! - [`synthesis`]: dimensional synthesis, co-design and the thesis's procedure;
//! - [`study`]: the study document and the one command path for edits, with undo and redo;
//! - [`screen`]: the atlas screen — every solvable leg synthesised, ranked, the best co-designed;
//! - [`io`]: project files, exports, parts and schematics.
//!
//! With the default feature `gui`: `render` (exolink's own wgpu linkage renderer,
//! egui-free, on-screen and off-screen) and `app` (the eframe desktop app).
//!
//! Conventions (verified against the thesis's own numbers): x forward, y up, origin at the crank pivot; angles in rad,
//! counter-clockwise from +x; lengths in mm. The crank turns clockwise, one turn per
//! gait cycle: φ1(s) = β − 2π·s.

pub mod analysis;
#[cfg(feature = "gui")]
pub mod app;
#[cfg(test)]
mod architecture;
pub mod dynamics;
pub mod files;
pub mod gait;
pub mod geom;
pub mod io;
pub mod job;
pub mod linkage;
#[cfg(feature = "gui")]
pub mod render;
pub mod rng;
pub mod screen;
pub mod structure;
pub mod study;
pub mod synthesis;
pub mod text;

pub use gait::Gait;
pub use geom::Vec2;
pub use linkage::design::Design;
pub use linkage::model::{Branch, Linkage, LinkageBuilder};
