//! The cluster lines of the README run as written: `scripts/atlas-screen.sbatch` under a
//! real single-node Slurm (slurmctld, slurmd and munge from the OS packages, started
//! here on free ports in a temporary folder), with a task requeued mid-leg, and the GNU
//! parallel line; both merge to exactly one run's result. Each is skipped, saying why,
//! where its programs or the root rights the daemons need are missing (`scripts/test`
//! installs them where it can).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// A small screen of every 6-link leg.
const SCREEN: [&str; 24] = common::SMALL_SCREEN;

const EXOLINK: &str = env!("CARGO_BIN_EXE_exolink");
const SBATCH_SCRIPT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/atlas-screen.sbatch");

/// The files a finished screen folder holds, by path inside it, with their bytes.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = ["ranking.csv", "ranking.json", "report.html"]
        .iter()
        .map(|n| (n.to_string(), std::fs::read(dir.join(n)).unwrap()))
        .collect();
    for sub in ["survivors", "designs", "machine"] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir.join(sub))
            .map(|r| r.map(|e| e.unwrap().path()).collect())
            .unwrap_or_default();
        files.sort();
        for p in files {
            v.push((
                format!("{sub}/{}", p.file_name().unwrap().to_string_lossy()),
                std::fs::read(&p).unwrap(),
            ));
        }
    }
    v
}

/// The screen run once, whole, in one process.
fn single() -> &'static Path {
    static ONE: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    let (_, p) = ONE.get_or_init(|| {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("one");
        let mut args: Vec<&str> = vec!["atlas", "screen"];
        args.extend(SCREEN);
        let o = out.display().to_string();
        args.extend(["--quiet", "--out", &o]);
        let r = common::exolink(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        (t, out)
    });
    p
}

fn merge(dirs: &[PathBuf], out: &Path) {
    let mut args = vec!["atlas".to_string(), "merge".into()];
    args.extend(dirs.iter().map(|d| d.display().to_string()));
    args.extend(["--quiet".into(), "--out".into(), out.display().to_string()]);
    let r = common::exolink(&args);
    assert!(r.status.success(), "merge: {}", String::from_utf8_lossy(&r.stderr));
}

