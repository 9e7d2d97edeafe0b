//! One read of a gait file: its bytes read once under the size cap, its kind sniffed
//! once from its name and first bytes ([`Source`]), and every reader — a study's gait,
//! the command line's import, a gait set's members, the app — working on that one read.

use super::{
    GaitFile, ImportError, ImportOptions, ImportReport, MAX_GAIT_BYTES, SubjectData, exolink_gait, from_c3d, from_csv,
    from_gcd, from_opensim, from_spreadsheet, grf, is_workbook,
};
use crate::gait::Gait;
use std::path::Path;

/// What a gait file is, from its name and first bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// A C3D motion-capture file (`.c3d`).
    C3d,
    /// A workbook (`.xlsx`, `.xlsm`, `.xlsb`, `.xls`, `.ods` that is a ZIP or OLE file).
    Workbook,
    /// Text under a workbook's name (OrthoTrak writes tab-separated text as `.xls`).
    TextNamedWorkbook,
    /// An OpenSim motion or storage file (`.mot`, `.sto`).
    OpenSim,
    /// An `exolink-gait` file (`.json`).
    ExolinkGait,
    /// An `exolink-gait-set` file (`.json` that says so): several gaits, not one.
    GaitSet,
    /// A Vicon GCD file (`.gcd`, or any text starting `#!DST`).
    Gcd,
    /// A text table (CSV, tab-separated; any other name).
    Table,
}

/// A gait file read once: its name, kind and content.
#[derive(Clone, Debug)]
pub struct Source {
    /// The file's path as given, in messages.
    pub name: String,
    /// Its kind.
    pub kind: FileKind,
    /// Its extension, lower case (`""` for none).
    pub ext: String,
    content: Content,
}

#[derive(Clone, Debug)]
enum Content {
    /// UTF-8 text, a leading byte-order mark removed.
    Text(String),
    /// Anything else.
    Binary(Vec<u8>),
}

/// What one read of a gait file gives.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitRead {
    /// The gait.
    pub gait: Gait,
    /// How a lab file was read; `None` for a thesis-style table taken as it is.
    pub report: Option<ImportReport>,
    /// The subject data the file carries: an `exolink-gait` file written with the
    /// subject's thigh length, body mass or height.
    pub subject: Option<SubjectData>,
}

impl Source {
    /// Reads `path` (at most [`MAX_GAIT_BYTES`]) and sniffs its kind.
    pub fn open(path: &Path) -> Result<Source, ImportError> {
        let name = path.display().to_string();
        let bytes = crate::files::read_capped(path, MAX_GAIT_BYTES, "gait files").map_err(|e| ImportError::Io {
            path: name.clone(),
            message: e.reason(),
        })?;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        Ok(Source::of_bytes(name, ext, bytes))
    }

    /// A source from bytes already in memory, named `name` with extension `ext`.
    pub fn of_bytes(name: String, ext: String, bytes: Vec<u8>) -> Source {
        let workbook_name = matches!(ext.as_str(), "xlsx" | "xlsm" | "xlsb" | "xls" | "ods");
        let binary = ext == "c3d" || (workbook_name && is_workbook(&bytes));
        let content = if binary {
            Content::Binary(bytes)
        } else {
            match crate::files::text_of(bytes) {
                Ok(t) => Content::Text(t),
                Err(e) => Content::Binary(e.into_bytes()),
            }
        };
        let text = match &content {
            Content::Text(t) => Some(t.as_str()),
            Content::Binary(_) => None,
        };
        let kind = match ext.as_str() {
            "c3d" => FileKind::C3d,
            _ if binary => FileKind::Workbook,
            _ if workbook_name => FileKind::TextNamedWorkbook,
            "mot" | "sto" => FileKind::OpenSim,
            "json" if text.is_some_and(|t| t.contains("\"exolink-gait-set\"")) => FileKind::GaitSet,
            "json" => FileKind::ExolinkGait,
            "gcd" => FileKind::Gcd,
            _ if text.is_some_and(|t| t.trim_start().starts_with("#!DST")) => FileKind::Gcd,
            _ => FileKind::Table,
        };
        Source {
            name,
            kind,
            ext,
            content,
        }
    }

