//! The atlas screen: every solvable leg of the 6- and 8-link atlas synthesised on a
//! study's gait and ranked, the best co-designed.
//!
//! The work is one unit per leg, and each unit's result depends only on the leg, the
//! study and the settings — never on which machine, shard or thread ran it — so a
//! screen split into shards and merged ranks exactly as one run does. Within a leg,
//! every assembly mode (configuration) with dimensions that assemble gets a short
//! synthesis; successive halving (Jamieson & Talwalkar, "Non-stochastic best arm
//! identification and hyperparameter optimization", AISTATS 2016) keeps the better half
//! and doubles its generations until one mode is left, so a leg's generations go mostly
//! to its best mode. Legs with a cut group run this J stage from several seeds. Every
//! leg whose best design passes (feasible, J no worse than the study's design's) is
//! co-designed with a fixed evaluation count under the same machine limits, and the
//! legs are ranked by their best machine: the least motor energy.

mod build;
mod codesign;
mod leg;
mod verify;

pub use build::{MachineFigures, MachineToBuild, Prototype, change_percent, measure};
pub use codesign::{FrontDesign, Machines, codesign_leg, machine_limits};
pub use leg::{leg_design, screen_leg};
pub use verify::verify_leg;

use crate::structure::atlas::describe::LegId;
use crate::structure::atlas::{AtlasError, assignments};
use serde::{Deserialize, Serialize};

/// Why a screen step failed.
#[derive(Debug, thiserror::Error)]
pub enum ScreenError {
    /// The atlas could not list or compile a leg.
    #[error(transparent)]
    Atlas(#[from] AtlasError),
    /// A setting is out of range (the message names it).
    #[error("screen setting: {0}")]
    Settings(String),
    /// The study cannot be screened (its figures or settings fail).
    #[error("the study: {0}")]
    Study(String),
    /// Cancelled before the leg finished (nothing of it is kept).
    #[error("cancelled")]
    Cancelled,
}

/// Generations multiply by this from one round of the halving to the next, and this
/// fraction of the modes goes on (1/2).
pub const ETA: usize = 2;

/// What a screen runs: the legs, and how hard each is tried. Every field enters the
/// result, so a resumed or merged screen must have the same settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScreenSettings {
    /// Links per chain of the legs screened (6, 8 or both).
    pub links: Vec<usize>,
    /// Only these legs (ids such as `8-123`), when not empty.
    pub only: Vec<String>,
    /// Base seed; each leg, mode and round derives its own from it.
    pub seed: u64,
    /// Random poses tried for dimensions that assemble over the whole cycle, per set of
    /// dyad branches: the modes of a leg's triad, four-loop and general groups share them.
    pub poses: usize,
    /// Population of each synthesis.
    pub population: usize,
    /// Generations of each mode's first synthesis; each later round of the halving
    /// runs [`ETA`] times as many.
    pub generations: usize,
    /// Constrained Gauss–Newton and Nelder–Mead polish evaluations at the end of a
    /// leg's last round.
    pub polish: usize,
    /// J stages (from unrelated seeds) of a leg with a cut group; its best is kept
    /// and the spread reported. A leg of dyads runs one.
    pub seeds: usize,
    /// The best machines given a project file in `survivors/` and a front plot in the
    /// report.
    pub survivors: usize,
    /// Population of each leg's co-design.
    pub codesign_population: usize,
    /// Generations of each leg's co-design.
    pub codesign_generations: usize,
    /// Largest J a co-designed machine may have (rad²), besides the study design's J.
    pub max_j: f64,
}

impl Default for ScreenSettings {
    fn default() -> Self {
        ScreenSettings {
            links: vec![6, 8],
            only: Vec::new(),
            seed: 1,
            poses: 2000,
            population: 32,
            generations: 40,
            polish: 1500,
            seeds: 3,
            survivors: 5,
            codesign_population: 48,
            codesign_generations: 300,
            max_j: 0.1,
        }
    }
}

