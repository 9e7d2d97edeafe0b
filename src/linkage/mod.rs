//! A linkage: its topology as data ([`model`]), the Assur groups it is solved by, one
//! file per kind ([`groups`]), exact kinematics over them ([`kinematics`]), and which
//! of its parts are the user's thigh and shank ([`leg`]).

pub mod design;
pub mod geometry;
pub mod groups;
pub mod kinematics;
pub mod leg;
pub mod model;
pub mod sweep;
