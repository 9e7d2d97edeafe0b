//! The file session: the study's file and title, unsaved changes and what waits on
//! them (New, Open, Quit), autosave and recovery, and the dialogs under way.
//! [`Session`] holds that state with the rules that need no window (when an autosave is
//! due, what the title says, whether a request must wait for the user); the
//! `impl ExolinkApp` below carries them out in the app.

use super::*;

/// True for files the app imports as a gait rather than opens as a study: C3D,
/// OpenSim motion/storage, CSV tables, Vicon GCD files, spreadsheets and `exolink-gait`
/// JSON files.
pub(super) fn is_gait_file(path: &Path) -> bool {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "c3d" | "mot" | "sto" | "csv" | "txt" | "gcd" | "xlsx" | "xlsm" | "xlsb" | "xls" | "ods" => true,
        "json" => crate::files::read_text_capped(path, crate::gait::import::MAX_GAIT_BYTES, "gait files")
            .ok()
            .and_then(|t| crate::io::project::format_of(&t))
            .is_some_and(|f| f == "exolink-gait"),
        _ => false,
    }
}

/// Something waiting for the user to decide about unsaved changes.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Pending {
    New,
    Open(Option<PathBuf>),
    Quit,
}

/// The file session's state.
pub(super) struct Session {
    /// The study's file, once opened from or saved to one.
    pub(super) path: Option<PathBuf>,
    /// A New, Open or Quit waiting for the user's answer about unsaved changes.
    pub(super) pending: Option<Pending>,
    /// What waits for a Save as under way (New, Open or Quit after "Save").
    pub(super) after_save: Option<Pending>,
    /// The window may close: nothing unsaved, or the user let it go.
    pub(super) allow_close: bool,
    /// Close the window at the next frame (a Quit carried out after a save).
    pub(super) close_now: bool,
    /// The window title last set.
    title: String,
    autosave: Autosave,
    /// An autosave of an instance that did not close normally, offered at start-up.
    pub(super) recovery: Option<PathBuf>,
    /// Read and write settings (theme, recent files) through eframe's storage.
    pub(super) persist: bool,
    /// Where file dialogs get their answers.
    pub(super) dialogs: Dialogs,
    /// The file dialog under way, if any.
    pub(super) dialog: Option<super::dialogs::OpenDialog>,
}

/// Autosave bookkeeping.
struct Autosave {
    /// This instance's autosave file (one per running instance); `None` without a data
    /// folder.
    slot: Option<autosave::Slot>,
    /// The history state last autosaved.
    saved: Option<u64>,
    /// The history state last seen, and when it was first seen (clock s).
    seen: (u64, f64),
    /// When the first edit not yet autosaved was made (clock s).
    unsaved_since: Option<f64>,
}

/// What an autosave check finds.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum AutosaveDue {
    /// Nothing to write: no unsaved work, already written, or no data folder.
    Nothing,
    /// Due in this many seconds.
    In(f64),
    /// Due now, to this file.
    Now(PathBuf),
}

impl Session {
    /// A session with no file yet, its autosave slot and any orphan autosave in the
    /// data folder of `options`.
    pub(super) fn new(options: &AppOptions) -> Session {
        Session {
            path: None,
            pending: None,
            after_save: None,
            allow_close: false,
            close_now: false,
            title: String::new(),
            autosave: Autosave {
                slot: options.data_dir.as_deref().map(autosave::Slot::new),
                saved: None,
                seen: (0, 0.0),
                unsaved_since: None,
            },
            recovery: options.data_dir.as_deref().and_then(autosave::orphan),
            persist: options.persist,
            dialogs: options.dialogs.clone(),
            dialog: None,
        }
    }

    /// The window title for the study's file and whether work is unsaved.
    pub(super) fn title_for(&self, dirty: bool) -> String {
        let name = self
            .path
            .as_ref()
            .and_then(|p| p.file_name())
            .map_or_else(|| "unsaved study".to_string(), |f| f.to_string_lossy().into_owned());
        format!("{name}{} — {APP_ID}", if dirty { " •" } else { "" })
    }

    /// Records `title` as set; true when it differs from the last one set.
    pub(super) fn retitle(&mut self, title: String) -> bool {
        let changed = title != self.title;
        self.title = title;
        changed
    }

    /// The window title as last set.
    pub(super) fn title(&self) -> &str {
        &self.title
    }

    /// `what` to carry out now, or `None` when unsaved work makes it wait for the
    /// user's answer (it is then pending).
    pub(super) fn hold(&mut self, dirty: bool, what: Pending) -> Option<Pending> {
        if dirty {
            self.pending = Some(what);
            None
        } else {
            Some(what)
        }
    }

