//! Background work the app runs off the UI thread: dimensional synthesis (with
//! generation progress and best-so-far), the design procedure, spring optimisation and
//! predictive dynamics. At most one job per kind; dropping a job cancels it. No egui.

use crate::dynamics::predictive::{PdResult, PdSettings, predictive_dynamics_until};
use crate::dynamics::{MassModel, SpringCase, SpringKind, SpringStudy, thesis_cases};
use crate::job::Job;
use crate::linkage::design::Design;
use crate::synthesis::procedure::{ProcedureResult, ProcedureSettings, Row, run_procedure};
use crate::synthesis::{self, Candidate, Problem, ProblemSettings, Progress};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// A closure run as a [`Job`] with a cancel flag and a text status it may update.
pub struct Task<T: Send + 'static> {
    job: Job<String, Result<T, String>>,
    result: Option<Result<T, String>>,
    /// What the task does, for the UI.
    pub title: String,
}

impl<T: Send + 'static> Task<T> {
    /// Starts `work` on a new thread named after `title`.
    pub fn spawn(
        title: &str,
        work: impl FnOnce(&AtomicBool, &(dyn Fn(String) + Sync)) -> Result<T, String> + Send + 'static,
    ) -> Task<T> {
        let job = Job::background(title, String::new(), move |c| {
            work(c.cancel_flag(), &|line| c.update(|s| *s = line))
        });
        Task {
            job,
            result: None,
            title: title.into(),
        }
    }

    /// Asks the work to stop.
    pub fn cancel(&self) {
        self.job.cancel();
    }

    /// True once the work was asked to stop.
    pub fn cancelled(&self) -> bool {
        self.job.is_cancelled()
    }

    /// The work's latest status line.
    pub fn status(&self) -> String {
        self.job.snapshot(Clone::clone).unwrap_or_default()
    }

    /// Collects the result once the thread has ended; `None` while it runs.
    pub fn poll(&mut self) -> Option<&Result<T, String>> {
        if self.result.is_none()
            && let Some(r) = self.job.try_take()
        {
            self.result = Some(r.unwrap_or_else(|e| Err(e.to_string())));
        }
        self.result.as_ref()
    }

    /// The result once it is in; until then a spinner, and after a failure its message,
    /// in `ui` (`None` in both cases).
    pub fn ready_or_show(&mut self, ui: &mut egui::Ui) -> Option<&T> {
        match self.poll() {
            None => {
                ui.spinner();
                None
            }
            Some(Err(e)) => {
                ui.colored_label(ui.visuals().error_fg_color, e.clone());
                None
            }
            Some(Ok(r)) => Some(r),
        }
    }

    /// True while the thread runs.
    pub fn running(&self) -> bool {
        self.result.is_none() && !self.job.is_finished()
    }
}

/// A running or finished dimensional synthesis.
pub struct SynthesisJob {
    job: Option<synthesis::Job>,
    /// The problem's linkage and settings, to turn candidates into designs.
    problem: Problem,
    /// The final outcome, once finished.
    pub outcome: Option<synthesis::Outcome>,
    /// Why it ended without an outcome (its thread did not start, or crashed).
    pub error: Option<String>,
    /// Whether its end has been told (one toast per run).
    pub announced: bool,
    /// Generation limit, for the progress bar (when set).
    pub generations: Option<usize>,
    /// Time budget (s), for the progress bar (when set).
    pub budget_s: Option<f64>,
    /// Name given to the result.
    pub name: String,
    last_progress: Option<Progress>,
    /// The outcome's best as a design, made once when it arrives.
    result: Option<Design>,
}

impl SynthesisJob {
    /// Starts synthesis of `design`'s type against every gait of `set`.
    pub fn start(
        design: &Design,
        set: &crate::gait::set::GaitSet,
        problem_settings: ProblemSettings,
        settings: synthesis::Settings,
        pause_after: Option<usize>,
    ) -> Result<SynthesisJob, String> {
        let problem = Problem::for_set(design, set, problem_settings).map_err(|e| e.to_string())?;
        let generations = settings.generations;
        let budget_s = settings.budget.map(|b| b.as_secs_f64());
        let job = synthesis::Job::spawn_pausing_after(problem.clone(), settings, pause_after);
        Ok(SynthesisJob {
            job: Some(job),
            problem,
            outcome: None,
            error: None,
            announced: false,
            generations,
            budget_s,
            name: format!("{} synthesised", design.code()),
            last_progress: None,
            result: None,
        })
    }

    /// Collects the outcome once the run ended. Returns true when it just finished.
    pub fn poll(&mut self) -> bool {
        if let Some(p) = self.job.as_ref().and_then(|j| j.progress()) {
            self.last_progress = Some(p);
        }
        if self.outcome.is_none()
            && self.job.as_ref().is_some_and(|j| j.is_finished())
            && let Some(j) = self.job.take()
        {
            match j.join() {
                Ok(o) => {
                    self.result = Some(self.design_of(&o.best));
                    self.outcome = Some(o);
                }
                Err(e) => self.error = Some(e.to_string()),
            }
            return true;
        }
        false
    }

    /// The finished run's best as a design (made once, when the outcome came).
    pub fn result_design(&self) -> Option<&Design> {
        self.result.as_ref()
    }

    /// True while it runs.
    pub fn running(&self) -> bool {
        self.job.is_some()
    }

    /// True once it ended because it was cancelled.
    pub fn cancelled(&self) -> bool {
        self.outcome
            .as_ref()
            .is_some_and(|o| o.stopped == synthesis::StopReason::Cancelled)
    }

