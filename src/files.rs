//! The user's files, read and written so that nothing is lost: reads stop at a size
//! cap counted in bytes actually read (a device such as `/dev/zero` reports no length);
//! writes go through a temporary file and a rename, follow a symbolic link to the file
//! it names, keep that file's permissions, and refuse to replace anything that is not a
//! regular file; a folder of results is built beside its destination and swapped in
//! whole.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// A file that could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The operating system refused.
    #[error("{}: {error}{}", path.display(), hint(error.kind()))]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        error: std::io::Error,
    },
    /// The file holds more than `max` bytes.
    #[error("{}: more than {max} bytes; {what} are at most {max} bytes", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The cap (bytes).
        max: u64,
        /// What kind of file was expected (`gait files`).
        what: &'static str,
    },
    /// The path names something other than a regular file (a device, a folder).
    #[error("{}: {kind}, not a regular file; give a file path", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
        /// What it is.
        kind: &'static str,
    },
    /// A results folder that holds files exolink did not write.
    #[error("{}: {message}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl FileError {
    /// The message without the path, for an error that names the path itself.
    pub fn reason(&self) -> String {
        match self {
            FileError::Io { error, .. } => format!("{error}{}", hint(error.kind())),
            FileError::TooLarge { max, what, .. } => format!("more than {max} bytes; {what} are at most {max} bytes"),
            FileError::NotAFile { kind, .. } => format!("{kind}, not a regular file; give a file path"),
            FileError::Folder { message, .. } => message.clone(),
        }
    }
}

/// What to do about an operating-system error, after its own words ("" where the
/// words say it all).
fn hint(kind: std::io::ErrorKind) -> &'static str {
    use std::io::ErrorKind as K;
    match kind {
        K::NotFound => "; check the path (the file or a folder on the way to it is missing)",
        K::PermissionDenied => "; choose a place you may write to, or change its permissions",
        K::AlreadyExists => "; give another path, or remove what is there",
        K::NotADirectory => "; a part of the path is a file where a folder was expected",
        K::IsADirectory => "; give a file path, not a folder",
        K::ReadOnlyFilesystem => "; the disk is mounted read-only: choose another place",
        K::StorageFull | K::QuotaExceeded => "; free some space or choose another disk",
        _ => "",
    }
}

fn io_at(path: &Path) -> impl Fn(std::io::Error) -> FileError + '_ {
    move |error| FileError::Io {
        path: path.to_path_buf(),
        error,
    }
}

/// Reads at most `max` bytes of `path`; more is [`FileError::TooLarge`] (`what` names
/// the kind of file in the message). Anything but a regular file (a folder, a pipe, a
/// socket, a device; links followed) is [`FileError::NotAFile`], found before the file
/// is opened: opening a pipe would wait for a writer for ever.
pub fn read_capped(path: &Path, max: u64, what: &'static str) -> Result<Vec<u8>, FileError> {
    let refuse = |kind| FileError::NotAFile {
        path: path.to_path_buf(),
        kind,
    };
    if let Some(kind) = not_a_file(&std::fs::metadata(path).map_err(io_at(path))?) {
        return Err(refuse(kind));
    }
    let f = std::fs::File::open(path).map_err(io_at(path))?;
    // What was checked is what was opened (it may have been replaced in between).
    if let Some(kind) = f.metadata().ok().as_ref().and_then(not_a_file) {
        return Err(refuse(kind));
    }
    let mut bytes = Vec::new();
    f.take(max.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io_at(path))?;
    if bytes.len() as u64 > max {
        return Err(FileError::TooLarge {
            path: path.to_path_buf(),
            max,
            what,
        });
    }
    Ok(bytes)
}

/// [`read_capped`] as UTF-8 text, without a leading byte-order mark (Excel's "CSV
/// UTF-8" and Windows editors write one); other bytes are an error naming the file.
pub fn read_text_capped(path: &Path, max: u64, what: &'static str) -> Result<String, FileError> {
    text_of(read_capped(path, max, what)?).map_err(|e| FileError::Io {
        path: path.to_path_buf(),
        error: std::io::Error::new(std::io::ErrorKind::InvalidData, format!("not UTF-8 text ({e})")),
    })
}

