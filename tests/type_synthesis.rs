//! Type synthesis: counts, the thesis's type D, structural checks, isomorphism.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use exolink::Design;
use exolink::type_synthesis::{
    Family, check_structure, dedup_isomorphic, find_assembling_values, leg_family, parse_design, successive,
};

fn counts(types: &[exolink::type_synthesis::LinkageType]) -> (usize, usize) {
    (types.len(), types.iter().map(|t| t.designs().len()).sum())
}

#[test]
fn successive_family_reproduces_the_thesis_counts() {
    assert_eq!(counts(&successive(1)), (1, 2));
    assert_eq!(counts(&successive(2)), (3, 12));
    assert_eq!(counts(&successive(3)), (15, 120));
    assert_eq!(counts(&successive(4)), (105, 1680));
    // No two are isomorphic (coloured link graphs).
    for n in 1..=4 {
        let (kept, removed) = dedup_isomorphic(successive(n));
        assert_eq!(removed, 0, "{n} outputs");
        assert_eq!(kept.len(), successive(n).len());
    }
    let names: Vec<String> = successive(2).iter().map(|t| t.name.clone()).collect();
    assert_eq!(names, ["SA", "SB", "SC"]);
    assert_eq!(successive(3)[4].name, "SAF");
}

#[test]
fn leg_family_is_complete_and_contains_thesis_d() {
    let fam = leg_family();
    let (kept, removed) = dedup_isomorphic(fam.clone());
    assert_eq!(removed, 0);
    assert_eq!(counts(&kept), (15, 54));
    let thesis: Vec<_> = fam.iter().filter(|t| t.in_thesis_count).cloned().collect();
    assert_eq!(counts(&thesis), (5, 14));
    let d = fam.iter().find(|t| t.thesis_name.as_deref() == Some("D")).unwrap();
    assert_eq!(d.name, "KCG");
    assert!(d.designs().contains(&"D112".to_string()));
}

#[test]
fn enumerated_d112_is_the_embedded_thesis_design() {
    let (t, lk) = parse_design("D112").unwrap();
    assert_eq!(t.family, Family::Leg);
    let embedded = Design::thesis();
    lk.same_structure(&embedded.linkage).unwrap();
    // Same parameter names in the same order as the thesis (l1…l12, α1…α5, β).
    let names: Vec<&str> = lk.params.iter().map(|p| p.name.as_str()).collect();
    let thesis: Vec<&str> = embedded.linkage.params.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, thesis);
    assert_eq!(lk.configuration_code(), "112");
    // The other names parse too, and other configurations differ.
    parse_design("KCG112")
        .unwrap()
        .1
        .same_structure(&embedded.linkage)
        .unwrap();
    assert!(
        parse_design("D122")
            .unwrap()
            .1
            .same_structure(&embedded.linkage)
            .is_err()
    );
}

#[test]
fn every_design_passes_the_structural_checks() {
    let mut all = leg_family();
    for n in 1..=3 {
        all.extend(successive(n));
    }
    for t in &all {
        for code in t.configurations() {
            let lk = t.design(&code).unwrap();
            check_structure(&lk).unwrap_or_else(|e| panic!("{}{code}: {e}", t.name));
            assert_eq!(lk.grubler_dof(), 1);
            assert_eq!(lk.configuration_code(), code);
        }
    }
}

#[test]
fn every_leg_and_two_output_design_has_dimensions_that_assemble() {
    let mut all = leg_family();
    all.extend(successive(2));
    for t in &all {
        for code in t.configurations() {
            let lk = t.design(&code).unwrap();
            let v = find_assembling_values(&lk, 7, 4000, 360, 1.0)
                .unwrap_or_else(|| panic!("{}{code}: no assembling dimensions found", t.name));
            let p = lk.prepare(&v).unwrap();
            assert!(exolink::evaluate::sweep(&p, 720).assembles(), "{}{code}", t.name);
        }
    }
}

#[test]
fn canonical_form_is_invariant_under_relabelling_and_tells_graphs_apart() {
    use exolink::type_synthesis::{Role, canonical_graph_form};
    for t in successive(3).iter().chain(leg_family().iter()) {
        let roles = t.links();
        let edges = t.edges();
        let n = roles.len();
        // A fixed, non-trivial relabelling: reverse the order of the vertices.
        let map = |i: usize| n - 1 - i;
        let mut roles2 = vec![Role::Auxiliary; n];
        for (i, r) in roles.iter().enumerate() {
            roles2[map(i)] = *r;
        }
        let edges2: Vec<(usize, usize)> = edges.iter().map(|&(a, b)| (map(b), map(a))).collect();
        assert_eq!(
            canonical_graph_form(&roles, &edges),
            canonical_graph_form(&roles2, &edges2),
            "{}",
            t.name
        );
    }
    // The same mechanism described the other way round (auxiliary dyad written from
    // the ground, knee on its second link) is recognised as a duplicate of D.
    let d = leg_family().into_iter().find(|t| t.name == "KCG").unwrap();
    let mut mirrored = d.clone();
    mirrored.name = "KCGm".into();
    mirrored.dyads[0].first_on = 0;
    mirrored.dyads[0].second_on = 1;
    mirrored.dyads[1].first_on = 5;
    assert_eq!(d.canonical_form(), mirrored.canonical_form());
    let (kept, removed) = dedup_isomorphic(vec![d.clone(), mirrored]);
    assert_eq!((kept.len(), removed), (1, 1));
    // …while a genuinely different type is not.
    let e = leg_family().into_iter().find(|t| t.name == "KGC").unwrap();
    assert_ne!(d.canonical_form(), e.canonical_form());
}

#[test]
fn design_codes_parse_and_print_both_ways() {
    for code in ["D112", "KCG112", "B12", "KC12", "SA12", "SAF121", "KTU122"] {
        let (t, lk) = parse_design(code).unwrap();
        let printed = format!("{}{}", t.display_name(), lk.configuration_code());
        let (t2, lk2) = parse_design(&printed).unwrap();
        assert_eq!(t, t2);
        lk.same_structure(&lk2).unwrap();
        assert!(code.ends_with(&lk.configuration_code()));
    }
    for bad in ["D11", "D1121", "D113", "Q12", "", "112", "SZ12"] {
        assert!(parse_design(bad).is_err(), "{bad}");
    }
    let e = parse_design("D11").unwrap_err().to_string();
    assert!(e.contains("3 loops"), "{e}");
}

#[test]
fn all_120_three_output_designs_assemble_with_found_dimensions() {
    let mut designs = 0;
    for t in successive(3) {
        for code in t.configurations() {
            let lk = t.design(&code).unwrap();
            assert!(
                find_assembling_values(&lk, 3, 20_000, 360, 1.0).is_some(),
                "{}{code}",
                t.name
            );
            designs += 1;
        }
    }
    assert_eq!(designs, 120);
}

#[test]
fn constraint_sets_follow_the_topology() {
    let (_, lk) = parse_design("D112").unwrap();
    let c = exolink::type_synthesis::constraint_set(&lk);
    assert_eq!(c.crank_rocker_loops, ["A–B–C–H", "A–D–E–G"]);
    assert_eq!(c.dyads, ["B–C–H", "D–E–G", "I–J–K"]);
    assert_eq!(c.fixed, ["l12"]);
    assert_eq!(c.free.len(), 17);
    assert_eq!(c.limited_outputs, ["hip", "knee"]);
}
