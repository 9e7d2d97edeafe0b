//! The one kind of background job: work on a named thread with a cancel flag, pause
//! and resume between its steps, a budget clock that stands still while it is paused,
//! and a snapshot (progress, best so far) the watcher reads at any time. Synthesis,
//! co-design, spring optimisation, predictive dynamics and the app's other work all
//! run as one.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Elapsed time for budgets: the wall clock, or in tests a deterministic one.
pub trait Clock: Sync {
    /// Time since the run started.
    fn elapsed(&self) -> Duration;

    /// Whether another thread may read the clock to enforce a deadline ([`with_deadline`]):
    /// false for a clock whose reads move it ([`StepClock`]).
    fn can_be_watched(&self) -> bool {
        true
    }
}

/// Runs `work` with a stop flag that is raised when `cancel` is, or when `clock` passes
/// `deadline`: the phases of a run that take a cancel flag but do not read the clock
/// themselves (a polish, a refit, sizing springs) then end on time, keeping their best
/// so far. A named thread watches the clock every few milliseconds; without a deadline,
/// or on a clock that cannot be watched, `work` gets `cancel` itself.
pub fn with_deadline<R>(
    cancel: &AtomicBool,
    clock: &dyn Clock,
    deadline: Option<Duration>,
    work: impl FnOnce(&AtomicBool) -> R,
) -> R {
    let Some(deadline) = deadline.filter(|_| clock.can_be_watched()) else {
        return work(cancel);
    };
    let stop = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let watch = || {
            while !done.load(Ordering::Relaxed) {
                let left = deadline.saturating_sub(clock.elapsed());
                if cancel.load(Ordering::Relaxed) || left.is_zero() {
                    stop.store(true, Ordering::Relaxed);
                    return;
                }
                std::thread::sleep(left.min(Duration::from_millis(5)));
            }
        };
        // Without a watcher (the system refused a thread) the work still stops on cancel.
        let watching = std::thread::Builder::new()
            .name("exolink-deadline".into())
            .spawn_scoped(scope, watch)
            .is_ok();
        let r = work(if watching { &stop } else { cancel });
        done.store(true, Ordering::Relaxed);
        r
    })
}

/// The wall clock, from when it was made.
#[derive(Clone, Copy, Debug)]
pub struct WallClock(Instant);

impl WallClock {
    /// A clock starting now.
    pub fn start() -> Self {
        Self(Instant::now())
    }
}

impl Clock for WallClock {
    fn elapsed(&self) -> Duration {
        self.0.elapsed()
    }
}

/// A clock that advances by `step` each time it is read: budgets in tests become a
/// count of clock reads, the same on any machine and load.
#[derive(Debug)]
pub struct StepClock {
    step: Duration,
    reads: AtomicU64,
}

impl StepClock {
    /// A clock at zero that moves `step` per read.
    pub fn new(step: Duration) -> Self {
        Self {
            step,
            reads: AtomicU64::new(0),
        }
    }
}

impl Clock for StepClock {
    fn elapsed(&self) -> Duration {
        let n = self.reads.fetch_add(1, Ordering::Relaxed) + 1;
        self.step.saturating_mul(u32::try_from(n).unwrap_or(u32::MAX))
    }

    fn can_be_watched(&self) -> bool {
        false
    }
}

/// Whether a job waits at its next checkpoint.
#[derive(Debug, Default)]
struct PauseState {
    paused: bool,
    /// Pause by itself at the checkpoint of this step.
    pause_after: Option<usize>,
}

/// What a job's work sees of its job: whether it is cancelled, where it may be held
/// ([`Control::checkpoint`]), its budget clock (less the time spent paused) and the
/// snapshot it publishes.
pub struct Control<S> {
    cancel: AtomicBool,
    pause: Mutex<PauseState>,
    wake: Condvar,
    clock: Arc<dyn Clock + Send>,
    paused_for: Mutex<Duration>,
    snapshot: Mutex<S>,
}

impl<S> Control<S> {
    /// True once the job has been asked to stop.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// The cancel flag, for work that takes one.
    pub fn cancel_flag(&self) -> &AtomicBool {
        &self.cancel
    }

    /// Changes the published snapshot.
    pub fn update(&self, f: impl FnOnce(&mut S)) {
        if let Ok(mut s) = self.snapshot.lock() {
            f(&mut s);
        }
    }