    /// Whether an autosave is due at clock time `now` for history revision `rev`:
    /// [`AUTOSAVE_AFTER_EDIT_S`] after the last edit, or every [`AUTOSAVE_EVERY_S`]
    /// while edits go on.
    pub(super) fn autosave_due(&mut self, rev: u64, dirty: bool, now: f64) -> AutosaveDue {
        let a = &mut self.autosave;
        if rev != a.seen.0 {
            a.seen = (rev, now);
        }
        if !dirty || a.saved == Some(rev) {
            a.unsaved_since = None;
            return AutosaveDue::Nothing;
        }
        let Some(slot) = &a.slot else {
            return AutosaveDue::Nothing;
        };
        let since = *a.unsaved_since.get_or_insert(a.seen.1);
        let wait = (AUTOSAVE_AFTER_EDIT_S - (now - a.seen.1)).min(AUTOSAVE_EVERY_S - (now - since));
        if wait > 0.0 {
            AutosaveDue::In(wait)
        } else {
            AutosaveDue::Now(slot.path.clone())
        }
    }

    /// Writes `study` to the autosave file `to`, with the study's own file's path
    /// beside it (or no such link for a study without a file).
    pub(super) fn write_autosave(&self, study: &Document, to: &Path) -> Result<(), String> {
        if let Some(dir) = to.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        crate::io::project::save(study, to).map_err(|e| e.to_string())?;
        match &self.path {
            Some(f) => crate::files::write_atomic(&autosave::link_of(to), f.display().to_string().as_bytes())
                .map_err(|e| e.to_string()),
            None => {
                let _ = std::fs::remove_file(autosave::link_of(to));
                Ok(())
            }
        }
    }

    /// Records revision `rev` as autosaved.
    pub(super) fn autosaved(&mut self, rev: u64) {
        self.autosave.saved = Some(rev);
        self.autosave.unsaved_since = None;
    }

    /// Records a failed autosave at `now`: it is tried again after another pause.
    pub(super) fn autosave_failed(&mut self, now: f64) {
        self.autosave.seen.1 = now;
    }

    /// Removes this instance's autosave (the work it held was saved or let go).
    pub(super) fn forget_autosave(&mut self) {
        if let Some(p) = self.autosave.slot.as_ref().map(|s| s.path.clone()) {
            let _ = std::fs::remove_file(autosave::link_of(&p));
            let _ = std::fs::remove_file(p);
        }
        self.autosave.saved = None;
        self.autosave.unsaved_since = None;
    }

    /// Removes the orphan autosave offered for recovery, and its link.
    pub(super) fn discard_recovery(&mut self) {
        if let Some(p) = self.recovery.take() {
            let _ = std::fs::remove_file(autosave::link_of(&p));
            let _ = std::fs::remove_file(p);
        }
    }

    /// A close the window asked for: true when it must wait (unsaved work; Quit is
    /// then pending), false when it may go on (the autosave is then removed).
    pub(super) fn close_requested(&mut self, dirty: bool) -> bool {
        if self.allow_close {
            return false;
        }
        if dirty {
            self.pending = Some(Pending::Quit);
            true
        } else {
            self.allow_close = true;
            self.forget_autosave();
            false
        }
    }
}

impl ExolinkApp {
    /// Opens a project or design file, replacing the document (nothing to undo
    /// afterwards); a gait file (C3D, OpenSim, CSV, exolink-gait) is imported into the
    /// study instead. A bad file leaves everything as it was and says why.
    pub fn open_path(&mut self, path: &Path) -> bool {
        if is_gait_file(path) {
            return self.import_gait(path);
        }
        match crate::io::project::load(path) {
            Ok(doc) => {
                self.history.reset(doc);
                self.remove_autosave();
                self.session.path = Some(path.to_path_buf());
                self.add_recent(path);
                self.framing.request_fit();
                self.refresh();
                self.toast(format!("Opened {}", path.display()));
                true
            }
            Err(e) => {
                self.toast_error(format!("Could not open: {e}"));
                false
            }
        }
    }

    /// Saves to `path` (atomically). A design that does not assemble is not saved: it
    /// could not be opened again.
    pub fn save_to(&mut self, path: &Path) -> bool {
        if let Some(why) = &self.invalid {
            let msg = format!("Not saved: the design does not assemble ({why}). Undo or fix the edit first.");
            self.toast_error(msg);
            return false;
        }
        match crate::io::project::save(self.history.doc(), path) {
            Ok(()) => {
                self.history.mark_saved();
                self.session.path = Some(path.to_path_buf());
                self.add_recent(path);
                self.remove_autosave();
                self.toast(format!("Saved {}", path.display()));
                true
            }
            Err(e) => {
                self.toast_error(format!("Could not save: {e}"));
                false
            }
        }
    }

