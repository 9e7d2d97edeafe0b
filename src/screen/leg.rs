//! One leg screened: dimensions that assemble for each mode, then successive halving
//! over the modes.

use super::codesign::{Machines, codesign_leg};
use super::{ETA, Figures, LegBest, LegResult, ModeStanding, Round, ScreenError, ScreenSettings, SeedRun, derive_seed};
use crate::Design;
use crate::analysis::metrics::Metrics;
use crate::structure::atlas::describe::{self, LegId};
use crate::structure::atlas::{Assignment, AtlasError};
use crate::study::Document;
use crate::synthesis::{Outcome, Problem, ProblemSettings, Settings, run};
use std::sync::atomic::{AtomicBool, Ordering};

/// Leg `id`'s linkage in configuration `mode`, with its atlas assignment.
fn leg_linkage(id: LegId, mode: &str) -> Result<(crate::Linkage, Assignment), ScreenError> {
    let (g, a) = describe::leg(id)?;
    let compile_error = |message: String| AtlasError::Compile {
        id: id.to_string(),
        message,
    };
    let lk = crate::structure::atlas::compile::compile(&g, &a).map_err(|e| compile_error(e.to_string()))?;
    let lk = if mode.is_empty() {
        lk
    } else {
        lk.with_configuration(mode).map_err(|e| compile_error(e.to_string()))?
    };
    Ok((lk, a))
}

/// The design of leg `id` in configuration `mode` with `values`, named for the screen.
pub fn leg_design(id: LegId, mode: &str, values: Vec<f64>) -> Result<Design, ScreenError> {
    let (lk, a) = leg_linkage(id, mode)?;
    let description = format!(
        "atlas leg {id} (chain {} of the {}-link chains, {}), configuration {mode}, from an atlas screen",
        a.chain,
        id.links,
        a.needs()
    );
    Design::new(
        &format!("atlas leg {id} mode {mode}"),
        &format!("atlas{id}"),
        &description,
        lk,
        values,
    )
    .map_err(|e| {
        ScreenError::Atlas(AtlasError::Compile {
            id: id.to_string(),
            message: e.to_string(),
        })
    })
}

/// The study's synthesis constraints for a leg: with its thigh length, and only the
/// fixed parameters the leg has.
pub(super) fn limits(doc: &Document, design: &Design) -> ProblemSettings {
    let mut p = doc.procedure_settings().problem;
    p.fixed.retain(|(n, _)| design.linkage.param_id(n).is_some());
    p
}

/// The geometric limits every stage of a screen holds a leg to, the same for every leg
/// and group: the study's constraints ([`limits`]: transmission of every Assur group,
/// hole spacing, link bounds) and a footprint within the reference's own (the study's
/// design weighed as every candidate is), so that a design the J stage passes is one
/// the machine limits admit.
pub(super) fn screen_limits(doc: &Document, design: &Design, reference: &Metrics) -> ProblemSettings {
    let mut p = limits(doc, design);
    let [w, h] = reference.footprint_mm;
    p.max_footprint_mm = Some(p.max_footprint_mm.map_or((w, h), |(a, b)| (a.min(w), b.min(h))));
    p
}

/// One mode in the halving: its problem and its best so far.
struct Contender {
    mode: String,
    problem: Problem,
    values: Vec<f64>,
    feasible: bool,
    objective_j: Option<f64>,
}

impl Contender {
    fn standing(&self) -> ModeStanding {
        ModeStanding {
            mode: self.mode.clone(),
            feasible: self.feasible,
            objective_j: self.objective_j,
        }
    }

    /// Feasible first, then by J (a mode that does not close last), then by mode.
    fn cmp(&self, o: &Contender) -> std::cmp::Ordering {
        let j = |c: &Contender| c.objective_j.unwrap_or(f64::INFINITY);
        (!self.feasible)
            .cmp(&!o.feasible)
            .then(j(self).total_cmp(&j(o)))
            .then(self.mode.cmp(&o.mode))
    }
}

