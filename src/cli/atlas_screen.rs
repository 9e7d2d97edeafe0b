//! `exolink atlas screen` and `exolink atlas merge`: the atlas screened on a study's
//! gait, in one run or in shards merged afterwards.

use super::*;
use exolink::io::screen_folder::{Event, ScreenDir, Summary};
use exolink::screen::{ScreenSettings, Shard};
use std::sync::atomic::{AtomicBool, Ordering};

/// Options of `exolink atlas screen`.
#[derive(clap::Args, Debug)]
pub(crate) struct ScreenArgs {
    /// The screen's folder: created, or resumed where a run stopped (a killed run
    /// loses only the legs it was running). Resuming needs no other option; any
    /// given must match the folder's.
    #[arg(long)]
    out: PathBuf,
    /// Links per chain: 6, 8 or both (`6,8`).
    #[arg(long, value_delimiter = ',', value_parser = atlas_links)]
    links: Vec<usize>,
    /// Only these legs (ids as `exolink atlas --list` prints them, comma-separated).
    #[arg(long, value_delimiter = ',')]
    legs: Vec<String>,
    /// The study (a project file) whose gait, subject, speed and limits the screen
    /// uses, and whose design is the reference every machine must match on J and
    /// footprint and is compared with; default: the thesis design on the thesis gait.
    #[arg(long)]
    study: Option<PathBuf>,
    /// Base seed (each leg, mode and round derives its own).
    #[arg(long)]
    seed: Option<u64>,
    /// Random poses tried for dimensions that assemble, per set of dyad branches (the modes of triad, four-loop and general groups share them)
    #[arg(long)]
    poses: Option<usize>,
    /// Population of each synthesis.
    #[arg(long)]
    population: Option<usize>,
    /// Generations of each mode's first synthesis (each halving round doubles them).
    #[arg(long)]
    generations: Option<usize>,
    /// Polish evaluations at the end of a leg's last round.
    #[arg(long)]
    polish: Option<usize>,
    /// J stages (from unrelated seeds) of each leg with a triad or four-loop group;
    /// the best is kept and the spread reported.
    #[arg(long)]
    seeds: Option<usize>,
    /// The best machines given a project file in `survivors/` and a front plot in
    /// the report.
    #[arg(long)]
    survivors: Option<usize>,
    /// Population of each leg's co-design.
    #[arg(long)]
    codesign_population: Option<usize>,
    /// Generations of each leg's co-design (a fixed evaluation count).
    #[arg(long)]
    codesign_generations: Option<usize>,
    /// Largest J of a co-designed machine (rad²).
    #[arg(long, value_parser = positive(1000.0, "rad²"))]
    max_j: Option<f64>,
    /// Run only part K of N of the legs (e.g. 3/16); merge the shards' folders with
    /// `exolink atlas merge`.
    #[arg(long)]
    shard: Option<Shard>,
    /// Stop after this much time (e.g. 20m), keeping every finished leg; run again to
    /// resume.
    #[arg(long, value_parser = parse_duration)]
    budget: Option<std::time::Duration>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// `atlas screen`'s options with the defaults they take when not given stated in their
/// help (they are `Option`s so that a resume compares only the options given, and so
/// clap cannot show the defaults itself): read from [`ScreenSettings::default`], never
/// written twice.
pub(crate) fn state_defaults(cmd: clap::Command) -> clap::Command {
    let d = ScreenSettings::default();
    let links = d.links.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
    let stated: [(&str, String); 11] = [
        ("links", links),
        ("seed", d.seed.to_string()),
        ("poses", d.poses.to_string()),
        ("population", d.population.to_string()),
        ("generations", d.generations.to_string()),
        ("polish", d.polish.to_string()),
        ("seeds", d.seeds.to_string()),
        ("survivors", d.survivors.to_string()),
        ("codesign_population", d.codesign_population.to_string()),
        ("codesign_generations", d.codesign_generations.to_string()),
        ("max_j", d.max_j.to_string()),
    ];
    stated.into_iter().fold(cmd, |cmd, (id, value)| {
        cmd.mut_arg(id, |a| {
            let help = a.get_help().map(ToString::to_string).unwrap_or_default();
            a.help(format!("{help} [default: {value}]"))
        })
    })
}

impl ScreenArgs {
    /// `base` with the options given in its place.
    fn over(&self, base: &ScreenSettings) -> ScreenSettings {
        let d = base.clone();
        ScreenSettings {
            links: if self.links.is_empty() {
                d.links.clone()
            } else {
                self.links.clone()
            },
            only: if self.legs.is_empty() {
                d.only.clone()
            } else {
                self.legs.iter().map(|s| s.trim().to_string()).collect()
            },
            seed: self.seed.unwrap_or(d.seed),
            poses: self.poses.unwrap_or(d.poses),
            population: self.population.unwrap_or(d.population),
            generations: self.generations.unwrap_or(d.generations),
            polish: self.polish.unwrap_or(d.polish),
            seeds: self.seeds.unwrap_or(d.seeds),
            survivors: self.survivors.unwrap_or(d.survivors),
            codesign_population: self.codesign_population.unwrap_or(d.codesign_population),
            codesign_generations: self.codesign_generations.unwrap_or(d.codesign_generations),
            max_j: self.max_j.unwrap_or(d.max_j),
        }
    }
}

/// `exolink atlas screen`: a new screen from the options given over the defaults, or
/// the folder's screen resumed, where every option given must match it (and only those
/// given are compared).
pub(crate) fn atlas_screen(a: &ScreenArgs) -> Result<()> {
    let has_manifest = a.out.join(exolink::io::screen_folder::MANIFEST).exists();
    let dir = if has_manifest {
        // A shard's folder resumes as that shard unless --shard says otherwise.
        let shard = a.shard.or(exolink::io::screen_folder::folder_shard(&a.out)?);
        let dir = ScreenDir::open(&a.out, None, shard)?;
        let wanted = a.over(&dir.settings);
        if wanted != dir.settings {
            return Err(exolink::io::screen_folder::ScreenDirError::Mismatch {
                path: a.out.join(exolink::io::screen_folder::MANIFEST),
                what: "settings",
                message: exolink::io::screen_folder::settings_difference(&dir.settings, &wanted),
            }
            .into());
        }
        match &a.study {
            Some(study) => ScreenDir::open(&a.out, Some((load_study(Some(study))?, wanted)), shard)?,
            None => dir,
        }
    } else {
        let settings = a.over(&ScreenSettings::default());
        ScreenDir::open(&a.out, Some((load_study(a.study.as_deref())?, settings)), a.shard)?
    };
    run_screen(&dir, a.budget, a.quiet)
}

/// `exolink atlas merge DIR… --out DIR`.
pub(crate) fn atlas_merge(dirs: &[PathBuf], out: &Path, quiet: bool) -> Result<()> {
    let dir = exolink::io::screen_folder::merge(dirs, out)?;
    run_screen(&dir, None, quiet)
}

fn run_screen(dir: &ScreenDir, budget: Option<std::time::Duration>, quiet: bool) -> Result<()> {
    let cancel = AtomicBool::new(false);
    let start = std::time::Instant::now();
    let bar = std::sync::Mutex::new(indicatif::ProgressBar::hidden());
    let on_event = |e: Event<'_>| {
        let Ok(bar) = bar.lock() else { return };
        match e {
            Event::Planned { legs, done } => {
                if !quiet {
                    bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                }
                bar.set_length(legs as u64);
                bar.set_position(done as u64);
                bar.set_style(
                    indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} legs {msg}")
                        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
            }
            Event::Leg(r) => {
                bar.inc(1);
                let j = r
                    .best
                    .as_ref()
                    .and_then(|b| b.objective_j)
                    .map_or("–".into(), |j| format!("{j:.5}"));
                let m = r
                    .machine()
                    .map_or(String::new(), |m| format!(", machine {:.2} J", m.energy_j));
                bar.set_message(format!("last {} J {j}{m}", r.id));
            }
            Event::Redo(p, why) => bar.println(format!("{}: {why}; redone (kept aside)", p.display())),
        }
    };
    // A watcher raises the cancel flag when the budget is spent: the units running
    // stop at their next generation and nothing finished is lost.
    let summary = std::thread::scope(|sc| {
        let (cancel, start) = (&cancel, &start);
        let watch = budget.map(|b| {
            sc.spawn(move || {
                while !cancel.load(Ordering::Relaxed) && start.elapsed() < b {
                    std::thread::sleep(std::time::Duration::from_millis(200));
                }
                cancel.store(true, Ordering::Relaxed);
            })
        });
        let r = dir.run(cancel, &on_event);
        cancel.store(true, Ordering::Relaxed);
        if let Some(w) = watch {
            let _ = w.join();
        }
        r
    })?;
    if let Ok(b) = bar.lock() {
        b.finish_and_clear();
    }
    print_summary(dir, &summary, start.elapsed().as_secs_f64());
    Ok(())
}

