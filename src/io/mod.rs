//! Files a study is kept in and made from: project files ([`project`]), exports
//! (SVG, DXF, cycle CSV, GIF, the HTML report; [`export`]), flat parts and the bill of
//! materials ([`parts`]), schematic drawings ([`schematic`]), and an atlas screen's folder ([`screen_folder`]) and
//! outputs ([`screen_report`]).

pub mod export;
pub mod parts;
pub mod project;
pub mod schematic;
pub mod screen_folder;
pub mod screen_report;