/// Screens leg `id` on `doc`'s gait under its constraints, then co-designs its machines.
/// The J stage: every mode with dimensions that assemble gets `settings.generations`,
/// the better half [`ETA`] times as many, and so on until one is left, which gets the
/// last round and the polish — once for a leg of dyads, [`ScreenSettings::seeds`]
/// times from unrelated seeds for a leg with a cut group (triad or four-loop), whose
/// random start finds assembling dimensions less reliably. A leg whose best design is
/// feasible with J no worse than the study's design's is co-designed
/// ([`codesign_leg`](super::codesign::codesign_leg)).
pub fn screen_leg(
    id: LegId,
    doc: &Document,
    s: &ScreenSettings,
    cancel: &AtomicBool,
) -> Result<LegResult, ScreenError> {
    let start = std::time::Instant::now();
    let (lk, a) = leg_linkage(id, "")?;
    let reference = doc
        .candidate_metrics()
        .map_err(|e| ScreenError::Study(format!("the study's design: {e}")))?;
    let cut = a.groups.iter().any(|g| !g.class.closed_form());
    let runs = if cut { s.seeds } else { 1 };
    let mut seed_runs = Vec::new();
    let mut chosen: Option<(Contender, Vec<Round>, Vec<String>)> = None;
    let mut evaluations = 0;
    for k in 0..runs {
        let (winner, rounds, assembled, evals) =
            j_stage(id, &lk, stage_seed(s.seed, id, k), doc, &reference, s, cancel)?;
        evaluations += evals;
        seed_runs.push(SeedRun {
            mode: winner.as_ref().map(|c| c.mode.clone()),
            feasible: winner.as_ref().is_some_and(|c| c.feasible),
            objective_j: winner.as_ref().and_then(|c| c.objective_j),
        });
        let better = match (&winner, &chosen) {
            (Some(w), Some((c, ..))) => w.cmp(c).is_lt(),
            (Some(_), None) => true,
            (None, _) => false,
        };
        if better {
            chosen = winner.map(|w| (w, rounds, assembled));
        }
    }
    let (best, rounds, assembled) = match chosen {
        Some((c, rounds, assembled)) => (Some(c), rounds, assembled),
        None => (None, Vec::new(), Vec::new()),
    };
    let best = best.map(|c| best_of(id, c, doc));
    let (machines, machine_note) = machines_of(id, best.as_ref(), doc, &reference, s, cancel)?;
    evaluations += machines.as_ref().map_or(0, |m| m.evaluations);
    Ok(LegResult {
        id: id.to_string(),
        links: id.links,
        chain: a.chain,
        needs: a.needs(),
        groups: a.groups.iter().map(|x| x.class.name()).collect(),
        modes: lk.configurations().len(),
        assembled,
        rounds,
        seed_runs: if cut { seed_runs } else { Vec::new() },
        best,
        machines,
        machine_note,
        evaluations,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The seed of a leg's `k`-th J stage: the first is the one a single-seed screen uses.
fn stage_seed(base: u64, id: LegId, k: usize) -> u64 {
    let leg = [id.links as u64, id.index as u64];
    if k == 0 {
        derive_seed(base, &leg)
    } else {
        derive_seed(base, &[leg[0], leg[1], u64::MAX - k as u64])
    }
}

/// What a J stage gives: its last mode standing, the rounds, the modes that assembled
/// and the evaluations.
type Stage = (Option<Contender>, Vec<Round>, Vec<String>, u64);

/// One J stage of leg `id` (linkage `lk`) from `leg_seed`.
fn j_stage(
    id: LegId,
    lk: &crate::Linkage,
    leg_seed: u64,
    doc: &Document,
    reference: &Metrics,
    s: &ScreenSettings,
    cancel: &AtomicBool,
) -> Result<Stage, ScreenError> {
    let modes = lk.configurations();
    let linkages = modes
        .iter()
        .map(|m| leg_linkage(id, m).map(|x| x.0))
        .collect::<Result<Vec<_>, _>>()?;
    let values = crate::structure::find_assembling_values_each(&linkages, leg_seed, (s.poses, 360, 1.0), cancel);
    if cancel.load(Ordering::Relaxed) {
        return Err(ScreenError::Cancelled);
    }
    let mut alive = Vec::new();
    for (mode, v) in modes.iter().zip(values) {
        if let Some(v) = v {
            alive.push(contender(id, mode, v, doc, reference)?);
        }
    }
    let assembled: Vec<String> = alive.iter().map(|c| c.mode.clone()).collect();
    let (rounds, evaluations) = halve(&mut alive, leg_seed, s, cancel)?;
    Ok((alive.into_iter().next(), rounds, assembled, evaluations))
}

/// The leg's machines when its best design passes the J stage (feasible, J no worse
/// than the reference's), otherwise why it was not co-designed.
fn machines_of(
    id: LegId,
    best: Option<&LegBest>,
    doc: &Document,
    reference: &Metrics,
    s: &ScreenSettings,
    cancel: &AtomicBool,
) -> Result<(Option<Machines>, Option<String>), ScreenError> {
    let Some(b) = best else {
        return Ok((None, Some("no mode assembled".into())));
    };
    let limit = s.max_j.min(reference.objective_j);
    match b.objective_j {
        _ if !b.feasible => Ok((None, Some("its best design breaks a limit".into()))),
        Some(j) if j <= limit => {
            let design = leg_design(id, &b.mode, b.values.clone())?;
            let seed = derive_seed(s.seed, &[id.links as u64, id.index as u64, u64::MAX]);
            let m = codesign_leg(&design, seed, doc, reference, s, cancel)?;
            let note = m.best.is_none().then(|| {
                format!(
                    "no machine met the limits ({})",
                    m.diagnosis.as_deref().unwrap_or("none feasible")
                )
            });
            Ok((Some(m), note))
        }
        j => Ok((
            None,
            Some(format!(
                "J {} above the reference's {limit:.5} rad²",
                j.map_or("undefined".into(), |j| format!("{j:.5}"))
            )),
        )),
    }
}

/// Mode `mode` of leg `id` with dimensions `values` that assemble, ready to
/// synthesise.
fn contender(
    id: LegId,
    mode: &str,
    values: Vec<f64>,
    doc: &Document,
    reference: &Metrics,
) -> Result<Contender, ScreenError> {
    let design = leg_design(id, mode, values.clone())?;
    let problem = Problem::new(&design, &doc.gait.gait, screen_limits(doc, &design, reference))
        .map_err(|e| ScreenError::Study(format!("leg {id} mode {mode}: {e}")))?;
    Ok(Contender {
        mode: mode.to_string(),
        problem,
        values,
        feasible: false,
        objective_j: None,
    })
}

/// Successive halving over `alive`, which ends holding the one mode left (or none).
/// Returns the rounds and the evaluations made.
fn halve(
    alive: &mut Vec<Contender>,
    leg_seed: u64,
    s: &ScreenSettings,
    cancel: &AtomicBool,
) -> Result<(Vec<Round>, u64), ScreenError> {
    let mut rounds = Vec::new();
    let mut evaluations = 0;
    let mut generations = s.generations;
    while !alive.is_empty() {
        let last = alive.len() == 1;
        for c in alive.iter_mut() {
            let settings = Settings {
                population: s.population,
                generations: Some(generations),
                budget: None,
                seed: derive_seed(leg_seed, &[rounds.len() as u64 + 1, c.mode_number()]),
                polish_evaluations: if last { s.polish } else { 0 },
                hints: names_and_values(&c.problem, &c.values),
                ..Settings::default()
            };
            let out = run(&c.problem, &settings, cancel, |_, _| {});
            if cancel.load(Ordering::Relaxed) {
                return Err(ScreenError::Cancelled);
            }
            evaluations += out.evaluations;
            c.take(&out);
        }
        alive.sort_by(Contender::cmp);
        rounds.push(Round {
            generations,
            modes: alive.iter().map(Contender::standing).collect(),
        });
        if last {
            break;
        }
        alive.truncate(alive.len().div_ceil(ETA));
        generations = generations.saturating_mul(ETA);
    }
    Ok((rounds, evaluations))
}

impl Contender {
    /// The mode code read as a number, for seeds (`"12"` → 12).
    fn mode_number(&self) -> u64 {
        self.mode
            .bytes()
            .fold(0u64, |n, b| n.wrapping_mul(37).wrapping_add(u64::from(b)))
    }

    /// Keeps a round's outcome when it is at least as good as what the mode had (the
    /// hints put the old best into the population, so it normally is).
    fn take(&mut self, out: &Outcome) {
        let j = Some(out.best.fitness.j).filter(|j| j.is_finite());
        let better = match (out.feasible, self.feasible) {
            (true, false) => true,
            (false, true) => false,
            _ => self.objective_j.is_none() || j.is_some_and(|j| j <= self.objective_j.unwrap_or(f64::INFINITY)),
        };
        if better {
            self.values.clone_from(&out.best.values);
            self.feasible = out.feasible;
            self.objective_j = j;
        }
    }
}

/// Every parameter's name with its value in `values`: the hints that start a
/// synthesis from a mode's best so far.
fn names_and_values(problem: &Problem, values: &[f64]) -> Vec<(String, f64)> {
    problem
        .linkage
        .params
        .iter()
        .zip(values)
        .map(|(p, &v)| (p.name.clone(), v))
        .collect()
}

/// The leg's best design with its figures under the study's mass model.
fn best_of(id: LegId, c: Contender, doc: &Document) -> LegBest {
    let figures = leg_design(id, &c.mode, c.values.clone())
        .map_err(|e| e.to_string())
        .and_then(|d| {
            let mass = crate::study::mass_model(&d, &doc.subject, &doc.settings.hardware)?;
            crate::analysis::metrics::metrics(&d, &doc.gait.gait, &mass, doc.settings.speed_fraction)
        });
    let diagnosis = (!c.feasible).then(|| crate::synthesis::diagnose(&c.problem, &c.values));
    let (figures, note) = match figures {
        Ok(m) => (Some(Figures::of(&m)), diagnosis),
        Err(e) => (
            None,
            Some(diagnosis.map_or(e.clone(), |d| format!("{d}; figures: {e}"))),
        ),
    };
    LegBest {
        mode: c.mode,
        feasible: c.feasible,
        objective_j: c.objective_j,
        values: c.values,
        figures,
        note,
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::analysis::evaluate::{Evaluator, Scratch};

    #[test]
    fn a_legs_halving_keeps_its_best_mode_and_the_design_closes_over_the_cycle() {
        let doc = Document::new(Design::thesis());
        let s = ScreenSettings {
            generations: 3,
            population: 8,
            poses: 300,
            polish: 40,
            ..ScreenSettings::default()
        };
        let id = LegId { links: 6, index: 6 };
        let never = AtomicBool::new(false);
        let r = screen_leg(id, &doc, &s, &never).unwrap();
        assert_eq!(r.modes, 4);
        // 4 modes, then the better 2 with twice the generations, then 1 with four times.
        let shape: Vec<(usize, usize)> = r.rounds.iter().map(|x| (x.modes.len(), x.generations)).collect();
        assert_eq!(
            shape,
            [(r.assembled.len(), 3), (r.assembled.len().div_ceil(2), 6), (1, 12)][..r.rounds.len()]
        );
        let best = r.best.as_ref().unwrap();
        let last = &r.rounds.last().unwrap().modes[0];
        assert_eq!(
            (best.mode.as_str(), best.objective_j),
            (last.mode.as_str(), last.objective_j)
        );
        // Each round ran on the best modes of the round before, so the winner is no
        // worse than any feasible mode of the first round.
        if best.feasible {
            let first_best = r.rounds[0]
                .modes
                .iter()
                .filter(|m| m.feasible)
                .filter_map(|m| m.objective_j)
                .fold(f64::INFINITY, f64::min);
            assert!(best.objective_j.unwrap() <= first_best, "{r:?}");
        }
        // Loop closure: every link keeps its joint distances at every crank position.
        let d = leg_design(id, &best.mode, best.values.clone()).unwrap();
        let p = d.prepare();
        assert!(crate::linkage::sweep::closes_at_every(&p, 360));
        let pose0 = p.pose_at_phase(0.0).unwrap();
        for k in 1..60 {
            let pose = p.pose_at_phase(k as f64 / 60.0).unwrap();
            for l in &d.linkage.links {
                for (i, &a) in l.joints.iter().enumerate() {
                    for &b in &l.joints[i + 1..] {
                        let (d0, dk) = ((pose0[a] - pose0[b]).norm(), (pose[a] - pose[b]).norm());
                        assert!((d0 - dk).abs() < 1e-7 * (1.0 + d0), "link {} {d0} vs {dk}", l.name);
                    }
                }
            }
        }
        // The J and figures reported are those the design has.
        let ev = Evaluator::new(&doc.gait.gait, &d.linkage).unwrap();
        let j = ev.objective(&p, &mut Scratch::new(&d.linkage)).unwrap();
        assert!((j - best.objective_j.unwrap()).abs() <= 1e-12 * j.max(1.0));
        let mass = crate::study::mass_model(&d, &doc.subject, &doc.settings.hardware).unwrap();
        let m = crate::analysis::metrics::metrics(&d, &doc.gait.gait, &mass, doc.settings.speed_fraction).unwrap();
        assert_eq!(best.figures.as_ref(), Some(&Figures::of(&m)));
        // The same leg, settings and seed give the same result.
        let again = screen_leg(id, &doc, &s, &never).unwrap();
        assert_eq!(LegResult { seconds: 0.0, ..again }, LegResult { seconds: 0.0, ..r });
    }

    #[test]
    fn a_cancelled_leg_returns_cancelled_and_keeps_nothing() {
        let doc = Document::new(Design::thesis());
        let cancel = AtomicBool::new(true);
        let r = screen_leg(LegId { links: 6, index: 6 }, &doc, &ScreenSettings::default(), &cancel);
        assert!(matches!(r, Err(ScreenError::Cancelled)), "{r:?}");
    }
}
