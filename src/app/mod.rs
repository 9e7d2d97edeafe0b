//! The desktop app (feature `gui`): eframe shell, design panel, wgpu canvas, timeline,
//! plots, background jobs, files. Every edit goes through [`crate::study::History`].

pub mod analysis;
mod atlas_view;

mod autosave;
pub mod canvas;
mod codesign;
mod dialogs;
mod file_browser;
mod framing;
mod gait_set_view;
mod import_view;
pub mod jobs;
mod panels;
mod plots;
mod preview;
mod screen_view;
mod sketch;

pub use dialogs::Dialogs;
use dialogs::FilePurpose;
use file_browser::BrowseKind;
pub use panels::Export;
pub use plots::PlotTab;

use crate::geom::Vec2;
use crate::linkage::design::Design;
use crate::render::{Palette, Scene, SceneOptions, View};
use crate::study::{Command, Document, History};
use analysis::Analysis;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The app's id: window title, storage folder.
pub const APP_ID: &str = "exolink";
/// Most recent files remembered.
pub const MAX_RECENT: usize = 8;
/// Seconds between autosaves of unsaved work while edits go on.
pub const AUTOSAVE_EVERY_S: f64 = 20.0;
/// Seconds after the last edit (once edits pause) that unsaved work is autosaved.
pub const AUTOSAVE_AFTER_EDIT_S: f64 = 2.0;

/// Keyboard shortcuts, shown in the menus and handled in one place.
pub mod keys {
    use egui::{Key, KeyboardShortcut, Modifiers};
    /// New design.
    pub const NEW: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::N);
    /// Open.
    pub const OPEN: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::O);
    /// Save.
    pub const SAVE: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::S);
    /// Save as.
    pub const SAVE_AS: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND.plus(Modifiers::SHIFT), Key::S);
    /// Undo.
    pub const UNDO: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
    /// Redo.
    pub const REDO: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND.plus(Modifiers::SHIFT), Key::Z);
    /// Redo (alternative).
    pub const REDO_Y: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Y);
    /// Quit.
    pub const QUIT: KeyboardShortcut = KeyboardShortcut::new(Modifiers::COMMAND, Key::Q);
    /// Play or pause.
    pub const PLAY: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::Space);
    /// One frame back.
    pub const STEP_BACK: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::ArrowLeft);
    /// One frame forward.
    pub const STEP_FORWARD: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::ArrowRight);
    /// Fit the linkage in the canvas.
    pub const FIT: KeyboardShortcut = KeyboardShortcut::new(Modifiers::NONE, Key::F);
}

/// Where time comes from: the wall clock, or a fixed value (tests, so that elapsed
/// times and rates in snapshots do not change from run to run).
#[derive(Clone, Copy, Debug)]
pub enum Clock {
    /// Real time since the app started.
    Real(std::time::Instant),
    /// Always this many seconds.
    Fixed(f64),
}

impl Clock {
    /// Seconds.
    pub fn now(&self) -> f64 {
        match self {
            Clock::Real(t) => t.elapsed().as_secs_f64(),
            Clock::Fixed(s) => *s,
        }
    }
}

/// How the app starts.
#[derive(Clone, Debug)]
pub struct AppOptions {
    /// The design to open (the thesis design when `None`).
    pub design_path: Option<PathBuf>,
    /// Folder for autosave and recovery; `None` disables both.
    pub data_dir: Option<PathBuf>,
    /// Time source.
    pub clock: Clock,
    /// Read and write settings (theme, recent files) through eframe's storage.
    pub persist: bool,
    /// Where file dialogs get their answers: the system's dialogs (exolink's own
    /// browser where none answers), exolink's own, or (in tests) a queue of paths, one
    /// taken per dialog (an empty queue is a cancelled dialog).
    pub dialogs: Dialogs,
}

/// File kinds the app opens as studies, and those it imports as gaits.
const STUDY_FILTERS: &[(&str, &[&str])] = &[("exolink project or design", &["exoproj", "json"])];
/// What "Add gaits…" opens: gait files, long tables and set files.
const GAIT_SET_FILTERS: &[(&str, &[&str])] = &[(
    "Gaits and gait sets",
    &["csv", "txt", "json", "mot", "sto", "c3d", "gcd", "xlsx", "xls", "ods"],
)];

const GAIT_FILTERS: &[(&str, &[&str])] = &[(
    "gait (C3D, OpenSim, CSV, GCD, spreadsheet, exolink-gait)",
    &["c3d", "mot", "sto", "csv", "gcd", "xlsx", "xlsm", "xls", "ods", "json"],
)];

impl Default for AppOptions {
    fn default() -> Self {
        AppOptions {
            design_path: None,
            data_dir: eframe::storage_dir(APP_ID),
            clock: Clock::Real(std::time::Instant::now()),
            persist: true,
            dialogs: Dialogs::Native,
        }
    }
}

/// Settings remembered between runs.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(default)]
struct Prefs {
    dark: bool,
    recent: Vec<PathBuf>,
    traces: bool,
    leg: bool,
    coms: bool,
    plot_tab: plots::PlotTab,
    anim_speed: f64,
}

impl Default for Prefs {
    fn default() -> Self {
        Prefs {
            dark: false,
            recent: Vec::new(),
            traces: true,
            leg: true,
            coms: false,
            plot_tab: plots::PlotTab::Angles,
            anim_speed: 1.0,
        }
    }
}

/// Animation state.
#[derive(Clone, Debug)]
pub struct Animation {
    /// Gait phase shown, [0, 1).
    pub phase: f64,
    /// Running.
    pub playing: bool,
    /// Start again at the end.
    pub looping: bool,
}

/// A note shown in the corner for a few seconds.
#[derive(Clone, Debug)]
pub struct Toast {
    /// Text.
    pub text: String,
    /// An error (red) or information.
    pub error: bool,
    /// When it was posted (clock s).
    pub at: f64,
}

/// Something waiting for the user to decide about unsaved changes.
#[derive(Clone, Debug, PartialEq)]
enum Pending {
    New,
    Open(Option<PathBuf>),
    Quit,
}

