//! `exolink pareto`: co-design, a Pareto front of whole machines.

use super::*;

use exolink::synthesis::pareto::ParetoSettings;

/// Options of `exolink pareto`.
#[derive(clap::Args, Debug)]
pub(crate) struct ParetoArgs {
    /// A design code (e.g. D112: its type and configuration, random dimensions) or a
    /// project or design file (its type; a project also brings its gait, subject and
    /// settings).
    #[arg(long, default_value = "D112")]
    design: String,
    /// Also start from this design's dimensions ("improve mine").
    #[arg(long)]
    from: Option<PathBuf>,
    /// Gaits the machine must serve (repeat it, give a long table or an
    /// `exolink-gait-set` file): one machine for them all, the first the study's own
    /// gait; J, energy and peak torque are then the set's (worst or mean over the
    /// gaits, each at its own speed and subject). Default: the study's gait or set.
    #[arg(long)]
    gait: Vec<PathBuf>,
    #[command(flatten)]
    set: SetArgs,
    /// Random seed; the same seed and generation count give the same front on any
    /// number of threads; default: the study's (1).
    #[arg(long)]
    seed: Option<u64>,
    /// Time budget of the whole run — search, springs and writing the front (5 % of it) —
    /// e.g. 60s, 10m; default: 60 s, none when --generations or --evaluations is given
    /// or the project sets a co-design evaluation count.
    #[arg(long, value_parser = parse_duration)]
    budget: Option<std::time::Duration>,
    /// Stop after this many generations (also).
    #[arg(long, value_parser = count(0, exolink::synthesis::MAX_GENERATIONS))]
    generations: Option<usize>,
    /// Stop after the generation that reaches this many evaluations (also): a run
    /// limited by --generations or --evaluations alone is the same on a loaded machine.
    #[arg(long, value_parser = count(1, 1_000_000_000_000))]
    evaluations: Option<usize>,
    /// Population size.
    #[arg(long, default_value_t = ParetoSettings::default().population, value_parser = count(8, 10_000))]
    population: usize,
    /// Crank speed as a fraction of normal walking; default: the study's (0.25).
    #[arg(long, value_parser = speed)]
    speed: Option<f64>,
    /// Singularity margin ξ (mm); default: the study's (5).
    #[arg(long, value_parser = xi_mm)]
    xi: Option<f64>,
    /// Engineering limits: `buildable` (every Assur group's transmission angle at least 30°,
    /// hole centres on one part at least the hardware's bore plus two webs apart) or
    /// `thesis` (the thesis's problem, without those two); default: the study's (a new
    /// study, a design code or a design file: buildable).
    #[arg(long, value_parser = ["buildable", "thesis"])]
    problem: Option<String>,
    /// Smallest transmission angle of every Assur group (deg; on a dyad min(μ, 180° − μ)); default: the
    /// study's limit, if any.
    #[arg(long, value_parser = transmission_deg)]
    min_transmission: Option<f64>,
    /// Largest extent of the moving linkage in x or y (mm).
    #[arg(long, value_parser = length_mm)]
    max_extent: Option<f64>,
    /// Footprint limit WxH (mm).
    #[arg(long, value_name = "WxH", value_parser = parse_size_mm)]
    max_footprint: Option<(f64, f64)>,
    /// Largest link length (mm); default: the study's, if any.
    #[arg(long, value_parser = length_mm)]
    max_link: Option<f64>,
    /// Largest acceptable tracking objective J (rad²); the thesis design has 0.0542.
    #[arg(long, default_value_t = 0.1, value_parser = positive(1000.0, "rad²"))]
    max_j: f64,
    /// Single-objective tracking runs seeding the first population (together at most
    /// half the budget).
    /// Default: 4, none with `--dominate` (the well-tracking starts need much energy
    /// and draw a search that must beat a reference's energy away from it: with them,
    /// 60-second runs beat D112 for 4 of 5 seeds, without, for 10 of 10).
    #[arg(long, value_parser = count(0, 64))]
    tracking_starts: Option<usize>,
    /// Energy and peak torque with the optimal clutched springs at hip and knee of
    /// each front design (`both`; written into its project file), or of the bare
    /// machine (`none`).
    #[arg(long, default_value = "none", value_parser = ["none", "both"])]
    springs: String,
    /// Keep only designs at least as good as this one on every figure: J, motor energy,
    /// peak torque, footprint and worst transmission angle become constraints at its
    /// values (re-measured for this study). `thesis` is D112 measured as every candidate
    /// is (the material model with the study's subject, hardware and speed). Its dimensions are not a start (add
    /// `--from` for that).
    #[arg(long, value_name = "FILE|thesis")]
    dominate: Option<String>,
    /// Folder for `front.csv` and one project file per front design.
    #[arg(long)]
    out: PathBuf,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// No progress lines (the front is still printed).
    #[arg(long)]
    quiet: bool,
}