fn print_summary(dir: &ScreenDir, s: &Summary, secs: f64) {
    let out = dir.dir.display();
    let Some(ranking) = &s.ranking else {
        let what = dir.shard.map_or("screen".to_string(), |k| format!("shard {k}"));
        println!(
            "{what}: {} legs, {} computed in this run ({secs:.0} s); {}",
            s.legs,
            s.computed,
            if dir.shard.is_some() {
                "merge the shards' folders with `exolink atlas merge DIR… --out DIR`"
            } else {
                "stopped before the end: run the same command again to resume"
            }
        );
        return;
    };
    println!(
        "atlas screen of {} legs ({} computed in this run, {secs:.0} s) in {out}",
        s.legs, s.computed
    );
    print_machine(s.machine_to_build.as_ref());
    println!(
        "{:>4} {:>7} {:<22} {:>5} {:>9} {:>9} {:>8} {:>9} {:>6}",
        "rank", "leg", "needs", "mode", "J stage", "energy", "torque", "J", "μ min"
    );
    for (i, l) in ranking.iter().take(10).enumerate() {
        let b = l.best.as_ref();
        let m = l.machine();
        let num = |v: Option<f64>, d: usize| v.map_or("–".to_string(), |v| format!("{v:.d$}"));
        println!(
            "{:>4} {:>7} {:<22} {:>5} {:>9} {:>9} {:>8} {:>9} {:>6}{}",
            i + 1,
            l.id,
            l.needs,
            b.map_or("", |b| b.mode.as_str()),
            num(b.and_then(|b| b.objective_j), 5),
            num(m.map(|m| m.energy_j), 3),
            num(m.map(|m| m.peak_torque_nm), 3),
            num(m.map(|m| m.objective_j), 5),
            num(m.map(|m| m.min_transmission_deg), 1),
            l.machine_note.as_deref().map_or(String::new(), |n| format!("  ({n})"))
        );
    }
    println!(
        "ranking.csv, ranking.json, report.html, designs/{} written in {out}",
        if s.machine_to_build.is_some() {
            ", machine/ and survivors/"
        } else {
            ""
        }
    );
}