/// A joint being dragged on the canvas.
#[derive(Clone, Debug)]
struct JointDrag {
    joint: usize,
    gesture: u64,
    pose: Vec<Vec2>,
    design: Design,
    phase: f64,
    /// Whether this drag has said why the joint cannot move (once a drag, not once a
    /// frame).
    warned: bool,
}

/// The exolink application.
pub struct ExolinkApp {
    history: History,
    analysis: Option<Arc<Analysis>>,
    good: Design,
    invalid: Option<String>,
    analysed: Option<Document>,
    /// Animation.
    pub anim: Animation,
    /// The canvas's view and what it frames.
    framing: framing::Framing,
    /// Forget the panels' sizes next frame (View → Reset layout).
    reset_layout: bool,
    hover: Option<usize>,
    drag: Option<JointDrag>,
    gesture_seq: u64,
    prefs: Prefs,
    path: Option<PathBuf>,
    toasts: Vec<Toast>,
    pending: Option<Pending>,
    allow_close: bool,
    clock: Clock,
    last_autosave: f64,
    /// The history state last autosaved.
    autosaved: Option<u64>,
    /// The history state last seen, and when it was first seen (clock s).
    seen: (u64, f64),
    /// The window title last set.
    title: String,
    /// An export being written in the background.
    exporting: Option<jobs::Task<PathBuf>>,
    /// What waits for a Save as under way (New, Open or Quit after "Save").
    after_save: Option<Pending>,
    /// Close the window at the next frame (a Quit carried out after a save).
    close_now: bool,
    /// When the first edit not yet autosaved was made (clock s).
    unsaved_since: Option<f64>,
    recovery: Option<PathBuf>,
    /// This instance's autosave file (one per running instance).
    autosave_file: Option<autosave::Slot>,
    persist: bool,
    dialogs: Dialogs,
    /// The file dialog under way, if any.
    dialog: Option<dialogs::OpenDialog>,
    /// File → Import gait with options…, while its window is open.
    import_choices: Option<import_view::ImportChoices>,
    render_state: Option<egui_wgpu::RenderState>,
    panels: panels::PanelState,
    last_canvas: Option<(egui::Rect, View)>,
    /// The egui theme in use this frame (the canvas follows it).
    dark_visuals: bool,
}

impl ExolinkApp {
    /// Builds the app for eframe (or egui_kittest): installs the renderer, reads the
    /// remembered settings, opens the design.
    pub fn new(cc: &eframe::CreationContext<'_>, options: AppOptions) -> ExolinkApp {
        let render_state = cc.wgpu_render_state.clone();
        if let Some(rs) = &render_state {
            canvas::install_renderer(rs);
        }
        let prefs: Prefs = if options.persist {
            cc.storage
                .and_then(|s| s.get_string(APP_ID))
                .and_then(|t| serde_json::from_str(&t).ok())
                .unwrap_or_default()
        } else {
            Prefs::default()
        };
        let app = ExolinkApp::headless(options, render_state, prefs);
        app.apply_theme(&cc.egui_ctx);
        app
    }

    fn headless(options: AppOptions, render_state: Option<egui_wgpu::RenderState>, prefs: Prefs) -> ExolinkApp {
        let design = Design::thesis();
        let recovery = options.data_dir.as_deref().and_then(autosave::orphan);
        let autosave_file = options.data_dir.as_deref().map(autosave::Slot::new);
        let mut app = ExolinkApp {
            history: History::new(Document::new(design.clone())),
            analysis: None,
            good: design,
            invalid: None,
            analysed: None,
            anim: Animation {
                phase: 0.0,
                playing: false,
                looping: true,
            },
            framing: framing::Framing::new(),
            reset_layout: false,
            hover: None,
            drag: None,
            gesture_seq: 0,
            prefs,
            path: None,
            toasts: Vec::new(),
            pending: None,
            allow_close: false,
            clock: options.clock,
            last_autosave: 0.0,
            autosaved: None,
            seen: (0, 0.0),
            title: String::new(),
            exporting: None,
            after_save: None,
            close_now: false,
            unsaved_since: None,
            recovery,
            autosave_file,
            persist: options.persist,
            dialogs: options.dialogs,
            dialog: None,
            import_choices: None,
            render_state,
            panels: panels::PanelState::default(),
            last_canvas: None,
            dark_visuals: false,
        };
        if let Some(p) = options.design_path {
            app.open_path(&p);
        }
        app.refresh();
        app
    }

    // ---- The one edit path ----

    /// Applies an edit (one undo step, or merged into the running `gesture`).
    pub fn edit(&mut self, cmd: Command, gesture: Option<u64>) {
        match self.history.apply(cmd, gesture) {
            Ok(_) => self.refresh(),
            Err(e) => self.toast_error(format!("Edit refused: {e}")),
        }
    }

    /// A fresh gesture id for a drag.
    pub fn new_gesture(&mut self) -> u64 {
        self.gesture_seq += 1;
        self.gesture_seq
    }

    /// Ends the running gesture.
    pub fn end_gesture(&mut self) {
        self.history.end_gesture();
    }

    /// Undo; false when there was nothing to undo.
    pub fn undo(&mut self) -> bool {
        let done = self.history.undo();
        self.refresh();
        done
    }

    /// Redo; false when there was nothing to redo.
    pub fn redo(&mut self) -> bool {
        let done = self.history.redo();
        self.refresh();
        done
    }

    /// The current document.
    pub fn doc(&self) -> &Document {
        self.history.doc()
    }

    /// The edit history.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// Why the current design does not assemble, if it does not.
    pub fn invalid(&self) -> Option<&str> {
        self.invalid.as_deref()
    }

    /// The last design that assembled (the one drawn).
    pub fn good_design(&self) -> &Design {
        &self.good
    }

    /// The current analysis (of the last good design).
    pub fn analysis(&self) -> Option<&Analysis> {
        self.analysis.as_deref()
    }

