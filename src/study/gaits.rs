//! A study's design measured over a gait set: each gait's own settings (its phase
//! offset and the adjustable parameters, fitted with the shared dimensions held), J,
//! and the dynamics at that gait's own speed with its subject's mass.

use super::{Document, mass_model};
use crate::analysis::metrics;
use crate::dynamics::NORMAL_CYCLE_S;
use crate::dynamics::Subject;
use crate::gait::set::{GaitCase, GaitSet};
use crate::synthesis::{Adjustable, CaseOutcome, fit_gait};
use serde::Serialize;

/// One gait's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GaitFigures {
    /// The gait.
    pub name: String,
    /// J (rad²) at this gait's settings.
    pub objective_j: f64,
    /// Whether every constraint of the study holds at these settings.
    pub feasible: bool,
    /// The study's constraint violation at these settings (mm-equivalent; 0 when
    /// feasible). A design synthesised on its constraints can show a trace here: its
    /// whole-revolution check samples from this gait's own crank start.
    pub violation: f64,
    /// The per-gait parameters' values (name, value in its unit: mm or rad).
    pub settings: Vec<(String, f64)>,
    /// The machine's full parameter vector for this gait.
    pub values: Vec<f64>,
    /// The device's speed for this gait (fraction of normal walking): the study's speed
    /// scaled by the normal cycle over this gait's cycle.
    pub speed_fraction: f64,
    /// This gait's cycle at full speed (s).
    pub cycle_s: f64,
    /// Motor energy per cycle (J) and peak |torque| (N·m), no springs; `None` with
    /// the reason where the dynamics cannot be computed.
    pub energy_j: Option<f64>,
    /// Peak |motor torque| (N·m).
    pub peak_torque_nm: Option<f64>,
    /// Why there are no dynamics, if there are none.
    pub dynamics_error: Option<String>,
    /// Every figure of the machine at this gait's settings and speed (as `analyze`
    /// gives them for one gait), where its dynamics can be computed.
    #[serde(skip)]
    pub metrics: Option<metrics::Metrics>,
}

/// A design over a gait set: every gait's figures, and the worst and weighted mean.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SetReport {
    /// Per gait, in the set's order.
    pub gaits: Vec<GaitFigures>,
    /// The worst J.
    pub worst_j: f64,
    /// The weighted mean J.
    pub mean_j: f64,
    /// The median J.
    pub median_j: f64,
    /// The most energy per cycle of any gait (J).
    pub worst_energy_j: Option<f64>,
    /// The weighted mean energy per cycle (J).
    pub mean_energy_j: Option<f64>,
    /// The highest peak torque of any gait (N·m).
    pub worst_peak_torque_nm: Option<f64>,
    /// The weighted mean peak torque (N·m).
    pub mean_peak_torque_nm: Option<f64>,
}

impl Document {
    /// This study's design over `set`, each gait at its own settings of the crank's
    /// start and `adjustable` (fitted, shared dimensions held), its own speed and its
    /// subject's body mass (the study's subject where the gait has none).
    pub fn measure_set(&self, set: &GaitSet, adjustable: &[Adjustable]) -> Result<SetReport, String> {
        set.check().map_err(|e| e.to_string())?;
        let settings = crate::synthesis::ProblemSettings {
            adjustable: adjustable.to_vec(),
            ..self.settings.problem_settings()
        };
        let mut fits = Vec::with_capacity(set.cases.len());
        for case in &set.cases {
            let mut design = self.design.clone();
            if let (Some(t), Some(i)) = (case.subject.thigh_mm, design.linkage.thigh_param()) {
                design.values[i] = t;
            }
            fits.push(fit_gait(&design, case, &settings).map_err(|e| format!("gait `{}`: {e}", case.name))?);
        }
        Ok(self.measure_set_at(set, fits))
    }