/// The machine to build against the study's design in the same model (and Table 7.2).
fn print_machine(b: Option<&exolink::screen::MachineToBuild>) {
    use exolink::screen::change_percent as pc;
    let Some(b) = b else {
        println!("no machine to build: no leg's co-design met the machine limits");
        return;
    };
    let (f, r) = (&b.figures, &b.reference);
    println!(
        "the machine to build: leg {} ({}), mode {}: J {:.5} rad², {:.3} J ({:+.1} %), {:.3} N·m ({:+.1} %) against the study's design in the same model ({:.3} J, {:.3} N·m)",
        b.id,
        b.needs,
        b.mode,
        f.objective_j,
        f.energy_j,
        pc(f.energy_j, r.energy_j),
        f.peak_torque_nm,
        pc(f.peak_torque_nm, r.peak_torque_nm),
        r.energy_j,
        r.peak_torque_nm
    );
    if let Some(p) = &b.table_7_2 {
        println!(
            "  against the prototype's measured masses (thesis Table 7.2: {:.3} J, {:.3} N·m): {:+.1} % energy, {:+.1} % peak torque",
            p.energy_j,
            p.peak_torque_nm,
            pc(f.energy_j, p.energy_j),
            pc(f.peak_torque_nm, p.peak_torque_nm)
        );
    }
    if let (Some(e), Some(re)) = (f.springs_energy_j, r.springs_energy_j) {
        println!("  with optimal springs at hip and knee: {e:.3} J against the study's design's {re:.3} J");
    }
}
