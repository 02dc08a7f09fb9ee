//! Case identity: a content hash of everything that determines a case's numbers.
//!
//! `id` = the first 16 hex digits of SHA-256 over the canonical JSON (serde_json of the
//! typed structs: fields in declaration order, floats in shortest round-trip form) of
//!
//! - receptance cases: `{ model_version, kind, repeat, params, receptance }` (exactly as
//!   before time studies existed, so receptance ids did not change);
//! - time cases: `{ model_version, kind, repeat, params, vehicle, contact, time }`, where
//!   `time.irregularity` is replaced by its canonical form: the parsed specification's
//!   [`Display`](crate::model::irregularity::spec::IrregularitySpec) (so
//!   `"german-low + short-wave"` and `"german-low+short-wave"` are the same case), with
//!   each `measured:`/`table:` file named by the SHA-256 of its content instead of its path
//!   (`measured:sha256:…`). A changed file therefore changes the id (its cases rerun),
//!   while moving the study directory, or the file, does not.
//!
//! The contact's profiles are named canonically too ([`canonical_contact`]): a built-in by
//! its lowercase name, a file by `sha256:` and its content's hash.
//!
//! Parameter fields added after ids were first stored (so far `ballast.tangential_support`,
//! `receptance.points` and `receptance.tolerance`; and the profile fields of `contact`,
//! left out of a case whose `contact.geometry` is `"conical"`, whose id is then the one it
//! had before profiles) are left out of that JSON while they hold their default
//! ([`serialize_for_case_id`](crate::model::params::serialize_for_case_id)): a new option
//! changes the ids of the cases that set it and of no others.
//!
//! `receptance.method` is the exception, deliberately: it is left out when `direct`, the
//! method every stored result was computed with, so those results keep their ids, and
//! enters (with `receptance.tolerance`, when not the default) when `reduced`, the default
//! since. A reduced value differs from the direct one by less than the tolerance, not by
//! nothing, so a study rerun with the default method computes its cases afresh rather than
//! mixing the two; the direct method ignores the tolerance, so for the id it is taken at
//! its default then (`direct` cases that differ only in `tolerance` are one case).
//!
//! `seed` = the same first 8 bytes as a big-endian `u64`, so `format!("{seed:016x}") == id`.
//! Nothing else enters: not the study name, the manifest's formatting or comments, the
//! order of axes, the case's position in the study, the manifest's directory, the machine
//! or the thread count. Two studies that share a case share its id (and its results can be
//! recognised as such).
//!
//! The irregularity of a time case is seeded by `time.seed` (and the repeat), not by this
//! seed: see [`TimeOptions::irregularity_seed`].

use super::options::{ReceptanceOptions, TimeOptions, parse_irregularity};
use super::{Case, InputFile, StudyKind};
use crate::model::contact::ContactParams;
use crate::model::irregularity::spec::SpecTerm;
use crate::model::params::TrackParams;
use crate::model::vehicle::VehicleParams;
use crate::solve::receptance::{DEFAULT_TOLERANCE, Method};
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::path::PathBuf;

/// Version of the model's numerics. Part of every case id: bump it when a change to the
/// model or solvers changes results for unchanged parameters, so that stored results are
/// recognised as stale and rerun.
pub const MODEL_VERSION: &str = "ballast-model-1";

#[derive(Serialize)]
struct IdInput<'a> {
    model_version: &'a str,
    kind: &'a str,
    repeat: u32,
    params: &'a TrackParams,
    #[serde(skip_serializing_if = "Option::is_none")]
    receptance: Option<&'a ReceptanceOptions>,
    #[serde(skip_serializing_if = "Option::is_none")]
    vehicle: Option<&'a VehicleParams>,
    #[serde(skip_serializing_if = "Option::is_none")]
    contact: Option<&'a ContactParams>,
    #[serde(skip_serializing_if = "Option::is_none")]
    time: Option<&'a TimeOptions>,
}

/// `time.irregularity` in the form the id uses (see the module docs): canonical, with
/// files named by their content hash from `files` (by the path as written). Text that does
/// not parse is used as written.
pub(crate) fn canonical_irregularity(time: &TimeOptions, files: &[InputFile]) -> String {
    let Ok(Some(spec)) = parse_irregularity(&time.irregularity) else {
        return time.irregularity.trim().to_owned();
    };
    let by_hash = |p: &PathBuf| {
        let written = p.display().to_string();
        match files.iter().find(|f| f.written == written) {
            Some(f) => PathBuf::from(format!("sha256:{}", f.sha256)),
            None => p.clone(),
        }
    };
    let terms = spec
        .terms
        .iter()
        .map(|t| match t {
            SpecTerm::Table(p) => SpecTerm::Table(by_hash(p)),
            SpecTerm::Measured(p) => SpecTerm::Measured(by_hash(p)),
            other => other.clone(),
        })
        .collect();
    crate::model::irregularity::spec::IrregularitySpec { terms }.to_string()
}

