//! The study: the one edit path (`study/edit.rs`) and the project file that keeps a
//! whole study (`study/project.rs`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
#[path = "study/edit.rs"]
mod edit;
#[path = "study/project.rs"]
mod project;

/// A study's two springs are the hip's and the knee's by the design's leg roles: on a
/// design whose outputs are not called `hip` and `knee`, the enabled knee spring acts on
/// the output the knee role names, and an optimised knee case sets the knee spring,
/// not the hip's.
#[test]
fn a_studys_springs_go_to_the_outputs_its_leg_roles_name() {
    use exolink::dynamics::*;
    let mut file: serde_json::Value = serde_json::from_str(&exolink::Design::thesis().to_json()).unwrap();
    file["outputs"][0]["name"] = "thigh_swing".into();
    file["outputs"][1]["name"] = "shank_swing".into();
    file["leg"]["hip_output"] = "thigh_swing".into();
    file["leg"]["knee_output"] = "shank_swing".into();
    let mut doc = exolink::study::Document::new(exolink::Design::from_json(&file.to_string()).unwrap());
    doc.knee_spring.enabled = true;
    let springs = doc.springs();
    assert_eq!(springs.len(), 1);
    assert_eq!(springs[0].output, "shank_swing");
    let p = doc.design.prepare();
    let mass = MassModel::thesis_d112(&doc.design.linkage).unwrap();
    let study = SpringStudy::of_linkage(&p, &mass, &DynamicsSettings::default()).unwrap();
    let kind = SpringKind::Clutched {
        smooth_per_s: Some(THESIS_RELEASE_SHARPNESS),
    };
    let cases = thesis_cases(&study, kind, 100.0).unwrap();
    let knee = cases.iter().find(|c| c.case == "knee").unwrap();
    let (h, k) = doc.spring_settings_of(knee);
    assert!(!h.enabled && k.enabled);
    assert_eq!(k.k_nm_per_rad, knee.springs[0].spring.k_nm_per_rad);
}
