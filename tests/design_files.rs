//! Design files: exact round trips, clear errors on bad input, no panics on hostile
//! bytes, atomic saves.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use exolink::Design;
use exolink::linkage::design::{DesignError, DesignFile, FOURBAR_HIP_JSON, THESIS_DESIGN_JSON};
use proptest::prelude::*;

fn thesis_value() -> serde_json::Value {
    serde_json::from_str(THESIS_DESIGN_JSON).unwrap()
}

fn load_value(v: &serde_json::Value) -> Result<Design, DesignError> {
    Design::from_json(&serde_json::to_string(v).unwrap())
}

fn err_text(r: Result<Design, DesignError>) -> String {
    match r {
        Ok(d) => panic!("expected an error, loaded {}", d.name),
        Err(e) => e.to_string(),
    }
}

#[test]
fn embedded_designs_load_and_round_trip_exactly() {
    for text in [THESIS_DESIGN_JSON, FOURBAR_HIP_JSON] {
        let d = Design::from_json(text).unwrap();
        let again = Design::from_json(&d.to_json()).unwrap();
        assert_eq!(d, again);
        // Text is stable after one save: save → load → save gives the same bytes.
        assert_eq!(d.to_json(), again.to_json());
    }
}

#[test]
fn awkward_floats_round_trip_bit_for_bit() {
    let mut d = Design::thesis();
    let awkward = [
        0.1 + 0.2,
        std::f64::consts::PI / 3.0,
        1.0 / 3.0,
        5e-324_f64.max(1e-300),
        123.456_789_012_345_67,
    ];
    let i = d.linkage.param_id("alpha4").unwrap();
    let l = d.linkage.param_id("l9").unwrap();
    for a in awkward {
        d.set_value(i, a).unwrap();
        d.set_value(l, 127.8 + a * 1e-9).unwrap();
        let back = DesignFile::parse(&d.to_json()).unwrap().to_design().unwrap();
        assert_eq!(back.values[i].to_bits(), a.to_bits());
        assert_eq!(back.values[l].to_bits(), d.values[l].to_bits());
    }
}

#[test]
fn save_and_load_through_the_file_system() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("d112.json");
    let d = Design::thesis();
    d.save(&path).unwrap();
    assert_eq!(Design::load(&path).unwrap(), d);
    // Overwriting keeps a valid file and leaves no temporary files behind.
    let mut e = d.clone();
    e.name = "renamed".into();
    e.save(&path).unwrap();
    assert_eq!(Design::load(&path).unwrap().name, "renamed");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn a_save_into_a_missing_folder_or_onto_a_folder_fails_and_touches_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no such dir").join("d.json");
    let e = Design::thesis().save(&missing).unwrap_err();
    assert!(
        matches!(e, DesignError::File(exolink::files::FileError::Io { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("no such dir"), "{e}");
    // Saving onto a directory fails and the directory is still there, untouched.
    let target = dir.path().join("occupied");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep.txt"), "keep").unwrap();
    assert!(Design::thesis().save(&target).is_err());
    assert_eq!(std::fs::read_to_string(target.join("keep.txt")).unwrap(), "keep");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_save_that_fails_half_way_leaves_the_old_file_untouched() {
    // A real failure in the middle of writing: a 512-byte file-size limit (SIGXFSZ
    // ignored, so the write returns EFBIG) on a save of the 6 kB design file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.json");
    let mut old = Design::thesis();
    old.name = "my good design".into();
    old.save(&path).unwrap();
    let before = std::fs::read(&path).unwrap();
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 1; exec \"$0\" export --format json --out \"$1\"")
        .arg(env!("CARGO_BIN_EXE_exolink"))
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("mine.json") && err.contains("too large"),
        "{err}"
    );
    assert_eq!(std::fs::read(&path).unwrap(), before, "the old file changed");
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["mine.json"], "a temporary file was left behind");
}

#[test]
fn truncated_files_give_line_and_column() {
    let cut = &THESIS_DESIGN_JSON[..THESIS_DESIGN_JSON.len() / 2];
    let msg = err_text(Design::from_json(cut));
    assert!(msg.contains("line") && msg.contains("column"), "{msg}");
    assert!(matches!(Design::from_json(""), Err(DesignError::Syntax { .. })));
}

#[test]
fn wrong_types_name_the_problem() {
    let mut v = thesis_value();
    v["parameters"][0]["length_mm"] = serde_json::json!("26.48");
    let msg = err_text(load_value(&v));
    assert!(msg.contains("invalid type") && msg.contains("line"), "{msg}");
    let mut v = thesis_value();
    v["steps"][4]["dyad"]["branch"] = serde_json::json!("up");
    let msg = err_text(load_value(&v));
    assert!(msg.contains("up") && msg.contains("left"), "{msg}");
}