/// `exolink pareto`.
pub(crate) fn pareto(a: &ParetoArgs) -> Result<()> {
    use exolink::synthesis::ProblemSettings;
    use exolink::synthesis::pareto::run;
    let study = with_problem(study_from_arg(&a.design)?, a.problem.as_deref())?;
    let mut study = study_with_set(study, &a.gait, &a.set)?;
    if let Some(v) = a.speed {
        study.settings.speed_fraction = v;
    }
    let xi = a.xi.unwrap_or(study.settings.xi_mm);
    if a.springs == "both" && a.dominate.is_some() {
        anyhow::bail!("--dominate compares the bare machines' figures; it does not go with --springs both");
    }
    let bar = match &a.dominate {
        Some(r) => Some(reference_metrics(r, &study)?),
        None => None,
    };
    let of_study = study.settings.problem_settings();
    let limits = ProblemSettings {
        xi_mm: xi,
        max_link_mm: a.max_link.or(of_study.max_link_mm),
        max_extent_mm: a.max_extent,
        max_footprint_mm: a.max_footprint,
        min_transmission_deg: a.min_transmission.or(of_study.min_transmission_deg),
        ..of_study
    };
    // Over a gait set, --from's design is measured over it and the search starts from
    // each gait's fitted settings.
    let (starts, fits) = match &a.from {
        Some(p) => {
            let mine = load_study(Some(p))?.design;
            mine.linkage
                .same_structure(&study.design.linkage)
                .map_err(|e| anyhow::anyhow!("--from {}: not the same type: {e}", p.display()))?;
            let fits = if study.gait_set.is_single() {
                Vec::new()
            } else {
                let mut doc = study.clone();
                doc.design = mine.clone();
                doc.codesign_reference()
                    .map_err(|e| anyhow::anyhow!("--from {}: {e}", p.display()))?
                    .1
            };
            (vec![mine.values], fits)
        }
        None => (Vec::new(), Vec::new()),
    };
    let springs = if a.springs == "both" {
        exolink::synthesis::pareto::SpringMode::Both
    } else {
        exolink::synthesis::pareto::SpringMode::None
    };
    // A reference's figures tighten the limits given (never loosen them).
    let request = exolink::synthesis::pareto::CoDesignRequest {
        limits,
        max_j: a.max_j,
        dominate: bar,
        springs,
    };
    let co = study.codesign(request).map_err(anyhow::Error::msg)?;
    let of_study = study.settings.pareto_settings(a.dominate.is_some(), starts);
    // A project's evaluation limit holds unless the command line gives its own stop.
    let evaluations = a.evaluations.map(|e| e as u64).or_else(|| {
        of_study
            .evaluations
            .filter(|_| a.budget.is_none() && a.generations.is_none())
    });
    let settings = ParetoSettings {
        gene_starts: co.problem.genes_of_gaits(&fits).into_iter().collect(),
        seed: a.seed.unwrap_or(of_study.seed),
        population: a.population,
        // The search's share of the budget: the rest re-measures and writes the front.
        budget: a
            .budget
            .or_else(|| {
                (a.generations.is_none() && evaluations.is_none()).then_some(std::time::Duration::from_secs(60))
            })
            .map(|b| b.mul_f64(1.0 - WRITE_SHARE)),
        generations: a.generations,
        evaluations,
        tracking_starts: a.tracking_starts.unwrap_or(of_study.tracking_starts),
        // A plain front of D112's type also holds designs at least as good as D112
        // where the search finds them (D112's figures are of one gait).
        reference: if a.dominate.is_none() && study.gait_set.is_single() {
            study.thesis_reference().map(|r| r.same_model)
        } else {
            None
        },
        ..of_study
    };
    settings.check().map_err(anyhow::Error::msg)?;
    // Before the search: a run must not end by refusing its folder.
    exolink::files::check_output_folder(&a.out, front_file)?;
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let quiet = a.json || a.quiet;
    let progress = |p: &exolink::synthesis::pareto::Progress, _: &[exolink::synthesis::pareto::Point]| {
        if !quiet && p.generation.is_multiple_of(20) {
            eprintln!(
                "gen {:>4} | {:>7} evaluations | {:>5.1} s | front {:>3} | feasible {:>3} | best J {}",
                p.generation,
                p.evaluations,
                p.elapsed_s,
                p.front,
                p.feasible,
                p.best_j.map_or("-".into(), |j| format!("{j:.5}"))
            );
        }
    };
    let outcome = run(&co, &settings, &cancel, progress);
    write_front(a, &study, &co, &outcome)
}