/// `bytes` as UTF-8 text without a leading byte-order mark (U+FEFF).
pub fn text_of(bytes: Vec<u8>) -> Result<String, std::string::FromUtf8Error> {
    let mut text = String::from_utf8(bytes)?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

/// What is at `path` when it is not a regular file: a device, a folder, a pipe.
fn not_a_file(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a folder");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() || t.is_block_device() {
            return Some("a device");
        }
        if t.is_fifo() {
            return Some("a pipe");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some("not a regular file")
}

/// `path` with its chain of symbolic links followed, and what is there (`None`: nothing
/// yet). A link is followed as the operating system would, relative to its folder.
fn resolve(path: &Path) -> Result<(PathBuf, Option<std::fs::Metadata>), FileError> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = std::fs::read_link(&p).map_err(io_at(&p))?;
                p = match p.parent() {
                    Some(dir) => dir.join(to),
                    None => to,
                };
            }
            Ok(m) => return Ok((p, Some(m))),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok((p, None)),
            Err(e) => return Err(io_at(&p)(e)),
        }
    }
    Err(FileError::Io {
        path: path.to_path_buf(),
        error: std::io::Error::other("too many levels of symbolic links"),
    })
}

/// The file a write to `path` must replace: `path` itself, or the file its chain of
/// symbolic links names (a link is kept and its target written, as editors do).
fn write_target(path: &Path) -> Result<PathBuf, FileError> {
    match resolve(path)? {
        (p, Some(m)) => match not_a_file(&m) {
            Some(kind) => Err(FileError::NotAFile { path: p, kind }),
            None => Ok(p),
        },
        (p, None) => Ok(p),
    }
}

/// The folder `path` is in (`.` for a bare name).
fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Proves that a file can be created in the folder `dir` by creating and removing one
/// (permissions alone do not tell: a read-only mount, a full quota, an ACL).
fn probe_writable(dir: &Path, name: &std::ffi::OsStr) -> Result<(), FileError> {
    let (tmp, f) = fresh_temp(dir, name).map_err(io_at(dir))?;
    drop(f);
    let _ = std::fs::remove_file(tmp);
    Ok(())
}

/// Checks, before a long run, that [`write_atomic`] will be able to write `path`: it
/// is a file or nothing yet (links followed), in an existing folder this process may
/// write to. A run must not search for an hour and then fail on its output path.
pub fn check_output_file(path: &Path) -> Result<(), FileError> {
    let target = write_target(path)?;
    let dir = parent_of(&target);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(FileError::Folder {
                path: dir,
                message: "is a file, not a folder; give a path in an existing folder".into(),
            });
        }
        Err(e) => return Err(io_at(&dir)(e)),
    }
    probe_writable(&dir, target.file_name().unwrap_or_default())
}