impl ScreenSettings {
    /// Checks the ranges; the message names the setting.
    pub fn check(&self) -> Result<(), ScreenError> {
        let bad = |m: String| Err(ScreenError::Settings(m));
        if self.links.is_empty() || self.links.iter().any(|l| !matches!(l, 6 | 8 | 10)) {
            return bad(format!("links must be 6, 8 or 10, got {:?}", self.links));
        }
        let (lo, hi) = crate::synthesis::POPULATION;
        for (name, v) in [
            ("population", self.population),
            ("co-design population", self.codesign_population),
        ] {
            if !(lo.max(8)..=hi.min(10_000)).contains(&v) {
                return bad(format!("{name} must be {} to {}, got {v}", lo.max(8), hi.min(10_000)));
            }
        }
        for (name, v, min, max) in [
            ("generations", self.generations, 1, 100_000),
            ("co-design generations", self.codesign_generations, 0, 1_000_000),
            ("poses", self.poses, 1, 10_000_000),
            ("polish", self.polish, 0, 1_000_000),
            ("survivors", self.survivors, 0, 10_000),
            ("seeds", self.seeds, 1, 100),
        ] {
            if !(min..=max).contains(&v) {
                return bad(format!("{name} must be {min} to {max}, got {v}"));
            }
        }
        if !(self.max_j > 0.0 && self.max_j <= 1000.0) {
            return bad(format!(
                "max J must be above 0 and at most 1000 rad², got {}",
                self.max_j
            ));
        }
        Ok(())
    }

    /// The legs screened, in atlas order: every solvable leg of each link count (or
    /// the `only` ones, which must exist and be solvable).
    pub fn legs(&self) -> Result<Vec<LegId>, ScreenError> {
        self.check()?;
        let mut out = Vec::new();
        for &links in &self.links {
            for (index, a) in assignments(links)?.iter().enumerate() {
                if a.solvable() {
                    out.push(LegId { links, index });
                }
            }
        }
        if self.only.is_empty() {
            return Ok(out);
        }
        let mut chosen = Vec::new();
        for s in &self.only {
            let id: LegId = s.parse().map_err(ScreenError::Settings)?;
            if !self.links.contains(&id.links) {
                return Err(ScreenError::Settings(format!(
                    "leg {id} has {} links, not {:?}",
                    id.links, self.links
                )));
            }
            if !out.contains(&id) {
                return Err(ScreenError::Settings(format!(
                    "leg {id} is not a solvable leg of the atlas (see `exolink atlas --list --links {}`)",
                    id.links
                )));
            }
            if !chosen.contains(&id) {
                chosen.push(id);
            }
        }
        chosen.sort();
        Ok(chosen)
    }
}

/// A deterministic part of a screen: `k` of `n` (1-based) takes every leg whose place in
/// the plan is `k − 1` modulo `n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, 1 to `n`.
    pub k: usize,
    /// Shards in all.
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not a shard K/N with 1 ≤ K ≤ N ≤ 100000 (e.g. 2/8)");
        let (k, n) = s.trim().split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n || n > 100_000 {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Shard {
    /// The legs of `plan` this shard runs.
    pub fn pick(&self, plan: &[LegId]) -> Vec<LegId> {
        plan.iter()
            .enumerate()
            .filter(|(i, _)| i % self.n == self.k - 1)
            .map(|(_, &id)| id)
            .collect()
    }
}

pub use crate::rng::derive_seed;

/// One mode's standing after a round of the halving.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeStanding {
    /// The configuration code (one digit per group with several assembly modes).
    pub mode: String,
    /// Its best design meets every constraint.
    pub feasible: bool,
    /// Its best design's J (rad²); `None` when it does not close at every reference point.
    pub objective_j: Option<f64>,
}

/// One round of a leg's halving.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Round {
    /// Generations each mode ran this round.
    pub generations: usize,
    /// The modes that ran, best first.
    pub modes: Vec<ModeStanding>,
}

/// The engineering figures of a design (the study's mass model and speed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Figures {
    /// Motor energy per cycle (J), no springs.
    pub energy_j: f64,
    /// Peak |motor torque| (N·m).
    pub peak_torque_nm: f64,
    /// Worst transmission angle over every closing group and the cycle (deg; see
    /// [`crate::analysis::metrics::Metrics::min_transmission_deg`]); `None` for a leg
    /// that closes no loop.
    pub min_transmission_deg: Option<f64>,
    /// Bounding box of every joint over the cycle, width and height (mm).
    pub footprint_mm: [f64; 2],
    /// Moving mass (kg).
    pub mass_kg: f64,
}

