//! Files a study is kept in and made from: project files ([`project`]), exports
//! (SVG, DXF, cycle CSV, GIF, the HTML report; [`export`]), flat parts and the bill of
//! materials ([`parts`]) and schematic drawings ([`schematic`]).

pub mod export;
pub mod parts;
pub mod project;
pub mod schematic;
