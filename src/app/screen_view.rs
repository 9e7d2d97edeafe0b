//! The type picker's Screen tab: an atlas screen's ranking, read from its folder and
//! filtered by links and groups, any leg opened in the editor as one undo step (a
//! survivor with its co-designed dimensions); and a screen of the current study
//! started, or a stopped one resumed, in the background with progress and cancel.

use super::ExolinkApp;
use super::atlas_view::ClassFilter;
use super::jobs::Task;
use super::sketch::{Sketch, draw_thumb};
use crate::io::screen_folder::{Event, FolderScreen, Results, ScreenDir, folder_screen, load_results};
use crate::linkage::design::Design;
use crate::screen::{LegResult, ScreenSettings, leg_design};
use crate::study::Command;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The Screen tab's state.
#[derive(Default)]
pub struct ScreenBrowser {
    /// The screen folder shown.
    pub folder: Option<PathBuf>,
    /// Links shown (0: all).
    pub links: usize,
    /// The group filter.
    pub groups: ClassFilter,
    results: Option<Task<Loaded>>,
    /// Drawings of the ranked machines by leg id, computed once the results are read.
    sketches: Option<Task<HashMap<String, Sketch>>>,
    running: Option<Task<()>>,
    /// The running screen's legs.
    progress: Arc<ScreenProgress>,
    /// The running screen's time on the app's clock.
    clock: super::jobs::Stopwatch,
}

/// What the folder holds and, for a finished screen, its results.
#[derive(Clone)]
struct Loaded {
    state: FolderScreen,
    results: Option<Results>,
}

/// A running screen's legs, as its thread counts them.
#[derive(Debug, Default)]
struct ScreenProgress {
    /// The plan is known.
    planned: AtomicBool,
    /// Legs of the plan.
    total: AtomicUsize,
    /// Legs in the folder when this run started.
    at_start: AtomicUsize,
    /// Legs done (at the start and since).
    done: AtomicUsize,
}

impl ScreenBrowser {
    fn keeps(&self, l: &LegResult) -> bool {
        (self.links == 0 || l.links == self.links) && self.groups.keeps_screened(&l.groups)
    }

    fn load(&mut self) {
        self.sketches = None;
        if let Some(dir) = self.folder.clone() {
            self.results = Some(Task::spawn("screen results", move |_, _| {
                let state = folder_screen(&dir).map_err(|e| e.to_string())?;
                let results = match state {
                    FolderScreen::Finished(_) => Some(load_results(&dir).map_err(|e| e.to_string())?),
                    _ => None,
                };
                Ok(Loaded { state, results })
            }));
        }
    }
}

/// The machine a ranked leg stands for: its best co-designed machine (and true), or
/// for a leg without one its synthesised design.
fn screened_design(leg: &LegResult) -> Result<(Design, bool), String> {
    let best = leg.best.as_ref().ok_or("the leg has no design")?;
    let picked = leg.machine();
    let values = picked.map_or_else(|| best.values.clone(), |p| p.values.clone());
    let id = leg.id.parse().map_err(|e: String| e)?;
    let design = leg_design(id, &best.mode, values).map_err(|e| e.to_string())?;
    Ok((design, picked.is_some()))
}

/// Drawings of every ranked machine (see [`screened_design`]) at phase 0, off the UI
/// thread.
fn draw_ranking(results: Results) -> Task<HashMap<String, Sketch>> {
    Task::spawn("screen thumbnails", move |cancel, _| {
        let mut out = HashMap::new();
        for leg in &results.ranking {
            if cancel.load(Ordering::Relaxed) {
                break;
            }
            if let Ok((d, _)) = screened_design(leg)
                && let Some(s) = Sketch::posed(&d.linkage, &d.values)
            {
                out.insert(leg.id.clone(), s);
            }
        }
        Ok(out)
    })
}

