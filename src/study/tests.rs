//! Expansion and identity. (Error messages: `tests/manifest_errors.rs`.)

use super::*;
use crate::model::contact::ContactParams;
use crate::model::irregularity::spec::SpecTerm;
use crate::model::params::SleeperKind;
use crate::model::vehicle::VehicleParams;
use crate::solve::receptance::{Direction, Position, Rails};
use std::collections::BTreeSet;

const HEAD: &str = "[study]\nname = \"t\"\nkind = \"receptance\"\n";
/// A time study's header, and a track long enough for the default vehicle and margins.
const TIME_HEAD: &str = "[study]\nname = \"t\"\nkind = \"time\"\n";

fn time_study(body: &str) -> Study {
    let text = format!("{TIME_HEAD}{body}");
    Study::from_str(&text, Path::new("t.toml")).unwrap_or_else(|e| panic!("{e}\n---\n{text}"))
}

fn study(body: &str) -> Study {
    let text = format!("{HEAD}{body}");
    Study::from_str(&text, Path::new("t.toml")).unwrap_or_else(|e| panic!("{e}\n---\n{text}"))
}

fn ids(s: &Study) -> Vec<String> {
    s.cases().into_iter().map(|c| c.id).collect()
}

fn varied(c: &Case, path: &str) -> VariedValue {
    c.varied
        .iter()
        .find(|(p, _)| p == path)
        .map(|(_, v)| v.clone())
        .unwrap_or_else(|| panic!("{path} not varied"))
}

#[test]
fn no_axes_is_the_single_base_case() {
    let s = study("[base]\n\"layout.sleepers\" = 40\n");
    let cases = s.cases();
    assert_eq!(cases.len(), 1);
    assert_eq!(cases[0].params.layout.sleepers, 40);
    assert_eq!(cases[0].origin, CaseOrigin::Grid(vec![]));
    assert!(cases[0].varied.is_empty());
    assert_eq!(cases[0].receptance, ReceptanceOptions::default());
    assert_eq!(s.description, "");
}

#[test]
fn grid_is_the_cartesian_product_last_axis_fastest() {
    let s = study(
        "[grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\", \"solid\"]\n\
         \"ballast.vertical_stiffness\" = [1e7, 2e7]\n",
    );
    let cases = s.cases();
    assert_eq!(cases.len(), 6);
    let got: Vec<(SleeperKind, f64)> = cases
        .iter()
        .map(|c| (c.params.sleeper.kind, c.params.ballast.vertical_stiffness))
        .collect();
    use SleeperKind::*;
    assert_eq!(
        got,
        [
            (Rigid, 1e7),
            (Rigid, 2e7),
            (Beam, 1e7),
            (Beam, 2e7),
            (Solid, 1e7),
            (Solid, 2e7)
        ]
    );
    for (i, c) in cases.iter().enumerate() {
        assert_eq!(c.index, i);
        assert_eq!(c.repeat, 0);
    }
    assert_eq!(
        s.varied_paths(),
        ["sleeper.kind", "ballast.vertical_stiffness"]
    );
    assert_eq!(
        varied(&cases[3], "sleeper.kind"),
        VariedValue::Str("beam".into())
    );
    assert_eq!(
        varied(&cases[3], "ballast.vertical_stiffness"),
        VariedValue::Float(2e7)
    );
    assert_eq!(cases[3].origin, CaseOrigin::Grid(vec![1, 1]));
    // Every other parameter keeps its default.
    assert_eq!(cases[0].params.rail, TrackParams::default().rail);
}

#[test]
fn zip_groups_are_axes_after_the_grid() {
    let s = study(
        "[grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\"]\n\
         [[zip]]\n\"ballast.lateral_stiffness\" = [2e7, 5e7, 8e7]\n\
         \"ballast.lateral_damping\" = [1e4, 2e4, 3e4]\n\
         [[zip]]\n\"pad.vertical_stiffness\" = [1e8, 2e8]\n\"pad.vertical_damping\" = [4e4, 5e4]\n",
    );
    let cases = s.cases();
    assert_eq!(cases.len(), 2 * 3 * 2);
    let c = &cases[0];
    assert_eq!(
        (
            c.params.ballast.lateral_stiffness,
            c.params.ballast.lateral_damping
        ),
        (2e7, 1e4)
    );
    // Zip members move together; the last group varies fastest.
    let c = &cases[3];
    assert_eq!(c.params.sleeper.kind, SleeperKind::Rigid);
    assert_eq!(
        (
            c.params.ballast.lateral_stiffness,
            c.params.ballast.lateral_damping
        ),
        (5e7, 2e4)
    );
    assert_eq!(
        (
            c.params.pad.vertical_stiffness,
            c.params.pad.vertical_damping
        ),
        (2e8, 5e4)
    );
    assert_eq!(c.origin, CaseOrigin::Grid(vec![0, 1, 1]));
    assert_eq!(cases[6].params.sleeper.kind, SleeperKind::Beam);
    assert_eq!(
        s.varied_paths(),
        [
            "sleeper.kind",
            "ballast.lateral_stiffness",
            "ballast.lateral_damping",
            "pad.vertical_stiffness",
            "pad.vertical_damping"
        ]
    );
}

