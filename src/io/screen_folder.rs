//! An atlas screen's folder: the manifest (`screen.json`: the study and the settings),
//! one result file per leg (`legs/ID.json`: its J stages and its machines), each
//! written whole by a rename as soon as it is done — so a screen killed at any moment
//! resumes from its folder, redoing only the legs that were running — and, once every
//! leg is in, the ranking (`ranking.csv`, `ranking.json`), the machine to build
//! (`machine/`: project, drawing, DXF parts, bill of materials), a project file per
//! best machine (`survivors/`), every leg's design (`designs/`) and `report.html`.
//! Shards write the same leg files; merging folders is copying them.

use super::project::ProjectFile;
use crate::files::{FileError, read_text_capped, write_atomic};
use crate::screen::{LegResult, ScreenError, ScreenSettings, Shard, rank, screen_leg};
use crate::structure::atlas::describe::LegId;
use crate::study::Document;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// The manifest's file name.
pub const MANIFEST: &str = "screen.json";
const FORMAT: &str = "exolink-screen";
/// 3: every leg that passes the J stage is co-designed in its own unit, cut-group legs
/// run several J stages, and each leg file records its screen and a checksum.
const VERSION: u32 = 3;
/// Largest result file read back (bytes).
const MAX_FILE: u64 = 64 << 20;

/// Why a screen folder could not be used.
#[derive(Debug, thiserror::Error)]
pub enum ScreenDirError {
    /// Reading or writing a file.
    #[error(transparent)]
    File(#[from] FileError),
    /// A file of the folder is not what the screen wrote.
    #[error("{path}: {message}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The folder holds another screen.
    #[error("{path} holds a screen with other {what}: {message}")]
    Mismatch {
        /// The manifest.
        path: PathBuf,
        /// `settings`, `study` or `shard`.
        what: &'static str,
        /// The difference.
        message: String,
    },
    /// Merging found legs no folder has.
    #[error("{missing} of {total} legs are in none of the folders (first: {first}); finish those shards first")]
    Incomplete {
        /// Legs missing.
        missing: usize,
        /// Legs in the plan.
        total: usize,
        /// The first few missing ids.
        first: String,
    },
    /// A screen step failed.
    #[error(transparent)]
    Screen(#[from] ScreenError),
    /// The study in a manifest cannot be rebuilt.
    #[error("{0}")]
    Study(String),
}

/// The manifest: what the folder's results were computed for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format: String,
    version: u32,
    settings: ScreenSettings,
    shard: Option<Shard>,
    study: ProjectFile,
}

/// An open screen folder.
pub struct ScreenDir {
    /// The folder.
    pub dir: PathBuf,
    /// The study screened.
    pub doc: Document,
    /// The settings.
    pub settings: ScreenSettings,
    /// This folder's part of the work; `None` for the whole screen.
    pub shard: Option<Shard>,
}

/// Something a running screen reports.
pub enum Event<'a> {
    /// The work: legs of this run, of which `done` are already in the folder.
    Planned {
        /// Legs this run covers.
        legs: usize,
        /// Of them, already done.
        done: usize,
    },
    /// A leg finished (and is saved).
    Leg(&'a LegResult),
    /// A leg file was unreadable and is redone (kept aside as `NAME.unreadable`).
    Redo(&'a Path, String),
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Legs of this run.
    pub legs: usize,
    /// Legs computed and saved by this run (the rest were in the folder; a leg a budget
    /// or cancel stopped is not counted: it is redone by the next run).
    pub computed: usize,
    /// The ranking, when the whole screen is done (not for a shard).
    pub ranking: Option<Vec<LegResult>>,
    /// The machine to build, when the whole screen is done and a leg has a machine.
    pub machine_to_build: Option<crate::screen::MachineToBuild>,
}

fn manifest_path(dir: &Path) -> PathBuf {
    dir.join(MANIFEST)
}

/// The shard a screen folder holds (`None`: a whole screen, or no screen there), so that
/// a resume needs no option but the folder.
pub fn folder_shard(dir: &Path) -> Result<Option<Shard>, ScreenDirError> {
    Ok(read_manifest(dir)?.and_then(|m| m.shard))
}

fn read_manifest(dir: &Path) -> Result<Option<Manifest>, ScreenDirError> {
    let path = manifest_path(dir);
    if !path.exists() {
        return Ok(None);
    }
    let text = read_text_capped(&path, MAX_FILE, "screen manifest")?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| ScreenDirError::Corrupt {
        path: path.clone(),
        message: format!("not an exolink screen manifest: {e}"),
    })?;
    if m.format != FORMAT || m.version != VERSION {
        return Err(ScreenDirError::Corrupt {
            path,
            message: format!(
                "format `{}` version {}, expected `{FORMAT}` version {VERSION}",
                m.format, m.version
            ),
        });
    }
    Ok(Some(m))
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), ScreenDirError> {
    // Invariant: the screen's records are plain data of strings and finite numbers.
    let text = serde_json::to_string_pretty(value).map_err(|e| ScreenDirError::Corrupt {
        path: path.to_path_buf(),
        message: e.to_string(),
    })? + "\n";
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| FileError::Io {
            path: d.to_path_buf(),
            error: e,
        })?;
    }
    write_atomic(path, text.as_bytes())?;
    Ok(())
}