    /// This study's machine over `set` at given settings, `fits[k]` gait k's (its full
    /// parameter vector, J, violation and settings, e.g. a co-design's
    /// [`crate::synthesis::Problem::case_outcomes`]): each gait's dynamics at its own
    /// speed with its subject's mass ([`Document::gait_load`]).
    pub fn measure_set_at(&self, set: &GaitSet, fits: Vec<CaseOutcome>) -> SetReport {
        let gaits = set
            .cases
            .iter()
            .zip(fits)
            .map(|(case, fit)| {
                let design = crate::Design {
                    values: fit.values.clone(),
                    ..self.design.clone()
                };
                let (speed, _) = self.gait_load(case);
                let dynamics = self
                    .gait_mass(&design, case)
                    .and_then(|mass| metrics::metrics(&design, &case.gait, &mass, speed));
                GaitFigures {
                    name: case.name.clone(),
                    objective_j: fit.j,
                    feasible: fit.violation == 0.0,
                    violation: fit.violation,
                    settings: fit.settings,
                    values: fit.values,
                    speed_fraction: speed,
                    cycle_s: case.cycle_s.unwrap_or(NORMAL_CYCLE_S),
                    energy_j: dynamics.as_ref().ok().map(|m| m.energy_j),
                    peak_torque_nm: dynamics.as_ref().ok().map(|m| m.peak_torque_nm),
                    metrics: dynamics.as_ref().ok().cloned(),
                    dynamics_error: dynamics.err(),
                }
            })
            .collect();
        SetReport::of(gaits, &set.normalised_weights())
    }

    /// How fast the machine runs for `case` and who wears it: the study's speed scaled
    /// by the normal cycle over the gait's own (fraction of normal walking), and the
    /// gait's subject — its body mass (de Leva segments) and shank length where given,
    /// else the study's subject's.
    pub fn gait_load(&self, case: &GaitCase) -> (f64, Subject) {
        let speed = self.settings.speed_fraction * NORMAL_CYCLE_S / case.cycle_s.unwrap_or(NORMAL_CYCLE_S);
        let mut subject = case
            .subject
            .body_mass_kg
            .map_or_else(|| self.subject.subject(), Subject::of_body_mass);
        if let Some(mm) = case.subject.shank_mm {
            subject.shank_length_m = 1e-3 * mm;
        }
        (speed, subject)
    }

    /// The mass model of `design` worn for `case`: the study's ([`mass_model`], Table
    /// 7.2 where it applies) when the gait names no subject of its own, else links from
    /// their dimensions carrying the gait's subject ([`Document::gait_load`]).
    fn gait_mass(&self, design: &crate::Design, case: &GaitCase) -> Result<crate::dynamics::MassModel, String> {
        let own = &case.subject;
        if own.body_mass_kg.is_none() && own.shank_mm.is_none() {
            return mass_model(design, &self.subject, &self.settings.hardware);
        }
        let (_, subject) = self.gait_load(case);
        let p = design.linkage.prepare(&design.values).map_err(|e| e.to_string())?;
        crate::dynamics::MassModel::of_material(
            &design.linkage,
            &p,
            &crate::dynamics::LinkMaterial::default(),
            &self.settings.hardware,
            Some(&subject),
        )
        .map_err(|e| e.to_string())
    }
}

/// Each gait's name and the machine's full parameter vector at its settings.
pub type GaitValues = Vec<(String, Vec<f64>)>;

impl Document {
    /// This study's design's figures as a co-design of the study ranks designs: over
    /// its gait set, each gait's settings fitted ([`Document::measure_set`]) and the
    /// figures combined by the set's objective ([`SetReport::combined`]); for one gait,
    /// its figures weighed as the candidates are ([`Document::candidate_metrics`]).
    pub fn codesign_figures(&self) -> Result<metrics::Metrics, String> {
        self.codesign_reference().map(|r| r.0)
    }

    /// [`Document::codesign_figures`] and, over a gait set, each gait's fitted settings
    /// (its name and full parameter vector), from which a co-design of the study starts
    /// ([`crate::synthesis::Problem::genes_of_gaits`]); none for one gait.
    pub fn codesign_reference(&self) -> Result<(metrics::Metrics, GaitValues), String> {
        if self.gait_set.is_single() {
            return Ok((self.candidate_metrics()?, Vec::new()));
        }
        let r = self.measure_set(&self.gait_set_cases(), &self.gait_set.adjustable)?;
        let m = r
            .combined(self.gait_set.objective)
            .ok_or("its dynamics cannot be computed for every gait of the set")?;
        Ok((m, r.gaits.into_iter().map(|g| (g.name, g.values)).collect()))
    }
}