/// Checks, before a long run, that `dir` is a folder this process can write in, or one
/// it can create (its nearest existing ancestor is a writable folder); links followed.
pub fn check_output_dir(dir: &Path) -> Result<(), FileError> {
    let (target, meta) = resolve(dir)?;
    if let Some(m) = meta {
        if !m.is_dir() {
            return Err(FileError::Folder {
                path: target,
                message: "exists and is not a folder; give a folder path".into(),
            });
        }
        return probe_writable(&target, std::ffi::OsStr::new("probe"));
    }
    let mut up = parent_of(&target);
    loop {
        match resolve(&up)? {
            (p, Some(m)) if m.is_dir() => return probe_writable(&p, std::ffi::OsStr::new("probe")),
            (p, Some(_)) => {
                return Err(FileError::Folder {
                    path: p,
                    message: format!("is a file, so the folder {} cannot be made in it", dir.display()),
                });
            }
            (p, None) => {
                let next = parent_of(&p);
                if next == p {
                    return Err(io_at(&p)(std::io::ErrorKind::NotFound.into()));
                }
                up = next;
            }
        }
    }
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename,
/// so readers see the old file or the new one, never half of one. A symbolic link is
/// followed (its target is replaced, the link stays); the replaced file's permissions
/// are kept; a device, folder or pipe at `path` is refused and left alone.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    let target = write_target(path)?;
    let io = io_at(&target);
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let file_name = target
        .file_name()
        .ok_or_else(|| io(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file path")))?;
    sweep_leftovers(&dir, file_name);
    let (tmp, mut f) = fresh_temp(&dir, file_name).map_err(&io)?;
    let result = (|| {
        if let Ok(m) = std::fs::metadata(&target) {
            f.set_permissions(m.permissions())?;
        }
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, &target)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    sync_dir(&dir);
    Ok(())
}

/// A new temporary file `.NAME.PID-N.tmp` in `dir`: a fresh name per attempt, so a
/// leftover from a crash or a concurrent save never blocks this one.
fn fresh_temp(dir: &Path, file_name: &std::ffi::OsStr) -> std::io::Result<(PathBuf, std::fs::File)> {
    let mut attempt = 0;
    loop {
        let tmp = dir.join(temp_name(file_name, "tmp"));
        match std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 100 => attempt += 1,
            Err(e) => return Err(e),
        }
    }
}

fn temp_name(file_name: &std::ffi::OsStr, tag: &str) -> std::ffi::OsString {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut name = std::ffi::OsString::from(".");
    name.push(file_name);
    name.push(format!(".{}-{n}.{tag}", std::process::id()));
    name
}

/// Makes a rename durable (best effort: not every platform can sync a folder).
fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Checks, before a long run, that a [`StagedDir`] can replace `target` (see
/// [`StagedDir::new`]) and returns the folder it will replace, links followed.
pub fn check_output_folder(target: &Path, owns: impl Fn(&str) -> bool) -> Result<PathBuf, FileError> {
    let (target, meta) = resolve(target)?;
    let Some(m) = meta else {
        check_output_dir(&parent_of(&target))?;
        return Ok(target);
    };
    if !m.is_dir() {
        return Err(FileError::Folder {
            path: target,
            message: "exists and is not a folder; give a new or empty folder for the results".into(),
        });
    }
    let entries = std::fs::read_dir(&target).map_err(io_at(&target))?;
    for e in entries {
        let name = e.map_err(io_at(&target))?.file_name().to_string_lossy().into_owned();
        if !owns(&name) {
            return Err(FileError::Folder {
                path: target,
                message: format!(
                    "holds `{name}`, which this command did not write; give a new or empty folder (the whole folder is replaced)"
                ),
            });
        }
    }
    // The staging folder is made beside it.
    probe_writable(&parent_of(&target), target.file_name().unwrap_or_default())?;
    Ok(target)
}

/// Removes what a killed run of exolink left in `dir` for the file or folder `name`:
/// the temporary files `.NAME.PID-N.tmp` of [`write_atomic`] (and of the siblings
/// `STEM.TAG.EXT` it writes beside `STEM.EXT`) and the `.NAME.PID-N.partial` folders of
/// [`StagedDir`]; a `.NAME.PID-N.old` folder is the previous results of a swap cut off
/// half-way, put back where `NAME` is missing. Only what is recognised by its name,
/// belongs to this user and was left by a process that no longer runs; nothing is ever
/// read from them. Linux only (elsewhere no process can be told dead; nothing is done).
pub fn sweep_leftovers(dir: &Path, name: &std::ffi::OsStr) {
    #[cfg(target_os = "linux")]
    {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        let Some(name) = name.to_str() else { return };
        for e in entries.flatten() {
            let Some(entry) = e.file_name().to_str().map(str::to_owned) else {
                continue;
            };
            let Some((pid, tag)) = leftover_of(&entry, name) else {
                continue;
            };
            // A temporary file is a file, a staging or old folder a folder.
            let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
            if is_dir != (tag != "tmp") || !left_by_a_dead_run_of_ours(&e.path(), pid) {
                continue;
            }
            let path = e.path();
            let _ = match tag {
                "tmp" => std::fs::remove_file(&path),
                "old" if !dir.join(name).exists() => std::fs::rename(&path, dir.join(name)),
                _ => std::fs::remove_dir_all(&path),
            };
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (dir, name);
}

/// The process id and the tag (`tmp`, `partial`, `old`) of `entry` when it is a
/// leftover of a write to `name` (see [`sweep_leftovers`]).
fn leftover_of<'a>(entry: &'a str, name: &str) -> Option<(u32, &'a str)> {
    let rest = entry.strip_prefix('.')?;
    let (rest, tag) = rest.rsplit_once('.')?;
    if !matches!(tag, "tmp" | "partial" | "old") {
        return None;
    }
    let (of, run) = rest.rsplit_once('.')?;
    let (pid, n) = run.split_once('-')?;
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    if !digits(pid) || !digits(n) {
        return None;
    }
    let stem = Path::new(name).file_stem().and_then(|s| s.to_str()).unwrap_or(name);
    let sibling = of.strip_prefix(stem).is_some_and(|t| t.starts_with('.')) && tag == "tmp";
    (of == name || sibling).then_some(())?;
    Some((pid.parse().ok()?, tag))
}

/// Whether `path` belongs to this user and process `pid` no longer runs (nor is this
/// one).
#[cfg(target_os = "linux")]
fn left_by_a_dead_run_of_ours(path: &Path, pid: u32) -> bool {
    use std::os::unix::fs::MetadataExt;
    let (Ok(me), Ok(it)) = (std::fs::metadata("/proc/self"), std::fs::symlink_metadata(path)) else {
        return false;
    };
    pid != std::process::id() && it.uid() == me.uid() && !Path::new("/proc").join(pid.to_string()).exists()
}

/// A folder of results built beside its destination and swapped in whole by
/// [`StagedDir::commit`]: a run killed while writing leaves the previous folder as it
/// was (and a hidden `.NAME.PID-N.partial` folder beside it), and the committed folder
/// holds exactly this run's files. Dropped without a commit, the staging folder is
/// removed.
pub struct StagedDir {
    staging: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Starts a folder that will replace `target` (a symbolic link is followed: the
    /// folder it names is replaced, the link stays). `owns(entry name)` says which files
    /// a previous run of the same command writes: a `target` holding anything else is
    /// refused (it is not this command's folder, and a swap would lose those files).
    /// What a killed run left beside it is tidied first ([`sweep_leftovers`]).
    pub fn new(target: &Path, owns: impl Fn(&str) -> bool) -> Result<StagedDir, FileError> {
        let target = check_output_folder(target, owns)?;
        let name = target
            .file_name()
            .ok_or_else(|| FileError::Folder {
                path: target.clone(),
                message: "not a folder name".into(),
            })?
            .to_os_string();
        let parent = parent_of(&target);
        std::fs::create_dir_all(&parent).map_err(io_at(&parent))?;
        sweep_leftovers(&parent, &name);
        let staging = parent.join(temp_name(&name, "partial"));
        std::fs::create_dir(&staging).map_err(io_at(&staging))?;
        Ok(StagedDir {
            staging,
            target,
            committed: false,
        })
    }

    /// Where to write a file that will be `target/name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Replaces the destination by the staged folder: the old folder is renamed aside,
    /// the new one into place, the old one removed.
    pub fn commit(mut self) -> Result<(), FileError> {
        let old = self
            .target
            .with_file_name(temp_name(self.target.file_name().unwrap_or_default(), "old"));
        let had_old = self.target.exists();
        if had_old {
            std::fs::rename(&self.target, &old).map_err(io_at(&self.target))?;
        }
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(io_at(&self.target)(e));
        }
        self.committed = true;
        if let Some(dir) = self.target.parent() {
            sync_dir(if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            });
        }
        if had_old {
            std::fs::remove_dir_all(&old).map_err(io_at(&old))?;
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

/// The FNV-1a 64-bit offset basis.
pub const FNV_BASIS: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bits, from `basis` ([`FNV_BASIS`] for the standard hash): a digest that is
/// the same on every build and platform, for checksums and identifiers derived from
/// content (not for security).
pub fn fnv1a64(bytes: &[u8], basis: u64) -> u64 {
    bytes
        .iter()
        .fold(basis, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_device_is_refused_before_it_is_read_and_a_file_over_the_cap_is_refused() {
        // A device that never ends (or a pipe that never opens) is not read at all.
        let e = read_capped(Path::new("/dev/zero"), 1000, "test files").unwrap_err();
        assert!(matches!(e, FileError::NotAFile { kind: "a device", .. }), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.csv");
        std::fs::write(&path, vec![b'x'; 1001]).unwrap();
        let e = read_capped(&path, 1000, "test files").unwrap_err();
        assert!(matches!(e, FileError::TooLarge { max: 1000, .. }), "{e}");
        assert_eq!(read_capped(&path, 1001, "test files").unwrap().len(), 1001);
    }

    #[test]
    fn two_writers_on_one_file_leave_one_of_their_files_whole() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("shared.json");
        let contents: Vec<Vec<u8>> = (0..2u8).map(|w| vec![b'a' + w; 200_000]).collect();
        write_atomic(&path, &contents[0]).unwrap();
        std::thread::scope(|s| {
            for c in &contents {
                let path = &path;
                s.spawn(move || {
                    for _ in 0..40 {
                        write_atomic(path, c).unwrap();
                    }
                });
            }
            s.spawn(|| {
                for _ in 0..200 {
                    let now = std::fs::read(&path).unwrap();
                    assert!(contents.contains(&now), "a reader saw {} bytes of neither", now.len());
                }
            });
        });
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(left.len(), 1, "temporary files left beside it");
    }

    #[cfg(unix)]
    #[test]
    fn a_save_keeps_the_permissions_of_the_file_it_replaces() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("patient.exoproj");
        std::fs::write(&path, "old").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
        write_atomic(&path, b"new").unwrap();
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o600, "a private file became readable by others");
    }

    #[test]
    fn a_staged_folder_replaces_the_old_one_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("run");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("front_001.exoproj"), "old").unwrap();
        std::fs::write(out.join("front_002.exoproj"), "old").unwrap();
        let owns = |n: &str| n.starts_with("front");
        let s = StagedDir::new(&out, owns).unwrap();
        std::fs::write(s.path("front_001.exoproj"), "new").unwrap();
        drop(s);
        assert_eq!(std::fs::read_to_string(out.join("front_002.exoproj")).unwrap(), "old");
        let s = StagedDir::new(&out, owns).unwrap();
        std::fs::write(s.path("front_001.exoproj"), "new").unwrap();
        s.commit().unwrap();
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("run")], "nothing left beside it");
        assert!(!out.join("front_002.exoproj").exists());
        std::fs::write(out.join("notes.txt"), "mine").unwrap();
        assert!(matches!(StagedDir::new(&out, owns), Err(FileError::Folder { .. })));
    }

    /// The id of a process that has run and ended.
    fn a_dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn what_a_killed_run_left_is_tidied_by_the_next_write_and_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let dead = a_dead_pid();
        let live = std::os::unix::process::parent_id();
        let leftovers = [format!(".F.json.{dead}-0.tmp"), format!(".F.worse.json.{dead}-3.tmp")];
        let kept = [
            format!(".F.json.{live}-0.tmp"),     // a live run's
            format!(".G.json.{dead}-0.tmp"),     // another file's
            format!(".F.json.x{dead}-0.tmp"),    // not our name
            format!(".F.json.{dead}-0.partial"), // a staging folder is a folder
            "notes.txt".into(),
        ];
        for n in leftovers.iter().chain(&kept) {
            std::fs::write(d.join(n), "x").unwrap();
        }
        write_atomic(&d.join("F.json"), b"new").unwrap();
        for n in &leftovers {
            assert!(!d.join(n).exists(), "{n} left");
        }
        for n in &kept {
            assert!(d.join(n).exists(), "{n} removed");
        }
        // A folder: a dead run's staging folder goes; a swap cut off half-way (the old
        // folder aside, the new one not yet in place) is put back, then replaced.
        let partial = d.join(format!(".out.{dead}-0.partial"));
        std::fs::create_dir(&partial).unwrap();
        std::fs::write(partial.join("front.csv"), "half").unwrap();
        let old = d.join(format!(".out.{dead}-1.old"));
        std::fs::create_dir(&old).unwrap();
        std::fs::write(old.join("front.csv"), "previous").unwrap();
        let staged = StagedDir::new(&d.join("out"), |n| n == "front.csv").unwrap();
        assert!(!partial.exists() && !old.exists());
        assert_eq!(std::fs::read_to_string(d.join("out/front.csv")).unwrap(), "previous");
        write_atomic(&staged.path("front.csv"), b"this run").unwrap();
        staged.commit().unwrap();
        assert_eq!(std::fs::read_to_string(d.join("out/front.csv")).unwrap(), "this run");
    }
}