/// The difference between two settings, field by field, for the refusal message:
/// `a` is what the folder holds, `b` what was asked for.
pub fn settings_difference(a: &ScreenSettings, b: &ScreenSettings) -> String {
    let (a, b) = (
        serde_json::to_value(a).unwrap_or_default(),
        serde_json::to_value(b).unwrap_or_default(),
    );
    let (Some(a), Some(b)) = (a.as_object(), b.as_object()) else {
        return "unreadable".into();
    };
    let diffs: Vec<String> = a
        .iter()
        .filter(|(k, v)| b.get(*k) != Some(v))
        .map(|(k, v)| {
            format!(
                "{k} {v} there, {} here",
                b.get(k).map_or("nothing".into(), |w| w.to_string())
            )
        })
        .collect();
    diffs.join("; ")
}

impl ScreenDir {
    /// Opens `dir` for a screen. A folder with a manifest resumes it: `requested`
    /// (the study and settings the user asked for, when they asked for any) must
    /// match it, and so must `shard`. A folder without one starts the screen
    /// `requested` describes.
    pub fn open(
        dir: &Path,
        requested: Option<(Document, ScreenSettings)>,
        shard: Option<Shard>,
    ) -> Result<ScreenDir, ScreenDirError> {
        let path = manifest_path(dir);
        match read_manifest(dir)? {
            Some(m) => {
                if let Some((doc, settings)) = &requested {
                    if settings != &m.settings {
                        return Err(ScreenDirError::Mismatch {
                            path,
                            what: "settings",
                            message: settings_difference(&m.settings, settings),
                        });
                    }
                    if ProjectFile::of(doc) != m.study {
                        return Err(ScreenDirError::Mismatch {
                            path,
                            what: "study",
                            message:
                                "the study (design, gait, subject or settings) differs; give the same --study or none"
                                    .into(),
                        });
                    }
                }
                if shard != m.shard {
                    let s = |x: Option<Shard>| x.map_or("the whole screen".into(), |s| format!("shard {s}"));
                    return Err(ScreenDirError::Mismatch {
                        path,
                        what: "shard",
                        message: format!("{} there, {} here", s(m.shard), s(shard)),
                    });
                }
                let doc = m
                    .study
                    .to_document(&path)
                    .map_err(|e| ScreenDirError::Study(e.to_string()))?;
                Ok(ScreenDir {
                    dir: dir.to_path_buf(),
                    doc,
                    settings: m.settings,
                    shard,
                })
            }
            None => {
                let (doc, settings) = requested.ok_or_else(|| ScreenDirError::Corrupt {
                    path: path.clone(),
                    message: "no screen here to resume".into(),
                })?;
                settings.legs()?;
                crate::files::check_output_dir(dir)?;
                // A run killed while it wrote the manifest left only its temporary file.
                crate::files::sweep_leftovers(dir, std::ffi::OsStr::new(MANIFEST));
                refuse_foreign(dir)?;
                let m = Manifest {
                    format: FORMAT.into(),
                    version: VERSION,
                    settings: settings.clone(),
                    shard,
                    study: ProjectFile::of(&doc),
                };
                write_json(&path, &m)?;
                Ok(ScreenDir {
                    dir: dir.to_path_buf(),
                    doc,
                    settings,
                    shard,
                })
            }
        }
    }

