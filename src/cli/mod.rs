//! The `exolink` command line: one file per command, each a thin layer over the
//! library (studies, reports, gait loading and the mass model live there).

pub(crate) use anyhow::{Context, Result};
pub(crate) use clap::{Parser, Subcommand};
pub(crate) use exolink::analysis::evaluate::{Evaluator, evaluate};
pub(crate) use exolink::analysis::report::{report_json, report_text};
pub(crate) use exolink::linkage::sweep::DEFAULT_SWEEP_SAMPLES;
pub(crate) use exolink::synthesis::Settings;
pub(crate) use exolink::{Design, Gait};
pub(crate) use serde_json::{Value, json};
pub(crate) use std::ffi::OsString;
pub(crate) use std::path::{Path, PathBuf};

mod analyze;
mod args;
mod atlas;
mod atlas_screen;
mod bench;
mod dynamics;
mod export;
mod gait;
mod gui;
mod pareto;
mod pd;
mod pendulum;
mod procedure;
mod reference;
mod render;
mod springs;
mod synth;
mod types;

use analyze::*;
pub(crate) use args::*;
use atlas::*;
use atlas_screen::*;
use bench::*;
use dynamics::*;
use export::*;
use gait::*;
use gui::*;
use pareto::*;
use pd::*;
use pendulum::*;
use procedure::*;
use render::*;
use springs::*;
use synth::*;
use types::*;