/// The share of a time budget kept for after the search: every front design re-measured
/// as `analyze` and `dynamics` report it and written (a few milliseconds each, up to about
/// 0.6 s for 100 designs on a loaded 2-core machine), so that the whole command keeps
/// its budget, not only the search.
const WRITE_SHARE: f64 = 0.05;

/// An empty front is an error that says what the closest candidate still violates.
fn nothing_found(outcome: &exolink::synthesis::pareto::Outcome) -> Result<()> {
    match &outcome.diagnosis {
        Some(d) if outcome.front.is_empty() => anyhow::bail!("{d}"),
        _ => Ok(()),
    }
}

/// The figures of `--dominate`'s reference for this study: `thesis` (D112 measured as
/// the candidates are: the material model with the study's subject, hardware and speed;
/// over a gait set, D112 measured over it) or a design or project file (its design measured with this study's gait or
/// set, subject and speed: [`exolink::study::Document::codesign_figures`]).
fn reference_metrics(r: &str, study: &exolink::study::Document) -> Result<exolink::analysis::metrics::Metrics> {
    let what = || format!("--dominate {r}");
    if r == "thesis" && !study.gait_set.is_single() {
        // Table 7.2 is of one gait: D112 measured over the set instead.
        let mut doc = study.clone();
        doc.design = exolink::Design::thesis();
        return doc.codesign_figures().map_err(anyhow::Error::msg).with_context(what);
    }
    if r == "thesis" {
        let t = exolink::analysis::metrics::thesis_reference(
            &study.gait.gait,
            &study.subject.subject(),
            &study.settings.hardware,
            study.settings.speed_fraction,
        )
        .map_err(anyhow::Error::msg)
        .with_context(what)?;
        return Ok(t.same_model);
    }
    let mut doc = study.clone();
    doc.design = load_study(Some(Path::new(r))).with_context(what)?.design;
    doc.design
        .linkage
        .same_structure(&study.design.linkage)
        .map_err(|e| anyhow::anyhow!("{}: not the same type as the search: {e}", what()))?;
    doc.codesign_figures().map_err(anyhow::Error::msg).with_context(what)
}

/// The columns of `front.csv` before the design's parameters.
const FRONT_COLUMNS: [&str; 13] = [
    "rank",
    "file",
    "objective_j",
    "energy_j",
    "peak_torque_nm",
    "energy_without_springs_j",
    "peak_torque_without_springs_nm",
    "extent_mm",
    "footprint_w_mm",
    "footprint_h_mm",
    "min_transmission_deg",
    "worst_group",
    "mass_kg",
];

/// True for the files a `pareto --out` folder holds: `front.csv` and `front_NNN.exoproj`
/// (and what a killed save of one leaves).
fn front_file(name: &str) -> bool {
    // A hidden `.front….tmp` is what a save killed mid-write leaves.
    let leftover = name.starts_with(".front") && name.ends_with(".tmp");
    leftover
        || name == "front.csv"
        || name == "gaits.csv"
        || name
            .strip_prefix("front_")
            .and_then(|n| n.strip_suffix(".exoproj"))
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
}

/// One front design as re-measured from its file.
struct Row {
    /// Its figures without springs, as `analyze` reports them.
    m: exolink::analysis::metrics::Metrics,
    /// Energy (J) and peak torque (N·m) with its springs, as `dynamics` reports them
    /// (without springs when it has none).
    energy_j: f64,
    peak_torque_nm: f64,
    /// Its springs, under `--springs both`.
    springs: Option<Vec<exolink::dynamics::Spring>>,
    file: PathBuf,
    beats: bool,
    /// Over a gait set: each gait's figures at the design's settings for it.
    set: Option<exolink::study::SetReport>,
}