/// `name` on PATH or in the system folders a non-root PATH leaves out.
fn program(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/sbin", "/usr/bin"].map(PathBuf::from))
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// How to run a command as root: directly, through passwordless sudo, or not at all.
fn as_root() -> Option<Vec<String>> {
    let uid = Command::new("id").arg("-u").output().ok()?;
    if String::from_utf8_lossy(&uid.stdout).trim() == "0" {
        return Some(Vec::new());
    }
    let sudo = Command::new("sudo").args(["-n", "true"]).status().ok()?;
    sudo.success().then(|| vec!["sudo".into(), "-n".into()])
}

/// A free TCP port on the loopback (free when asked; the daemons take it at once).
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// A single-node Slurm of this machine's CPUs in a temporary folder, stopped on drop.
struct LocalSlurm {
    dir: tempfile::TempDir,
    daemons: Vec<Child>,
    root: Vec<String>,
}

impl LocalSlurm {
    /// Starts munged, slurmctld and slurmd, or says why it cannot.
    fn start() -> Result<LocalSlurm, String> {
        let root = as_root().ok_or("neither root nor passwordless sudo: Slurm's daemons need root")?;
        let need = [
            "munged",
            "slurmctld",
            "slurmd",
            "sbatch",
            "squeue",
            "scontrol",
            "sinfo",
            "scancel",
        ];
        let found: Vec<PathBuf> = need
            .iter()
            .map(|n| {
                program(n).ok_or(format!(
                    "{n} is not installed (Debian: slurmctld slurmd slurm-client munge)"
                ))
            })
            .collect::<Result<_, _>>()?;
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().to_path_buf();
        let d = d.as_path();
        use std::os::unix::fs::PermissionsExt;
        // munged refuses a socket in a folder others cannot enter, and a readable key.
        std::fs::set_permissions(d, std::fs::Permissions::from_mode(0o755)).unwrap();
        for sub in ["state", "spool", "log"] {
            std::fs::create_dir(d.join(sub)).unwrap();
        }
        let mut key = vec![0u8; 1024];
        std::io::Read::read_exact(&mut std::fs::File::open("/dev/urandom").unwrap(), &mut key).unwrap();
        std::fs::write(d.join("munge.key"), &key).unwrap();
        std::fs::set_permissions(d.join("munge.key"), std::fs::Permissions::from_mode(0o600)).unwrap();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let p = |s: &str| d.join(s).display().to_string();
        // slurmctld runs only on the host its configuration names.
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .map_err(|e| format!("this machine's host name: {e}"))?
            .trim()
            .to_string();
        let conf = format!(
            "ClusterName=exolinktest\nSlurmctldHost={host}(127.0.0.1)\nSlurmctldPort={}\nSlurmdPort={}\n\
             AuthType=auth/munge\nAuthInfo=socket={}\nCredType=cred/munge\nSlurmUser=root\nSlurmdUser=root\n\
             StateSaveLocation={}\nSlurmdSpoolDir={}\nSlurmctldPidFile={}\nSlurmdPidFile={}\n\
             SlurmctldLogFile={}\nSlurmdLogFile={}\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n\
             MpiDefault=none\nReturnToService=2\nNodeName=exolink-node NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
             PartitionName=test Nodes=exolink-node Default=YES MaxTime=INFINITE State=UP\n",
            free_port(),
            free_port(),
            p("munge.sock"),
            p("state"),
            p("spool"),
            p("slurmctld.pid"),
            p("slurmd.pid"),
            p("log/slurmctld.log"),
            p("log/slurmd.log"),
        );
        std::fs::write(d.join("slurm.conf"), conf).unwrap();
        let mut s = LocalSlurm {
            dir,
            daemons: Vec::new(),
            root,
        };
        let sock = format!("--socket={}", p("munge.sock"));
        let munged: Vec<String> = vec![
            found[0].display().to_string(),
            "-F".into(),
            "-f".into(),
            sock,
            format!("--key-file={}", p("munge.key")),
            format!("--log-file={}", p("log/munged.log")),
            format!("--pid-file={}", p("munged.pid")),
            format!("--seed-file={}", p("munged.seed")),
        ];
        s.daemon(&munged)?;
        s.wait_for(|| d.join("munge.sock").exists(), "munged's socket")?;
        let conf = p("slurm.conf");
        s.daemon(&[
            found[1].display().to_string(),
            "-D".into(),
            "-i".into(),
            "-f".into(),
            conf.clone(),
        ])?;
        s.daemon(&[
            found[2].display().to_string(),
            "-D".into(),
            "-N".into(),
            "exolink-node".into(),
            "-f".into(),
            conf,
        ])?;
        s.wait_for(
            || s.client("sinfo", &["-h", "-o", "%t"]).is_ok_and(|o| o.trim() == "idle"),
            "the node to be idle",
        )?;
        Ok(s)
    }

    fn daemon(&mut self, cmd: &[String]) -> Result<(), String> {
        let mut full = self.root.clone();
        full.extend(cmd.iter().cloned());
        let log =
            std::fs::File::create(self.dir.path().join("log").join(format!("{}.out", self.daemons.len()))).unwrap();
        let child = Command::new(&full[0])
            .args(&full[1..])
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .map_err(|e| format!("{}: {e}", full.join(" ")))?;
        self.daemons.push(child);
        Ok(())
    }

    fn wait_for(&self, ready: impl Fn() -> bool, what: &str) -> Result<(), String> {
        self.wait_up_to(Duration::from_secs(60), ready, what)
    }

    fn wait_up_to(&self, limit: Duration, ready: impl Fn() -> bool, what: &str) -> Result<(), String> {
        let t = Instant::now();
        while !ready() {
            if t.elapsed() > limit {
                let logs: String = std::fs::read_dir(self.dir.path().join("log"))
                    .unwrap()
                    .map(|e| std::fs::read_to_string(e.unwrap().path()).unwrap_or_default())
                    .collect();
                return Err(format!("waited {limit:?} for {what}; the daemons' logs:\n{logs}"));
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        Ok(())
    }

    /// A Slurm client command's output, against this cluster.
    fn client(&self, name: &str, args: &[&str]) -> Result<String, String> {
        let exe = program(name).ok_or(format!("{name} is not installed"))?;
        let o = Command::new(exe)
            .args(args)
            .env("SLURM_CONF", self.dir.path().join("slurm.conf"))
            .output()
            .map_err(|e| e.to_string())?;
        if !o.status.success() {
            return Err(format!("{name} {args:?}: {}", String::from_utf8_lossy(&o.stderr)));
        }
        Ok(String::from_utf8_lossy(&o.stdout).into_owned())
    }

    /// What `scontrol show job` says of `id`'s state (`PENDING`, `RUNNING`,
    /// `COMPLETED`, …; "" when it cannot say).
    fn job_state(&self, id: &str) -> String {
        let info = self.client("scontrol", &["show", "job", id]).unwrap_or_default();
        info.split_whitespace()
            .find_map(|w| w.strip_prefix("JobState="))
            .unwrap_or_default()
            .to_string()
    }

    /// Submits the README's array in `work`, shards into `work/screen`: the job id.
    fn submit(&self, work: &Path, tasks: usize, screen_dir: &str) -> String {
        let array = format!("--array=1-{tasks}");
        let export = format!(
            "--export=ALL,EXOLINK={EXOLINK},SCREEN_DIR={screen_dir},SCREEN_ARGS={}",
            SCREEN.join(" ")
        );
        let exe = program("sbatch").unwrap();
        let o = Command::new(exe)
            .args(["--parsable", &array, &export, SBATCH_SCRIPT])
            .current_dir(work)
            .env("SLURM_CONF", self.dir.path().join("slurm.conf"))
            .output()
            .unwrap();
        assert!(o.status.success(), "sbatch: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).trim().to_string()
    }

    /// Waits until no task of job `id` is queued or running.
    fn wait_job(&self, id: &str) {
        self.wait_up_to(
            Duration::from_secs(600),
            || {
                self.client("squeue", &["-h", "-j", id])
                    .is_ok_and(|o| o.trim().is_empty())
            },
            &format!("job {id} to end"),
        )
        .unwrap();
    }
}

impl Drop for LocalSlurm {
    fn drop(&mut self) {
        let _ = self.client("scancel", &["--user", &whoami()]);
        for c in self.daemons.iter_mut().rev() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn whoami() -> String {
    String::from_utf8_lossy(&Command::new("id").arg("-un").output().unwrap().stdout)
        .trim()
        .to_string()
}

/// Skips a test, saying why — or fails it where `EXOLINK_REQUIRE_CLUSTER=1` (CI), so
/// that a run which promises the cluster tests cannot pass without them.
fn skip(why: &str) {
    assert!(
        std::env::var("EXOLINK_REQUIRE_CLUSTER").as_deref() != Ok("1"),
        "EXOLINK_REQUIRE_CLUSTER=1 and {why}"
    );
    eprintln!("skipped: {why}");
}

/// What each task of `job` wrote to its Slurm log.
fn task_logs(work: &Path, job: &str, tasks: usize) -> Vec<String> {
    (1..=tasks)
        .map(|k| std::fs::read_to_string(work.join(format!("slurm-exolink-{job}_{k}.out"))).unwrap_or_default())
        .collect()
}

fn leg_files(shard: &Path) -> usize {
    std::fs::read_dir(shard.join("legs")).map_or(0, |r| {
        r.filter(|e| {
            e.as_ref()
                .is_ok_and(|e| !e.file_name().to_string_lossy().starts_with('.'))
        })
        .count()
    })
}

#[test]
fn the_sbatch_array_under_a_real_slurm_merges_to_one_run_even_with_a_task_requeued() {
    let slurm = match LocalSlurm::start() {
        Ok(s) => s,
        Err(why) => return skip(&format!("no local Slurm: {why}")),
    };
    let one = single();
    let work = tempfile::tempdir().unwrap();
    let w = work.path();
    // A fresh folder, the README's line: no folder made by hand, no exolink on PATH.
    let job = slurm.submit(w, 3, "screen");
    slurm.wait_job(&job);
    let logs = task_logs(w, &job, 3);
    for (k, log) in logs.iter().enumerate() {
        assert!(log.contains(&format!("shard {}/3", k + 1)), "task {}: {log}", k + 1);
    }
    let shards: Vec<PathBuf> = (1..=3).map(|k| w.join(format!("screen/shard-{k}"))).collect();
    merge(&shards, &w.join("screen/all"));
    assert!(
        outputs(&w.join("screen/all")) == outputs(one),
        "the array's merge differs from one run"
    );

    // Task 1 of a second array requeued while it runs, after its first leg is saved.
    let job = slurm.submit(w, 2, "requeued");
    let shard1 = w.join("requeued/shard-1");
    let t = Instant::now();
    while leg_files(&shard1) == 0 {
        assert!(
            t.elapsed() < Duration::from_secs(300),
            "task 1 saved no leg in 5 minutes"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let task = format!("{job}_1");
    let before = leg_files(&shard1);
    slurm.client("scontrol", &["requeue", &task]).unwrap();
    // Slurm holds a requeued job back for two minutes; once it is pending again, let it
    // start now.
    // (squeue can list no task for a moment while the requeue goes through, so the
    // task's own state is what is waited on.)
    slurm
        .wait_for(
            || slurm.job_state(&task) == "PENDING",
            "the requeued task to be pending",
        )
        .unwrap();
    // The harder case: the array's other task ends first, so that Slurm describes the
    // array to the rerun as what is left of it (its task count and range change).
    let other = format!("{job}_2");
    slurm
        .wait_up_to(
            Duration::from_secs(600),
            || slurm.job_state(&other) == "COMPLETED",
            "task 2 to end",
        )
        .unwrap();
    slurm
        .client("scontrol", &["update", &format!("jobid={task}"), "StartTime=now"])
        .unwrap();
    slurm
        .wait_up_to(
            Duration::from_secs(600),
            || {
                matches!(
                    slurm.job_state(&task).as_str(),
                    "COMPLETED" | "FAILED" | "CANCELLED" | "TIMEOUT"
                )
            },
            "the requeued task to end",
        )
        .unwrap();
    assert_eq!(
        slurm.job_state(&task),
        "COMPLETED",
        "task 1's log: {}",
        task_logs(w, &job, 2)[0]
    );
    slurm.wait_job(&job);
    let info = slurm.client("scontrol", &["show", "job", &task]).unwrap_or_default();
    assert!(info.contains("Restarts=1"), "task 1 was not requeued: {info}");
    // The run after the requeue resumed the shard: it computed only what was left.
    let log = &task_logs(w, &job, 2)[0];
    let total = 7; // 14 legs over two shards
    assert!(before < total, "task 1 had finished before the requeue");
    let last = log
        .lines()
        .rfind(|l| l.starts_with("shard 1/2:"))
        .unwrap_or_else(|| panic!("{log}"));
    let computed: usize = last
        .split_once(&format!("{total} legs, "))
        .and_then(|(_, r)| r.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{last}"));
    assert!(
        computed <= total - before,
        "{last}: {before} legs were saved before the requeue"
    );
    let shards: Vec<PathBuf> = (1..=2).map(|k| w.join(format!("requeued/shard-{k}"))).collect();
    merge(&shards, &w.join("requeued/all"));
    assert!(
        outputs(&w.join("requeued/all")) == outputs(one),
        "the requeued array's merge differs from one run"
    );
}

#[test]
fn the_gnu_parallel_line_merges_to_one_run() {
    let Some(parallel) = program("parallel") else {
        return skip("GNU parallel is not installed (Debian: parallel)");
    };
    let one = single();
    let work = tempfile::tempdir().unwrap();
    let w = work.path();
    // The README's line with this screen's options: `exolink` as the command it names.
    let bin = w.join("bin");
    std::fs::create_dir(&bin).unwrap();
    std::os::unix::fs::symlink(EXOLINK, bin.join("exolink")).unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let line = format!(
        "{} -j 3 exolink atlas screen {} --shard {{}}/3 --quiet --out screen/shard-{{}} ::: $(seq 3)",
        parallel.display(),
        SCREEN.join(" ")
    );
    let o = Command::new("bash")
        .args(["-c", &line])
        .current_dir(w)
        .env("PATH", &path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{line}: {}", String::from_utf8_lossy(&o.stderr));
    let shards: Vec<PathBuf> = (1..=3).map(|k| w.join(format!("screen/shard-{k}"))).collect();
    merge(&shards, &w.join("screen/all"));
    let (a, b) = (outputs(&w.join("screen/all")), outputs(one));
    let differ: Vec<&String> = a.iter().zip(&b).filter(|(x, y)| x != y).map(|(x, _)| &x.0).collect();
    assert!(
        a.len() == b.len() && differ.is_empty(),
        "the parallel run's merge differs from one run: {differ:?}"
    );
}
