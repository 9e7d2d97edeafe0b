//! The one place a study becomes run settings — the synthesis constraints and
//! optimiser settings, the co-design problem and its run settings — and the figures of
//! its design. The command line (whose flags then override) and the app both start
//! from these.

use super::{Document, StudySettings};
use crate::analysis::metrics::{self, Metrics};
use crate::synthesis::pareto::{CoDesign, CoDesignRequest, GaitLoad, ParetoSettings};
use crate::synthesis::procedure::ProcedureSettings;
use crate::synthesis::{ProblemSettings, Settings};

impl StudySettings {
    /// The synthesis constraints the study sets (ξ, largest link, transmission and hole
    /// limits),
    /// the rest at their defaults: what the app's synthesis runs under and what the
    /// command line takes as the defaults of its flags.
    pub fn problem_settings(&self) -> ProblemSettings {
        ProblemSettings {
            xi_mm: self.xi_mm,
            max_link_mm: (self.synthesis.max_link_mm > 0.0).then_some(self.synthesis.max_link_mm),
            min_transmission_deg: (self.min_transmission_deg > 0.0).then_some(self.min_transmission_deg),
            min_hole_distance_mm: self.hole_limit.then(|| self.hardware.min_hole_distance_mm()),
            ..ProblemSettings::default()
        }
    }

    /// The optimiser settings of a synthesis of this study: its method, seed and
    /// budget, the rest at their defaults.
    pub fn synthesis_settings(&self) -> Settings {
        let s = &self.synthesis;
        Settings {
            method: s.method,
            budget: Some(std::time::Duration::from_secs_f64(s.budget_s)),
            seed: s.seed,
            ..Settings::default()
        }
    }

    /// The run settings of a co-design of this study (its seed, and its evaluation
    /// limit or else its time budget; the default population and archive), starting
    /// from `starts`; a run that must dominate a reference gets no tracking starts (the
    /// energy-hungry tracking designs mislead it). The command line's `--budget`,
    /// `--generations` and `--evaluations` override these.
    pub fn pareto_settings(&self, dominate: bool, starts: Vec<Vec<f64>>) -> ParetoSettings {
        let d = ParetoSettings::default();
        let evaluations = (self.synthesis.codesign_evaluations > 0).then_some(self.synthesis.codesign_evaluations);
        ParetoSettings {
            seed: self.synthesis.seed,
            evaluations,
            budget: evaluations
                .is_none()
                .then(|| std::time::Duration::from_secs_f64(self.synthesis.budget_s)),
            starts,
            tracking_starts: if dominate { 0 } else { d.tracking_starts },
            ..d
        }
    }
}

impl Document {
    /// What design figures `m` leave short of this study's engineering limits: the
    /// transmission limit's line (e.g. `transmission 27.6° in D–E–G is under the 30°
    /// limit`) and the hole limit's, each `None` where met or not set.
    pub fn short_of_limits(&self, m: &Metrics) -> [Option<String>; 2] {
        let limits = self.settings.problem_settings();
        let mut out = [None, None];
        if let Some(mu) = limits.min_transmission_deg
            && let Some(t) = m.min_transmission_deg
            && t < mu
        {
            out[0] = Some(format!(
                "transmission {t:.1}° in {} is under the {}° limit",
                m.worst_group,
                crate::text::num(mu)
            ));
        }
        if let Some(d) = limits.min_hole_distance_mm
            && m.closest_holes_mm < d
        {
            out[1] = Some(format!(
                "holes {} are {:.1} mm apart, under the {} mm the hardware needs",
                m.closest_holes,
                m.closest_holes_mm,
                crate::text::num(d)
            ));
        }
        out
    }

    /// D112's figures for this study's gait, subject, hardware and speed (in the
    /// candidates' mass model, and with Table 7.2's prototype masses beside it), when
    /// its design is of D112's type.
    pub fn thesis_reference(&self) -> Option<metrics::ThesisReference> {
        self.design
            .linkage
            .same_structure(&crate::Design::thesis().linkage)
            .ok()?;
        metrics::thesis_reference(
            &self.gait.gait,
            &self.subject.subject(),
            &self.settings.hardware,
            self.settings.speed_fraction,
        )
        .ok()
    }

