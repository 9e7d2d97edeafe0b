//! The desktop app (feature `gui`): eframe shell, design panel, wgpu canvas, timeline,
//! plots, background jobs, files. Every edit goes through [`crate::study::History`].

pub mod analysis;
mod atlas_view;

mod autosave;
pub mod canvas;
mod central;
mod codesign;
mod dialogs;
mod exporting;
mod file_browser;
mod framing;
mod gait_set_view;
mod import_view;
pub mod jobs;
mod menus;
mod panels;
mod plots;
mod preview;
mod run_view;
mod screen_view;
mod session;
mod sketch;
mod subject_view;
mod types_view;

pub use dialogs::Dialogs;
use dialogs::FilePurpose;
use file_browser::BrowseKind;
pub use panels::Export;
pub use plots::PlotTab;
use session::Pending;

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
    toasts: Vec<Toast>,
    /// The file session: file, title, unsaved changes, autosave, recovery, dialogs.
    session: session::Session,
    clock: Clock,
    /// An export being written in the background.
    exporting: Option<jobs::Task<PathBuf>>,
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
            toasts: Vec::new(),
            session: session::Session::new(&options),
            clock: options.clock,
            exporting: None,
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

    /// The study with the last design that assembled (what exports and jobs use).
    fn good_study(&self) -> Document {
        Document {
            design: self.good.clone(),
            ..self.history.doc().clone()
        }
    }

    fn apply_theme(&self, ctx: &egui::Context) {
        ctx.set_theme(if self.prefs.dark {
            egui::ThemePreference::Dark
        } else {
            egui::ThemePreference::Light
        });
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
}

/// True in the first egui pass of a frame. egui may run a frame twice (a discarded
/// sizing pass) with the same input; actions that are not idempotent (toggle, step,
/// undo, open a dialog) act on the first pass only.
fn first_pass(ui: &egui::Ui) -> bool {
    ui.ctx().current_pass_index() == 0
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
        if std::mem::take(&mut self.session.close_now) {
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
        if self.session.persist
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