    /// Where joint `j` of the drawn design is on screen (points), once the canvas has
    /// been laid out.
    pub fn joint_screen_pos(&self, j: usize) -> Option<egui::Pos2> {
        let (rect, view) = self.last_canvas?;
        let pose = self.good.prepare().pose_at_phase(self.anim.phase).ok()?;
        let s = view.to_screen(*pose.get(j)?, [rect.width(), rect.height()]);
        Some(egui::pos2(rect.min.x + s[0], rect.min.y + s[1]))
    }

    /// Replaces the app's clock (a test moves a fixed clock on).
    pub fn set_clock(&mut self, clock: Clock) {
        self.clock = clock;
    }

    /// The canvas's rectangle (points) when it was last drawn.
    pub fn canvas_rect(&self) -> Option<egui::Rect> {
        self.last_canvas.map(|c| c.0)
    }

    /// Notes shown in the corner.
    pub fn toasts(&self) -> &[Toast] {
        &self.toasts
    }

    /// The plot tab shown.
    pub fn plot_tab(&self) -> PlotTab {
        self.prefs.plot_tab
    }

    /// Re-analyses the document when it changed. A design that stops closing keeps the
    /// last good analysis on screen and records why.
    fn refresh(&mut self) {
        let doc = self.history.doc();
        if self.analysed.as_ref() == Some(doc) {
            return;
        }
        match Analysis::of(doc) {
            Ok(a) => {
                self.analysis = Some(Arc::new(a));
                self.good = doc.design.clone();
                self.invalid = None;
            }
            Err(e) => self.invalid = Some(e),
        }
        self.analysed = Some(doc.clone());
    }

    fn toast(&mut self, text: impl Into<String>) {
        let at = self.clock.now();
        self.toasts.push(Toast {
            text: text.into(),
            error: false,
            at,
        });
    }

    fn toast_error(&mut self, text: impl Into<String>) {
        let at = self.clock.now();
        self.toasts.push(Toast {
            text: text.into(),
            error: true,
            at,
        });
    }

    // ---- Files ----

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
                self.path = Some(path.to_path_buf());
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
                self.path = Some(path.to_path_buf());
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

    fn add_recent(&mut self, path: &Path) {
        let p = path.to_path_buf();
        self.prefs.recent.retain(|q| *q != p);
        self.prefs.recent.insert(0, p);
        self.prefs.recent.truncate(MAX_RECENT);
    }

    fn save(&mut self) {
        match self.path.clone() {
            Some(p) => {
                self.save_to(&p);
            }
            None => self.save_as(),
        }
    }

