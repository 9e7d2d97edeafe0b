//! exolink — design of one-degree-of-freedom planar linkages that drive several joints
//! from one motor, above all leg exoskeletons moving hip and knee through a human gait.
//!
//! The numerical core (this crate without the `gui` feature) has no GUI dependencies:
//! - [`linkage`]: a linkage topology as data — ground pivots, one crank, points on links
//!   and Assur groups (one file per kind) with explicit assembly modes — compiled into
//!   ordered solve steps over one flat, named parameter vector, and its exact
//!   positions, velocities and accelerations;
//! - [`gait`]: reference gaits (thesis Table 4.1 embedded) and interpolation;
//! - [`evaluate`]: objective J, errors, limits, Grashof classes, assemblability sweep;
//! - [`design`]: designs and their JSON files;
//! - [`edit`]: the one command path for edits, with undo and redo.
//!
//! With the default feature `gui`: `render` (exolink's own wgpu linkage renderer,
//! egui-free, on-screen and off-screen) and `app` (the eframe desktop app).
//!
//! Conventions (verified against the thesis's own numbers): x forward, y up, origin at the crank pivot; angles in rad,
//! counter-clockwise from +x; lengths in mm. The crank turns clockwise, one turn per
//! gait cycle: φ1(s) = β − 2π·s.

#[cfg(feature = "gui")]
pub mod app;
#[cfg(test)]
mod architecture;
pub mod atlas;
pub mod c3d;
pub mod design;
pub mod dynamics;
pub mod edit;
pub mod evaluate;
pub mod export;
pub mod files;
pub mod gait;
pub mod gait_import;
pub mod geom;
pub mod linkage;
pub mod metrics;
pub mod pareto;
pub mod parts;
pub mod predictive;
pub mod procedure;
pub mod project;
#[cfg(feature = "gui")]
pub mod render;
pub mod report;
pub mod rng;
pub mod schematic;
pub mod synthesis;
pub mod text;
pub mod type_synthesis;

pub use design::Design;
pub use gait::Gait;
pub use geom::Vec2;
pub use linkage::model::{Branch, Linkage, LinkageBuilder};