/// Runs (or resumes) the screen in `dir` for `doc`, counting legs in `progress`.
fn run_screen(dir: PathBuf, doc: crate::study::Document, progress: Arc<ScreenProgress>) -> Task<()> {
    Task::spawn("atlas screen", move |cancel, _| {
        let requested =
            (!dir.join(crate::io::screen_folder::MANIFEST).exists()).then(|| (doc, ScreenSettings::default()));
        let screen = ScreenDir::open(&dir, requested, None).map_err(|e| e.to_string())?;
        let on_event = |e: Event<'_>| match e {
            Event::Planned { legs, done } => {
                progress.total.store(legs, Ordering::Relaxed);
                progress.at_start.store(done, Ordering::Relaxed);
                progress.done.store(done, Ordering::Relaxed);
                progress.planned.store(true, Ordering::Relaxed);
            }
            Event::Leg(_) => {
                progress.done.fetch_add(1, Ordering::Relaxed);
            }
            Event::Redo(..) => {}
        };
        screen.run(cancel, &on_event).map_err(|e| e.to_string())?;
        Ok(())
    })
}

/// A running screen's progress in words: legs done of the plan and, once this run has
/// finished a leg, legs per minute and the time left at that rate; before that, how
/// long it has run (a leg takes a minute or more).
fn progress_line(planned: bool, done: usize, total: usize, at_start: usize, elapsed_s: f64) -> String {
    if !planned {
        return format!("reading the folder and planning the screen… {elapsed_s:.0} s");
    }
    let now = done.saturating_sub(at_start);
    if now == 0 || elapsed_s <= 0.0 {
        return format!(
            "{done} of {total} legs · the first legs of this run are being screened, {elapsed_s:.0} s so far"
        );
    }
    let per_min = now as f64 / (elapsed_s / 60.0);
    let left_min = total.saturating_sub(done) as f64 / per_min;
    format!(
        "{done} of {total} legs · {per_min:.1} legs/min · about {} left",
        if left_min < 1.0 {
            "a minute".to_string()
        } else {
            format!("{left_min:.0} min")
        }
    )
}

/// What a folder holds, in words, and the settings of its screen.
fn folder_line(state: &FolderScreen) -> String {
    let settings = |s: &ScreenSettings| {
        format!(
            "seed {}, {} generations of {}, {} poses, {} survivors co-designed ({} generations of {})",
            s.seed, s.generations, s.population, s.poses, s.survivors, s.codesign_generations, s.codesign_population
        )
    };
    match state {
        FolderScreen::Empty => {
            "No screen in this folder yet: Run screen screens the atlas for this study into it.".into()
        }
        FolderScreen::Unfinished(s, done, total) => format!(
            "This folder's screen has {done} of {total} legs: Run screen resumes it. Settings: {}.",
            settings(s)
        ),
        FolderScreen::Finished(s) => format!("Settings: {}.", settings(s)),
    }
}

impl ExolinkApp {
    /// Shows the screen in `dir` in the Screen tab (what Choose folder… does).
    pub fn open_screen(&mut self, dir: PathBuf) {
        let b = &mut self.panels.screen;
        b.folder = Some(dir);
        b.load();
    }