    fn save_as(&mut self) {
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

    fn request(&mut self, what: Pending) {
        if self.history.is_dirty() {
            self.pending = Some(what);
        } else {
            self.carry_out(what);
        }
    }

    fn carry_out(&mut self, what: Pending) {
        match what {
            Pending::New => {
                self.history.reset(Document::new(Design::thesis()));
                // The unsaved work was saved or let go: its autosave goes with it.
                self.remove_autosave();
                self.path = None;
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
                self.allow_close = true;
                self.remove_autosave();
            }
        }
    }

    fn autosave_path(&self) -> Option<PathBuf> {
        self.autosave_file.as_ref().map(|s| s.path.clone())
    }

    /// The study with the last design that assembled (what exports and jobs use).
    fn good_study(&self) -> Document {
        Document {
            design: self.good.clone(),
            ..self.history.doc().clone()
        }
    }

    /// Writes unsaved work (the whole study, with the last design that assembled) to
    /// this instance's autosave file in the data folder, with the study's own file's
    /// path beside it: [`AUTOSAVE_AFTER_EDIT_S`] after the last edit, or every
    /// [`AUTOSAVE_EVERY_S`] while edits go on. Returns how long until one is due (s),
    /// for the frame that must come then whether or not anything else repaints.
    fn autosave(&mut self) -> Option<f64> {
        let now = self.clock.now();
        let rev = self.history.revision();
        if rev != self.seen.0 {
            self.seen = (rev, now);
        }
        if !self.history.is_dirty() || self.autosaved == Some(rev) {
            self.unsaved_since = None;
            return None;
        }
        let p = self.autosave_path()?;
        let since = *self.unsaved_since.get_or_insert(self.seen.1);
        // Once edits pause, or every AUTOSAVE_EVERY_S of edits that go on.
        let wait = (AUTOSAVE_AFTER_EDIT_S - (now - self.seen.1)).min(AUTOSAVE_EVERY_S - (now - since));
        if wait > 0.0 {
            return Some(wait);
        }
        if let Some(dir) = p.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let linked = self.path.as_ref().map(|f| f.display().to_string());
        let written = crate::io::project::save(&self.good_study(), &p)
            .map_err(|e| e.to_string())
            .and_then(|()| match linked {
                Some(f) => crate::files::write_atomic(&autosave::link_of(&p), f.as_bytes()).map_err(|e| e.to_string()),
                None => {
                    let _ = std::fs::remove_file(autosave::link_of(&p));
                    Ok(())
                }
            });
        match written {
            Ok(()) => {
                self.autosaved = Some(rev);
                self.unsaved_since = None;
                self.last_autosave = now;
                None
            }
            Err(e) => {
                // Tried again after another pause.
                self.seen.1 = now;
                self.toast_error(format!("Autosave failed: {e}"));
                Some(AUTOSAVE_AFTER_EDIT_S)
            }
        }
    }

    fn remove_autosave(&mut self) {
        if let Some(p) = self.autosave_path() {
            let _ = std::fs::remove_file(autosave::link_of(&p));
            let _ = std::fs::remove_file(p);
        }
        self.autosaved = None;
        self.unsaved_since = None;
    }

    /// Restores the autosaved study of an instance that did not close normally, found at
    /// start-up (unsaved; the orphan file is removed once its work is in this instance).
    pub fn recover(&mut self) -> bool {
        let Some(p) = self.recovery.take() else { return false };
        match crate::io::project::load(&p) {
            Ok(doc) => {
                self.edit(Command::ReplaceDocument(Box::new(doc)), None);
                self.framing.request_fit();
                // Still the study of the file it was opened from (unsaved).
                let link = autosave::link_of(&p);
                if let Ok(f) = std::fs::read_to_string(&link) {
                    self.path = Some(PathBuf::from(f.trim_end()));
                }
                // The work now lives in this instance (and its own autosave).
                let _ = std::fs::remove_file(&link);
                let _ = std::fs::remove_file(&p);
                self.toast(match &self.path {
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

    // ---- Exports ----

    fn export(&mut self, what: panels::Export) {
        use panels::Export;
        let d = self.good.clone();
        let (ext, label) = match what {
            Export::Png => ("png", "PNG image"),
            Export::Json => ("json", "exolink design"),
            Export::Csv => ("csv", "cycle CSV"),
            Export::Svg => ("svg", "SVG drawing"),
            Export::Dxf => ("dxf", "DXF outlines"),
            Export::Gif => ("gif", "GIF animation"),
            Export::Html => ("html", "HTML report"),
        };
        let name = format!("{}.{ext}", d.name.replace(['/', '\\'], "_"));
        self.ask_file(FilePurpose::Export(what), BrowseKind::Save, &name, &[(label, &[ext])]);
    }

    /// Writes an export of the last good design to `path` (atomically).
    pub fn export_to(&self, what: panels::Export, path: &Path) -> Result<(), String> {
        if what == panels::Export::Png {
            return self.export_png(path);
        }
        let bytes = export_bytes(what, &self.good_study(), self.anim.phase)?;
        crate::files::write_atomic(path, &bytes).map_err(|e| e.to_string())
    }

    /// Writes an export to `path` on a thread named `export` (a GIF takes seconds; the
    /// UI goes on), saying so when it is written; the PNG, which needs the renderer,
    /// at once.
    pub(super) fn export_in_background(&mut self, what: panels::Export, path: &Path) {
        // A finished export says so before another takes its place.
        if self.poll_export() {
            self.toast_error("An export is still being written: export again once it is done");
            return;
        }
        if what == panels::Export::Png {
            match self.export_to(what, path) {
                Ok(()) => self.toast(format!("Exported {}", path.display())),
                Err(e) => self.toast_error(format!("Export failed: {e}")),
            }
            return;
        }
        let (study, phase, path) = (self.good_study(), self.anim.phase, path.to_path_buf());
        self.exporting = Some(jobs::Task::spawn("export", move |_, status| {
            status(format!("writing {}", path.display()));
            let bytes = export_bytes(what, &study, phase)?;
            crate::files::write_atomic(&path, &bytes).map_err(|e| e.to_string())?;
            Ok(path)
        }));
    }

    /// Says when a background export is written; true while one runs.
    fn poll_export(&mut self) -> bool {
        let Some(t) = &mut self.exporting else { return false };
        let Some(r) = t.poll().cloned() else { return true };
        self.exporting = None;
        match r {
            Ok(p) => self.toast(format!("Exported {}", p.display())),
            Err(e) => self.toast_error(format!("Export failed: {e}")),
        }
        false
    }

    /// True while an export is being written in the background.
    pub fn exporting(&self) -> bool {
        self.exporting.as_ref().is_some_and(|t| t.running())
    }

    /// The canvas as a PNG at twice its on-screen size, drawn by the same renderer.
    fn export_png(&self, path: &Path) -> Result<(), String> {
        let rs = self.render_state.as_ref().ok_or("no graphics device")?;
        let gpu = crate::render::Gpu {
            device: rs.device.clone(),
            queue: rs.queue.clone(),
            adapter_name: rs.adapter.get_info().name,
        };
        let (rect, view) = self.last_canvas.ok_or("the canvas has not been drawn yet")?;
        let (w, h) = ((rect.width() * 2.0) as u32, (rect.height() * 2.0) as u32);
        let mut v = view;
        v.scale *= 2.0;
        let pose = self
            .good
            .prepare()
            .pose_at_phase(self.anim.phase)
            .map_err(|e| e.to_string())?;
        let scene = self.scene_at(&pose, None);
        let rgba = crate::render::render_rgba(&gpu, &scene, &v, w, h).map_err(|e| e.to_string())?;
        let png = crate::render::encode_png(&rgba, w, h)?;
        crate::files::write_atomic(path, &png).map_err(|e| e.to_string())
    }

    // ---- Drawing ----

    fn palette(&self) -> Palette {
        if self.dark_visuals {
            Palette::DARK
        } else {
            Palette::LIGHT
        }
    }

    /// The scene of the last good design in `pose` — or of the synthesis's best so far
    /// when `preview` is given (its pose, then).
    fn scene_at(&self, pose: &[Vec2], preview: Option<&preview::Preview>) -> Scene {
        let (design, traces) = match preview {
            Some(p) => (&p.design, Some(&p.traces)),
            None => (&self.good, self.analysis.as_ref().map(|a| &a.traces)),
        };
        let coms = match (&self.analysis, preview, self.prefs.coms) {
            (Some(a), None, true) => a.mass.as_ref().map(|m| coms(m, pose)).unwrap_or_default(),
            _ => Vec::new(),
        };
        let opt = SceneOptions {
            palette: self.palette(),
            traces: self.prefs.traces,
            leg: self.prefs.leg,
            coms,
            highlight: self.drag.as_ref().map(|d| d.joint).or(self.hover),
        };
        Scene::linkage(design, pose, traces, &opt)
    }

    fn apply_theme(&self, ctx: &egui::Context) {
        ctx.set_theme(if self.prefs.dark {
            egui::ThemePreference::Dark
        } else {
            egui::ThemePreference::Light
        });
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        let typing = ctx.egui_wants_keyboard_input();
        let pressed = |s: &egui::KeyboardShortcut| ctx.input_mut(|i| i.consume_shortcut(s));
        if pressed(&keys::REDO) || pressed(&keys::REDO_Y) {
            self.redo();
        }
        if pressed(&keys::UNDO) {
            self.undo();
        }
        if pressed(&keys::NEW) {
            self.request(Pending::New);
        }
        if pressed(&keys::OPEN) {
            self.request(Pending::Open(None));
        }
        if pressed(&keys::SAVE_AS) {
            self.save_as();
        }
        if pressed(&keys::SAVE) {
            self.save();
        }
        if pressed(&keys::QUIT) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if typing {
            return;
        }
        if pressed(&keys::PLAY) {
            self.anim.playing = !self.anim.playing;
        }
        if pressed(&keys::STEP_BACK) {
            self.step_frame(-1);
        }
        if pressed(&keys::STEP_FORWARD) {
            self.step_frame(1);
        }
        if pressed(&keys::FIT) {
            self.framing.request_fit();
        }
    }

    /// Moves the animation by `n` frames of 1/360 of the cycle and pauses it.
    pub fn step_frame(&mut self, n: i32) {
        self.anim.playing = false;
        let k = (self.anim.phase * 360.0).round() + f64::from(n);
        self.anim.phase = (k / 360.0).rem_euclid(1.0);
    }

    fn advance(&mut self, dt: f64) {
        if !self.anim.playing {
            return;
        }
        let period = crate::dynamics::NORMAL_CYCLE_S / self.prefs.anim_speed.max(1e-3);
        let next = self.anim.phase + dt / period;
        if next >= 1.0 && !self.anim.looping {
            self.anim.phase = 0.0;
            self.anim.playing = false;
        } else {
            self.anim.phase = next.rem_euclid(1.0);
        }
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if ui
                    .add(egui::Button::new("New").shortcut_text(ctx.format_shortcut(&keys::NEW)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.request(Pending::New);
                }
                if ui
                    .add(egui::Button::new("Open…").shortcut_text(ctx.format_shortcut(&keys::OPEN)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.request(Pending::Open(None));
                }
                ui.menu_button("Open recent", |ui| {
                    if self.prefs.recent.is_empty() {
                        ui.label("(none)");
                    }
                    for p in self.prefs.recent.clone() {
                        if ui.button(p.display().to_string()).clicked() && first_pass(ui) {
                            self.request(Pending::Open(Some(p)));
                        }
                    }
                });
                ui.separator();
                if ui
                    .add(egui::Button::new("Save").shortcut_text(ctx.format_shortcut(&keys::SAVE)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.save();
                }
                if ui
                    .add(egui::Button::new("Save as…").shortcut_text(ctx.format_shortcut(&keys::SAVE_AS)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.save_as();
                }
                if ui.button("Import gait…").clicked() && first_pass(ui) {
                    self.import_gait_dialog();
                }
                if ui.button("Import gait with options…").clicked() && first_pass(ui) {
                    self.import_gait_with_options_dialog();
                }
                ui.menu_button("Export", |ui| {
                    for (e, label) in panels::Export::ALL {
                        if ui.button(label).clicked() && first_pass(ui) {
                            self.export(e);
                        }
                    }
                });
                self.dialogs_menu(ui);
                ui.separator();
                if ui
                    .add(egui::Button::new("Quit").shortcut_text(ctx.format_shortcut(&keys::QUIT)))
                    .clicked()
                    && first_pass(ui)
                {
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("Edit", |ui| {
                let undo = self.history.undo_label().map(|l| format!("Undo {l}"));
                if ui
                    .add_enabled(
                        undo.is_some(),
                        egui::Button::new(undo.unwrap_or_else(|| "Undo".into()))
                            .shortcut_text(ctx.format_shortcut(&keys::UNDO)),
                    )
                    .clicked()
                    && first_pass(ui)
                {
                    self.undo();
                }
                let redo = self.history.redo_label().map(|l| format!("Redo {l}"));
                if ui
                    .add_enabled(
                        redo.is_some(),
                        egui::Button::new(redo.unwrap_or_else(|| "Redo".into()))
                            .shortcut_text(ctx.format_shortcut(&keys::REDO)),
                    )
                    .clicked()
                    && first_pass(ui)
                {
                    self.redo();
                }
            });
            ui.menu_button("View", |ui| {
                if ui
                    .add(egui::Button::new("Fit linkage").shortcut_text(ctx.format_shortcut(&keys::FIT)))
                    .clicked()
                    && first_pass(ui)
                {
                    self.framing.request_fit();
                }
                if ui.button("Reset layout").clicked() && first_pass(ui) {
                    self.reset_layout = true;
                    self.framing.request_fit();
                }
                ui.checkbox(&mut self.prefs.traces, "Joint traces");
                ui.checkbox(&mut self.prefs.leg, "Leg overlay");
                ui.checkbox(&mut self.prefs.coms, "Centres of mass");
                ui.separator();
                if ui.checkbox(&mut self.prefs.dark, "Dark theme").changed() {
                    self.apply_theme(&ctx);
                }
            });
            ui.menu_button("Run", |ui| {
                if ui.button("Dimensional synthesis").clicked() && first_pass(ui) {
                    self.start_synthesis();
                }
                if ui.button("Spring optimisation").clicked() && first_pass(ui) {
                    self.start_springs();
                    // Its results where the user is looking: the Energy tab's bars.
                    self.prefs.plot_tab = plots::PlotTab::Energy;
                }
                if ui.button("Predictive dynamics").clicked() && first_pass(ui) {
                    self.start_pd();
                }
                if ui.button("Design procedure (all thesis types)").clicked() && first_pass(ui) {
                    self.start_procedure();
                }
                if ui.button("Co-design (Pareto front)").clicked() && first_pass(ui) {
                    self.start_codesign(false);
                }
                if ui
                    .button("Co-design: better than this design on every figure")
                    .clicked()
                    && first_pass(ui)
                {
                    self.start_codesign(true);
                }
            });
        });
    }

    /// The window's title: the study's file (or "unsaved study") and a dot while there
    /// is unsaved work, set when it changes.
    fn window_title(&mut self, ctx: &egui::Context) {
        let name = self
            .path
            .as_ref()
            .and_then(|p| p.file_name())
            .map_or_else(|| "unsaved study".to_string(), |f| f.to_string_lossy().into_owned());
        let dirty = if self.history.is_dirty() { " •" } else { "" };
        let title = format!("{name}{dirty} — {APP_ID}");
        if title != self.title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
    }

    /// The window's title as last set.
    pub fn window_title_text(&self) -> &str {
        &self.title
    }

    fn status_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let d = &self.history.doc().design;
            let name = self
                .path
                .as_ref()
                .map_or_else(|| "unsaved".to_string(), |p| p.display().to_string());
            let dirty = if self.history.is_dirty() { " •" } else { "" };
            ui.label(format!("{} — {}{dirty}", d.name, name));
            ui.separator();
            match &self.invalid {
                Some(e) => {
                    ui.colored_label(ui.visuals().error_fg_color, format!("does not assemble: {e}"));
                }
                None => {
                    if let Some(a) = &self.analysis {
                        let j = a
                            .evaluation
                            .objective_j
                            .map_or_else(|| "—".to_string(), |j| format!("{j:.6}"));
                        ui.label(format!("J = {j}"));
                        ui.separator();
                        ui.label(format!("min margin {:.1} mm", a.evaluation.sweep.min_margin_mm()));
                    }
                }
            }
            ui.separator();
            ui.label(format!("gait {:.1} %", self.anim.phase * 100.0));
            if let Some(h) = self.hover
                && let Ok(pose) = self.good.prepare().pose_at_phase(self.anim.phase)
            {
                ui.separator();
                ui.label(format!(
                    "{} ({:.1}, {:.1}) mm",
                    self.good.linkage.joints[h], pose[h].x, pose[h].y
                ));
            }
        });
    }

    fn timeline(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let label = if self.anim.playing { "Pause" } else { "Play" };
            if ui
                .add(egui::Button::new(label).shortcut_text(ui.ctx().format_shortcut(&keys::PLAY)))
                .on_hover_text("Play or pause the gait cycle")
                .clicked()
                && first_pass(ui)
            {
                self.anim.playing = !self.anim.playing;
            }
            if ui
                .button("-1 frame")
                .on_hover_text("One frame (1/360 of the cycle) back: Left arrow")
                .clicked()
                && first_pass(ui)
            {
                self.step_frame(-1);
            }
            if ui
                .button("+1 frame")
                .on_hover_text("One frame forward: Right arrow")
                .clicked()
                && first_pass(ui)
            {
                self.step_frame(1);
            }
            ui.checkbox(&mut self.anim.looping, "Loop");
            let l = ui.label("Speed");
            ui.add(
                egui::DragValue::new(&mut self.prefs.anim_speed)
                    .range(0.05..=2.0)
                    .speed(0.01)
                    .fixed_decimals(2)
                    .suffix(" × walking"),
            )
            .labelled_by(l.id)
            .on_hover_text("Fraction of normal walking speed (cycle 1.074 s at 1.0)");
            ui.separator();
            let mut pct = self.anim.phase * 100.0;
            // The phase in a fixed-width label of one decimal (the slider's own value
            // would show 3, 4 or 5 decimals from frame to frame, and fixed decimals there
            // would round the running phase and report it as a user change), its name,
            // then the slider in what is left, so that nothing is cut off.
            ui.label(egui::RichText::new(format!("{pct:5.1}")).monospace());
            let name = ui.label("gait %");
            let w = (ui.available_width() - 4.0).max(100.0);
            ui.spacing_mut().slider_width = w;
            if ui
                .add(egui::Slider::new(&mut pct, 0.0..=100.0).show_value(false))
                .labelled_by(name.id)
                .changed()
            {
                self.anim.phase = (pct / 100.0).clamp(0.0, 1.0) % 1.0;
                self.anim.playing = false;
                // The status line above was drawn with the old phase.
                ui.ctx().request_repaint();
            }
        });
    }

    fn central(&mut self, ui: &mut egui::Ui) {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        let size = [rect.width(), rect.height()];
        let preview = self.panels.preview().cloned();
        let phase = self.anim.phase;
        let design_for_pose = preview.as_ref().map_or(&self.good, |p| &p.design);
        let pose = design_for_pose.prepare().pose_at_phase(phase).ok();
        let joint_names = design_for_pose.linkage.joints.clone();
        let fallback = self.analysis.as_ref().and_then(|a| a.traces.bounds());
        let mut view = self.framing.frame(design_for_pose, preview.is_some(), size, fallback);
        // Zoom about the pointer, pan with the secondary or middle button or on empty space.
        if response.hovered() {
            let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            if let Some(at) = response.hover_pos() {
                let factor = f64::from(zoom) * (f64::from(scroll) / 200.0).exp();
                if (factor - 1.0).abs() > 1e-6 {
                    view.zoom_at(factor, [at.x - rect.min.x, at.y - rect.min.y], size);
                    self.framing.moved = true;
                }
            }
        }
        let pointer = response.hover_pos().or(response.interact_pointer_pos());

        self.hover = match (&pose, pointer, preview.is_none()) {
            (Some(p), Some(at), true) if self.drag.is_none() => canvas::joint_at(p, &view, rect, at, 9.0),
            _ => None,
        };
        // The joint under the button where it went down: a fast drag is recognised
        // only once the pointer has left it.
        let pressed_on = ui.input(|i| i.pointer.press_origin());
        let picked = match (&pose, pressed_on, preview.is_none()) {
            (Some(p), Some(at), true) => canvas::joint_at(p, &view, rect, at, 9.0),
            _ => None,
        };
        if response.drag_started_by(egui::PointerButton::Primary)
            && let (Some(j), Some(p)) = (picked, &pose)
        {
            let gesture = self.new_gesture();
            self.drag = Some(JointDrag {
                joint: j,
                gesture,
                pose: p.clone(),
                design: self.good.clone(),
                phase,
                warned: false,
            });
            self.anim.playing = false;
        }
        if response.dragged() {
            match self.drag.clone() {
                Some(drag) => {
                    if let Some(at) = response.interact_pointer_pos() {
                        self.drag_joint(&drag, canvas::world_at(&view, rect, at));
                    }
                }
                None => {
                    let d = response.drag_delta();
                    self.framing.moved |= d != egui::Vec2::ZERO;
                    view.center = Vec2::new(
                        view.center.x - f64::from(d.x) / view.scale,
                        view.center.y + f64::from(d.y) / view.scale,
                    );
                }
            }
        }
        if response.drag_stopped() {
            self.drag = None;
            self.end_gesture();
        }
        if response.double_clicked() {
            self.framing.request_fit();
        }
        self.framing.view = Some(view);
        self.last_canvas = Some((rect, view));
        let scene = Arc::new(match &pose {
            Some(p) => self.scene_at(p, preview.as_ref()),
            None => Scene::default(),
        });
        let painter = ui.painter_at(rect);
        if self.render_state.is_some() {
            canvas::paint_scene(&painter, rect, scene, view);
        } else {
            painter.rect_filled(rect, 0.0, ui.visuals().extreme_bg_color);
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no wgpu device: the canvas needs the wgpu renderer",
                egui::FontId::proportional(14.0),
                ui.visuals().error_fg_color,
            );
        }
        // Labels over the GPU drawing: hovered joint, preview, failure.
        if let (Some(h), Some(p)) = (self.hover.or(self.drag.as_ref().map(|d| d.joint)), &pose) {
            let s = view.to_screen(p[h], size);
            let at = egui::pos2(rect.min.x + s[0] + 10.0, rect.min.y + s[1] - 10.0);
            let text = format!("{}  ({:.1}, {:.1}) mm", joint_names[h], p[h].x, p[h].y);
            painter.text(
                at,
                egui::Align2::LEFT_BOTTOM,
                text,
                egui::FontId::proportional(13.0),
                ui.visuals().strong_text_color(),
            );
        }
        if let Some(p) = &preview {
            painter.text(
                rect.left_top() + egui::vec2(10.0, 10.0),
                egui::Align2::LEFT_TOP,
                format!("preview: {}", p.what),
                egui::FontId::proportional(14.0),
                ui.visuals().warn_fg_color,
            );
        }
        if self.invalid.is_some() {
            painter.text(
                rect.left_top() + egui::vec2(10.0, 30.0),
                egui::Align2::LEFT_TOP,
                "The edit does not assemble (see the design panel); showing the last design that does.",
                egui::FontId::proportional(14.0),
                ui.visuals().error_fg_color,
            );
        }
    }

    /// Moves joint `drag.joint` to `to` (mm) and refits the parameters to the new pose
    /// (one undo step for the whole drag).
    fn drag_joint(&mut self, drag: &JointDrag, to: Vec2) {
        let mut pose = drag.pose.clone();
        pose[drag.joint] = to;
        let lk = &drag.design.linkage;
        match lk.fit_pose(&pose, &drag.design.values) {
            Ok((linkage, mut values)) => {
                // fit_pose reads β as the crank angle of the pose; the pose is at phase
                // `drag.phase`, where the crank is at β − 2π·phase.
                let (.., beta) = linkage.crank();
                values[beta] += std::f64::consts::TAU * drag.phase;
                let spec = &linkage.params[beta];
                while values[beta] > spec.upper && values[beta] - std::f64::consts::TAU >= spec.lower {
                    values[beta] -= std::f64::consts::TAU;
                }
                while values[beta] < spec.lower && values[beta] + std::f64::consts::TAU <= spec.upper {
                    values[beta] += std::f64::consts::TAU;
                }
                let cmd = if linkage == *lk {
                    Command::SetValues(values)
                } else {
                    let mut d = drag.design.clone();
                    d.linkage = linkage;
                    d.values = values;
                    Command::ReplaceDesign(d)
                };
                self.edit(cmd, Some(drag.gesture));
            }
            Err(e) => {
                if !drag.warned {
                    self.toast_error(format!("Cannot move {}: {e}", lk.joints[drag.joint]));
                    if let Some(d) = self.drag.as_mut() {
                        d.warned = true;
                    }
                }
            }
        }
    }

    fn toasts_ui(&mut self, ctx: &egui::Context) {
        let now = self.clock.now();
        let fixed = matches!(self.clock, Clock::Fixed(_));
        self.toasts.retain(|t| fixed || now - t.at < 8.0);
        if self.toasts.is_empty() {
            return;
        }
        egui::Area::new(egui::Id::unique("toasts"))
            .anchor(egui::Align2::RIGHT_BOTTOM, egui::vec2(-12.0, -40.0))
            .show(ctx, |ui| {
                for t in self.toasts.iter().rev().take(4) {
                    egui::Frame::popup(ui.style()).show(ui, |ui| {
                        ui.set_max_width(420.0);
                        if t.error {
                            ui.colored_label(ui.visuals().error_fg_color, &t.text);
                        } else {
                            ui.label(&t.text);
                        }
                    });
                }
            });
        if !fixed {
            ctx.request_repaint_after(std::time::Duration::from_millis(500));
        }
    }

    fn modals(&mut self, ctx: &egui::Context) {
        if let Some(what) = self.pending.clone() {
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
                    self.pending = None;
                    if self.path.is_none() {
                        // Save as asks for a file, answered in a later frame: what was
                        // waiting is carried out once that save succeeds.
                        self.after_save = Some(what);
                        self.save_as();
                    } else {
                        self.save();
                        if !self.history.is_dirty() {
                            self.carry_out_and_close(ctx, what);
                        }
                    }
                }
                Some(1) => {
                    self.pending = None;
                    self.history.mark_saved();
                    self.carry_out_and_close(ctx, what);
                }
                Some(_) => self.pending = None,
                None => {}
            }
        }
        if self.recovery.is_some() {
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
                Some(false) => {
                    // The orphan goes, not this instance's own (still empty) slot, or it
                    // would be offered again at every start.
                    if let Some(p) = self.recovery.take() {
                        let _ = std::fs::remove_file(autosave::link_of(&p));
                        let _ = std::fs::remove_file(p);
                    }
                }
                None => {}
            }
        }
    }

