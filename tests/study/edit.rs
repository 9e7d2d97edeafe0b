//! The one edit path: commands, undo/redo, gestures merged into one step, refused
//! edits leaving the document untouched.

use exolink::Design;
use exolink::study::{Command, Document, EditError, History, MAX_UNDO, SpringJoint, SpringSetting, apply};

fn history() -> History {
    History::new(Document::new(Design::thesis()))
}

fn l3(h: &History) -> (usize, f64) {
    let i = h.doc().design.linkage.param_id("l3").unwrap();
    (i, h.doc().design.values[i])
}

#[test]
fn each_edit_is_one_undo_step_and_redo_replays_it() {
    let mut h = history();
    let (i, orig) = l3(&h);
    assert!(!h.is_dirty());
    assert!(h.apply(Command::SetParam { index: i, value: 90.0 }, None).unwrap());
    assert!(h.apply(Command::SetParam { index: i, value: 91.0 }, None).unwrap());
    assert_eq!(h.undo_len(), 2);
    assert!(h.is_dirty());
    assert_eq!(h.undo_label(), Some("set l3"));
    assert!(h.undo());
    assert_eq!(h.doc().design.values[i], 90.0);
    assert!(h.undo());
    assert_eq!(h.doc().design.values[i], orig);
    assert!(!h.undo(), "nothing left to undo");
    assert!(h.redo());
    assert!(h.redo());
    assert_eq!(h.doc().design.values[i], 91.0);
    assert!(!h.redo());
}

#[test]
fn a_gesture_merges_into_one_step_and_a_new_one_starts_another() {
    let mut h = history();
    let (i, orig) = l3(&h);
    for k in 1..=30 {
        h.apply(
            Command::SetParam {
                index: i,
                value: orig + f64::from(k),
            },
            Some(7),
        )
        .unwrap();
    }
    assert_eq!(h.undo_len(), 1, "a slider drag is one undo step");
    h.end_gesture();
    h.apply(Command::SetParam { index: i, value: 10.0 }, Some(7)).unwrap();
    assert_eq!(
        h.undo_len(),
        2,
        "after the gesture ended, the same id starts a new step"
    );
    h.undo();
    h.undo();
    assert_eq!(h.doc().design.values[i], orig);
}

#[test]
fn a_new_edit_clears_redo() {
    let mut h = history();
    let (i, _) = l3(&h);
    h.apply(Command::SetParam { index: i, value: 90.0 }, None).unwrap();
    h.undo();
    assert!(h.redo_label().is_some());
    h.apply(Command::SetParam { index: i, value: 95.0 }, None).unwrap();
    assert!(h.redo_label().is_none());
    assert!(!h.redo());
}

#[test]
fn refused_edits_change_nothing_and_say_why() {
    let mut h = history();
    let before = h.doc().clone();
    let (i, _) = l3(&h);
    for bad in [f64::NAN, f64::INFINITY, -5.0, 0.0] {
        let e = h.apply(Command::SetParam { index: i, value: bad }, None).unwrap_err();
        assert!(matches!(e, EditError::Param(_)), "{e}");
        assert!(e.to_string().contains("l3"), "the error names the parameter: {e}");
    }
    let e = h.apply(Command::SetParam { index: 999, value: 1.0 }, None).unwrap_err();
    assert!(matches!(e, EditError::Param(_)));
    let e = h.apply(Command::SetValues(vec![1.0; 3]), None).unwrap_err();
    assert!(matches!(e, EditError::Param(_)));
    let bad_spring = SpringSetting {
        t_on_percent: 140.0,
        ..SpringSetting::off()
    };
    let e = h
        .apply(Command::SetSpring(SpringJoint::Hip, bad_spring), None)
        .unwrap_err();
    assert!(e.to_string().contains("t_on"), "{e}");
    assert_eq!(h.doc(), &before);
    assert_eq!(h.undo_len(), 0);
    assert!(!h.is_dirty());
}

#[test]
fn an_edit_that_changes_nothing_is_not_a_step() {
    let mut h = history();
    let (i, orig) = l3(&h);
    assert!(!h.apply(Command::SetParam { index: i, value: orig }, None).unwrap());
    assert_eq!(h.undo_len(), 0);
}

#[test]
fn an_edit_may_break_assembly_but_keeps_the_values() {
    // The history holds what the user typed; whether it assembles is the app's to show.
    let doc = Document::new(Design::thesis());
    let i = doc.design.linkage.param_id("l10").unwrap();
    let d = apply(&doc, &Command::SetParam { index: i, value: 60.0 }).unwrap();
    assert_eq!(d.design.values[i], 60.0);
    let err = d.design.check_assembly(720).unwrap_err().to_string();
    assert!(err.contains("I–J–K") && err.contains('%'), "{err}");
}