    /// The Screen tab; returns true when a leg was opened (the picker then closes).
    pub(super) fn screen_tab(&mut self, ui: &mut egui::Ui) -> bool {
        ui.label("An atlas screen: every leg synthesised on the study's gait, each that passes co-designed, ranked by its best machine (exolink atlas screen).");
        ui.horizontal(|ui| {
            if ui.button("Choose folder…").clicked() {
                self.ask_file(super::FilePurpose::ScreenFolder, super::BrowseKind::Folder, "", &[]);
            }
            let folder = self.panels.screen.folder.clone();
            ui.label(folder.as_ref().map_or("no folder".into(), |f| f.display().to_string()));
            let idle = self.panels.screen.running.as_ref().is_none_or(|t| !t.running());
            if let Some(dir) = folder
                && ui
                    .add_enabled(idle, egui::Button::new("Run screen"))
                    .on_hover_text("Screens the atlas for this study into the folder, or resumes the screen it holds")
                    .clicked()
            {
                let progress = Arc::new(ScreenProgress::default());
                self.panels.screen.progress = progress.clone();
                self.panels.screen.clock = super::jobs::Stopwatch::start(self.clock.now());
                self.panels.screen.running = Some(run_screen(dir, self.doc().clone(), progress));
            }
        });
        let running = self.screen_progress(ui);
        let b = &mut self.panels.screen;
        let Some(task) = &mut b.results else {
            return false;
        };
        let Some(loaded) = task.ready_or_show(ui).cloned() else {
            return false;
        };
        // While a screen runs its progress says it all; the folder's state is of before.
        if !running {
            ui.label(folder_line(&loaded.state));
        }
        let Some(results) = loaded.results else {
            return false;
        };
        if b.sketches.is_none() {
            b.sketches = Some(draw_ranking(results.clone()));
        }
        ui.horizontal(|ui| {
            ui.label("Links");
            for (n, name) in [(0, "all"), (6, "6"), (8, "8")] {
                ui.selectable_value(&mut b.links, n, name);
            }
        });
        ui.horizontal_wrapped(|ui| {
            for (c, name) in ClassFilter::choices(false) {
                ui.selectable_value(&mut b.groups, c, name);
            }
        });
        ui.label(machine_line(results.machine_to_build.as_ref()));
        let shown: Vec<(usize, &LegResult)> = results.ranking.iter().enumerate().filter(|(_, l)| b.keeps(l)).collect();
        ui.label(format!(
            "{} of the {} legs screened",
            shown.len(),
            results.ranking.len()
        ));
        let sketches = b.sketches.as_mut().and_then(|t| t.poll()).and_then(|r| r.as_ref().ok());
        let open = screen_grid(ui, &shown, sketches);
        open.is_some_and(|(rank, leg)| self.open_screened(rank, &leg))
    }

    /// The running screen's progress and Cancel; reloads the folder when it ends. True
    /// while it runs.
    fn screen_progress(&mut self, ui: &mut egui::Ui) -> bool {
        let now = self.clock.now();
        let b = &mut self.panels.screen;
        let Some(task) = &mut b.running else { return false };
        let running = task.running();
        b.clock.observe(now, running, false);
        let p = &b.progress;
        let (done, total) = (p.done.load(Ordering::Relaxed), p.total.load(Ordering::Relaxed));
        match task.poll() {
            None => {
                let line = progress_line(
                    p.planned.load(Ordering::Relaxed),
                    done,
                    total,
                    p.at_start.load(Ordering::Relaxed),
                    b.clock.elapsed(now),
                );
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(line);
                    if ui.button("Cancel screen").clicked() {
                        task.cancel();
                    }
                });
                ui.ctx().request_repaint_after(std::time::Duration::from_millis(200));
                true
            }
            Some(r) => {
                let r = r.clone();
                let cancelled = task.cancelled();
                b.running = None;
                b.load();
                match r {
                    Ok(()) if cancelled => self.toast(format!(
                        "Screen cancelled after {done} of {total} legs: every finished leg is kept, and Run screen resumes it."
                    )),
                    Ok(()) => {}
                    Err(e) => self.toast_error(format!("The screen stopped: {e}")),
                }
                false
            }
        }
    }

    /// Opens ranked leg `leg` (rank `rank`, 1-based) as one undo step: its best
    /// machine's dimensions, or for a leg without one its synthesised ones.
    fn open_screened(&mut self, rank: usize, leg: &LegResult) -> bool {
        match screened_design(leg) {
            Ok((mut d, codesigned)) => {
                let mode = leg.best.as_ref().map_or("", |b| b.mode.as_str());
                d.name = format!(
                    "atlas leg {} mode {mode} (screen rank {rank}{})",
                    leg.id,
                    if codesigned { ", co-designed" } else { "" }
                );
                let name = d.name.clone();
                self.edit(Command::ReplaceDesign(d), None);
                self.framing.request_fit();
                self.toast(format!("{name} opened"));
                true
            }
            Err(e) => {
                self.toast_error(format!("Could not open leg {}: {e}", leg.id));
                false
            }
        }
    }
}

