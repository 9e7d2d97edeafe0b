//! Per-instance autosave. Every running app writes its unsaved study to its own file,
//! `autosave-<pid>-<n>.exoproj` in the data folder (`n` counts instances within one
//! process). At start-up a file whose instance is gone — its process no longer runs, or
//! it is of this process but no instance holds it — is offered for recovery. One
//! instance never removes or recovers a file that another running instance holds.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Instance numbers of this process's live apps.
static LIVE: Mutex<Option<HashSet<u64>>> = Mutex::new(None);
static NEXT: AtomicU64 = AtomicU64::new(0);

/// Another process's autosave untouched this long is taken as orphaned where the
/// platform cannot say whether that process still runs (s).
const STALE_S: u64 = 3600;

/// One instance's autosave file; dropping it marks the instance gone.
#[derive(Debug)]
pub struct Slot {
    /// The file.
    pub path: PathBuf,
    id: u64,
}

impl Slot {
    /// A fresh slot for a new instance in `dir`.
    pub fn new(dir: &Path) -> Slot {
        let id = NEXT.fetch_add(1, Ordering::Relaxed);
        if let Ok(mut live) = LIVE.lock() {
            live.get_or_insert_with(HashSet::new).insert(id);
        }
        Slot {
            path: dir.join(format!("autosave-{}-{id}.exoproj", std::process::id())),
            id,
        }
    }
}

impl Drop for Slot {
    fn drop(&mut self) {
        if let Ok(mut live) = LIVE.lock()
            && let Some(set) = live.as_mut()
        {
            set.remove(&self.id);
        }
    }
}

/// The file beside autosave `p` that names the study's own file, where it has one (so
/// that a recovered study is still that file's).
pub fn link_of(p: &Path) -> PathBuf {
    p.with_extension("path")
}

/// (pid, instance) of an autosave file name.
fn parse_name(name: &str) -> Option<(u32, u64)> {
    let rest = name.strip_prefix("autosave-")?.strip_suffix(".exoproj")?;
    let (pid, n) = rest.split_once('-')?;
    Some((pid.parse().ok()?, n.parse().ok()?))
}

fn process_alive(pid: u32, path: &Path) -> bool {
    if cfg!(target_os = "linux") {
        return Path::new(&format!("/proc/{pid}")).exists();
    }
    let age = std::fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.elapsed().ok())
        .map_or(0, |d| d.as_secs());
    age < STALE_S
}

/// The newest autosave in `dir` whose instance is gone, if any.
pub fn orphan(dir: &Path) -> Option<PathBuf> {
    let own = std::process::id();
    let live: HashSet<u64> = LIVE.lock().ok().and_then(|l| l.clone()).unwrap_or_default();
    let mut found: Vec<(std::time::SystemTime, PathBuf)> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(Result::ok)
        .filter_map(|e| {
            let path = e.path();
            let (pid, n) = parse_name(&e.file_name().to_string_lossy())?;
            let gone = if pid == own {
                !live.contains(&n)
            } else {
                !process_alive(pid, &path)
            };
            let modified = e.metadata().and_then(|m| m.modified()).ok()?;
            gone.then_some((modified, path))
        })
        .collect();
    found.sort();
    found.pop().map(|f| f.1)
}