    /// D112's figures to set beside the study's own design's [`Document::metrics`]: in
    /// the mass model that design is weighed in — Table 7.2 where the study's design is
    /// D112 itself with the thesis's masses ([`crate::study::mass_model`]), else the
    /// material model with the study's subject — so that like is compared with like.
    pub fn reference_for_design(&self) -> Option<Metrics> {
        let r = self.thesis_reference()?;
        Some(if super::uses_table_7_2(&self.design, &self.subject) {
            r.table_7_2
        } else {
            r.same_model
        })
    }

    /// The co-design of this study's design type for its gait set (its own gait alone
    /// where it has no set): each gait at its own speed and subject
    /// ([`Document::gait_load`]), its adjustable parameters and set objective, the
    /// request's limits and the study's hardware.
    pub fn codesign(&self, req: CoDesignRequest) -> Result<CoDesign, String> {
        if self.gait_set.is_single() {
            return self.codesign_of(&self.design, req);
        }
        let set = self.gait_set_cases();
        let loads = set
            .cases
            .iter()
            .map(|case| {
                let (speed_fraction, subject) = self.gait_load(case);
                GaitLoad {
                    subject,
                    speed_fraction,
                }
            })
            .collect();
        let limits = ProblemSettings {
            adjustable: self.gait_set.adjustable.clone(),
            set_objective: self.gait_set.objective,
            ..req.limits
        };
        let mut co = CoDesign::for_set(&self.design, &set, loads, CoDesignRequest { limits, ..req })?;
        co.hardware = self.settings.hardware.clone();
        Ok(co)
    }

    /// The co-design of `design`'s type (another than the study's, e.g. a screened
    /// leg) for this study's own gait, subject, hardware and speed (not its gait set,
    /// whose adjustable parameters are the study design's).
    pub fn codesign_of(&self, design: &crate::Design, req: CoDesignRequest) -> Result<CoDesign, String> {
        let mut co = CoDesign::new(
            design,
            &self.gait.gait,
            self.subject.subject(),
            self.settings.speed_fraction,
            req,
        )?;
        co.hardware = self.settings.hardware.clone();
        Ok(co)
    }

    /// The settings of the thesis's design procedure for this study: its constraints,
    /// its design's thigh length, its gait set's objective and its seed, the budgets and candidates at their
    /// defaults.
    pub fn procedure_settings(&self) -> ProcedureSettings {
        let thigh = self.design.linkage.thigh_param().map(|i| self.design.values[i]);
        ProcedureSettings {
            problem: ProblemSettings {
                thigh_mm: thigh,
                set_objective: self.gait_set.objective,
                ..self.settings.problem_settings()
            },
            seed: self.settings.synthesis.seed,
            ..ProcedureSettings::default()
        }
    }

    /// The engineering figures of this study's design: its gait, mass model and speed.
    pub fn metrics(&self) -> Result<Metrics, String> {
        let mass = self.mass_model()?;
        metrics::metrics(&self.design, &self.gait.gait, &mass, self.settings.speed_fraction)
    }

    /// This study's design's figures weighed as every candidate of its co-design and
    /// screen is: links from their dimensions ([`crate::dynamics::MassModel::of_material`])
    /// with the study's hardware and subject — never Table 7.2, which only the thesis
    /// design at its own dimensions can have — at the study's gait and speed.
    pub fn candidate_metrics(&self) -> Result<Metrics, String> {
        let mass = super::material_model(&self.design, &self.subject, &self.settings.hardware)?;
        metrics::metrics(&self.design, &self.gait.gait, &mass, self.settings.speed_fraction)
    }

    /// Motor energy per cycle (J) and peak |torque| (N·m) with the study's enabled
    /// springs ([`metrics::with_springs`]); `None` when no spring is enabled.
    pub fn metrics_with_springs(&self) -> Result<Option<(f64, f64)>, String> {
        let mass = self.mass_model()?;
        metrics::with_springs(&self.design, &mass, self.settings.speed_fraction, &self.springs())
    }
}