#[test]
fn explicit_cases_follow_the_grid_and_extend_the_varied_columns() {
    let s = study(
        "[base]\n\"layout.sleepers\" = 30\n\
         [grid]\n\"ballast.vertical_stiffness\" = [1e7, 2e7]\n\
         [[case]]\n\"sleeper.kind\" = \"solid\"\n\"sleeper.solid_elements_length\" = 11\n",
    );
    let cases = s.cases();
    assert_eq!(cases.len(), 3);
    let last = &cases[2];
    assert_eq!(last.origin, CaseOrigin::Explicit(1));
    assert_eq!(last.params.sleeper.kind, SleeperKind::Solid);
    assert_eq!(last.params.sleeper.solid_elements_length, 11);
    assert_eq!(
        last.params.layout.sleepers, 30,
        "base applies to explicit cases"
    );
    assert_eq!(
        last.params.ballast.vertical_stiffness,
        TrackParams::default().ballast.vertical_stiffness,
        "an explicit case is base + its own values, not a grid point"
    );
    assert_eq!(
        s.varied_paths(),
        [
            "ballast.vertical_stiffness",
            "sleeper.kind",
            "sleeper.solid_elements_length"
        ]
    );
    // Grid cases report the (default) value of case-only columns, typed.
    assert_eq!(
        varied(&cases[0], "sleeper.kind"),
        VariedValue::Str("beam".into())
    );
    let default = TrackParams::default().sleeper.solid_elements_length as i64;
    assert_ne!(default, 11);
    assert_eq!(
        varied(&cases[0], "sleeper.solid_elements_length"),
        VariedValue::Int(default)
    );
    assert_eq!(
        varied(&cases[2], "sleeper.solid_elements_length"),
        VariedValue::Int(11)
    );
}

#[test]
fn explicit_cases_alone_are_the_whole_study() {
    let s =
        study("[[case]]\n\"sleeper.kind\" = \"rigid\"\n[[case]]\n\"sleeper.kind\" = \"solid\"\n");
    let kinds: Vec<_> = s.cases().iter().map(|c| c.params.sleeper.kind).collect();
    assert_eq!(kinds, [SleeperKind::Rigid, SleeperKind::Solid]);
}

#[test]
fn ranges_expand_in_axes_and_in_base() {
    let s = study(
        "[base]\n\"receptance.frequencies\" = { start = 1, stop = 3000, count = 7, spacing = \"log\" }\n\
         [grid]\n\"ballast.vertical_stiffness\" = { start = 1e7, stop = 2e8, count = 5, spacing = \"log\" }\n\
         \"ballast.vertical_damping\" = { start = 1e4, stop = 1e5, step = 1e4 }\n\
         \"layout.sleepers\" = { start = 20, stop = 40, step = 10 }\n",
    );
    let cases = s.cases();
    assert_eq!(cases.len(), 5 * 10 * 3);
    let k: BTreeSet<u64> = cases
        .iter()
        .map(|c| c.params.ballast.vertical_stiffness.to_bits())
        .collect();
    assert_eq!(k.len(), 5);
    assert_eq!(cases[0].params.ballast.vertical_stiffness, 1e7);
    assert_eq!(cases.last().unwrap().params.ballast.vertical_stiffness, 2e8);
    assert_eq!(cases[0].params.ballast.vertical_damping, 1e4);
    assert_eq!(cases[27].params.ballast.vertical_damping, 1e5);
    assert_eq!(cases[1].params.layout.sleepers, 30);
    assert_eq!(varied(&cases[2], "layout.sleepers"), VariedValue::Int(40));
    let f = &cases[0].receptance.frequencies;
    assert_eq!(f.len(), 7);
    assert_eq!((f[0], f[6]), (1.0, 3000.0));
    assert_eq!(cases[0].estimated_receptance_rows(), 7 * 3);
}

#[test]
fn receptance_points_select_the_reported_rows() {
    use crate::solve::receptance::Point;
    let all = study("[base]\n\"receptance.frequencies\" = [10, 100]\n");
    let one =
        study("[base]\n\"receptance.frequencies\" = [10, 100]\n\"receptance.points\" = \"rail\"\n");
    let two = study(
        "[base]\n\"receptance.frequencies\" = [10, 100]\n\
         \"receptance.points\" = [\"rail\", \"sleeper_seat\"]\n",
    );
    assert_eq!(all.cases()[0].receptance.points, Point::ALL);
    assert_eq!(one.cases()[0].receptance.points, [Point::Rail]);
    assert_eq!(
        two.cases()[0].receptance.points,
        [Point::Rail, Point::SleeperSeat]
    );
    assert_eq!(all.cases()[0].estimated_receptance_rows(), 2 * 3);
    assert_eq!(one.cases()[0].estimated_receptance_rows(), 2);
    // Choosing points changes the id; the default (every point) keeps the old one.
    assert_ne!(all.cases()[0].id, one.cases()[0].id);
    let explicit = study(
        "[base]\n\"receptance.frequencies\" = [10, 100]\n\
         \"receptance.points\" = [\"rail\", \"sleeper_centroid\", \"sleeper_seat\"]\n",
    );
    assert_eq!(all.cases()[0].id, explicit.cases()[0].id);
}