#[test]
fn nan_and_non_finite_numbers_are_refused() {
    // JSON has no NaN; a writer that emits it anyway gets a syntax error.
    let text = THESIS_DESIGN_JSON.replacen("26.48", "NaN", 1);
    let msg = err_text(Design::from_json(&text));
    assert!(msg.contains("line 8"), "{msg}");
    // A number too large for f64 would become infinity.
    let text = THESIS_DESIGN_JSON.replacen("26.48", "1e999", 1);
    assert!(Design::from_json(&text).is_err());
}

#[test]
fn bad_values_name_the_field() {
    let mut v = thesis_value();
    v["parameters"][9]["length_mm"] = serde_json::json!(-396.35);
    let msg = err_text(load_value(&v));
    assert!(
        msg.contains("parameters[9]") && msg.contains("l10") && msg.contains("positive"),
        "{msg}"
    );
    let mut v = thesis_value();
    v["parameters"][9]["length_mm"] = serde_json::json!(0.0);
    assert!(err_text(load_value(&v)).contains("l10"));
}

#[test]
fn unknown_and_missing_elements_are_refused() {
    let mut v = thesis_value();
    v["steps"][5] = serde_json::json!({ "slider": { "joint": "C" } });
    let msg = err_text(load_value(&v));
    assert!(msg.contains("slider"), "{msg}");

    let mut v = thesis_value();
    v["parameters"][0]["colour"] = serde_json::json!("red");
    let msg = err_text(load_value(&v));
    assert!(msg.contains("colour"), "{msg}");

    let mut v = thesis_value();
    v.as_object_mut().unwrap().remove("steps");
    let msg = err_text(load_value(&v));
    assert!(msg.contains("steps"), "{msg}");

    // A step that names a joint no link carries.
    let mut v = thesis_value();
    v["steps"][4]["dyad"]["second"] = serde_json::json!("Z");
    let msg = err_text(load_value(&v));
    assert!(msg.contains("steps[4]") && msg.contains('Z'), "{msg}");

    // A parameter nobody declared.
    let mut v = thesis_value();
    v["steps"][3]["crank"]["length"] = serde_json::json!("l99");
    let msg = err_text(load_value(&v));
    assert!(msg.contains("steps[3]") && msg.contains("l99"), "{msg}");
}

#[test]
fn foreign_files_and_future_versions_are_named() {
    let mut v = thesis_value();
    v["format"] = serde_json::json!("something-else");
    assert!(err_text(load_value(&v)).contains("something-else"));
    let mut v = thesis_value();
    v["schema_version"] = serde_json::json!(7);
    assert!(err_text(load_value(&v)).contains("schema_version 7"));
    assert!(err_text(Design::from_json("[1, 2, 3]")).contains("JSON object"));
}

#[test]
fn a_design_that_cannot_close_names_the_dyad_and_phase() {
    let mut v = thesis_value();
    // IJ shorter than the I–K span everywhere in the cycle.
    v["parameters"][9]["length_mm"] = serde_json::json!(100.0);
    let e = load_value(&v).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, DesignError::Assembly { .. }), "{msg}");
    assert!(msg.contains("I–J–K") && msg.contains("% of the gait cycle"), "{msg}");

    // Fails only in part of the cycle: the reported phase is the first failing sample,
    // and the sample before it closes.
    let mut v = thesis_value();
    v["parameters"][10]["length_mm"] = serde_json::json!(45.0);
    let e = load_value(&v).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("I–J–K"), "{msg}");
    let DesignError::Assembly {
        error: exolink::linkage::kinematics::KinematicsError::CannotAssemble { phase, .. },
        ..
    } = e
    else {
        panic!("{msg}")
    };
    let d = DesignFile::parse(&serde_json::to_string(&v).unwrap())
        .unwrap()
        .to_design()
        .unwrap();
    let p = d.prepare();
    assert!(p.pose_at_phase(phase).is_err());
    assert!(
        phase > 0.0 && p.pose_at_phase(phase - 1.0 / 720.0).is_ok(),
        "phase {phase}"
    );
}