#[test]
fn springs_follow_the_settings() {
    let mut doc = Document::new(Design::thesis());
    assert!(doc.springs().is_empty(), "springs start off");
    doc.hip_spring = SpringSetting {
        enabled: true,
        clutched: true,
        t_on_percent: 10.0,
        t_off_percent: 45.0,
        k_nm_per_rad: 40.0,
        rest_rad: 0.0,
    };
    let s = doc.springs();
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].output, "hip");
    assert_eq!(s[0].k_nm_per_rad, 40.0);
    match &s[0].engagement {
        exolink::dynamics::Engagement::Clutched { windows, .. } => assert_eq!(windows, &vec![(0.10, 0.45)]),
        other => panic!("{other:?}"),
    }
    // A spring on an output the design lacks is ignored (the hip-only four-bar has no knee).
    let mut hip_only = Document::new(Design::fourbar_hip());
    hip_only.knee_spring.enabled = true;
    assert!(hip_only.springs().is_empty());
}

#[test]
fn history_is_bounded_and_reset_clears_it() {
    let mut h = history();
    let (i, orig) = l3(&h);
    for k in 0..(MAX_UNDO + 20) {
        h.apply(
            Command::SetParam {
                index: i,
                value: orig + 0.01 * (k + 1) as f64,
            },
            None,
        )
        .unwrap();
    }
    assert_eq!(h.undo_len(), MAX_UNDO);
    h.mark_saved();
    assert!(!h.is_dirty());
    h.reset(Document::new(Design::fourbar_hip()));
    assert_eq!(h.undo_len(), 0);
    assert!(!h.is_dirty());
}

#[test]
fn the_subject_sets_the_mass_model() {
    use exolink::study::SubjectSetting;
    let mut h = history();
    let thesis = h.doc().mass_model().unwrap().total_kg();
    let light = SubjectSetting {
        thesis_masses: false,
        body_mass_kg: 60.0,
        height_m: None,
    };
    h.apply(Command::SetSubject(light), None).unwrap();
    let m60 = h.doc().mass_model().unwrap().total_kg();
    h.apply(
        Command::SetSubject(SubjectSetting {
            thesis_masses: false,
            body_mass_kg: 90.0,
            height_m: None,
        }),
        None,
    )
    .unwrap();
    let m90 = h.doc().mass_model().unwrap().total_kg();
    // de Leva: thigh 14.16 % and shank + foot 5.70 % of body mass ride on the linkage.
    let segments = 0.1416 + 0.0433 + 0.0137;
    assert!((m90 - m60 - 30.0 * segments).abs() < 1e-9, "{m60} → {m90}");
    assert!(thesis > 0.0 && thesis != m60);
    let e = h
        .apply(
            Command::SetSubject(SubjectSetting {
                thesis_masses: false,
                body_mass_kg: f64::NAN,
                height_m: None,
            }),
            None,
        )
        .unwrap_err();
    assert!(e.to_string().contains("body mass"), "{e}");
    assert_eq!(h.undo_len(), 2);
}

#[test]
fn every_run_starts_from_the_study_s_settings() {
    // One place turns a study into run settings: synthesis, co-design and the
    // procedure all carry the study's constraints and seed.
    let mut doc = Document::new(Design::thesis());
    doc.settings.xi_mm = 7.0;
    doc.settings.synthesis.max_link_mm = 450.0;
    doc.settings.min_transmission_deg = 30.0;
    doc.settings.synthesis.seed = 9;
    let p = doc.settings.problem_settings();
    assert_eq!(
        (p.xi_mm, p.max_link_mm, p.min_transmission_deg),
        (7.0, Some(450.0), Some(30.0))
    );
    assert_eq!(doc.settings.synthesis_settings().seed, 9);
    assert_eq!(doc.settings.pareto_settings(false, Vec::new()).seed, 9);
    let pr = doc.procedure_settings();
    assert_eq!(
        (pr.problem.xi_mm, pr.problem.max_link_mm, pr.seed),
        (7.0, Some(450.0), 9)
    );
    // The thigh the procedure keeps is the study design's (D112's l12, the thigh: 370 mm).
    assert_eq!(pr.problem.thigh_mm, Some(370.0));
}

#[test]
fn undoing_back_to_the_saved_state_is_clean_and_leaving_it_is_not() {
    let mut h = history();
    let (i, orig) = l3(&h);
    h.apply(Command::SetParam { index: i, value: 90.0 }, None).unwrap();
    h.mark_saved();
    h.apply(Command::SetParam { index: i, value: 91.0 }, None).unwrap();
    assert!(h.is_dirty());
    // Back to what was saved: nothing unsaved.
    assert!(h.undo());
    assert!(!h.is_dirty());
    // Past it, or forward again: unsaved.
    assert!(h.undo());
    assert_eq!(h.doc().design.values[i], orig);
    assert!(h.is_dirty());
    assert!(h.redo());
    assert!(!h.is_dirty());
    assert!(h.redo());
    assert!(h.is_dirty());
    // A new edit from the saved state is a new state, however it was reached.
    assert!(h.undo());
    h.apply(Command::SetParam { index: i, value: 92.0 }, None).unwrap();
    assert!(h.is_dirty());
    assert!(h.undo());
    assert!(!h.is_dirty());
}