/// Front design `p`'s study (named `name`) and its figures re-measured as `analyze`
/// would: over a gait set, each gait at the settings the search gave it, the figures
/// combined by the set's objective.
fn measure_front(
    study: &exolink::study::Document,
    co: &exolink::synthesis::pareto::CoDesign,
    p: &exolink::synthesis::pareto::Point,
    name: &str,
) -> Result<(
    exolink::study::Document,
    exolink::analysis::metrics::Metrics,
    Option<exolink::study::SetReport>,
)> {
    let mut doc = study.clone();
    doc.design = co.problem.design(&p.values, name);
    if let Some(c) = &p.springs {
        (doc.hip_spring, doc.knee_spring) = doc.spring_settings_of(c);
    }
    if study.gait_set.is_single() {
        let m = doc.metrics().map_err(anyhow::Error::msg)?;
        return Ok((doc, m, None));
    }
    let report = doc.measure_set_at(&doc.gait_set_cases(), co.problem.case_outcomes(&p.genes));
    let m = report
        .combined(doc.gait_set.objective)
        .ok_or_else(|| anyhow::anyhow!("{name}: its dynamics cannot be computed for every gait of the set"))?;
    Ok((doc, m, Some(report)))
}

/// `gaits.csv` of a front over a gait set: one row per design and gait.
fn gaits_table(rows: &[Row]) -> exolink::text::CsvTable {
    let settings: Vec<String> = rows
        .iter()
        .find_map(|r| r.set.as_ref())
        .and_then(|s| s.gaits.first())
        .map(|g| g.settings.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    let mut header: Vec<String> = [
        "rank",
        "gait",
        "objective_j",
        "feasible",
        "speed_fraction",
        "energy_j",
        "peak_torque_nm",
    ]
    .map(String::from)
    .to_vec();
    header.extend(settings);
    let mut csv = exolink::text::CsvTable::new(header);
    for (k, r) in rows.iter().enumerate() {
        for g in r.set.iter().flat_map(|s| &s.gaits) {
            let num = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
            let mut row = vec![
                (k + 1).to_string(),
                g.name.clone(),
                g.objective_j.to_string(),
                g.feasible.to_string(),
                g.speed_fraction.to_string(),
                num(g.energy_j),
                num(g.peak_torque_nm),
            ];
            row.extend(g.settings.iter().map(|(_, v)| v.to_string()));
            csv.row(row);
        }
    }
    csv
}

/// Re-measures every front design as `analyze` and `dynamics` would, writes the files
/// and prints the front.
fn write_front(
    a: &ParetoArgs,
    study: &exolink::study::Document,
    co: &exolink::synthesis::pareto::CoDesign,
    outcome: &exolink::synthesis::pareto::Outcome,
) -> Result<()> {
    if outcome.front.is_empty() {
        eprintln!("no design on the front: {} left as it was", a.out.display());
        nothing_found(outcome)?;
        anyhow::bail!("no design on the front");
    }
    // The run is written to a folder beside --out and swapped in whole: a killed run
    // leaves the previous folder as it was, and the folder never mixes two runs.
    let staged = exolink::files::StagedDir::new(&a.out, front_file)?;
    let mut header: Vec<String> = FRONT_COLUMNS.iter().map(|c| c.to_string()).collect();
    header.extend(co.problem.linkage.params.iter().map(|p| p.name.clone()));
    let mut csv = exolink::text::CsvTable::new(header);
    let reference = study.thesis_reference();
    let mut rows = Vec::new();
    for (k, p) in outcome.front.iter().enumerate() {
        let title = format!("{} front {:03}", study.design.type_name, k + 1);
        let (doc, m, set) = measure_front(study, co, p, &title)?;
        // Over a set the figures are the set's, springs and all (none are optimised
        // there): the study's springs on one gait would mix in another measure.
        let sprung = match set {
            Some(_) => None,
            None => doc.metrics_with_springs().map_err(anyhow::Error::msg)?,
        };
        let name = format!("front_{:03}.exoproj", k + 1);
        let file = a.out.join(&name);
        exolink::io::project::save(&doc, &staged.path(&name))?;
        // Like with like: the bare machine against the bare thesis design.
        let beats = set.is_none() && reference.as_ref().is_some_and(|r| m.at_least_as_good_as(&r.same_model));
        let (e, t) = sprung.unwrap_or((m.energy_j, m.peak_torque_nm));
        let mut row = vec![(k + 1).to_string(), file.display().to_string()];
        row.extend(
            [
                m.objective_j,
                e,
                t,
                m.energy_j,
                m.peak_torque_nm,
                m.extent_mm,
                m.footprint_mm[0],
                m.footprint_mm[1],
            ]
            .map(|v| v.to_string()),
        );
        // Empty where nothing was measured (a linkage that closes no loop).
        row.push(m.min_transmission_deg.map_or(String::new(), |t| t.to_string()));
        row.push(m.worst_group.clone());
        row.push(m.mass_kg.to_string());
        row.extend(doc.design.values.iter().map(|v| v.to_string()));
        csv.row(row);
        rows.push(Row {
            energy_j: e,
            peak_torque_nm: t,
            springs: p.springs.is_some().then(|| doc.springs()),
            m,
            file,
            beats,
            set,
        });
    }
    exolink::files::write_atomic(&staged.path("front.csv"), csv.finish().as_bytes())?;
    if !study.gait_set.is_single() {
        exolink::files::write_atomic(&staged.path("gaits.csv"), gaits_table(&rows).finish().as_bytes())?;
    }
    staged.commit()?;
    let csv_path = a.out.join("front.csv");
    if a.json {
        let front: Vec<Value> = rows
            .iter()
            .map(|r| {
                let m = &r.m;
                json!({
                    "objective_j": m.objective_j,
                    "energy_j": r.energy_j,
                    "peak_torque_nm": r.peak_torque_nm,
                    "energy_without_springs_j": m.energy_j,
                    "peak_torque_without_springs_nm": m.peak_torque_nm,
                    "springs": r.springs,
                    "extent_mm": m.extent_mm,
                    "footprint_mm": m.footprint_mm,
                    "min_transmission_deg": m.min_transmission_deg,
                    "mass_kg": m.mass_kg,
                    "beats_thesis_design": r.beats,
                    "file": r.file.display().to_string(),
                    "gaits": r.set.as_ref().map(|s| &s.gaits),
                })
            })
            .collect();
        let out = json!({
            "front": front,
            "thesis_design": reference.filter(|_| study.gait_set.is_single()),
            "set_objective": (!study.gait_set.is_single()).then_some(study.gait_set.objective),
            "evaluations": outcome.evaluations,
            "generations": outcome.generations,
            "elapsed_s": outcome.elapsed_s,
            "diagnosis": outcome.diagnosis,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return nothing_found(outcome);
    }
    println!(
        "{} designs on the front ({} evaluations, {} generations, {:.1} s); wrote {}",
        rows.len(),
        outcome.evaluations,
        outcome.generations,
        outcome.elapsed_s,
        csv_path.display()
    );
    if !study.gait_set.is_single() {
        println!(
            "each figure is the {} over the set's {} gaits (the footprint and transmission the worst); per gait: {}",
            match study.gait_set.objective {
                exolink::synthesis::SetObjective::Worst => "worst",
                exolink::synthesis::SetObjective::Mean => "weighted mean",
            },
            study.gait_set.others.len() + 1,
            a.out.join("gaits.csv").display()
        );
    }
    println!(
        "{:>4} {:>9} {:>9} {:>8} {:>8} {:>7}  file",
        "", "J", "E (J)", "τ (N·m)", "extent", "μ min"
    );
    for (k, r) in rows.iter().enumerate() {
        println!(
            "{:>4} {:>9.5} {:>9.3} {:>8.3} {:>8.1} {:>7}  {}{}",
            k + 1,
            r.m.objective_j,
            r.energy_j,
            r.peak_torque_nm,
            r.m.extent_mm,
            r.m.min_transmission_deg.map_or("-".into(), |t| format!("{t:.1}°")),
            r.file.display(),
            if r.beats {
                "  (at least as good as D112 on every figure)"
            } else {
                ""
            }
        );
    }
    nothing_found(outcome)
}
