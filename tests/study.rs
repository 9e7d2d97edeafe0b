//! The study: the one edit path (`study/edit.rs`) and the project file that keeps a
//! whole study (`study/project.rs`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
#[path = "study/edit.rs"]
mod edit;
#[path = "study/project.rs"]
mod project;