    pub(super) fn add_recent(&mut self, path: &Path) {
        let p = path.to_path_buf();
        self.prefs.recent.retain(|q| *q != p);
        self.prefs.recent.insert(0, p);
        self.prefs.recent.truncate(MAX_RECENT);
    }

    pub(super) fn save(&mut self) {
        match self.session.path.clone() {
            Some(p) => {
                self.save_to(&p);
            }
            None => self.save_as(),
        }
    }

    pub(super) fn save_as(&mut self) {
        let name = format!("{}.exoproj", self.history.doc().design.name.replace(['/', '\\'], "_"));
        let filters: &[(&str, &[&str])] = &[("exolink project", &["exoproj"])];
        self.ask_file(FilePurpose::SaveStudy, BrowseKind::Save, &name, filters);
    }

    /// Imports a gait file into the study (one undo step); the import report is kept
    /// with the gait and shown in the design panel. Where it fails, the import window
    /// opens with the reason, its choices (leg, sheet, group, force plates) at hand.
    pub fn import_gait(&mut self, path: &Path) -> bool {
        match self.import_gait_read(path, &crate::gait::import::ImportOptions::default()) {
            Ok(()) => true,
            Err(e) => {
                self.toast_error(format!("Could not import the gait: {e}"));
                self.open_import_choices(path, Some(e));
                false
            }
        }
    }

    /// Imports `path` read as `opts` say, in one undo step; the error when it cannot.
    pub(super) fn import_gait_read(
        &mut self,
        path: &Path,
        opts: &crate::gait::import::ImportOptions,
    ) -> Result<(), String> {
        let (doc, taken) = crate::io::project::with_gait_file_read(self.history.doc(), path, opts)?;
        let n = doc.gait.report.as_ref().map_or(0, |r| r.warnings.len());
        // The subject a gait file carries comes with it, in the same undo step.
        if taken.is_empty() {
            self.edit(Command::SetGait(Box::new(doc.gait)), None);
        } else {
            self.edit(Command::ReplaceDocument(Box::new(doc)), None);
        }
        self.toast(format!(
            "Imported gait {}{}{}",
            path.display(),
            if taken.is_empty() {
                String::new()
            } else {
                format!(" with the subject's {}", taken.join(", "))
            },
            if n > 0 {
                format!(" ({n} warning(s): see Gait)")
            } else {
                String::new()
            }
        ));
        Ok(())
    }

    /// File → Import gait…: a file dialog, then [`ExolinkApp::import_gait`].
    pub fn import_gait_dialog(&mut self) {
        self.ask_file(FilePurpose::ImportGait, BrowseKind::Open, "", GAIT_FILTERS);
    }

    pub(super) fn request(&mut self, what: Pending) {
        if let Some(now) = self.session.hold(self.history.is_dirty(), what) {
            self.carry_out(now);
        }
    }

    pub(super) fn carry_out(&mut self, what: Pending) {
        match what {
            Pending::New => {
                self.history.reset(Document::new(Design::thesis()));
                // The unsaved work was saved or let go: its autosave goes with it.
                self.remove_autosave();
                self.session.path = None;
                self.framing.request_fit();
                self.refresh();
            }
            Pending::Open(Some(p)) => {
                self.open_path(&p);
            }
            Pending::Open(None) => {
                self.ask_file(FilePurpose::OpenStudy, BrowseKind::Open, "", STUDY_FILTERS);
            }
            Pending::Quit => {
                self.session.allow_close = true;
                self.remove_autosave();
            }
        }
    }

    /// Writes unsaved work (the whole study, with the last design that assembled) to
    /// this instance's autosave file in the data folder when it is due (see
    /// [`Session::autosave_due`]). Returns how long until one is due (s), for the frame
    /// that must come then whether or not anything else repaints.
    pub(super) fn autosave(&mut self) -> Option<f64> {
        let now = self.clock.now();
        let rev = self.history.revision();
        let to = match self.session.autosave_due(rev, self.history.is_dirty(), now) {
            AutosaveDue::Nothing => return None,
            AutosaveDue::In(wait) => return Some(wait),
            AutosaveDue::Now(to) => to,
        };
        match self.session.write_autosave(&self.good_study(), &to) {
            Ok(()) => {
                self.session.autosaved(rev);
                None
            }
            Err(e) => {
                self.session.autosave_failed(now);
                self.toast_error(format!("Autosave failed: {e}"));
                Some(AUTOSAVE_AFTER_EDIT_S)
            }
        }
    }