    fn leg_path(&self, id: LegId) -> PathBuf {
        self.dir.join("legs").join(format!("{id}.json"))
    }

    /// The screen's identity: an FNV-1a digest of the folder format, the settings and the
    /// study, which every leg file of it records.
    pub fn digest(&self) -> String {
        let text = serde_json::json!({
            "format": FORMAT,
            "version": VERSION,
            "settings": self.settings,
            "study": ProjectFile::of(&self.doc),
        });
        fnv1a(&text.to_string())
    }

    /// Reads leg `id`'s file at `path` and checks it: of this screen, unedited, and
    /// its figures those its designs give ([`crate::screen::verify_leg`]).
    fn read_leg(&self, path: &Path, id: LegId, digest: &str) -> Result<Option<LegFile>, String> {
        let Some(f) = read_leg_file(path, id, digest)? else {
            return Ok(None);
        };
        crate::screen::verify_leg(&f.leg, &self.doc, &self.settings)
            .map_err(|e| format!("its figures are not its design's: {e}"))?;
        Ok(Some(f))
    }

    /// Writes `leg` whole as this screen's, computed by `shard`.
    fn write_leg(
        &self,
        path: &Path,
        leg: &LegResult,
        shard: Option<Shard>,
        digest: &str,
    ) -> Result<(), ScreenDirError> {
        let f = LegFile {
            screen: digest.to_string(),
            shard,
            checksum: checksum(leg),
            leg: leg.clone(),
        };
        write_json(path, &f)
    }

    /// The legs this folder covers.
    pub fn plan(&self) -> Result<Vec<LegId>, ScreenDirError> {
        let all = self.settings.legs()?;
        Ok(self.shard.map_or(all.clone(), |s| s.pick(&all)))
    }
}

/// Refuses to start a screen in a folder that already holds anything: its outputs
/// (`report.html`, `ranking.csv`, …) would replace files that are not the screen's.
fn refuse_foreign(dir: &Path) -> Result<(), ScreenDirError> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    if let Some(e) = entries.flatten().next() {
        return Err(ScreenDirError::Corrupt {
            path: dir.to_path_buf(),
            message: format!(
                "holds `{}` and no screen: give a new or empty folder for a screen",
                e.file_name().to_string_lossy()
            ),
        });
    }
    Ok(())
}

/// A leg's file: its result, the screen it belongs to and a checksum of the result,
/// so that a merge or a resume can tell a file of this screen, written whole and not
/// edited since, from any other.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LegFile {
    /// The screen it was computed for ([`ScreenDir::digest`]).
    screen: String,
    /// The shard that computed it (`None`: a whole screen).
    shard: Option<Shard>,
    /// [`checksum`] of `leg` as written.
    checksum: String,
    /// The result.
    leg: LegResult,
}

/// FNV-1a, 64 bits (Fowler, Noll & Vo): a stable digest of `text` in hex (the same on
/// every build and platform; not a defence against a forger, which the re-evaluation
/// of [`crate::screen::verify_leg`] is).
fn fnv1a(text: &str) -> String {
    format!(
        "{:016x}",
        crate::files::fnv1a64(text.as_bytes(), crate::files::FNV_BASIS)
    )
}

/// The checksum a leg file carries for its result: an FNV-1a digest of the result's JSON.
pub fn checksum(leg: &LegResult) -> String {
    fnv1a(&serde_json::to_string(leg).unwrap_or_default())
}

/// Reads a leg file: `Ok(None)` when absent; `Err` with the reason when it does not
/// parse, is of another screen (`digest`), fails its checksum or is another leg's.
fn read_leg_file(path: &Path, id: LegId, digest: &str) -> Result<Option<LegFile>, String> {
    if !path.exists() {
        return Ok(None);
    }
    let text = read_text_capped(path, MAX_FILE, "screen result").map_err(|e| e.to_string())?;
    let f: LegFile = serde_json::from_str(&text).map_err(|e| format!("not a leg file of this exolink: {e}"))?;
    if f.screen != digest {
        return Err(format!(
            "written by another screen (screen {}, this one {digest}: other settings, study or exolink version)",
            f.screen
        ));
    }
    if checksum(&f.leg) != f.checksum {
        return Err("its result was edited after it was written (the checksum does not match)".into());
    }
    if f.leg.id != id.to_string() {
        return Err(format!("holds leg {}, not {id}", f.leg.id));
    }
    Ok(Some(f))
}