    /// The file's bytes.
    pub fn bytes(&self) -> &[u8] {
        match &self.content {
            Content::Text(t) => t.as_bytes(),
            Content::Binary(b) => b,
        }
    }

    /// The file as text; an error naming the file where it is not UTF-8 text.
    pub fn text(&self) -> Result<&str, ImportError> {
        match &self.content {
            Content::Text(t) => Ok(t),
            Content::Binary(_) => Err(ImportError::Io {
                path: self.name.clone(),
                message: match self.kind {
                    FileKind::TextNamedWorkbook => format!(
                        "named .{} but neither a workbook (its first bytes are not those of a ZIP or an OLE file) nor UTF-8 text",
                        self.ext
                    ),
                    _ => "not UTF-8 text".into(),
                },
            }),
        }
    }

    /// The file's gait for a study: a thesis-style table (`gait_cycle_percent,<joint>_<unit>,…`
    /// with plain joint names) as it is under the default options, an `exolink-gait`
    /// file with the subject it carries, any other file imported with its report.
    pub fn gait(&self, opts: &ImportOptions) -> Result<GaitRead, ImportError> {
        if self.kind == FileKind::Table
            && self.ext == "csv"
            && *opts == ImportOptions::default()
            && let Ok(text) = self.text()
            && let Ok(gait) = Gait::from_csv(text, &self.name)
            && gait.joints.iter().all(|j| plain_joint_name(&j.name))
        {
            return Ok(GaitRead {
                gait,
                report: None,
                subject: None,
            });
        }
        if self.kind == FileKind::ExolinkGait {
            // One parse gives the gait and the subject.
            let (gait, report, s) = exolink_gait(self.text()?, &self.name)?;
            return Ok(GaitRead {
                gait,
                report: Some(report),
                subject: carried(s),
            });
        }
        let (gait, report) = self.import(opts)?;
        Ok(GaitRead {
            gait,
            report: Some(report),
            subject: None,
        })
    }

    /// The subject data the file carries: an `exolink-gait` file written by `exolink
    /// gait import --thigh/--body-mass/--height` (other kinds carry none).
    pub fn subject(&self) -> Option<SubjectData> {
        if self.kind != FileKind::ExolinkGait {
            return None;
        }
        carried(GaitFile::parse(self.text().ok()?, "gait").ok()?.subject)
    }

    /// The file imported by its kind, with the import report. With
    /// [`ImportOptions::grf`], the heel strikes come from that force file.
    pub fn import(&self, opts: &ImportOptions) -> Result<(Gait, ImportReport), ImportError> {
        let mut opts = opts.clone();
        if let (Some(g), None) = (&opts.grf, &opts.strikes) {
            let threshold = opts.contact_threshold_n.unwrap_or(grf::DEFAULT_THRESHOLD_N);
            let f = grf::force_plate_strikes(g, opts.side, threshold)?;
            opts.strikes = Some((f.describe(), f.strikes_s));
        }
        let (opts, name) = (&opts, self.name.as_str());
        match self.kind {
            FileKind::C3d => from_c3d(self.bytes(), name, opts),
            FileKind::Workbook => from_spreadsheet(self.bytes(), name, opts),
            FileKind::TextNamedWorkbook => {
                let text = self.text()?;
                let note = format!(
                    "`{name}` is text, not a workbook, whatever its .{} name says (OrthoTrak writes tab-separated text so): read as a text table",
                    self.ext
                );
                match from_csv(text, name, opts) {
                    Ok((g, mut r)) => {
                        r.warnings.insert(0, note);
                        Ok((g, r))
                    }
                    Err(e) => Err(e.noted(&format!("{note}, and as a table it fails"))),
                }
            }
            FileKind::OpenSim => from_opensim(self.text()?, name, opts),
            FileKind::ExolinkGait | FileKind::GaitSet => exolink_gait(self.text()?, name).map(|(g, r, _)| (g, r)),
            FileKind::Gcd => from_gcd(self.text()?, name, opts),
            FileKind::Table => from_csv(self.text()?, name, opts),
        }
    }
}