    fn carry_out_and_close(&mut self, ctx: &egui::Context, what: Pending) {
        let quit = what == Pending::Quit;
        self.carry_out(what);
        if quit {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    fn handle_close(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested()) && !self.allow_close {
            if self.history.is_dirty() {
                ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
                self.pending = Some(Pending::Quit);
            } else {
                self.allow_close = true;
                self.remove_autosave();
            }
        }
    }

    fn dropped_files(&mut self, ctx: &egui::Context) {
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

/// True for files the app imports as a gait rather than opens as a study: C3D,
/// OpenSim motion/storage, CSV tables, Vicon GCD files, spreadsheets and `exolink-gait`
/// JSON files.
fn is_gait_file(path: &Path) -> bool {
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

/// True in the first egui pass of a frame. egui may run a frame twice (a discarded
/// sizing pass) with the same input; actions that are not idempotent (toggle, step,
/// undo, open a dialog) act on the first pass only.
fn first_pass(ui: &egui::Ui) -> bool {
    ui.ctx().current_pass_index() == 0
}

/// Centres of mass (mm) of the mass elements at `pose`.
fn coms(mass: &crate::dynamics::MassModel, pose: &[Vec2]) -> Vec<Vec2> {
    mass.elements
        .iter()
        .filter_map(|e| {
            let (a, b) = (*pose.get(e.com.from)?, *pose.get(e.com.toward)?);
            let d = b - a;
            let n = d.norm();
            if !(n > 0.0) {
                return None;
            }
            let (c, s) = (e.com.gamma_rad.cos(), e.com.gamma_rad.sin());
            Some(a + (1000.0 * e.com.r_m / n) * d.rotate_cs(c, s))
        })
        .collect()
}

impl eframe::App for ExolinkApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        self.dropped_files(ctx);
        self.handle_close(ctx);
        self.shortcuts(ctx);
        // The frame's real time (at a few frames a second too), capped after a stall.
        let dt = f64::from(ctx.input(|i| i.stable_dt)).min(0.5);
        self.advance(dt);
        if self.panels.poll_jobs() {
            self.collect_job_results();
        }
        if let Some(wait) = self.autosave() {
            ctx.request_repaint_after(std::time::Duration::from_secs_f64(wait.max(0.05)));
        }
        self.window_title(ctx);
        if std::mem::take(&mut self.close_now) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if self.poll_export() {
            ctx.request_repaint_after(std::time::Duration::from_millis(100));
        }
        if self.anim.playing || self.panels.any_running() {
            ctx.request_repaint();
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.dark_visuals = ui.visuals().dark_mode;
        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar(ui));
        egui::Panel::bottom("timeline").show(ui, |ui| self.timeline(ui));
        if std::mem::take(&mut self.reset_layout) {
            // Panel sizes live in egui's memory (and so in eframe's storage): forget
            // everything but the options (theme, zoom).
            ctx.memory_mut(|m| {
                let options = m.options.clone();
                *m = egui::Memory::default();
                m.options = options;
            });
        }
        // The panels never take more than their share of the window, whatever size was
        // stored: the canvas keeps at least half of each direction.
        let screen = ctx.content_rect().size();
        egui::Panel::bottom("plots")
            .resizable(true)
            .default_size(250.0_f32.min(0.3 * screen.y))
            .size_range(120.0..=(0.4 * screen.y).max(120.0))
            .show(ui, |ui| {
                // Take exactly the panel's size, whatever the plots use, so the
                // panel neither grows nor shrinks from frame to frame.
                let size = ui.available_size();
                ui.allocate_ui(size, |ui| {
                    ui.set_min_size(size);
                    self.plots_ui(ui);
                });
            });
        egui::Panel::left("design")
            .resizable(true)
            .default_size(330.0_f32.min(0.3 * screen.x))
            .size_range(200.0..=(0.4 * screen.x).max(200.0))
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.design_panel(ui));
            });
        egui::CentralPanel::no_frame().show(ui, |ui| self.central(ui));
        self.toasts_ui(&ctx);
        self.modals(&ctx);
        self.import_window(&ctx);
        self.types_window(&ctx);
        self.dialog_frame(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.persist
            && let Ok(t) = serde_json::to_string(&self.prefs)
        {
            storage.set_string(APP_ID, t);
        }
    }