/// Sets an unreadable result file aside so it is redone (never silently overwritten).
fn set_aside(path: &Path) {
    let _ = std::fs::rename(path, path.with_extension("json.unreadable"));
}

impl ScreenDir {
    /// Runs what is left of the screen: every leg of the plan not yet in the folder (as
    /// many at once as rayon has threads), then — for the whole screen, not a shard —
    /// the ranking and the outputs. Cancelled, it stops after
    /// the units running and keeps every finished one.
    pub fn run(&self, cancel: &AtomicBool, on_event: &(dyn Fn(Event<'_>) + Sync)) -> Result<Summary, ScreenDirError> {
        let plan = self.plan()?;
        let digest = self.digest();
        let mut done = Vec::new();
        let mut pending = Vec::new();
        for &id in &plan {
            let path = self.leg_path(id);
            match self.read_leg(&path, id, &digest) {
                Ok(Some(f)) => done.push(f.leg),
                Ok(None) => pending.push(id),
                Err(why) => {
                    on_event(Event::Redo(&path, why));
                    set_aside(&path);
                    pending.push(id);
                }
            }
        }
        on_event(Event::Planned {
            legs: plan.len(),
            done: done.len(),
        });
        let computed: Vec<Result<Option<LegResult>, ScreenDirError>> = pending
            .par_iter()
            .map(|&id| {
                if cancel.load(Ordering::Relaxed) {
                    return Ok(None);
                }
                match screen_leg(id, &self.doc, &self.settings, cancel) {
                    Ok(r) => {
                        self.write_leg(&self.leg_path(id), &r, self.shard, &digest)?;
                        on_event(Event::Leg(&r));
                        Ok(Some(r))
                    }
                    Err(ScreenError::Cancelled) => Ok(None),
                    Err(e) => Err(e.into()),
                }
            })
            .collect();
        // Only the legs finished now: one a budget or cancel stopped is redone later.
        let mut n_computed = 0;
        for r in computed {
            if let Some(r) = r? {
                done.push(r);
                n_computed += 1;
            }
        }
        let mut summary = Summary {
            legs: plan.len(),
            computed: n_computed,
            ranking: None,
            machine_to_build: None,
        };
        if cancel.load(Ordering::Relaxed) || self.shard.is_some() || done.len() < plan.len() {
            return Ok(summary);
        }
        rank(&mut done);
        summary.machine_to_build = self.write_outputs(&done)?;
        summary.ranking = Some(done);
        Ok(summary)
    }
}

/// Merges screen folders (shards of one screen, or partial copies) into `out`: every
/// manifest must hold the same study and settings, and no shard may come twice; every
/// leg file must be of this screen, unedited since it was written and its figures
/// those its designs give ([`crate::screen::verify_leg`], one evaluation per leg); a
/// file that is none of these is refused by name with the reason. A leg found in
/// several folders must have the same result in each (seconds aside). The merged folder is a whole
/// screen: [`ScreenDir::run`] on it ranks, co-designs and writes the outputs.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<ScreenDir, ScreenDirError> {
    let mut first: Option<Manifest> = None;
    let mut shards: Vec<(Shard, &Path)> = Vec::new();
    for d in dirs {
        let m = read_manifest(d)?.ok_or_else(|| ScreenDirError::Corrupt {
            path: manifest_path(d),
            message: "no screen manifest: not an atlas screen folder".into(),
        })?;
        if let Some(k) = m.shard {
            if let Some((_, other)) = shards.iter().find(|(s, _)| *s == k) {
                return Err(ScreenDirError::Mismatch {
                    path: manifest_path(d),
                    what: "shard",
                    message: format!("shard {k} is also {}: give each shard once", other.display()),
                });
            }
            shards.push((k, d));
        }
        if let Some(f) = &first {
            if f.settings != m.settings {
                return Err(ScreenDirError::Mismatch {
                    path: manifest_path(d),
                    what: "settings",
                    message: settings_difference(&m.settings, &f.settings),
                });
            }
            if f.study != m.study {
                return Err(ScreenDirError::Mismatch {
                    path: manifest_path(d),
                    what: "study",
                    message: format!("its study is not that of {}", dirs[0].display()),
                });
            }
        } else {
            first = Some(m);
        }
    }
    let m = first.ok_or_else(|| ScreenDirError::Study("give at least one screen folder to merge".into()))?;
    let path = manifest_path(out);
    let doc = m
        .study
        .to_document(&path)
        .map_err(|e| ScreenDirError::Study(e.to_string()))?;
    let merged = ScreenDir::open(out, Some((doc, m.settings.clone())), None)?;
    let plan = merged.plan()?;
    let digest = merged.digest();
    let mut missing = Vec::new();
    for &id in &plan {
        let target = merged.leg_path(id);
        let mut have = merged
            .read_leg(&target, id, &digest)
            .map_err(|message| ScreenDirError::Corrupt {
                path: target.clone(),
                message,
            })?;
        for d in dirs {
            let src = d.join("legs").join(format!("{id}.json"));
            let read = match &have {
                // One check of the figures per leg; a copy elsewhere must be the same.
                Some(_) => read_leg_file(&src, id, &digest),
                None => merged.read_leg(&src, id, &digest),
            };
            let Some(f) = read.map_err(|message| ScreenDirError::Corrupt {
                path: src.clone(),
                message,
            })?
            else {
                continue;
            };
            match &have {
                Some(h) if !same_result(&h.leg, &f.leg) => {
                    return Err(ScreenDirError::Corrupt {
                        path: src,
                        message: format!("leg {id} differs from the same leg in another folder"),
                    });
                }
                Some(_) => {}
                None => {
                    merged.write_leg(&target, &f.leg, f.shard, &digest)?;
                    have = Some(f);
                }
            }
        }
        if have.is_none() {
            missing.push(id.to_string());
        }
    }
    if !missing.is_empty() {
        return Err(ScreenDirError::Incomplete {
            missing: missing.len(),
            total: plan.len(),
            first: missing.iter().take(5).cloned().collect::<Vec<_>>().join(", "),
        });
    }
    Ok(merged)
}

/// Two results of one leg agree (the seconds they took aside).
fn same_result(a: &LegResult, b: &LegResult) -> bool {
    LegResult {
        seconds: 0.0,
        ..a.clone()
    } == LegResult {
        seconds: 0.0,
        ..b.clone()
    }
}

/// A finished screen's results as `ranking.json` holds them.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Results {
    /// Every leg, best machine first.
    pub ranking: Vec<LegResult>,
    /// The machine to build, when a leg has a machine.
    pub machine_to_build: Option<crate::screen::MachineToBuild>,
}