#[test]
fn oversized_files_are_refused_unread() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.json");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(exolink::linkage::design::MAX_FILE_BYTES + 1).unwrap();
    let e = Design::load(&path).unwrap_err();
    assert!(
        matches!(e, DesignError::File(exolink::files::FileError::TooLarge { .. })),
        "{e}"
    );
    let e = Design::load(&dir.path().join("absent.json")).unwrap_err();
    assert!(e.to_string().contains("absent.json"), "{e}");
}

#[test]
fn a_deeply_nested_hostile_file_does_not_overflow_the_stack() {
    let text = "[".repeat(100_000);
    assert!(Design::from_json(&text).is_err());
    let text = format!("{{\"format\":\"exolink-design\",\"x\":{}", "{\"a\":".repeat(50_000));
    assert!(Design::from_json(&text).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        let text = String::from_utf8_lossy(&bytes);
        match Design::from_json(&text) {
            // Whatever loads is a design that assembles.
            Ok(d) => prop_assert!(d.check_assembly(720).is_ok()),
            // A syntax error says where it is.
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains("line") && msg.contains("column"), "{msg}");
            }
        }
    }

    #[test]
    fn mutated_valid_files_never_panic(
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..4, any::<u8>()), 1..8)
    ) {
        let mut bytes = THESIS_DESIGN_JSON.as_bytes().to_vec();
        for (at, kind, b) in edits {
            let i = at.index(bytes.len().max(1));
            match kind {
                0 if !bytes.is_empty() => { bytes.remove(i.min(bytes.len() - 1)); }
                1 => bytes.insert(i.min(bytes.len()), b),
                2 if !bytes.is_empty() => { let j = i.min(bytes.len() - 1); bytes[j] = b; }
                _ => bytes.truncate(i),
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(d) = Design::from_json(&text) {
            // Whatever loads must assemble and round-trip.
            prop_assert!(d.check_assembly(720).is_ok());
            prop_assert_eq!(Design::from_json(&d.to_json()).ok(), Some(d));
        }
    }

    #[test]
    fn mutated_numbers_never_panic(idx in 0usize..18, value in prop_oneof![
        any::<f64>(), Just(0.0), Just(-1.0), Just(1e308), Just(1e-308), -1e4f64..1e4
    ]) {
        let mut v = thesis_value();
        let p = &mut v["parameters"][idx];
        let key = if p.get("length_mm").is_some() { "length_mm" } else { "angle_rad" };
        p[key] = serde_json::Number::from_f64(value).map_or(serde_json::Value::Null, serde_json::Value::Number);
        let name = v["parameters"][idx]["name"].as_str().unwrap_or_default().to_string();
        match load_value(&v) {
            Ok(d) => prop_assert!(d.values.iter().all(|x| x.is_finite())),
            // The error names the parameter, or the dyad or loop that stops closing.
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains(&name) || msg.contains('–'), "{name}: {msg}");
            }
        }
    }
}

/// The thesis design's leg roles, written in its file and read back; a file that names
/// roles the structure contradicts is refused, naming the field.
#[test]
fn leg_roles_are_kept_in_the_file_and_checked_when_read() {
    let d = Design::thesis();
    let lk = &d.linkage;
    let leg = lk.leg.expect("D112 is a leg");
    let link = |l: usize| lk.links[l].name.as_str();
    assert_eq!((link(leg.thigh), leg.shank.map(link)), ("CHK", Some("JK")));
    assert_eq!(
        (lk.joints[leg.hip].as_str(), leg.knee.map(|k| lk.joints[k].as_str())),
        ("H", Some("K"))
    );
    assert_eq!(leg.thigh_length.map(|p| lk.params[p].name.as_str()), Some("l12"));
    // Written explicitly, and read back to the same roles.
    let v: serde_json::Value = serde_json::from_str(&d.to_json()).unwrap();
    assert_eq!(v["leg"]["thigh"], "CHK");
    assert_eq!(Design::from_json(&d.to_json()).unwrap().linkage.leg, Some(leg));
    // A file without the entry gets the same roles from the structure.
    let mut bare = v.clone();
    bare.as_object_mut().unwrap().remove("leg");
    assert_eq!(load_value(&bare).unwrap().linkage.leg, Some(leg));
    // A thigh that does not carry the hip pivot, and an unknown shank, are refused.
    let mut wrong = v.clone();
    wrong["leg"]["thigh"] = "JK".into();
    let e = err_text(load_value(&wrong));
    assert!(e.contains("leg") && e.contains("hip"), "{e}");
    let mut unknown = v;
    unknown["leg"]["shank"] = "XY".into();
    let e = err_text(load_value(&unknown));
    assert!(e.contains("leg") && e.contains("XY"), "{e}");
}
