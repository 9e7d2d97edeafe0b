//! What a design does: its objective J against a gait and the assembly figures
//! ([`evaluate`]), its engineering figures with dynamics ([`metrics`]), and the
//! `analyze` report ([`report`]).

pub mod evaluate;
pub mod metrics;
pub mod report;