/// Design tool for one-degree-of-freedom planar linkages that drive several joints from
/// one motor, above all hip–knee leg exoskeletons for gait rehabilitation.
#[derive(Parser, Debug)]
#[command(
    name = "exolink",
    version,
    about,
    long_about = None,
    after_help = "`exolink FILE` opens a project (.exoproj) or design file in the desktop app."
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub(crate) enum Command {
    /// A file given instead of a command (`exolink FILE`, as a desktop "Open with"
    /// runs it): opened in the desktop app.
    #[command(external_subcommand)]
    File(Vec<OsString>),
    /// Open the desktop app (what `exolink` with no arguments does).
    Gui {
        /// Project file (`.exoproj`) or design file to open; the thesis design D112
        /// when omitted.
        design: Option<PathBuf>,
    },
    /// Render a design at a gait phase to a PNG with exolink's wgpu renderer, without a
    /// window (a GPU, or Mesa's lavapipe on machines without one).
    Render {
        /// Project or design file; the thesis design D112 when omitted.
        design: Option<PathBuf>,
        /// Gait phase in [0, 1].
        #[arg(long, default_value_t = 0.0, value_parser = real(0.0, 1.0, ""))]
        phase: f64,
        /// Image size WIDTHxHEIGHT in pixels (16 to 8192 a side).
        #[arg(long, default_value = "800x600", value_parser = pixels(16, 8192))]
        size: (u32, u32),
        /// Output PNG file.
        #[arg(long)]
        out: PathBuf,
        /// Render this many times and report the time per frame.
        #[arg(long, default_value_t = 1, value_parser = count(1, 10_000))]
        repeat: usize,
    },
    /// Evaluate a design against a reference gait: objective J, joint errors, limits,
    /// Grashof class of each four-bar loop, assembly and singularity margins.
    Analyze {
        /// Project file (its gait, subject and ξ are used) or design file; the
        /// embedded thesis design D112 when omitted.
        design: Option<PathBuf>,
        /// Reference gait replacing the study's: a table
        /// (`gait_cycle_percent,hip_deg,knee_deg`; units rad, deg or 1e-2rad), an
        /// `exolink-gait` file (its subject data too) or a lab file (C3D, .mot/.sto,
        /// CSV); the study's, else the thesis gait (Bovi et al. 2011), when omitted.
        /// Repeat it (or give a long table or an `exolink-gait-set` file) to measure the
        /// design over a gait set: each gait at its own phase offset and adjustable
        /// settings (fitted with the shared dimensions held), speed and body mass.
        #[arg(long)]
        gait: Vec<PathBuf>,
        #[command(flatten)]
        set: SetArgs,
        /// Measure one gait as a set of one: its phase offset (the crank's start)
        /// fitted rather than the design's.
        #[arg(long)]
        fit_phase: bool,
        /// Crank positions in the whole-revolution sweep.
        #[arg(long, default_value_t = DEFAULT_SWEEP_SAMPLES, value_parser = count(8, 100_000))]
        samples: usize,
        /// Singularity margin ξ (mm) for the feasibility verdict; default: the study's
        /// (5 mm for a design file).
        #[arg(long, value_parser = xi_mm)]
        xi: Option<f64>,
        /// List every assembly mode at the design's crank angle at 0 % of the cycle,
        /// each with all joint coordinates (mm), instead of the report.
        #[arg(long)]
        modes: bool,
        /// Print one JSON object instead of the readable report.
        #[arg(long)]
        json: bool,
    },
    /// List candidate linkage types from type synthesis: the leg family (thesis Fig.
    /// 4.6) and the successive-output family (thesis Figs. 3.1–3.3).
    Types {
        /// Successive-output types with this many outputs.
        #[arg(long, conflicts_with = "leg", value_parser = count(1, 5))]
        outputs: Option<usize>,
        /// The leg family only.
        #[arg(long)]
        leg: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Write one schematic SVG per type and an `index.html` catalogue into DIR.
        #[arg(long, value_name = "DIR")]
        svg: Option<PathBuf>,
    },
    /// Dimensional synthesis of one design against a reference gait.
    Synth(SynthArgs),
    /// The thesis's design procedure: the hip four-bar first, then every knee
    /// candidate from type synthesis, ranked like thesis Table 4.3.
    Procedure(ProcedureArgs),
    /// Inverse dynamics over one cycle: motor torque, energy and actuator sizing.
    Dynamics(DynamicsArgs),
    /// Optimise clutched springs at hip and knee for minimum motor energy (thesis
    /// cases none, hip, knee, both).
    Springs(SpringsArgs),
    /// Export a design: design JSON, a full cycle as CSV, an SVG drawing, a DXF for
    /// manufacture, an animated GIF of one cycle, or an HTML report.
    Export(ExportArgs),
    /// Reference gaits: import from CSV, OpenSim (.mot/.sto) or C3D.
    #[command(subcommand)]
    Gait(GaitCommand),
    /// Co-design: a Pareto front of designs over tracking J, motor energy per cycle,
    /// peak motor torque and footprint, under the synthesis and engineering
    /// constraints.
    Pareto(ParetoArgs),
    /// Predictive dynamics (thesis Chapters 6–7): B-spline crank motion and spring
    /// parameters optimised together by SQP with multistart.
    Pd(PdArgs),
    /// The thesis's pendulum-leg study (Chapter 6) at 1/4, 1/2, 3/4 and 1 × speed.
    Pendulum {
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Benchmarks of the synthesis (evaluation rate, time to the thesis's J, best J in
    /// a budget).
    Bench(BenchArgs),
    /// The leg atlas in numbers: every one-DOF chain of revolute joints with this many
    /// links, its ground choices, its hip-and-knee legs, and the Assur groups (dyads,
    /// triads, four-loop groups, larger) each leg is solved by.
    Atlas {
        /// `show ID`, `design ID`, `screen` or `merge`; the census (or `--list`)
        /// without one.
        #[command(subcommand)]
        action: Option<AtlasAction>,
        /// Links per chain (6, 8 or 10).
        #[arg(long, default_value_t = 8, value_parser = atlas_links)]
        links: usize,
        /// List every leg: its id, chain, ground, crank, thigh and shank links, and the
        /// Assur groups it needs.
        #[arg(long)]
        list: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Print the shell completion script for SHELL (`scripts/install` puts it in place).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the command reference as Markdown (what `docs/cli.md` holds).
    Reference,
    /// Write the man pages (`exolink.1`, one `exolink-COMMAND.1` per command) into DIR.
    Manpages {
        /// The folder to write them into (made if missing).
        dir: PathBuf,
    },
}

/// What `exolink atlas` does with one leg.
#[derive(Subcommand, Debug)]
pub(crate) enum AtlasAction {
    /// One leg: its links as lists of joints, which are ground, crank, thigh and shank,
    /// and its Assur groups in solve order.
    Show {
        /// The leg's id, `LINKS-NUMBER` as `--list` prints it (e.g. 8-123).
        id: exolink::structure::atlas::describe::LegId,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// A design file of one leg with dimensions that assemble over the whole cycle,
    /// ready for `synth`, `analyze` and the app.
    Design {
        /// The leg's id (e.g. 8-123).
        id: exolink::structure::atlas::describe::LegId,
        /// Seed of the random poses tried.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The design file to write.
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing file.
        #[arg(long)]
        force: bool,
    },
    /// Screens every solvable leg (6 and 8 links by default) on the study's gait: each
    /// assembly mode a short synthesis, successive halving giving the rest of a leg's
    /// generations to its best mode, a ranking, the best legs co-designed. Resumable,
    /// and shardable for a cluster (`--shard K/N`, then `exolink atlas merge`).
    Screen(Box<ScreenArgs>),
    /// Merges the folders of a screen's shards into one and finishes the screen there
    /// (ranking, survivors' co-design, report): the same result as one run.
    Merge {
        /// The shards' folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The merged screen's folder.
        #[arg(long)]
        out: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
}

pub(crate) fn parse_bound(s: &str) -> Result<(String, f64, f64), String> {
    let err = || format!("`{s}` is not NAME=LOW:HIGH (e.g. l10=100:400)");
    let (name, range) = s.split_once('=').ok_or_else(err)?;
    let (lo, hi) = range.split_once(':').ok_or_else(err)?;
    let lo: f64 = lo.trim().parse().map_err(|_| err())?;
    let hi: f64 = hi.trim().parse().map_err(|_| err())?;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(format!("`{s}`: LOW and HIGH must be finite numbers with LOW < HIGH"));
    }
    Ok((name.trim().to_string(), lo, hi))
}

/// `WxH` in millimetres, e.g. `420x480`.
pub(crate) fn parse_size_mm(s: &str) -> Result<(f64, f64), String> {
    let (w, h) = s.split_once(['x', 'X', '×']).ok_or("give WxH in mm, e.g. 420x480")?;
    let num = |t: &str| t.trim().parse::<f64>().map_err(|_| format!("`{t}` is not a number"));
    let (w, h) = (num(w)?, num(h)?);
    if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 && w <= 10_000.0 && h <= 10_000.0) {
        return Err(format!("{w}x{h}: each side must be above 0 and at most 10000 mm"));
    }
    Ok((w, h))
}

pub(crate) fn parse_duration(s: &str) -> Result<std::time::Duration, String> {
    let s = s.trim();
    let (num, unit) = match s.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => s.split_at(i),
        None => (s, "s"),
    };
    let v: f64 = num
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a duration like 30s, 500ms or 2m"))?;
    let secs = match unit {
        "ms" => v / 1000.0,
        "s" => v,
        "m" | "min" => v * 60.0,
        "h" => v * 3600.0,
        _ => return Err(format!("unknown unit `{unit}` in `{s}` (use ms, s, m or h)")),
    };
    if !(secs.is_finite() && secs >= 0.0) {
        return Err(format!("`{s}` is not a usable duration"));
    }
    if secs > MAX_BUDGET_S {
        return Err(format!("`{s}` is longer than a week, the longest budget taken"));
    }
    std::time::Duration::try_from_secs_f64(secs).map_err(|_| format!("`{s}` is too long a duration"))
}

/// The command line as parsed and as documented (`--help`, `docs/cli.md`, the man
/// pages, the completions): the derived definitions with the defaults the program sets
/// itself stated in their help.
pub(crate) fn command() -> clap::Command {
    use clap::CommandFactory;
    Cli::command().mut_subcommand("atlas", |a| a.mut_subcommand("screen", state_defaults))
}

/// Parses the process's arguments against [`command`] (a usage error exits, as clap does).
pub(crate) fn parse() -> Cli {
    use clap::FromArgMatches;
    Cli::from_arg_matches(&command().get_matches()).unwrap_or_else(|e| e.exit())
}

pub(crate) fn run(cli: Cli) -> Result<()> {
    match cli.command {
        None if cfg!(feature = "gui") => gui(None),
        None => {
            // A build without the app: the bare command explains itself.
            command().print_help()?;
            println!();
            Ok(())
        }
        Some(Command::Gui { design }) => gui(design),
        Some(Command::File(args)) => gui(Some(file_to_open(&args)?)),
        Some(Command::Render {
            design,
            phase,
            size,
            out,
            repeat,
        }) => render(design.as_deref(), phase, size, &out, repeat),
        Some(Command::Analyze {
            design,
            modes: true,
            json,
            ..
        }) => analyze_modes(design.as_deref(), json),
        Some(Command::Analyze {
            design,
            gait,
            set,
            fit_phase,
            samples,
            xi,
            json,
            ..
        }) => analyze::analyze_any(design.as_deref(), &gait, &set, fit_phase, samples, xi, json),
        Some(Command::Types {
            outputs,
            leg,
            json,
            svg,
        }) => types(outputs, leg, json, svg.as_deref()),
        Some(Command::Completions { shell }) => {
            print!("{}", reference::completions(shell));
            Ok(())
        }
        Some(Command::Reference) => {
            print!("{}", reference::markdown());
            Ok(())
        }
        Some(Command::Manpages { dir }) => {
            for p in reference::manpages(&dir)? {
                println!("wrote {}", p.display());
            }
            Ok(())
        }
        Some(Command::Synth(a)) => synth(&a),
        Some(Command::Procedure(a)) => procedure(&a),
        Some(Command::Bench(a)) => bench(&a),
        Some(Command::Atlas {
            action,
            links,
            list,
            json,
        }) => match action {
            Some(AtlasAction::Show { id, json }) => atlas_show(id, json),
            Some(AtlasAction::Design { id, seed, out, force }) => atlas_design(id, &out, seed, force),
            Some(AtlasAction::Screen(a)) => atlas_screen(&a),
            Some(AtlasAction::Merge { dirs, out, quiet }) => atlas_merge(&dirs, &out, quiet),
            None if list => atlas_list(links, json),
            None => atlas(links, json),
        },
        Some(Command::Dynamics(a)) => dynamics(&a),
        Some(Command::Springs(a)) => springs(&a),
        Some(Command::Pd(a)) => pd(&a),
        Some(Command::Pareto(a)) => pareto(&a),
        Some(Command::Gait(g)) => gait_command(g),
        Some(Command::Export(a)) => export(&a),
        Some(Command::Pendulum { json }) => pendulum(json),
    }
}
/// Opens a study: a project file (`exolink-project`) or a design file, else the
/// thesis design D112 with the thesis gait and default settings.
pub(crate) fn load_study(path: Option<&Path>) -> Result<exolink::study::Document> {
    match path {
        None => Ok(exolink::study::Document::new(Design::thesis())),
        Some(p) => exolink::io::project::load(p).with_context(|| format!("cannot open {}", p.display())),
    }
}

/// A study with `--gait` (when given) replacing its gait, and the subject data an
/// `exolink-gait` file carries ([`exolink::io::project::with_gait_file`]); import warnings
/// go to standard error.
pub(crate) fn load_study_with_gait(path: Option<&Path>, gait: Option<&Path>) -> Result<exolink::study::Document> {
    let doc = load_study(path)?;
    let Some(g) = gait else { return Ok(doc) };
    let (doc, taken) = exolink::io::project::with_gait_file(&doc, g)
        .map_err(|e| anyhow::anyhow!("cannot use gait {}: {e}", g.display()))?;
    for w in doc.gait.report.iter().flat_map(|r| &r.warnings) {
        eprintln!("warning: {}: {w}", g.display());
    }
    if !taken.is_empty() {
        eprintln!("{}: the subject's {}", g.display(), taken.join(", "));
    }
    Ok(doc)
}

/// Loads a gait file ([`exolink::io::project::load_gait`]), printing its warnings.
pub(crate) fn load_gait(p: &Path) -> Result<exolink::study::GaitSetting> {
    let g = exolink::io::project::load_gait(p).with_context(|| format!("cannot use gait {}", p.display()))?;
    for w in g.report.iter().flat_map(|r| &r.warnings) {
        eprintln!("warning: {}: {w}", p.display());
    }
    Ok(g)
}

/// The gait set of repeated `--gait` arguments ([`exolink::io::project::load_gait_cases`]:
/// gait files, long tables, set files), checked; `None` when none is given.
pub(crate) fn gait_set(paths: &[PathBuf]) -> Result<Option<exolink::gait::set::GaitSet>> {
    if paths.is_empty() {
        return Ok(None);
    }
    if let [one] = paths {
        let cases =
            exolink::io::project::load_gait_cases(one).with_context(|| format!("cannot use gait {}", one.display()))?;
        if let [case] = cases.as_slice() {
            // One gait file: the study's loader reports the import's warnings (a set
            // file or a long table of one gait is not its to read).
            let gait = if exolink::io::project::is_gait_set_file(one) {
                case.gait.clone()
            } else {
                load_gait(one).map_or_else(|_| case.gait.clone(), |g| g.gait)
            };
            let set = exolink::gait::set::GaitSet {
                cases: vec![exolink::gait::set::GaitCase { gait, ..case.clone() }],
            };
            set.check()?;
            return Ok(Some(set));
        }
    }
    let mut cases = Vec::new();
    for p in paths {
        cases.extend(
            exolink::io::project::load_gait_cases(p).with_context(|| format!("cannot use gait {}", p.display()))?,
        );
    }
    let set = exolink::gait::set::GaitSet { cases };
    set.check()?;
    Ok(Some(set))
}

/// Options of a gait set's synthesis or analysis.
#[derive(clap::Args, Debug, Clone)]
pub(crate) struct SetArgs {
    /// A parameter the built machine adjusts per gait (a slot, or a row of holes every
    /// STEP): NAME=LO..HI or NAME=LO..HI/STEP in its unit (mm, rad), e.g. `l5=80..120/5`
    /// (repeatable). With several gaits, the crank's start (each gait's phase offset) is
    /// always set per gait.
    #[arg(long = "adjustable", value_name = "NAME=LO..HI[/STEP]", value_parser = exolink::synthesis::Adjustable::parse)]
    pub(crate) adjustable: Vec<exolink::synthesis::Adjustable>,
    /// How the gaits' J make the objective: `worst` (min–max) or `mean` (weighted);
    /// default: the study's (worst).
    #[arg(long, value_enum)]
    pub(crate) set_objective: Option<exolink::synthesis::SetObjective>,
}

/// `study` serving the gait set of `--gait` arguments (its first gait becomes the
/// study's own) with `set`'s adjustable parameters and objective where given; the
/// study's own set where no `--gait` is given. Checked as an edit of the study.
pub(crate) fn study_with_set(
    mut study: exolink::study::Document,
    gaits: &[PathBuf],
    set: &SetArgs,
) -> Result<exolink::study::Document> {
    let mut setting = study.gait_set.clone();
    if let Some(cases) = gait_set(gaits)? {
        study.gait = exolink::study::GaitSetting {
            gait: cases.cases[0].gait.clone(),
            report: None,
        };
        setting = exolink::study::GaitSetSetting::of_set(&cases, setting.adjustable, setting.objective);
        if let [one] = cases.cases.as_slice() {
            // One gait replaces the study's own; its name and weight mean nothing alone.
            setting.own = exolink::study::OwnGait {
                cycle_s: one.cycle_s,
                subject: one.subject.clone(),
                ..Default::default()
            };
        }
    }
    if !set.adjustable.is_empty() {
        setting.adjustable.clone_from(&set.adjustable);
    }
    if let Some(o) = set.set_objective {
        setting.objective = o;
    }
    exolink::study::apply(&study, &exolink::study::Command::SetGaitSet(Box::new(setting)))
        .map_err(|e| anyhow::anyhow!("the gait set: {e}"))
}

/// A design from a code (`D112`, via type synthesis) or a file.
pub(crate) fn design_from_arg(arg: &str) -> Result<Design> {
    Ok(study_from_arg(arg)?.design)
}

/// The study with `--problem`'s limits, when given, replacing its own.
pub(crate) fn with_problem(
    mut study: exolink::study::Document,
    problem: Option<&str>,
) -> Result<exolink::study::Document> {
    if let Some(code) = problem {
        let limits = exolink::study::Limits::from_code(code)
            .ok_or_else(|| anyhow::anyhow!("--problem must be `buildable` or `thesis`, got `{code}`"))?;
        study.settings.set_limits(limits);
    }
    Ok(study)
}

/// A study from a file (project or design), or a blank design of a named type and
/// configuration (`D112`) for the thesis gait.
pub(crate) fn study_from_arg(arg: &str) -> Result<exolink::study::Document> {
    let path = Path::new(arg);
    if path.exists() || arg.ends_with(".json") || arg.ends_with(".exoproj") {
        return load_study(Some(path));
    }
    let split = arg.find(|c: char| c.is_ascii_digit()).unwrap_or(arg.len());
    let t = exolink::structure::find_type(&arg[..split])?;
    Ok(exolink::study::Document::new(t.blank_design(&arg[split..])?))
}

/// The file of `exolink FILE`: one argument that names an existing file. Anything else
/// is a mistyped command, refused as clap would refuse it, with the commands listed.
fn file_to_open(args: &[OsString]) -> Result<PathBuf> {
    let first = args.first().map(PathBuf::from).unwrap_or_default();
    if args.len() == 1 && first.is_file() {
        return Ok(first);
    }
    if args.len() == 1 && (first.extension().is_some() || first.components().count() > 1) {
        anyhow::bail!("cannot open {}: no such file", first.display());
    }
    let commands: Vec<String> = command()
        .get_subcommands()
        .filter(|c| !c.is_hide_set())
        .map(|c| c.get_name().to_string())
        .collect();
    anyhow::bail!(
        "`{}` is neither a command nor a file to open (commands: {}; `exolink FILE` opens a project or design file in the app)",
        first.display(),
        commands.join(", ")
    )
}