#[test]
fn receptance_options_from_base_and_as_an_axis() {
    let s = study(
        "[base]\n\"receptance.frequencies\" = [10, 100.5]\n\
         \"receptance.positions\" = \"sleeper\"\n\"receptance.rails\" = \"left\"\n\
         [grid]\n\"receptance.directions\" = [\"vertical\", [\"vertical\", \"lateral\"]]\n",
    );
    let cases = s.cases();
    assert_eq!(cases.len(), 2);
    let r = &cases[1].receptance;
    assert_eq!(r.frequencies, [10.0, 100.5]);
    assert_eq!(r.positions, [Position::Sleeper]);
    assert_eq!(r.rails, Rails::Left);
    assert_eq!(r.directions, [Direction::Vertical, Direction::Lateral]);
    assert_eq!(cases[0].receptance.directions, [Direction::Vertical]);
    assert_eq!(
        varied(&cases[1], "receptance.directions"),
        VariedValue::Str("vertical,lateral".into())
    );
    assert_eq!(cases[1].estimated_receptance_rows(), 2 * 2 * 3);
    assert_eq!(r.load_cases().len(), 2);
}

#[test]
fn repeats_are_innermost_with_distinct_ids_and_seeds() {
    let s = study("[grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\"]\n[repeats]\ncount = 3\n");
    let cases = s.cases();
    assert_eq!(cases.len(), 6);
    let rep: Vec<(SleeperKind, u32)> = cases
        .iter()
        .map(|c| (c.params.sleeper.kind, c.repeat))
        .collect();
    use SleeperKind::*;
    assert_eq!(
        rep,
        [
            (Rigid, 0),
            (Rigid, 1),
            (Rigid, 2),
            (Beam, 0),
            (Beam, 1),
            (Beam, 2)
        ]
    );
    let ids: BTreeSet<_> = cases.iter().map(|c| c.id.clone()).collect();
    let seeds: BTreeSet<_> = cases.iter().map(|c| c.seed).collect();
    assert_eq!((ids.len(), seeds.len()), (6, 6));
    assert_eq!(s.repeats(), 3);
    // Repeat 0 of a repeated study is the same case as the unrepeated one.
    let single = study("[grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\"]\n");
    assert_eq!(single.cases()[1].id, cases[3].id);
}

#[test]
fn ids_are_stable_and_ignore_formatting() {
    let a = "[grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\"]\n\
             \"ballast.vertical_stiffness\" = [1e7, 8e7]\n";
    let s1 = study(a);
    let s2 = study(a);
    assert_eq!(ids(&s1), ids(&s2), "same manifest twice → same ids");
    let seeds: Vec<u64> = s1.cases().iter().map(|c| c.seed).collect();
    assert_eq!(seeds, s2.cases().iter().map(|c| c.seed).collect::<Vec<_>>());
    assert_eq!(s1.manifest_hash(), s2.manifest_hash());

    // Whitespace, comments, number spelling, nesting and the study name do not matter.
    let b = "# a comment\n\n[grid]   # axes\n  sleeper.kind = [ \"rigid\" ,\n \"beam\" ]\n\
             ballast = { vertical_stiffness = [10_000_000, 8.0e7] }\n";
    let s3 = study(b);
    assert_eq!(ids(&s1), ids(&s3));
    assert_ne!(s1.manifest_hash(), s3.manifest_hash());
    let renamed = Study::from_str(
        &format!("[study]\nname = \"other\"\ndescription = \"x\"\nkind = \"receptance\"\n{a}"),
        Path::new("o.toml"),
    )
    .unwrap();
    assert_eq!(ids(&s1), ids(&renamed));

    // Axis order changes the case order, not the set of ids.
    let c = "[grid]\n\"ballast.vertical_stiffness\" = [1e7, 8e7]\n\
             \"sleeper.kind\" = [\"rigid\", \"beam\"]\n";
    let s4 = study(c);
    assert_ne!(ids(&s1), ids(&s4));
    let set = |s: &Study| ids(s).into_iter().collect::<BTreeSet<_>>();
    assert_eq!(set(&s1), set(&s4));

    // Setting a parameter to its default is the same case as not setting it.
    let d = study(&format!(
        "[base]\n\"ballast.vertical_stiffness\" = {:?}\n",
        TrackParams::default().ballast.vertical_stiffness
    ));
    assert_eq!(ids(&d), ids(&study("")));

    // Changing any value changes the id of exactly the cases that have it.
    let e = study(
        "[grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\"]\n\
         \"ballast.vertical_stiffness\" = [1e7, 8.000001e7]\n",
    );
    let (i1, i2) = (ids(&s1), ids(&e));
    assert_eq!(i1[0], i2[0]);
    assert_ne!(i1[1], i2[1]);
    assert_eq!(i1[2], i2[2]);
    assert_ne!(i1[3], i2[3]);
    // A solver option is part of the identity too.
    let f = study("[base]\n\"receptance.rails\" = \"right\"\n");
    assert_ne!(ids(&f), ids(&study("")));
}