/// The machine to build in one line: its figures against the study's design in the
/// same model.
fn machine_line(b: Option<&crate::screen::MachineToBuild>) -> String {
    use crate::screen::change_percent as pc;
    let Some(b) = b else {
        return "No machine to build: no leg's co-design met the machine limits.".into();
    };
    let (f, r) = (&b.figures, &b.reference);
    format!(
        "The machine to build: leg {} ({}), {:.2} J ({:+.0} %) and {:.2} N·m ({:+.0} %) against the study's design in the same model.",
        b.id,
        b.needs,
        f.energy_j,
        pc(f.energy_j, r.energy_j),
        f.peak_torque_nm,
        pc(f.peak_torque_nm, r.peak_torque_nm)
    )
}

/// The ranking's table; returns the rank and leg whose Open was clicked.
fn screen_grid(
    ui: &mut egui::Ui,
    shown: &[(usize, &LegResult)],
    sketches: Option<&HashMap<String, Sketch>>,
) -> Option<(usize, LegResult)> {
    let mut open = None;
    let num = |v: Option<f64>, d: usize| v.map_or("–".to_string(), |v| format!("{v:.d$}"));
    egui::ScrollArea::vertical().max_height(420.0).show(ui, |ui| {
        egui::Grid::new("screen ranking")
            .num_columns(11)
            .striped(true)
            .show(ui, |ui| {
                for h in [
                    "rank",
                    "machine",
                    "leg",
                    "groups",
                    "mode",
                    "J stage (rad²)",
                    "machine: energy (J)",
                    "torque (N·m)",
                    "μ min (°)",
                    "machines",
                    "",
                ] {
                    ui.strong(h);
                }
                ui.end_row();
                for (i, l) in shown {
                    let b = l.best.as_ref();
                    ui.label((i + 1).to_string());
                    thumbnail(ui, &l.id, sketches.and_then(|m| m.get(&l.id)));
                    ui.monospace(&l.id);
                    ui.label(&l.needs);
                    ui.label(b.map_or("", |b| b.mode.as_str()));
                    ui.label(
                        num(b.and_then(|b| b.objective_j), 5)
                            + if b.is_some_and(|b| b.feasible) {
                                ""
                            } else {
                                " (infeasible)"
                            },
                    );
                    let m = l.machine();
                    ui.label(num(m.map(|m| m.energy_j), 2));
                    ui.label(num(m.map(|m| m.peak_torque_nm), 2));
                    ui.label(num(m.map(|m| m.min_transmission_deg), 1));
                    let machines = l.machines.as_ref().map(|m| m.front.len());
                    ui.label(match (machines, l.machine_note.as_deref()) {
                        (Some(n), None) => format!("{n} on its front"),
                        (_, Some(note)) => note.to_string(),
                        (None, None) => String::new(),
                    });
                    let button = ui.add_enabled(b.is_some(), egui::Button::new("Open"));
                    let label = format!("Open screened leg {}", l.id);
                    button.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Button, b.is_some(), label.clone()));
                    if button.clicked() {
                        open = Some((i + 1, (*l).clone()));
                    }
                    ui.end_row();
                }
            });
    });
    open
}

/// A ranked machine's drawing in its row (blank until drawn or where it cannot be).
fn thumbnail(ui: &mut egui::Ui, id: &str, sketch: Option<&Sketch>) {
    let (rect, resp) = ui.allocate_exact_size(egui::vec2(72.0, 48.0), egui::Sense::hover());
    if let Some(s) = sketch {
        draw_thumb(ui, rect, s, false);
        let label = format!("Drawing of screened leg {id}");
        resp.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Image, true, label.clone()));
    }
}

#[cfg(test)]
mod tests {
    use super::progress_line;

    #[test]
    fn the_screen_progress_gives_legs_per_minute_and_the_time_left() {
        assert!(progress_line(false, 0, 0, 0, 3.0).contains("planning"));
        let first = progress_line(true, 40, 302, 40, 31.0);
        assert!(
            first.contains("40 of 302 legs") && first.contains("31 s so far"),
            "{first}"
        );
        // 20 legs in 10 minutes of this run: 2 legs/min, 242 left: about 121 min.
        assert_eq!(
            progress_line(true, 60, 302, 40, 600.0),
            "60 of 302 legs · 2.0 legs/min · about 121 min left"
        );
        assert_eq!(
            progress_line(true, 301, 302, 40, 600.0),
            "301 of 302 legs · 26.1 legs/min · about a minute left"
        );
    }
}