    fn on_exit(&mut self) {
        // Jobs are cancelled when dropped; a clean exit leaves no autosave behind
        // unless there is unsaved work to recover.
        self.panels.cancel_all();
        if !self.history.is_dirty() {
            self.remove_autosave();
        }
    }
}

/// The bytes of export `what` (not the PNG, which needs the renderer) of `study` (its
/// last good design) at gait phase `phase`.
fn export_bytes(what: panels::Export, study: &Document, phase: f64) -> Result<Vec<u8>, String> {
    use panels::Export;
    let d = &study.design;
    let e = |e: crate::io::export::ExportError| e.to_string();
    Ok(match what {
        Export::Png => return Err("a PNG needs the renderer".into()),
        Export::Json => d.to_json().into_bytes(),
        Export::Csv => crate::io::export::cycle_csv(study, 360).map_err(e)?.into_bytes(),
        Export::Svg => crate::io::export::drawing_svg(d, phase).map_err(e)?.into_bytes(),
        Export::Dxf => {
            // The study's bore, and its adjustables as slots and rows of holes.
            let opts = crate::io::export::DxfOptions {
                hole_diameter_mm: study.settings.hardware.bore_mm,
                adjustable: study.gait_set.adjustable.clone(),
                ..Default::default()
            };
            crate::io::export::dxf(d, phase, &opts).map_err(e)?
        }
        Export::Gif => crate::io::export::gif(d, 60, 640, 480, study.settings.speed_fraction).map_err(e)?,
        Export::Html => crate::io::export::report_html(study).map_err(e)?.into_bytes(),
    })
}