    /// Between two steps of the work (`step` counts them): holds here while the job is
    /// paused — or pauses by itself when asked to after this step — until it is resumed
    /// or cancelled. The time held is not budget: [`Clock::elapsed`] of the control
    /// leaves it out.
    pub fn checkpoint(&self, step: usize) {
        let Ok(mut st) = self.pause.lock() else {
            return; // the watcher panicked: run on
        };
        if st.pause_after.is_some_and(|g| step >= g) {
            st.pause_after = None;
            st.paused = true;
        }
        if !st.paused || self.cancelled() {
            return;
        }
        let since = self.clock.elapsed();
        while st.paused && !self.cancelled() {
            st = match self.wake.wait(st) {
                Ok(st) => st,
                Err(_) => return,
            };
        }
        if let Ok(mut p) = self.paused_for.lock() {
            *p += self.clock.elapsed().saturating_sub(since);
        }
    }
}

impl<S: Send> Clock for Control<S> {
    fn elapsed(&self) -> Duration {
        let paused = self.paused_for.lock().map(|p| *p).unwrap_or_default();
        self.clock.elapsed().saturating_sub(paused)
    }

    fn can_be_watched(&self) -> bool {
        self.clock.can_be_watched()
    }
}

/// How a job ended without a result.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum JobError {
    /// Its thread could not be started (the system refused one).
    #[error("could not start a thread for {title}: {reason}")]
    NotStarted {
        /// The job's title.
        title: String,
        /// The system's reason.
        reason: String,
    },
    /// Its work panicked (a bug).
    #[error("{0} crashed (a bug)")]
    Crashed(String),
}

/// Work running on its own named thread; see the module documentation. Dropping a job
/// cancels it.
pub struct Job<S, T> {
    control: Arc<Control<S>>,
    handle: Option<JoinHandle<T>>,
    not_started: Option<String>,
    title: String,
}

impl<S: Send + 'static, T: Send + 'static> Job<S, T> {
    /// Starts `work` on a thread named after `title`, with `snapshot` as its first
    /// snapshot, the wall clock, and no pause.
    pub fn background(title: &str, snapshot: S, work: impl FnOnce(&Control<S>) -> T + Send + 'static) -> Self {
        Job::launch(title, snapshot, Arc::new(WallClock::start()), None, work)
    }

    /// Starts `work` on a thread named after `title`, its budget measured on `clock`
    /// (less the time held paused), pausing by itself at the checkpoint of step
    /// `pause_after` (a deterministic point to inspect a running job).
    pub fn launch(
        title: &str,
        snapshot: S,
        clock: Arc<dyn Clock + Send>,
        pause_after: Option<usize>,
        work: impl FnOnce(&Control<S>) -> T + Send + 'static,
    ) -> Self {
        let control = Arc::new(Control {
            cancel: AtomicBool::new(false),
            pause: Mutex::new(PauseState {
                paused: false,
                pause_after,
            }),
            wake: Condvar::new(),
            clock,
            paused_for: Mutex::new(Duration::ZERO),
            snapshot: Mutex::new(snapshot),
        });
        let c = control.clone();
        let spawned = std::thread::Builder::new()
            .name(format!("exolink {title}"))
            .spawn(move || work(&c));
        let (handle, not_started) = match spawned {
            Ok(h) => (Some(h), None),
            Err(e) => (None, Some(e.to_string())),
        };
        Job {
            control,
            handle,
            not_started,
            title: title.into(),
        }
    }

    /// What the job does, for people.
    pub fn title(&self) -> &str {
        &self.title
    }

    /// Asks the work to stop; it returns what it has at its next check (a paused job
    /// stops at once).
    pub fn cancel(&self) {
        self.control.cancel.store(true, Ordering::Relaxed);
        self.control.wake.notify_all();
    }

    /// Holds the work at its next checkpoint.
    pub fn pause(&self) {
        if let Ok(mut st) = self.control.pause.lock() {
            st.paused = true;
        }
    }

    /// Lets a paused job go on.
    pub fn resume(&self) {
        if let Ok(mut st) = self.control.pause.lock() {
            st.paused = false;
        }
        self.control.wake.notify_all();
    }

    /// True while paused (or about to pause at its next checkpoint).
    pub fn is_paused(&self) -> bool {
        self.control.pause.lock().map(|st| st.paused).unwrap_or(false)
    }

    /// True once cancel was asked for.
    pub fn is_cancelled(&self) -> bool {
        self.control.cancelled()
    }

    /// Reads the latest snapshot; `None` if the work panicked while writing it.
    pub fn snapshot<R>(&self, f: impl FnOnce(&S) -> R) -> Option<R> {
        self.control.snapshot.lock().ok().map(|s| f(&s))
    }

    /// True once the work has ended (or never started).
    pub fn is_finished(&self) -> bool {
        self.handle.as_ref().is_none_or(|h| h.is_finished())
    }