#[test]
fn the_id_is_the_hash_of_the_resolved_case() {
    // Not pinned to a literal: the model's defaults are still moving, and any change of a
    // default must (and does) change the ids. What is fixed is how the id is made.
    let s = study("[base]\n\"layout.sleepers\" = 40\n[repeats]\ncount = 2\n");
    for c in s.cases() {
        assert_eq!(c.id.len(), 16);
        assert!(c.id.chars().all(|ch| ch.is_ascii_hexdigit()));
        let (id, seed) = case_identity(&c);
        assert_eq!((id.as_str(), seed), (c.id.as_str(), c.seed));
        assert_eq!(format!("{:016x}", c.seed), c.id);
    }
}

#[test]
fn resolved_toml_reproduces_the_cases() {
    let s = study(
        "[base]\n\"layout.sleepers\" = 30\n\
         \"receptance.frequencies\" = { start = 1, stop = 3000, count = 50, spacing = \"log\" }\n\
         [grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\"]\n\
         \"ballast.vertical_damping\" = { start = 0.1e4, stop = 0.5e4, step = 0.1e4 }\n\
         [[zip]]\n\"ballast.lateral_stiffness\" = [2e7, 5e7]\n\"ballast.lateral_damping\" = [1e4, 2e4]\n\
         [[case]]\n\"sleeper.kind\" = \"solid\"\n[repeats]\ncount = 2\n",
    );
    let text = s.resolved_toml();
    let again = Study::from_str(&text, Path::new("resolved.toml"))
        .unwrap_or_else(|e| panic!("{e}\n---\n{text}"));
    assert_eq!(ids(&s), ids(&again), "{text}");
    assert_eq!(s.cases(), again.cases());
    assert_eq!(again.name, "t");
    assert!(text.contains("\"layout.sleepers\" = 30\n"), "{text}");
    assert!(text.contains("\"rail.young_modulus\" = "), "{text}");
    assert!(
        !text.contains("\"sleeper.kind\" = \"beam\""),
        "axis paths are not in [base]"
    );
    // Resolving is idempotent.
    assert_eq!(
        again.resolved_toml().lines().skip(4).collect::<Vec<_>>(),
        text.lines().skip(4).collect::<Vec<_>>()
    );
}

#[test]
fn an_unedited_resolved_copy_is_the_same_study_and_an_edited_one_is_not() {
    let s = study(
        "[base]\n\"layout.sleepers\" = 12\n[grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\"]\n",
    );
    let text = s.resolved_toml();
    let copy = Study::from_str(&text, Path::new("elsewhere/manifest.toml")).unwrap();
    // The copy names its source, so it resolves to itself byte for byte (a fixed point:
    // runs of the copy write the same manifest.toml and metadata as runs of the source).
    assert_eq!(copy.manifest_hash(), s.manifest_hash());
    assert_eq!(copy.resolved_toml(), text);
    assert_eq!(ids(&copy), ids(&s));
    // An edited copy is a manifest of its own, with its own hash.
    let edited = text.replace("\"layout.sleepers\" = 12", "\"layout.sleepers\" = 13");
    assert_ne!(edited, text);
    let e = Study::from_str(&edited, Path::new("elsewhere/manifest.toml")).unwrap();
    assert_ne!(e.manifest_hash(), s.manifest_hash());
    assert!(
        e.resolved_toml()
            .contains("# Source: elsewhere/manifest.toml, sha256 ")
    );
}

#[test]
fn study_kind_names() {
    assert_eq!(
        StudyKind::from_name("receptance"),
        Ok(StudyKind::Receptance)
    );
    assert_eq!(StudyKind::from_name("time"), Ok(StudyKind::Time));
    assert_eq!(StudyKind::Time.name(), "time");
    assert!(StudyKind::PLANNED.is_empty());
    assert!(
        StudyKind::from_name("x")
            .unwrap_err()
            .contains("unknown study kind")
    );
}

#[test]
fn the_example_manifest_expands_to_the_three_sleeper_types() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/sleeper-receptance.toml");
    let s = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.name, "sleeper-receptance");
    assert_eq!(s.kind, StudyKind::Receptance);
    let cases = s.cases();
    let kinds: Vec<_> = cases.iter().map(|c| c.params.sleeper.kind).collect();
    assert_eq!(kinds, SleeperKind::ALL);
    for c in &cases {
        let r = &c.receptance;
        assert_eq!(r.frequencies.len(), 120);
        assert_eq!((r.frequencies[0], r.frequencies[119]), (1.0, 3000.0));
        assert_eq!(r.directions, [Direction::Vertical, Direction::Lateral]);
        assert_eq!(r.positions, [Position::Midspan, Position::Sleeper]);
        let mut default = TrackParams::default();
        default.sleeper.kind = c.params.sleeper.kind;
        default.layout.sleepers = 40;
        // 1–3000 Hz, vertical and lateral: the rail mesh that holds 2 % to 3 kHz.
        default.layout.rail_elements_per_bay = 64;
        assert_eq!(c.params, default, "the default track, 40 sleepers long");
    }
    assert_eq!(s.varied_paths(), ["sleeper.kind"]);
}