    /// Asks it to stop; the best so far becomes the outcome.
    pub fn cancel(&self) {
        if let Some(j) = &self.job {
            j.cancel();
        }
    }

    /// Holds the run after its current generation.
    pub fn pause(&self) {
        if let Some(j) = &self.job {
            j.pause();
        }
    }

    /// Lets a paused run go on.
    pub fn resume(&self) {
        if let Some(j) = &self.job {
            j.resume();
        }
    }

    /// True while it is paused.
    pub fn is_paused(&self) -> bool {
        self.job.as_ref().is_some_and(|j| j.is_paused())
    }

    /// Latest progress (the last one reported once the run has ended).
    pub fn progress(&self) -> Option<Progress> {
        self.job
            .as_ref()
            .and_then(|j| j.progress())
            .or_else(|| self.last_progress.clone())
    }

    /// Best candidate so far (or the outcome's).
    pub fn best(&self) -> Option<Candidate> {
        match (&self.outcome, &self.job) {
            (Some(o), _) => Some(o.best.clone()),
            (None, Some(j)) => j.best(),
            _ => None,
        }
    }

    /// Best feasible J per generation.
    pub fn history(&self) -> Vec<Option<f64>> {
        match (&self.outcome, &self.job) {
            (Some(o), _) => o.history.clone(),
            (None, Some(j)) => j.history(),
            _ => Vec::new(),
        }
    }

    /// The design of a candidate.
    pub fn design_of(&self, c: &Candidate) -> Design {
        self.problem.design(&c.values, &self.name)
    }
}

/// Starts the optimisation of the thesis's four spring cases (none, hip, knee, both).
pub fn start_springs(
    design: &Design,
    mass: MassModel,
    speed: f64,
    clutched: bool,
    k_max: f64,
) -> Task<Vec<SpringCase>> {
    let design = design.clone();
    Task::spawn("spring optimisation", move |cancel, status| {
        status("inverse dynamics".into());
        let settings = crate::dynamics::DynamicsSettings {
            crank: crate::dynamics::CrankMotion::Constant { speed_fraction: speed },
            ..Default::default()
        };
        let study = SpringStudy::of_linkage(&design.prepare(), &mass, &settings).map_err(|e| e.to_string())?;
        if cancel.load(Ordering::Relaxed) {
            return Err("cancelled".into());
        }
        status("optimising stiffness and timing".into());
        let kind = if clutched {
            SpringKind::Clutched {
                smooth_per_s: Some(crate::dynamics::THESIS_RELEASE_SHARPNESS),
            }
        } else {
            SpringKind::Unclutched
        };
        thesis_cases(&study, kind, k_max).map_err(|e| e.to_string())
    })
}

/// Starts predictive dynamics (B-spline crank trajectory + SQP) with clutched springs
/// on `springs`.
pub fn start_pd(design: &Design, mass: MassModel, speed: f64, springs: Vec<String>) -> Task<PdResult> {
    let design = design.clone();
    Task::spawn("predictive dynamics", move |cancel, status| {
        status(format!(
            "SQP, springs: {}",
            if springs.is_empty() {
                "none".into()
            } else {
                springs.join(", ")
            }
        ));
        let settings = PdSettings {
            speed_fraction: speed,
            springs,
            ..Default::default()
        };
        predictive_dynamics_until(&design.prepare(), &mass, &settings, cancel).map_err(|e| e.to_string())
    })
}

/// Starts the thesis's design procedure (hip four-bar, then every candidate type) over
/// the study's gait set.
pub fn start_procedure(set: &crate::gait::set::GaitSet, settings: ProcedureSettings) -> Task<ProcedureResult> {
    let set = set.clone();
    Task::spawn("design procedure", move |cancel, status| {
        let rows = Mutex::new(0usize);
        let on_row = |r: &Row| {
            if let Ok(mut n) = rows.lock() {
                *n += 1;
                status(format!(
                    "{} designs done; last {} J = {:?}",
                    *n, r.design, r.objective_j
                ));
            }
        };
        run_procedure(&set, &settings, cancel, on_row).map_err(|e| e.to_string())
    })
}

/// A job's own time on the app's clock: it stands still while the job is paused and
/// stops when the job ends, so that elapsed time and rates tell work, not waiting.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stopwatch {
    started: f64,
    paused_total: f64,
    paused_since: Option<f64>,
    ended: Option<f64>,
}

impl Stopwatch {
    /// Started at `now` (app clock, s).
    pub fn start(now: f64) -> Stopwatch {
        Stopwatch {
            started: now,
            ..Stopwatch::default()
        }
    }

    /// Tells the watch what the job is doing at `now`: call it every frame the job is shown.
    pub fn observe(&mut self, now: f64, running: bool, paused: bool) {
        if self.ended.is_some() {
            return;
        }
        match (paused && running, self.paused_since) {
            (true, None) => self.paused_since = Some(now),
            (false, Some(since)) => {
                self.paused_total += now - since;
                self.paused_since = None;
            }
            _ => {}
        }
        if !running {
            self.ended = Some(now);
        }
    }

    /// Seconds of work by `now`: from the start, less the time paused, to the end.
    pub fn elapsed(&self, now: f64) -> f64 {
        let until = self.ended.unwrap_or(now);
        let pausing = self.paused_since.map_or(0.0, |since| until - since);
        (until - self.started - self.paused_total - pausing).max(0.0)
    }

    /// True once the job was seen ended.
    pub fn has_ended(&self) -> bool {
        self.ended.is_some()
    }
}