impl Figures {
    /// The figures of a [`crate::analysis::metrics::Metrics`].
    pub fn of(m: &crate::analysis::metrics::Metrics) -> Figures {
        Figures {
            energy_j: m.energy_j,
            peak_torque_nm: m.peak_torque_nm,
            min_transmission_deg: m.min_transmission_deg,
            footprint_mm: m.footprint_mm,
            mass_kg: m.mass_kg,
        }
    }
}

/// The outcome of one of a cut-group leg's J stages.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedRun {
    /// The mode it ended with, when any assembled.
    pub mode: Option<String>,
    /// Its best design meets every constraint.
    pub feasible: bool,
    /// Its best design's J (rad²).
    pub objective_j: Option<f64>,
}

/// A leg's best design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegBest {
    /// Its configuration code.
    pub mode: String,
    /// It meets every constraint.
    pub feasible: bool,
    /// J (rad²), when it closes at every reference point.
    pub objective_j: Option<f64>,
    /// One value per parameter of the leg's linkage.
    pub values: Vec<f64>,
    /// Its figures, when the dynamics could be computed.
    pub figures: Option<Figures>,
    /// Why not, otherwise (or, when infeasible, what is violated).
    pub note: Option<String>,
}

/// What screening one leg found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegResult {
    /// The leg's id (`8-123`).
    pub id: String,
    /// Links per chain.
    pub links: usize,
    /// Its chain's index among the chains of that many links.
    pub chain: usize,
    /// The groups it needs beyond dyads, in words (`dyads only`, `a triad`, …).
    pub needs: String,
    /// Its groups' classes in solve order.
    pub groups: Vec<String>,
    /// Its assembly modes (configurations).
    pub modes: usize,
    /// The modes for which dimensions that assemble over the whole cycle were found.
    pub assembled: Vec<String>,
    /// The rounds of the halving (of the J stage that gave the best design).
    pub rounds: Vec<Round>,
    /// For a leg with a cut group: each J stage's outcome, in seed order (empty for a
    /// leg of dyads, which runs one).
    pub seed_runs: Vec<SeedRun>,
    /// Its best design, when any mode assembled.
    pub best: Option<LegBest>,
    /// Its co-designed machines, when its best design passed the J stage.
    pub machines: Option<Machines>,
    /// Why it has no machine, when it has none.
    pub machine_note: Option<String>,
    /// Evaluations of all its syntheses and its co-design.
    pub evaluations: u64,
    /// Seconds it took (varies with the machine; not part of the ranking, which
    /// leaves it out).
    #[serde(default)]
    pub seconds: f64,
}

impl LegResult {
    /// Its best machine, if it has one.
    pub fn machine(&self) -> Option<&FrontDesign> {
        self.machines.as_ref().and_then(Machines::best)
    }

    /// The ranking key: legs with a machine first, by its energy and then its peak
    /// torque; then the rest, feasible first, by J; ties by id.
    fn key(&self) -> (bool, f64, f64, bool, f64, LegId) {
        let b = self.best.as_ref();
        let m = self.machine();
        let id = self.id.parse().unwrap_or(LegId { links: 0, index: 0 });
        (
            m.is_none(),
            m.map_or(f64::INFINITY, |m| m.energy_j),
            m.map_or(f64::INFINITY, |m| m.peak_torque_nm),
            !b.is_some_and(|b| b.feasible),
            b.and_then(|b| b.objective_j).unwrap_or(f64::INFINITY),
            id,
        )
    }