#[test]
fn tangential_support_is_a_manifest_choice_that_keeps_existing_ids() {
    use crate::model::params::TangentialSupport;
    // The option came after ids were stored: at its default it must give the pinned ids
    // (receptance_ids_did_not_change_with_time_studies), set it must give new ones.
    let direct = "\"receptance.method\" = \"direct\"\n\"layout.rail_elements_per_bay\" = 16\n";
    let bottom = study(&format!(
        "[base]\n\"ballast.tangential_support\" = \"bottom\"\n{direct}"
    ));
    assert_eq!(ids(&bottom), [DEFAULT_RECEPTANCE_ID]);
    let s = study(&format!(
        "[base]\n{direct}[grid]\n\"ballast.tangential_support\" = [\"bottom\", \"sides\"]\n"
    ));
    let cases = s.cases();
    assert_eq!(cases[0].id, DEFAULT_RECEPTANCE_ID);
    assert_ne!(cases[1].id, cases[0].id);
    assert_eq!(
        cases[1].params.ballast.tangential_support,
        TangentialSupport::Sides
    );
    // The resolved manifest spells it out and reproduces both.
    let again = Study::from_str(&s.resolved_toml(), Path::new("resolved.toml")).unwrap();
    assert_eq!(ids(&again), ids(&s));
    let err = Study::from_str(
        "[base]\n\"ballast.tangential_support\" = \"side\"\n",
        Path::new("m.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("\"bottom\", \"sides\""), "{err}");
}

// ---- time studies ------------------------------------------------------------------------

/// The id of the default receptance case solved by the direct method (an empty manifest
/// but `receptance.method = "direct"`): since the rail mesh default went from 4 to 16
/// elements per bay (issue 17; its results changed, so its id did).
const DEFAULT_RECEPTANCE_ID: &str = "d981511b1f844a6b";

#[test]
fn receptance_ids_did_not_change_with_time_studies() {
    // Computed with the build before the `time` kind existed (same TrackParams defaults and
    // MODEL_VERSION), when every receptance was solved directly. A change of a track
    // default or of MODEL_VERSION changes these ids on purpose; adding option groups for
    // other kinds must not. The changes of defaults since are undone here by setting the
    // old values, which must give the stored ids: the rail mesh (4 → 16 elements per bay,
    // issue 17) and the method (`receptance.method = "direct"`; the reduced method, the
    // default since issue 15, makes cases of its own:
    // the_direct_method_keeps_the_ids_of_before_the_reduced_method in id.rs).
    let old_mesh = "\"layout.rail_elements_per_bay\" = 4\n\"receptance.method\" = \"direct\"\n";
    assert_eq!(
        ids(&study(&format!("[base]\n{old_mesh}"))),
        ["1c26ad2fbad47150"]
    );
    // The default sweep (1–3000 Hz) now gets 64 rail elements a bay, so the default
    // case's id is that of 16 set explicitly only when 16 is set.
    let mesh16 = "\"layout.rail_elements_per_bay\" = 16\n";
    assert_eq!(
        ids(&study(&format!(
            "[base]\n{mesh16}\"receptance.method\" = \"direct\"\n"
        ))),
        [DEFAULT_RECEPTANCE_ID]
    );
    assert_ne!(
        ids(&study("[base]\n\"receptance.method\" = \"direct\"\n")),
        [DEFAULT_RECEPTANCE_ID]
    );
    assert_ne!(ids(&study("")), [DEFAULT_RECEPTANCE_ID]);
    let s = study(&format!(
        "[base]\n{old_mesh}\"layout.sleepers\" = 40\n\"receptance.directions\" = [\"vertical\",\"lateral\"]\n\
         [grid]\n\"sleeper.kind\" = [\"rigid\",\"beam\",\"solid\"]\n[repeats]\ncount = 2\n",
    ));
    assert_eq!(
        ids(&s),
        [
            "c0c7da2b6e4c2160",
            "7b2e0e890dcbd5da",
            "44c04ae59f9a5757",
            "c65eb8000f853374",
            "8d575bd882273ee7",
            "3b6076f4ecd9fb9b"
        ]
    );
    // The receptance quick study of ballast 0.1 (studies/quick.toml before it became a
    // time study): its ids must not change.
    let text = RECEPTANCE_QUICK.replacen("[base]\n", &format!("[base]\n{old_mesh}"), 1);
    let quick = Study::from_str(&text, Path::new("quick.toml")).unwrap();
    assert_eq!(
        ids(&quick),
        ["a42a5dc76740aecb", "1790c69dfbdaad21", "34d4d7d069ecc3c0"]
    );
    // A receptance case carries the other kinds' defaults.
    let c = &s.cases()[0];
    assert_eq!(c.kind, StudyKind::Receptance);
    assert_eq!(c.vehicle, VehicleParams::default());
    assert_eq!(c.contact, ContactParams::default());
    assert!(c.input_files.is_empty());
    assert_eq!(c.estimated_time_output(), None);
}