impl SetReport {
    /// The set's figures as one machine's: J, energy and peak torque combined by
    /// `objective` (the worst, or the weighted mean), the footprint and extent the
    /// largest and the transmission angle and hole distance the smallest over the
    /// gaits, the mass the first gait's; `None` where a gait's dynamics are undefined.
    pub fn combined(&self, objective: crate::synthesis::SetObjective) -> Option<metrics::Metrics> {
        use crate::synthesis::SetObjective::{Mean, Worst};
        let all: Vec<&metrics::Metrics> = self.gaits.iter().map(|g| g.metrics.as_ref()).collect::<Option<_>>()?;
        let mut m = (*all.first()?).clone();
        (m.objective_j, m.energy_j, m.peak_torque_nm) = match objective {
            Worst => (self.worst_j, self.worst_energy_j?, self.worst_peak_torque_nm?),
            Mean => (self.mean_j, self.mean_energy_j?, self.mean_peak_torque_nm?),
        };
        for g in &all[1..] {
            m.footprint_mm = [0, 1].map(|i| m.footprint_mm[i].max(g.footprint_mm[i]));
            m.extent_mm = m.extent_mm.max(g.extent_mm);
            if let Some(t) = g.min_transmission_deg
                && m.min_transmission_deg.is_none_or(|w| t < w)
            {
                m.min_transmission_deg = Some(t);
                m.worst_group.clone_from(&g.worst_group);
            }
            if g.closest_holes_mm < m.closest_holes_mm {
                m.closest_holes_mm = g.closest_holes_mm;
                m.closest_holes.clone_from(&g.closest_holes);
            }
        }
        Some(m)
    }

    /// The summary of per-gait figures with normalised `weights`.
    fn of(gaits: Vec<GaitFigures>, weights: &[f64]) -> SetReport {
        let worst = |v: Vec<Option<f64>>| -> Option<f64> {
            v.into_iter()
                .collect::<Option<Vec<f64>>>()
                .map(|v| v.into_iter().fold(f64::NEG_INFINITY, f64::max))
        };
        let mean = |v: Vec<Option<f64>>| -> Option<f64> {
            v.into_iter()
                .zip(weights)
                .map(|(x, w)| x.map(|x| x * w))
                .sum::<Option<f64>>()
        };
        let js: Vec<f64> = gaits.iter().map(|g| g.objective_j).collect();
        let mut sorted = js.clone();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let median_j = if n % 2 == 1 {
            sorted[n / 2]
        } else {
            0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
        };
        let energy = || gaits.iter().map(|g| g.energy_j).collect::<Vec<_>>();
        let torque = || gaits.iter().map(|g| g.peak_torque_nm).collect::<Vec<_>>();
        SetReport {
            worst_j: js.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            mean_j: js.iter().zip(weights).map(|(j, w)| j * w).sum(),
            median_j,
            worst_energy_j: worst(energy()),
            mean_energy_j: mean(energy()),
            worst_peak_torque_nm: worst(torque()),
            mean_peak_torque_nm: mean(torque()),
            gaits,
        }
    }
}

impl Document {
    /// [`crate::synthesis::adjustables_curve`] of this study: its design over its gait
    /// set under its limits, with none, the first, the first two, … of its adjustable
    /// parameters.
    pub fn adjustables_curve(
        &self,
        settings: &crate::synthesis::Settings,
        cancel: &std::sync::atomic::AtomicBool,
        on_point: impl FnMut(&crate::synthesis::CurvePoint),
    ) -> Result<Vec<crate::synthesis::CurvePoint>, crate::synthesis::SynthError> {
        let problem = crate::synthesis::ProblemSettings {
            adjustable: self.gait_set.adjustable.clone(),
            set_objective: self.gait_set.objective,
            ..self.settings.problem_settings()
        };
        crate::synthesis::adjustables_curve(
            &self.design,
            &self.gait_set_cases(),
            &problem,
            settings,
            cancel,
            on_point,
        )
    }
}