    /// The spread of its J stages' J (rad²): least and largest among the stages that
    /// closed; `None` for a leg that ran one stage.
    pub fn seed_spread(&self) -> Option<(f64, f64)> {
        let js: Vec<f64> = self.seed_runs.iter().filter_map(|r| r.objective_j).collect();
        (self.seed_runs.len() > 1 && !js.is_empty()).then(|| {
            (
                js.iter().copied().fold(f64::INFINITY, f64::min),
                js.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        })
    }
}

/// The legs ranked by their best machines: least energy first, peak torque on ties;
/// then the legs without a machine, feasible first by J, then those with no
/// assembling mode; ties by id. A total order, so every run ranks the same legs alike.
pub fn rank(legs: &mut [LegResult]) {
    legs.sort_by(|a, b| {
        let (ka, kb) = (a.key(), b.key());
        (ka.0.cmp(&kb.0))
            .then(ka.1.total_cmp(&kb.1))
            .then(ka.2.total_cmp(&kb.2))
            .then(ka.3.cmp(&kb.3))
            .then(ka.4.total_cmp(&kb.4))
            .then(ka.5.cmp(&kb.5))
    });
}

/// The best leg of each class (its `needs`: dyads only, a triad, …) in a ranking, in
/// ranking order: the first leg of each class.
pub fn best_per_class(ranked: &[LegResult]) -> Vec<&LegResult> {
    let mut seen = std::collections::HashSet::new();
    ranked.iter().filter(|l| seen.insert(l.needs.as_str())).collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_is_every_solvable_leg_and_shards_partition_it() {
        let s = ScreenSettings::default();
        let plan = s.legs().unwrap();
        // The atlas census: 14 six-link legs and 346 eight-link legs, all solvable (58
        // of them by the general solver's six-link groups).
        let by = |n: usize| plan.iter().filter(|id| id.links == n).count();
        assert_eq!((by(6), by(8)), (14, 346));
        for n in [1, 2, 3, 7, 300, 400] {
            let mut all: Vec<LegId> = (1..=n).flat_map(|k| Shard { k, n }.pick(&plan)).collect();
            let sizes: Vec<usize> = (1..=n).map(|k| Shard { k, n }.pick(&plan).len()).collect();
            all.sort();
            assert_eq!(all, plan, "{n} shards cover the plan exactly once");
            assert!(
                sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1,
                "{n} shards: {sizes:?}"
            );
        }
    }

    #[test]
    fn shards_ids_and_settings_out_of_range_are_refused_by_name() {
        for bad in ["0/3", "4/3", "3", "a/b", "1/0", "1/1000000"] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!("2/8".parse::<Shard>().unwrap(), Shard { k: 2, n: 8 });
        let only = |ids: &[&str]| ScreenSettings {
            only: ids.iter().map(|s| s.to_string()).collect(),
            ..ScreenSettings::default()
        };
        assert_eq!(only(&["8-7", "6-3", "8-7"]).legs().unwrap().len(), 2);
        assert!(
            only(&["8-99999"])
                .legs()
                .unwrap_err()
                .to_string()
                .contains("not a solvable leg")
        );
        assert!(
            only(&["7-1"])
                .legs()
                .unwrap_err()
                .to_string()
                .contains("6-, 8- and 10-link")
        );
        for (s, word) in [
            (
                ScreenSettings {
                    generations: 0,
                    ..ScreenSettings::default()
                },
                "generations",
            ),
            (
                ScreenSettings {
                    population: 3,
                    ..ScreenSettings::default()
                },
                "population",
            ),
            (
                ScreenSettings {
                    max_j: f64::NAN,
                    ..ScreenSettings::default()
                },
                "max J",
            ),
            (
                ScreenSettings {
                    links: vec![7],
                    ..ScreenSettings::default()
                },
                "links",
            ),
        ] {
            let e = s.check().unwrap_err().to_string();
            assert!(e.contains(word), "{e}");
        }
    }

    #[test]
    fn derived_seeds_differ_between_parts_and_repeat_for_the_same_part() {
        let mut seen = std::collections::HashSet::new();
        for links in [6u64, 8] {
            for index in 0..400u64 {
                for mode in 0..24u64 {
                    assert!(seen.insert(derive_seed(1, &[links, index, mode])));
                }
            }
        }
        assert_eq!(derive_seed(3, &[8, 5]), derive_seed(3, &[8, 5]));
        assert_ne!(derive_seed(3, &[8, 5]), derive_seed(4, &[8, 5]));
    }
}