/// The rail mesh of a case that does not set it: a receptance case's from its highest
/// frequency and directions, a time case's from the highest frequency its irregularity
/// excites; a value set anywhere (base, axis, `[[case]]`) wins.
#[test]
fn the_rail_mesh_default_follows_the_frequencies_unless_set() {
    let mesh = |s: &Study| -> Vec<usize> {
        s.cases()
            .iter()
            .map(|c| c.params.layout.rail_elements_per_bay)
            .collect()
    };
    // Receptance: 16 to 2.4 kHz vertically and 600 Hz laterally, 32 to 2.5 / 2.3 kHz,
    // 64 above; the default sweep is 1–3000 Hz.
    assert_eq!(mesh(&study("")), [64]);
    let f = |list: &str, dirs: &str| {
        mesh(&study(&format!(
            "[base]\n\"receptance.frequencies\" = {list}\n\"receptance.directions\" = {dirs}\n"
        )))
    };
    assert_eq!(f("[10.0, 2400.0]", "[\"vertical\"]"), [16]);
    assert_eq!(f("[10.0, 2500.0]", "[\"vertical\"]"), [32]);
    assert_eq!(f("[10.0, 2600.0]", "[\"vertical\"]"), [64]);
    assert_eq!(f("[10.0, 600.0]", "[\"lateral\"]"), [16]);
    assert_eq!(f("[10.0, 2400.0]", "[\"vertical\", \"lateral\"]"), [64]);
    assert_eq!(f("[10.0, 1000.0]", "[\"vertical\", \"lateral\"]"), [32]);
    let s = study(
        "[base]\n\"receptance.frequencies\" = [10.0, 100.0]\n\
         [grid]\n\"receptance.directions\" = [\"vertical\", \"lateral\"]\n\
         [[case]]\n\"layout.rail_elements_per_bay\" = 8\n\"receptance.frequencies\" = [3000.0]\n",
    );
    assert_eq!(mesh(&s), [16, 16, 8]);
    assert_eq!(
        mesh(&study("[base]\n\"layout.rail_elements_per_bay\" = 4\n")),
        [4]
    );
    // Time: 16 up to 600 Hz of excitation (german-low at 200 km/h: 55.6 Hz), 32 above
    // (short waves down to 0.01 m: 5.6 kHz); a smooth track keeps 16.
    let t = time_study(
        "[grid]\n\"time.irregularity\" = [\"german-low\", \"german-low+short-wave\", \"none\"]\n",
    );
    assert_eq!(mesh(&t), [16, 32, 16]);
    let t = time_study(
        "[base]\n\"time.irregularity\" = \"short-wave\"\n\"layout.rail_elements_per_bay\" = 8\n",
    );
    assert_eq!(mesh(&t), [8]);
    // The excitation frequency itself: speed / shortest wavelength.
    let c = &time_study("[base]\n\"time.irregularity\" = \"short-wave\"\n\"time.speed\" = 36.0\n")
        .cases()[0];
    assert!((excitation_frequency(&c.time, &c.input_files) - 1000.0).abs() < 1e-9);
    assert_eq!(c.params.layout.rail_elements_per_bay, 32);
    let c = &time_study("[base]\n\"time.irregularity\" = \"short-wave\"\n\"time.speed\" = 18.0\n")
        .cases()[0];
    assert_eq!(c.params.layout.rail_elements_per_bay, 16, "500 Hz");
}

#[test]
fn time_defaults() {
    let s = time_study("[base]\n\"time.seed\" = 1\n");
    assert_eq!(s.kind, StudyKind::Time);
    let cases = s.cases();
    assert_eq!(cases.len(), 1);
    let c = &cases[0];
    assert_eq!(c.kind, StudyKind::Time);
    let cwd = std::env::current_dir().unwrap();
    assert_eq!(
        c.time,
        TimeOptions {
            base_dir: Some(cwd),
            ..TimeOptions::default()
        }
    );
    let t = &c.time;
    assert_eq!((t.speed, t.dt, t.scheme), (200.0, 1e-4, Scheme::Houbolt));
    assert_eq!((t.margin, t.lead_in, t.seed), (6.0, 5.0, 1));
    assert_eq!(t.irregularity, "german-low");
    assert_eq!(t.log_groups, LogGroup::ALL);
    assert_eq!(c.vehicle, VehicleParams::default());
    assert_eq!(c.contact, ContactParams::default());
    assert_eq!(c.receptance, ReceptanceOptions::default());
    assert!(c.input_files.is_empty());
    assert_eq!(c.irregularity_seed(), 1);
    // The travelling window of 80 sleepers, 100 m over a synthesized irregularity.
    assert_eq!((t.track, t.window), (TrackMode::Window, 80));
    assert_eq!(c.run_distance(), 100.0);
    let e = s.estimated_time_output();
    assert_eq!(
        e.steps,
        (c.run_distance() / (200.0 / 3.6) / 1e-4).floor() as usize
    );
    assert_eq!(e.maxima_rows, 1);
    // Sleepers passed after the 15 m of lead-in and run-up: (85 + 20) / 0.6 + 1; one
    // partial section at each end of the 85 m: 2 × 36 rows.
    assert_eq!(e.envelope_rows, 176);
    assert_eq!(e.section_rows, 2 * 36);
    // 60 signals (all outputs but the iteration count) × 500 Welch bins (10 Hz … 5 kHz).
    assert_eq!(e.psd_rows, 60 * 500);
    assert!(e.mcap_bytes > 0);
    assert_eq!(s.estimated_receptance_rows(), 0);
}