/// `contact` in the form the id uses: the profiles named canonically — a built-in by its
/// lowercase name (`"s1002"`, `"60e1"` for `"UIC60"` too), a file by the SHA-256 of its
/// content from `files` (`"sha256:…"`), so that moving a profile file does not change the
/// id and editing it does.
pub(crate) fn canonical_contact(contact: &ContactParams, files: &[InputFile]) -> ContactParams {
    use crate::model::contact::profile::{ProfileKind, ProfileSource};
    let name = |text: &str, kind| match ProfileSource::parse(text, kind) {
        Ok(ProfileSource::S1002) => "s1002".to_string(),
        Ok(ProfileSource::Rail60E1) => "60e1".to_string(),
        Ok(ProfileSource::File(p)) => {
            let written = p.display().to_string();
            files
                .iter()
                .find(|f| f.written == written)
                .map_or(text.trim().to_string(), |f| format!("sha256:{}", f.sha256))
        }
        Err(_) => text.trim().to_string(),
    };
    ContactParams {
        wheel_profile: name(&contact.wheel_profile, ProfileKind::Wheel),
        rail_profile: name(&contact.rail_profile, ProfileKind::Rail),
        ..contact.clone()
    }
}

/// Lowercase hex of `bytes`.
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of `bytes`, lowercase hex (64 digits).
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// `(id, seed)` of a case, from its kind, repeat, parameters, options and input files
/// (its `index`, `id`, `seed`, `varied` and `origin` do not enter).
pub fn case_identity(case: &Case) -> (String, u64) {
    let time;
    let receptance;
    let contact;
    let mut input = IdInput {
        model_version: MODEL_VERSION,
        kind: case.kind.name(),
        repeat: case.repeat,
        params: &case.params,
        receptance: None,
        vehicle: None,
        contact: None,
        time: None,
    };
    match case.kind {
        StudyKind::Receptance => {
            if case.receptance.method == Method::Direct {
                receptance = ReceptanceOptions {
                    tolerance: DEFAULT_TOLERANCE,
                    ..case.receptance.clone()
                };
                input.receptance = Some(&receptance);
            } else {
                input.receptance = Some(&case.receptance);
            }
        }
        StudyKind::Time => {
            time = TimeOptions {
                irregularity: canonical_irregularity(&case.time, &case.input_files),
                ..case.time.clone()
            };
            contact = canonical_contact(&case.contact, &case.input_files);
            input.vehicle = Some(&case.vehicle);
            input.contact = Some(&contact);
            input.time = Some(&time);
        }
    }
    // Fields added after ids were first stored are left out while at their default.
    let json = crate::model::params::serialize_for_case_id(|| serde_json::to_vec(&input))
        .expect("parameters serialize to JSON");
    let digest = Sha256::digest(&json);
    let first: [u8; 8] = digest[..8].try_into().expect("sha256 has 32 bytes");
    (hex(&first), u64::from_be_bytes(first))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::CaseOrigin;

    fn case(kind: StudyKind) -> Case {
        Case {
            index: 0,
            id: String::new(),
            seed: 0,
            repeat: 0,
            kind,
            params: TrackParams::default(),
            receptance: ReceptanceOptions::default(),
            time: TimeOptions::default(),
            vehicle: VehicleParams::default(),
            contact: ContactParams::default(),
            input_files: Vec::new(),
            varied: Vec::new(),
            origin: CaseOrigin::Grid(Vec::new()),
        }
    }

    #[test]
    fn id_and_seed_are_the_same_bits() {
        let (id, seed) = case_identity(&case(StudyKind::Receptance));
        assert_eq!(id.len(), 16);
        assert_eq!(format!("{seed:016x}"), id);
    }

    #[test]
    fn every_input_changes_the_id() {
        let c = case(StudyKind::Receptance);
        let base = case_identity(&c).0;
        assert_eq!(base, case_identity(&c).0);
        let mut c1 = c.clone();
        c1.repeat = 1;
        assert_ne!(base, case_identity(&c1).0);
        let mut c2 = c.clone();
        c2.params.rail.rayleigh_beta = 1e-12;
        assert_ne!(base, case_identity(&c2).0);
        let mut c3 = c.clone();
        c3.receptance.frequencies[150] *= 1.0 + f64::EPSILON;
        assert_ne!(base, case_identity(&c3).0);
        let mut c3b = c.clone();
        c3b.receptance.points.pop();
        assert_ne!(base, case_identity(&c3b).0);
        // What does not enter.
        let mut c4 = c.clone();
        c4.index = 7;
        c4.id = "x".into();
        c4.varied = vec![("a".into(), crate::study::VariedValue::Int(1))];
        c4.origin = CaseOrigin::Explicit(3);
        assert_eq!(base, case_identity(&c4).0);
        // A receptance case ignores the time-study groups, and the other way round.
        let mut c5 = c.clone();
        c5.time.speed = 100.0;
        c5.vehicle.car_mass = 1.0;
        assert_eq!(base, case_identity(&c5).0);
        let t = case(StudyKind::Time);
        let tid = case_identity(&t).0;
        assert_ne!(base, tid);
        let mut t1 = t.clone();
        t1.receptance.frequencies.pop();
        assert_eq!(tid, case_identity(&t1).0);
        for change in [
            (|c: &mut Case| c.time.speed = 100.0) as fn(&mut Case),
            |c| c.time.seed = 2,
            |c| c.vehicle.car_mass *= 1.0 + f64::EPSILON,
            |c| c.contact.friction = 0.31,
            |c| c.time.irregularity = "none".into(),
        ] {
            let mut t2 = t.clone();
            change(&mut t2);
            assert_ne!(tid, case_identity(&t2).0);
        }
        // The base directory does not enter; the spelling of the specification neither.
        let mut t3 = t.clone();
        t3.time.base_dir = Some("/somewhere".into());
        t3.time.irregularity = " german-low ".into();
        assert_eq!(tid, case_identity(&t3).0);
    }

    #[test]
    fn an_option_added_later_enters_the_id_only_when_set() {
        use crate::model::params::TangentialSupport;
        let c = case(StudyKind::Receptance);
        let base = case_identity(&c).0;
        let mut sides = c.clone();
        sides.params.ballast.tangential_support = TangentialSupport::Sides;
        assert_ne!(base, case_identity(&sides).0);
        // Left out of the id only: TOML and JSON elsewhere carry it.
        assert!(
            c.params
                .to_toml_string()
                .contains("tangential_support = \"bottom\"")
        );
        let json = serde_json::to_string(&c.params).unwrap();
        assert!(json.contains("\"tangential_support\":\"bottom\""), "{json}");
        let id_json = crate::model::params::serialize_for_case_id(|| {
            serde_json::to_string(&c.params).unwrap()
        });
        assert_eq!(
            id_json,
            json.replace(",\"tangential_support\":\"bottom\"", "")
        );
        // And the flag is reset afterwards.
        assert_eq!(serde_json::to_string(&c.params).unwrap(), json);
    }

    #[test]
    fn the_direct_method_keeps_the_ids_of_before_the_reduced_method() {
        // The id of the default receptance case as stored before receptance.method
        // existed (computed then by the direct method, the only one).
        let mut direct = case(StudyKind::Receptance);
        direct.receptance.method = Method::Direct;
        let json = crate::model::params::serialize_for_case_id(|| {
            serde_json::to_string(&direct.receptance).unwrap()
        });
        assert!(
            !json.contains("method") && !json.contains("tolerance"),
            "{json}"
        );
        let id = case_identity(&direct).0;
        // The tolerance does not matter to the direct method.
        let mut d2 = direct.clone();
        d2.receptance.tolerance = 1e-3;
        assert_eq!(id, case_identity(&d2).0);
        // The reduced method (the default) is a case of its own, and so is every
        // tolerance of it.
        let reduced = case(StudyKind::Receptance);
        assert_eq!(reduced.receptance.method, Method::Reduced);
        let rid = case_identity(&reduced).0;
        assert_ne!(id, rid);
        let mut r2 = reduced.clone();
        r2.receptance.tolerance = 1e-8;
        assert_ne!(rid, case_identity(&r2).0);
        let json = crate::model::params::serialize_for_case_id(|| {
            serde_json::to_string(&reduced.receptance).unwrap()
        });
        assert!(json.ends_with(",\"method\":\"reduced\"}"), "{json}");
    }

    #[test]
    fn irregularity_files_enter_by_content() {
        let mut t = case(StudyKind::Time);
        t.time.irregularity = "measured:a/x.csv + short-wave".into();
        let file = |sha: &str| InputFile {
            written: "a/x.csv".into(),
            path: "/abs/a/x.csv".into(),
            sha256: sha.into(),
            extent_m: Some((0.0, 100.0)),
            shortest_wavelength_m: Some(0.5),
        };
        t.input_files = vec![file("00ff")];
        assert_eq!(
            canonical_irregularity(&t.time, &t.input_files),
            "measured:sha256:00ff+short-wave"
        );
        let id = case_identity(&t).0;
        let mut moved = t.clone();
        moved.input_files[0].path = "/elsewhere/x.csv".into();
        moved.time.base_dir = Some("/elsewhere".into());
        assert_eq!(id, case_identity(&moved).0);
        let mut changed = t.clone();
        changed.input_files = vec![file("00fe")];
        assert_ne!(id, case_identity(&changed).0);
    }

    #[test]
    fn sha256_of_empty_input() {
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }
}