/// `s` where it holds any subject figure.
fn carried(s: SubjectData) -> Option<SubjectData> {
    (s.thigh_length_mm.is_some() || s.body_mass_kg.is_some() || s.height_m.is_some()).then_some(s)
}

/// Reads a gait file once for a study ([`Source::gait`]).
pub fn read(path: &Path, opts: &ImportOptions) -> Result<GaitRead, ImportError> {
    Source::open(path)?.gait(opts)
}

/// True for a joint column named by the joint alone (`hip`, `knee`): a thesis-style
/// table. `hip_flexion_mean`, `hip_sd` or `hip_r` carry a statistic, a side or a plane
/// that the importer reads by meaning instead.
fn plain_joint_name(name: &str) -> bool {
    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphabetic())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn kind(ext: &str, bytes: &[u8]) -> FileKind {
        Source::of_bytes(format!("f.{ext}"), ext.into(), bytes.to_vec()).kind
    }

    #[test]
    fn a_files_kind_comes_from_its_name_and_first_bytes() {
        assert_eq!(kind("c3d", b"\x02\x50"), FileKind::C3d);
        assert_eq!(kind("xlsx", b"PK\x03\x04\xff\xfe"), FileKind::Workbook);
        assert_eq!(kind("xls", b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"), FileKind::Workbook);
        assert_eq!(kind("xls", b"Frame\tHip\tKnee\n"), FileKind::TextNamedWorkbook);
        assert_eq!(kind("mot", b"#!DST is not GCD here"), FileKind::OpenSim);
        assert_eq!(kind("json", br#"{"format": "exolink-gait-set"}"#), FileKind::GaitSet);
        assert_eq!(kind("json", br#"{"format": "exolink-gait"}"#), FileKind::ExolinkGait);
        assert_eq!(kind("gcd", b"!LeftHipAngles"), FileKind::Gcd);
        assert_eq!(kind("txt", b"\xef\xbb\xbf  #!DST\n"), FileKind::Gcd);
        assert_eq!(kind("csv", b"phase,hip,knee\n"), FileKind::Table);
        assert_eq!(kind("", b"phase,hip,knee\n"), FileKind::Table);
    }

    #[test]
    fn text_is_read_without_its_byte_order_mark_and_binary_is_named_as_such() {
        let s = Source::of_bytes("a.csv".into(), "csv".into(), b"\xef\xbb\xbfphase,hip\n".to_vec());
        assert_eq!(s.text().unwrap(), "phase,hip\n");
        let odd = Source::of_bytes("a.xls".into(), "xls".into(), vec![0xff, 0xfe, 0x00, 0x9f]);
        let e = odd.text().unwrap_err().to_string();
        assert!(e.contains("a.xls") && e.contains("neither a workbook"), "{e}");
        let bin = Source::of_bytes("a.csv".into(), "csv".into(), vec![0xff, 0x00]);
        assert!(bin.text().unwrap_err().to_string().contains("not UTF-8 text"));
        assert_eq!(bin.bytes(), [0xff, 0x00]);
    }

    /// One read gives the gait and the subject an `exolink-gait` file carries.
    #[test]
    fn one_read_of_an_exolink_gait_file_gives_its_gait_and_its_subject() {
        let g = Gait::thesis();
        let subject = SubjectData {
            body_mass_kg: Some(80.0),
            ..SubjectData::default()
        };
        let text = serde_json::to_string(&GaitFile::new(&g, subject, None)).unwrap();
        let s = Source::of_bytes("walk.json".into(), "json".into(), text.into_bytes());
        let r = s.gait(&ImportOptions::default()).unwrap();
        assert_eq!(r.subject.and_then(|x| x.body_mass_kg), Some(80.0));
        assert_eq!(r.gait.phases, g.phases);
        assert!(r.report.is_some());
    }
}