#[test]
fn time_manifest_axes_expand_to_typed_cases() {
    let s = time_study(
        "[base]\n\"time.margin\" = 6.0\n\"time.speed\" = 250\n\"time.scheme\" = \"newmark\"\n\
         \"time.log_groups\" = \"wheel\"\n\
         [grid]\n\"sleeper.kind\" = [\"rigid\", \"solid\"]\n\
         \"time.irregularity\" = [\"german-low\", \"us-class-6 + short-wave\", \"none\"]\n\
         \"time.seed\" = [1, 2]\n\
         [[zip]]\n\"time.log\" = [true, false]\n\"time.log_decimation\" = [10, 20]\n",
    );
    let cases = s.cases();
    assert_eq!(cases.len(), 2 * 3 * 2 * 2);
    assert_eq!(
        s.varied_paths(),
        [
            "sleeper.kind",
            "time.irregularity",
            "time.seed",
            "time.log",
            "time.log_decimation"
        ]
    );
    for c in &cases {
        assert_eq!(c.time.speed, 250.0, "integers widen to floats");
        assert_eq!(c.time.scheme, Scheme::Newmark);
        assert_eq!(c.time.log_groups, [LogGroup::Wheel]);
    }
    // Last axis fastest: case 7 = rigid, us-class-6+short-wave, seed 2, zip entry 1.
    let c = &cases[7];
    assert_eq!(c.origin, CaseOrigin::Grid(vec![0, 1, 1, 1]));
    assert_eq!(c.params.sleeper.kind, SleeperKind::Rigid);
    assert_eq!(c.time.irregularity, "us-class-6 + short-wave");
    let spec = c.time.irregularity_spec().unwrap();
    assert_eq!(spec.to_string(), "us-class-6+short-wave");
    assert!(spec.has_short_wave());
    assert_eq!(c.time.seed, 2);
    assert_eq!((c.time.log, c.time.log_decimation), (false, 20));
    assert_eq!(
        varied(c, "time.irregularity"),
        VariedValue::Str("us-class-6 + short-wave".into())
    );
    assert_eq!(varied(c, "time.seed"), VariedValue::Int(2));
    assert_eq!(varied(c, "time.log"), VariedValue::Bool(false));
    assert_eq!(varied(c, "sleeper.kind"), VariedValue::Str("rigid".into()));
    // "none" is a smooth track.
    let smooth = &cases[8];
    assert_eq!(smooth.time.irregularity, "none");
    assert_eq!(smooth.time.irregularity_spec(), None);
    // The same seed and irregularity give the same track whatever the sleeper type.
    let solid = &cases[12 + 7];
    assert_eq!(solid.params.sleeper.kind, SleeperKind::Solid);
    assert_eq!(solid.time, c.time);
    assert_eq!(solid.irregularity_seed(), c.irregularity_seed());
    assert_ne!(solid.id, c.id);
    let all: BTreeSet<_> = ids(&s).into_iter().collect();
    assert_eq!(all.len(), cases.len());
}

#[test]
fn vehicle_and_contact_parameters_by_path() {
    let leaf = paths::schema().leaf("vehicle.primary_stiffness").unwrap();
    assert_eq!(leaf.kind, paths::LeafKind::FloatArray(3));
    assert_eq!(
        paths::schema().leaf("contact.friction").unwrap().kind,
        paths::LeafKind::Float
    );
    let s = time_study(
        "[base]\n\"time.margin\" = 6.0\n\"vehicle.car_mass\" = 40000\n\
         \"vehicle.primary_stiffness\" = [1e7, 5000000, 1.5e6]\n\
         contact = { friction = 0.2 }\n\
         [grid]\n\"vehicle.secondary_stiffness\" = [[1e5, 1e5, 3e5], [2e5, 2e5, 4e5]]\n\
         [[case]]\n\"vehicle.wheelset_mass\" = 2000\n",
    );
    let cases = s.cases();
    assert_eq!(cases.len(), 3);
    for c in &cases {
        assert_eq!(c.vehicle.car_mass, 40000.0);
        assert_eq!(c.vehicle.primary_stiffness, [1e7, 5e6, 1.5e6]);
        assert_eq!(c.contact.friction, 0.2);
    }
    assert_eq!(cases[1].vehicle.secondary_stiffness, [2e5, 2e5, 4e5]);
    assert_eq!(
        varied(&cases[1], "vehicle.secondary_stiffness"),
        VariedValue::Str("200000.0,200000.0,400000.0".into())
    );
    let default = VehicleParams::default();
    assert_eq!(
        cases[2].vehicle.secondary_stiffness,
        default.secondary_stiffness
    );
    assert_eq!(cases[2].vehicle.wheelset_mass, 2000.0);
    assert_eq!(cases[0].vehicle.bogie_mass, default.bogie_mass);
    // The resolved manifest spells out the time-study groups, not the receptance ones.
    let text = s.resolved_toml();
    assert!(text.contains("\"vehicle.car_mass\" = 40000.0\n"), "{text}");
    assert!(text.contains("\"contact.friction\" = 0.2\n"), "{text}");
    assert!(text.contains("\"time.scheme\" = \"houbolt\"\n"), "{text}");
    assert!(!text.contains("receptance."), "{text}");
    let again = Study::from_str(&text, Path::new("resolved.toml"))
        .unwrap_or_else(|e| panic!("{e}\n---\n{text}"));
    assert_eq!(s.cases(), again.cases());
}