    /// Takes the result once the work has ended; `None` while it runs (and after the
    /// result was taken).
    pub fn try_take(&mut self) -> Option<Result<T, JobError>> {
        if let Some(reason) = self.not_started.take() {
            return Some(Err(self.not_started_error(reason)));
        }
        if !self.handle.as_ref().is_some_and(|h| h.is_finished()) {
            return None;
        }
        self.handle
            .take()
            .map(|h| h.join().map_err(|_| JobError::Crashed(self.title.clone())))
    }

    /// Waits for the end.
    pub fn join(mut self) -> Result<T, JobError> {
        if let Some(reason) = self.not_started.take() {
            return Err(self.not_started_error(reason));
        }
        match self.handle.take() {
            Some(h) => h.join().map_err(|_| JobError::Crashed(self.title.clone())),
            None => Err(JobError::Crashed(self.title.clone())),
        }
    }

    fn not_started_error(&self, reason: String) -> JobError {
        JobError::NotStarted {
            title: self.title.clone(),
            reason,
        }
    }
}

impl<S, T> Drop for Job<S, T> {
    fn drop(&mut self) {
        // A dropped job (window closed, result replaced) stops promptly.
        self.control.cancel.store(true, Ordering::Relaxed);
        self.control.wake.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A clock the test sets (whole seconds).
    struct Manual(AtomicU64);

    impl Clock for Manual {
        fn elapsed(&self) -> Duration {
            Duration::from_secs(self.0.load(Ordering::SeqCst))
        }
    }

    #[test]
    fn a_job_runs_on_a_named_thread_and_time_paused_is_not_budget() {
        let clock = Arc::new(Manual(AtomicU64::new(7)));
        let mut job = Job::launch(
            "test job",
            Vec::new(),
            clock.clone(),
            Some(1),
            |c: &Control<Vec<u64>>| {
                let name = std::thread::current().name().map(str::to_string);
                for step in 0..4 {
                    c.update(|s| s.push(c.elapsed().as_secs()));
                    c.checkpoint(step);
                }
                name
            },
        );
        while !job.is_paused() {
            std::thread::yield_now();
        }
        // 100 s pass while the job is held after step 1.
        clock.0.store(107, Ordering::SeqCst);
        job.resume();
        while !job.is_finished() {
            std::thread::yield_now();
        }
        let name = job.try_take().and_then(Result::ok).flatten();
        assert_eq!(name.as_deref(), Some("exolink test job"));
        assert_eq!(job.snapshot(Clone::clone), Some(vec![7, 7, 7, 7]));
        assert!(job.try_take().is_none(), "a result is taken once");
    }

    #[test]
    fn a_cancelled_job_stops_at_its_checkpoint_even_when_paused() {
        let job = Job::background("cancel test", 0_usize, |c: &Control<usize>| {
            let mut step = 0;
            while !c.cancelled() {
                c.update(|s| *s = step);
                c.checkpoint(step);
                step += 1;
            }
            step
        });
        job.pause();
        job.cancel();
        assert!(job.join().is_ok());
    }

    /// Spins until `stop` is raised; the spins it took.
    fn until(stop: &AtomicBool) -> u64 {
        let mut n = 0;
        while !stop.load(Ordering::Relaxed) {
            n += 1;
            std::thread::sleep(Duration::from_millis(1));
        }
        n
    }

    #[test]
    fn work_that_reads_no_clock_is_stopped_at_the_deadline_or_by_cancel() {
        let clock = Manual(AtomicU64::new(0));
        let cancel = AtomicBool::new(false);
        std::thread::scope(|s| {
            // The clock passes the 3 s deadline while the work spins.
            s.spawn(|| {
                std::thread::sleep(Duration::from_millis(30));
                clock.0.store(3, Ordering::SeqCst);
            });
            let spins = with_deadline(&cancel, &clock, Some(Duration::from_secs(3)), until);
            assert!(spins > 0);
        });
        assert!(!cancel.load(Ordering::Relaxed), "the user's flag is left alone");
        // Cancel stops it too, before the deadline.
        std::thread::scope(|s| {
            s.spawn(|| {
                std::thread::sleep(Duration::from_millis(30));
                cancel.store(true, Ordering::SeqCst);
            });
            with_deadline(&cancel, &clock, Some(Duration::from_secs(60)), until);
        });
        // No deadline, or a clock whose reads move it: the work gets the cancel flag.
        let flag = AtomicBool::new(false);
        let same = |f: &AtomicBool| std::ptr::eq(f, &flag);
        assert!(with_deadline(&flag, &clock, None, same));
        assert!(with_deadline(
            &flag,
            &StepClock::new(Duration::from_secs(1)),
            Some(Duration::ZERO),
            same
        ));
    }
}