/// What a folder holds, as the app's Screen tab shows it.
#[derive(Clone, Debug, PartialEq)]
pub enum FolderScreen {
    /// No screen: nothing has been screened into it.
    Empty,
    /// A screen that has not finished: its settings, legs with a file, legs planned.
    Unfinished(ScreenSettings, usize, usize),
    /// A finished screen and its settings.
    Finished(ScreenSettings),
}

/// What `dir` holds ([`FolderScreen`]), from its manifest and files (no leg is checked:
/// a run or a merge does that).
pub fn folder_screen(dir: &Path) -> Result<FolderScreen, ScreenDirError> {
    if read_manifest(dir)?.is_none() {
        return Ok(FolderScreen::Empty);
    }
    let screen = ScreenDir::open(dir, None, folder_shard(dir)?)?;
    if dir.join("ranking.json").exists() {
        return Ok(FolderScreen::Finished(screen.settings));
    }
    let plan = screen.plan()?;
    let done = plan.iter().filter(|&&id| screen.leg_path(id).is_file()).count();
    Ok(FolderScreen::Unfinished(screen.settings, done, plan.len()))
}

/// Reads the results of the finished screen in `dir`.
pub fn load_results(dir: &Path) -> Result<Results, ScreenDirError> {
    let path = dir.join("ranking.json");
    if !path.exists() {
        let what = if manifest_path(dir).exists() {
            "the screen in this folder has not finished: run it (again) to finish it"
        } else {
            "not an atlas screen folder (no ranking.json)"
        };
        return Err(ScreenDirError::Corrupt {
            path,
            message: what.into(),
        });
    }
    let text = read_text_capped(&path, MAX_FILE, "screen ranking")?;
    serde_json::from_str(&text).map_err(|e| ScreenDirError::Corrupt {
        path,
        message: format!("not an exolink screen ranking: {e}"),
    })
}