#[test]
fn time_ids_are_stable_and_distinct_from_receptance_ids() {
    let body = "[base]\n\"time.margin\" = 6.0\n\
                [grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\"]\n\"time.seed\" = [1, 2]\n";
    let (a, b) = (time_study(body), time_study(body));
    assert_eq!(ids(&a), ids(&b));
    for c in a.case_list() {
        assert_eq!(case_identity(c), (c.id.clone(), c.seed));
    }
    // The same track in a receptance study is a different case.
    let r = study(
        "[base]\n\"layout.sleepers\" = 140\n[grid]\n\"sleeper.kind\" = [\"rigid\", \"beam\"]\n",
    );
    let time_ids: BTreeSet<_> = ids(&a).into_iter().collect();
    assert!(ids(&r).iter().all(|id| !time_ids.contains(id)));
    // Spelling of the irregularity does not matter; its value does.
    let spelled = time_study(&format!(
        "{body}\"time.irregularity\" = [\" german-low \"]\n"
    ));
    assert_eq!(ids(&a), ids(&spelled));
    let other = time_study(&format!(
        "{body}\"time.irregularity\" = [\"german-high\"]\n"
    ));
    assert!(ids(&other).iter().all(|id| !time_ids.contains(id)));
    // Repeats: distinct ids and irregularity seeds, repeat 0 = the unrepeated case.
    let rep = time_study(&format!("{body}[repeats]\ncount = 2\n"));
    let cases = rep.cases();
    assert_eq!(cases[0].id, a.cases()[0].id);
    assert_eq!(cases[1].irregularity_seed(), 1 + (1 << 32));
    assert_eq!(cases[2].irregularity_seed(), 2);
}

#[test]
fn irregularity_files_are_relative_to_the_manifest_and_hashed() {
    let dir = tempfile::tempdir().unwrap();
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/measured_ok.csv");
    std::fs::create_dir(dir.path().join("data")).unwrap();
    let csv = dir.path().join("data/line.csv");
    std::fs::copy(&data, &csv).unwrap();
    let manifest = dir.path().join("m.toml");
    std::fs::write(
        &manifest,
        format!(
            "{TIME_HEAD}[base]\n\"time.track\" = \"finite\"\n\"layout.sleepers\" = 140\n\
             \"time.irregularity\" = \"measured:data/line.csv+short-wave\"\n"
        ),
    )
    .unwrap();
    let s = Study::load(&manifest).unwrap_or_else(|e| panic!("{e}"));
    let c = &s.cases()[0];
    assert_eq!(c.input_files.len(), 1);
    let f = &c.input_files[0];
    assert_eq!(f.written, "data/line.csv");
    assert_eq!(f.path, csv);
    assert_eq!(f.sha256, sha256_hex(&std::fs::read(&csv).unwrap()));
    // The parsed spec points at the file whatever the current directory.
    let spec = c.time.irregularity_spec().unwrap();
    assert_eq!(spec.terms[0], SpecTerm::Measured(csv.clone()));
    // The resolved manifest, written elsewhere, names the file absolutely: same ids.
    let elsewhere = tempfile::tempdir().unwrap();
    let resolved = elsewhere.path().join("manifest.toml");
    std::fs::write(&resolved, s.resolved_toml()).unwrap();
    let again = Study::load(&resolved).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(ids(&again), ids(&s));
    // A moved study directory keeps its ids; a changed file changes them.
    let moved = tempfile::tempdir().unwrap();
    std::fs::create_dir(moved.path().join("data")).unwrap();
    std::fs::copy(&csv, moved.path().join("data/line.csv")).unwrap();
    std::fs::copy(&manifest, moved.path().join("m.toml")).unwrap();
    let m = Study::load(&moved.path().join("m.toml")).unwrap();
    assert_eq!(ids(&m), ids(&s));
    let mut text = std::fs::read_to_string(&csv).unwrap();
    text.push_str("# a changed file\n");
    std::fs::write(moved.path().join("data/line.csv"), text).unwrap();
    let changed = Study::load(&moved.path().join("m.toml")).unwrap();
    assert_ne!(ids(&changed), ids(&s));
}

/// studies/quick.toml as it was when it was a receptance study (ids pinned above).
const RECEPTANCE_QUICK: &str = r#"# The quick study: what `ballast run` computes when given no manifest (it is built into
# the program). The three sleeper models, vertical and lateral receptances at mid-span
# and over a sleeper, on a 40-sleeper track; about a minute on 2 cores.
#
#     ballast plan studies/quick.toml
#     ballast run  studies/quick.toml     # results in results/quick/

[study]
name = "quick"
description = "Receptances of the rigid, beam and solid sleeper models (vertical and lateral, mid-span and over a sleeper), 40 sleepers, 120 frequencies 5-3000 Hz"
kind = "receptance"

[base]
# A shorter track than the default 60 sleepers, so that the study is quick; the probes
# are still 11.7 m from the free rail ends.
"layout.sleepers" = 40
"receptance.frequencies" = { start = 5.0, stop = 3000.0, count = 120, spacing = "log" }
"receptance.directions" = ["vertical", "lateral"]
"receptance.positions" = ["midspan", "sleeper"]
"receptance.rails" = "both"

[grid]
"sleeper.kind" = ["rigid", "beam", "solid"]
"#;
