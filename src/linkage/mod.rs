//! A linkage: its topology as data ([`model`]), the Assur groups it is solved by, one
//! file per kind ([`groups`]), and exact kinematics over them ([`kinematics`]).

pub mod groups;
pub mod kinematics;
pub mod model;