    pub(super) fn remove_autosave(&mut self) {
        self.session.forget_autosave();
    }

    /// Restores the autosaved study of an instance that did not close normally, found at
    /// start-up (unsaved; the orphan file is removed once its work is in this instance).
    pub fn recover(&mut self) -> bool {
        let Some(p) = self.session.recovery.take() else {
            return false;
        };
        match crate::io::project::load(&p) {
            Ok(doc) => {
                self.edit(Command::ReplaceDocument(Box::new(doc)), None);
                self.framing.request_fit();
                // Still the study of the file it was opened from (unsaved).
                let link = autosave::link_of(&p);
                if let Ok(f) = std::fs::read_to_string(&link) {
                    self.session.path = Some(PathBuf::from(f.trim_end()));
                }
                // The work now lives in this instance (and its own autosave).
                let _ = std::fs::remove_file(&link);
                let _ = std::fs::remove_file(&p);
                self.toast(match &self.session.path {
                    Some(f) => format!("Recovered the autosaved study of {}", f.display()),
                    None => "Recovered the autosaved study".into(),
                });
                true
            }
            Err(e) => {
                self.toast_error(format!("Could not recover the autosave: {e}"));
                false
            }
        }
    }

    /// The window's title: the study's file (or "unsaved study") and a dot while there
    /// is unsaved work, set when it changes.
    pub(super) fn window_title(&mut self, ctx: &egui::Context) {
        let title = self.session.title_for(self.history.is_dirty());
        if self.session.retitle(title.clone()) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title));
        }
    }

    /// The window's title as last set.
    pub fn window_title_text(&self) -> &str {
        self.session.title()
    }

    pub(super) fn modals(&mut self, ctx: &egui::Context) {
        if let Some(what) = self.session.pending.clone() {
            let mut choice = None;
            egui::Modal::new(egui::Id::unique("unsaved")).show(ctx, |ui| {
                ui.heading("Unsaved changes");
                ui.label(format!(
                    "“{}” has changes that are not saved.",
                    self.history.doc().design.name
                ));
                ui.horizontal(|ui| {
                    if ui.button("Save").clicked() {
                        choice = Some(0);
                    }
                    if ui.button("Discard").clicked() {
                        choice = Some(1);
                    }
                    if ui.button("Cancel").clicked() {
                        choice = Some(2);
                    }
                });
            });
            match choice {
                Some(0) => {
                    self.session.pending = None;
                    if self.session.path.is_none() {
                        // Save as asks for a file, answered in a later frame: what was
                        // waiting is carried out once that save succeeds.
                        self.session.after_save = Some(what);
                        self.save_as();
                    } else {
                        self.save();
                        if !self.history.is_dirty() {
                            self.carry_out_and_close(ctx, what);
                        }
                    }
                }
                Some(1) => {
                    self.session.pending = None;
                    self.history.mark_saved();
                    self.carry_out_and_close(ctx, what);
                }
                Some(_) => self.session.pending = None,
                None => {}
            }
        }
        if self.session.recovery.is_some() {
            let mut choice = None;
            egui::Modal::new(egui::Id::unique("recover")).show(ctx, |ui| {
                ui.heading("Recover unsaved work?");
                ui.label("exolink did not close normally last time. An autosaved study was found.");
                ui.horizontal(|ui| {
                    if ui.button("Recover").clicked() {
                        choice = Some(true);
                    }
                    if ui.button("Discard").clicked() {
                        choice = Some(false);
                    }
                });
            });
            match choice {
                Some(true) => {
                    self.recover();
                }
                // The orphan goes, not this instance's own (still empty) slot, or it
                // would be offered again at every start.
                Some(false) => self.session.discard_recovery(),
                None => {}
            }
        }
    }

    pub(super) fn carry_out_and_close(&mut self, ctx: &egui::Context, what: Pending) {
        let quit = what == Pending::Quit;
        self.carry_out(what);
        if quit {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    pub(super) fn handle_close(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested()) && self.session.close_requested(self.history.is_dirty()) {
            ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
        }
    }

    pub(super) fn dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        if let Some(p) = dropped.into_iter().next() {
            if is_gait_file(&p) {
                self.import_gait(&p);
            } else {
                self.request(Pending::Open(Some(p)));
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn session_in(dir: Option<&Path>) -> Session {
        Session::new(&AppOptions {
            data_dir: dir.map(Path::to_path_buf),
            persist: false,
            dialogs: Dialogs::InApp,
            ..AppOptions::default()
        })
    }

    #[test]
    fn the_title_names_the_file_and_marks_unsaved_work() {
        let mut s = session_in(None);
        assert_eq!(s.title_for(true), format!("unsaved study • — {APP_ID}"));
        s.path = Some(PathBuf::from("/lab/walk.exoproj"));
        assert_eq!(s.title_for(false), format!("walk.exoproj — {APP_ID}"));
        assert!(s.retitle(s.title_for(false)));
        assert!(!s.retitle(s.title_for(false)), "an unchanged title is not set again");
        assert_eq!(s.title(), format!("walk.exoproj — {APP_ID}"));
    }

    #[test]
    fn a_request_waits_for_the_user_only_over_unsaved_work() {
        let mut s = session_in(None);
        assert_eq!(s.hold(false, Pending::New), Some(Pending::New));
        assert_eq!(s.pending, None);
        assert_eq!(s.hold(true, Pending::Quit), None);
        assert_eq!(s.pending, Some(Pending::Quit));
    }

    #[test]
    fn a_close_waits_over_unsaved_work_and_goes_on_otherwise() {
        let mut s = session_in(None);
        assert!(s.close_requested(true));
        assert_eq!(s.pending, Some(Pending::Quit));
        assert!(!s.allow_close);
        let mut clean = session_in(None);
        assert!(!clean.close_requested(false));
        assert!(clean.allow_close);
        assert!(!clean.close_requested(true), "once allowed, a close goes on");
    }

    /// Two seconds after the last edit, or every twenty while edits go on; nothing for
    /// saved work, for a revision already written, or without a data folder.
    #[test]
    fn an_autosave_is_due_after_a_pause_or_every_twenty_seconds_of_edits() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = session_in(Some(dir.path()));
        let file = s.autosave.slot.as_ref().unwrap().path.clone();
        assert_eq!(s.autosave_due(0, false, 0.0), AutosaveDue::Nothing);
        assert_eq!(s.autosave_due(1, true, 10.0), AutosaveDue::In(AUTOSAVE_AFTER_EDIT_S));
        assert_eq!(s.autosave_due(1, true, 11.5), AutosaveDue::In(0.5));
        assert_eq!(s.autosave_due(1, true, 12.0), AutosaveDue::Now(file.clone()));
        s.autosaved(1);
        assert_eq!(s.autosave_due(1, true, 13.0), AutosaveDue::Nothing);
        // An edit every second from t = 20: never a 2 s pause, so due once the first
        // unsaved edit is 20 s old.
        let dues: Vec<AutosaveDue> = (20..40u32)
            .map(|t| s.autosave_due(u64::from(t), true, f64::from(t)))
            .collect();
        assert_eq!(dues[0], AutosaveDue::In(2.0));
        assert_eq!(dues[18], AutosaveDue::In(2.0), "t = 38");
        assert_eq!(dues[19], AutosaveDue::In(1.0), "t = 39");
        assert_eq!(s.autosave_due(40, true, 40.0), AutosaveDue::Now(file));
        let mut none = session_in(None);
        assert_eq!(none.autosave_due(1, true, 100.0), AutosaveDue::Nothing);
    }

    /// The study goes to the slot with the study's file named beside it; forgetting the
    /// autosave removes both, and a failed write is tried again after another pause.
    #[test]
    fn an_autosave_holds_the_study_and_its_file_and_is_forgotten_whole() {
        let dir = tempfile::tempdir().unwrap();
        let mut s = session_in(Some(dir.path()));
        let to = s.autosave.slot.as_ref().unwrap().path.clone();
        let study = Document::new(Design::thesis());
        s.path = Some(dir.path().join("mine.exoproj"));
        s.write_autosave(&study, &to).unwrap();
        assert_eq!(crate::io::project::load(&to).unwrap().design.name, study.design.name);
        let link = std::fs::read_to_string(autosave::link_of(&to)).unwrap();
        assert_eq!(PathBuf::from(link), dir.path().join("mine.exoproj"));
        s.forget_autosave();
        assert!(!to.exists() && !autosave::link_of(&to).exists());
        assert_eq!(s.autosave_due(7, true, 48.0), AutosaveDue::In(AUTOSAVE_AFTER_EDIT_S));
        assert_eq!(s.autosave_due(7, true, 50.0), AutosaveDue::Now(to.clone()));
        s.autosave_failed(50.0);
        assert_eq!(s.autosave_due(7, true, 51.0), AutosaveDue::In(1.0));
        let blocked = dir.path().join("file-not-folder");
        std::fs::write(&blocked, b"x").unwrap();
        assert!(s.write_autosave(&study, &blocked.join("a.exoproj")).is_err());
    }
}
