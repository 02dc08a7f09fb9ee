//! Stage 2, validate: shadow types → a checked [`Plan`] (typed values, every one with the
//! location it came from) → the expanded, validated cases.

use super::error::{Location, ManifestError, Problem, Section};
use super::grid::{MAX_AXIS_VALUES, product};
use super::id::{case_identity, sha256_hex};
use super::options::parse_irregularity;
use super::paths::{Leaf, Resolved, kinds_using, schema, tree_of};
use super::raw::{RawManifest, RawStudy, RawTable, RawValue, SourceMap};
use super::{Case, CaseOrigin, InputFile, StudyKind, VariedValue};
use crate::model::irregularity::measured::parse_measured_csv;
use crate::model::irregularity::spec::SpecTerm;
use crate::model::irregularity::table::parse_table_csv;
use crate::model::params::InvalidParam;
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// Most cases a study may expand to (grid × zips + explicit cases, × repeats).
pub const MAX_CASES: usize = 100_000;
/// Most repeats of each case.
pub const MAX_REPEATS: u32 = 10_000;
/// Longest study name.
pub const MAX_NAME_LEN: usize = 64;
/// Most errors reported at once (after that, the first ones are usually enough).
const MAX_ERRORS: usize = 50;

/// The path of the rail mesh, whose default a case derives from its frequencies (receptance)
/// or its irregularity (time) when the manifest does not set it.
pub(crate) const RAIL_MESH_PATH: &str = "layout.rail_elements_per_bay";

/// One parameter set to one value.
#[derive(Debug, Clone)]
pub(crate) struct Setting {
    pub path: String,
    pub value: toml::Value,
    pub at: Location,
    pub section: Section,
}

/// One parameter of an axis, with its values and where each was written.
#[derive(Debug, Clone)]
pub(crate) struct Member {
    pub path: String,
    pub at: Location,
    pub values: Vec<(toml::Value, Location)>,
}

/// An axis of the product: a `[grid]` entry (one member) or a `[[zip]]` group.
#[derive(Debug, Clone)]
pub(crate) struct Dimension {
    pub section: Section,
    pub members: Vec<Member>,
}

impl Dimension {
    pub fn len(&self) -> usize {
        self.members.first().map_or(0, |m| m.values.len())
    }
}

/// A `[[case]]`.
#[derive(Debug, Clone)]
pub(crate) struct ExplicitCase {
    pub number: usize,
    pub at: Location,
    pub settings: Vec<Setting>,
}

/// A checked manifest, before expansion.
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    pub name: String,
    pub description: String,
    pub kind: StudyKind,
    pub base: Vec<Setting>,
    pub dims: Vec<Dimension>,
    pub explicit: Vec<ExplicitCase>,
    pub repeats: u32,
    /// Paths that vary: axis members in order, then `[[case]]` paths.
    pub varied: Vec<String>,
    /// Where to point errors about the grid as a whole.
    pub grid_at: Location,
    /// The manifest's directory (absolute when it could be made so): relative file paths
    /// in values are taken against it.
    pub base_dir: PathBuf,
}

impl Plan {
    /// Whether the grid contributes cases: it does when it has axes, and, as the single
    /// base case, when there are neither axes nor explicit cases.
    pub fn has_grid_cases(&self) -> bool {
        !self.dims.is_empty() || self.explicit.is_empty()
    }
}

struct Checker<'m, 't> {
    map: &'m SourceMap<'t>,
    errors: Vec<ManifestError>,
}

/// A parameter-table entry after un-nesting (`ballast = { x = 1 }` is `"ballast.x" = 1`).
struct Entry<'r> {
    path: String,
    key_span: Range<usize>,
    value: &'r Spanned<RawValue>,
}

impl<'m, 't> Checker<'m, 't> {
    fn at(&self, span: &Range<usize>) -> Location {
        self.map.span(span)
    }

    fn problem(&mut self, section: Section, path: &str, p: Problem) {
        self.errors.push(ManifestError::Value {
            at: self.at(&p.span),
            section,
            path: path.to_owned(),
            problem: p.text,
        });
    }

    /// The entries of a parameter table with full paths; unknown paths and paths given
    /// twice are reported.
    fn flatten<'r>(&mut self, table: &'r RawTable, section: Section) -> Vec<Entry<'r>> {
        let mut out = Vec::new();
        self.flatten_into(table, "", section, &mut out);
        let mut seen: HashMap<&str, Location> = HashMap::new();
        for e in &out {
            let at = self.at(&e.key_span);
            if let Some(first) = seen.get(e.path.as_str()) {
                self.errors.push(ManifestError::Conflict {
                    at,
                    section,
                    path: e.path.clone(),
                    other: first.clone(),
                    other_section: section,
                    advice: "give each parameter once",
                });
            } else {
                seen.insert(&e.path, at);
            }
        }
        out
    }

    fn flatten_into<'r>(
        &mut self,
        table: &'r RawTable,
        prefix: &str,
        section: Section,
        out: &mut Vec<Entry<'r>>,
    ) {
        let schema = schema();
        for (key, value) in &table.0 {
            let path = if prefix.is_empty() {
                key.get_ref().clone()
            } else {
                format!("{prefix}.{}", key.get_ref())
            };
            if schema.leaf(&path).is_some() {
                out.push(Entry {
                    path,
                    key_span: key.span(),
                    value,
                });
            } else if schema.is_group(&path) {
                if let RawValue::Table(t) = value.get_ref() {
                    self.flatten_into(t, &path, section, out);
                } else {
                    let members = schema.members(&path).join(", ");
                    self.errors.push(ManifestError::Value {
                        at: self.at(&key.span()),
                        section,
                        path: path.clone(),
                        problem: format!(
                            "is a group of parameters, not a parameter; write \
                             \"{path}.<name>\" = …, where <name> is one of: {members}"
                        ),
                    });
                }
            } else {
                self.errors.push(ManifestError::UnknownPath {
                    at: self.at(&key.span()),
                    section,
                    hint: schema.hint(&path),
                    path,
                });
            }
        }
    }

    fn settings(&mut self, table: &RawTable, section: Section) -> Vec<Setting> {
        let entries = self.flatten(table, section);
        let mut out = Vec::new();
        for e in entries {
            let leaf = schema().leaf(&e.path).expect("flatten yields leaves");
            match leaf.value(e.value, false) {
                Ok(value) => out.push(Setting {
                    at: self.at(&e.key_span),
                    path: e.path,
                    value,
                    section,
                }),
                Err(p) => self.problem(section, &e.path, p),
            }
        }
        out
    }

    /// The values of an axis (`distinct`: each must differ, as on a `[grid]` axis; a
    /// `[[zip]]` entry may repeat values as long as the group's combinations differ).
    fn axis_values(
        &self,
        leaf: &Leaf,
        raw: &Spanned<RawValue>,
        section: Section,
        distinct: bool,
    ) -> Result<Vec<(toml::Value, Location)>, Problem> {
        let values = match raw.get_ref() {
            RawValue::Array(items) => {
                if items.is_empty() {
                    return Err(Problem::new(
                        raw.span(),
                        format!(
                            "empty axis: give at least one value ({}), or a range",
                            leaf.expected()
                        ),
                    ));
                }
                if items.len() > MAX_AXIS_VALUES {
                    return Err(Problem::new(
                        raw.span(),
                        format!("{} values; at most {MAX_AXIS_VALUES} per axis", items.len()),
                    ));
                }
                let mut values = Vec::with_capacity(items.len());
                let mut seen: HashMap<String, Location> = HashMap::new();
                for e in items {
                    let v = leaf.value(e, true)?;
                    let at = self.at(&e.span());
                    if distinct {
                        if let Some(first) = seen.get(&v.to_string()) {
                            return Err(Problem::new(
                                e.span(),
                                format!(
                                    "the value {v} is already given at {first}; the values of \
                                     an axis must be distinct"
                                ),
                            ));
                        }
                        seen.insert(v.to_string(), at.clone());
                    }
                    values.push((v, at));
                }
                values
            }
            RawValue::Table(t) if leaf.is_numeric_scalar() => {
                let at = self.at(&raw.span());
                leaf.range_values(t, raw.span())?
                    .into_iter()
                    .map(|v| (v, at.clone()))
                    .collect()
            }
            other => {
                let what = if matches!(section, Section::Zip(_)) {
                    "a [[zip]] entry"
                } else {
                    "an axis"
                };
                let range = if leaf.is_numeric_scalar() {
                    " or a range { start, stop, step } / { start, stop, count, spacing }"
                } else {
                    ""
                };
                return Err(Problem::new(
                    raw.span(),
                    format!(
                        "{what} needs a list of values{range}, each {}; found {} (a fixed \
                         value belongs in [base])",
                        leaf.expected(),
                        other.describe()
                    ),
                ));
            }
        };
        Ok(values)
    }

    fn members(&mut self, table: &RawTable, section: Section) -> Vec<Member> {
        let entries = self.flatten(table, section);
        let mut out = Vec::new();
        for e in entries {
            let leaf = schema().leaf(&e.path).expect("flatten yields leaves");
            match self.axis_values(leaf, e.value, section, section == Section::Grid) {
                Ok(values) => out.push(Member {
                    at: self.at(&e.key_span),
                    path: e.path,
                    values,
                }),
                Err(p) => self.problem(section, &e.path, p),
            }
        }
        out
    }

    fn header(&mut self, raw: Option<&Spanned<RawStudy>>) -> Option<(String, String, StudyKind)> {
        let Some(study) = raw else {
            self.errors.push(ManifestError::Structure {
                at: self.map.at(0),
                key: "[study]".into(),
                message: "missing section; a manifest starts with [study] name = \"…\" and \
                          kind = \"receptance\""
                    .into(),
            });
            return None;
        };
        let header_at = self.at(&study.span());
        let s = study.get_ref();
        let name = match &s.name {
            None => {
                self.errors.push(ManifestError::Study {
                    at: header_at.clone(),
                    field: "name",
                    problem: "missing; give the study a name of lowercase letters a-z, digits, \
                              _ and - (it names the results folder results/<name>/)"
                        .into(),
                });
                None
            }
            Some(n) => match check_name(n.get_ref()) {
                Ok(()) => Some(n.get_ref().clone()),
                Err(problem) => {
                    self.errors.push(ManifestError::Study {
                        at: self.at(&n.span()),
                        field: "name",
                        problem,
                    });
                    None
                }
            },
        };
        let kind = match &s.kind {
            None => {
                self.errors.push(ManifestError::Study {
                    at: header_at,
                    field: "kind",
                    problem: format!("missing; expected {}", StudyKind::accepted()),
                });
                None
            }
            Some(k) => match StudyKind::from_name(k.get_ref()) {
                Ok(kind) => Some(kind),
                Err(problem) => {
                    self.errors.push(ManifestError::Study {
                        at: self.at(&k.span()),
                        field: "kind",
                        problem,
                    });
                    None
                }
            },
        };
        let description = s
            .description
            .as_ref()
            .map(|d| d.get_ref().clone())
            .unwrap_or_default();
        Some((name?, description, kind?))
    }

    fn repeats(&mut self, raw: &RawManifest) -> u32 {
        let Some(count) = raw
            .repeats
            .as_ref()
            .and_then(|r| r.get_ref().count.as_ref())
        else {
            return 1;
        };
        match count.get_ref() {
            RawValue::Integer(n) if (1..=i64::from(MAX_REPEATS)).contains(n) => *n as u32,
            other => {
                self.errors.push(ManifestError::Structure {
                    at: self.at(&count.span()),
                    key: "[repeats] count".into(),
                    message: format!(
                        "expected a whole number from 1 to {MAX_REPEATS}, found {}",
                        other.describe()
                    ),
                });
                1
            }
        }
    }
}

fn check_name(name: &str) -> Result<(), String> {
    const RULE: &str = "use lowercase letters a-z, digits, _ and - (the name becomes the \
                        results folder results/<name>/)";
    if name.is_empty() {
        return Err(format!("must not be empty; {RULE}"));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_' || *c == '-'))
    {
        return Err(format!("\"{name}\" contains {c:?}; {RULE}"));
    }
    if name.chars().count() > MAX_NAME_LEN {
        return Err(format!(
            "\"{name}\" is longer than {MAX_NAME_LEN} characters"
        ));
    }
    Ok(())
}

/// The error for a parameter of a group `kind` does not use, e.g. `receptance.*` in a time
/// study.
fn wrong_kind(kind: StudyKind, path: &str) -> Option<String> {
    let group = path.split('.').next().unwrap_or(path);
    let users = kinds_using(group);
    if users.contains(&kind) {
        return None;
    }
    let users: Vec<String> = users.iter().map(|k| format!("\"{k}\"")).collect();
    Some(format!(
        "has no effect in a {kind} study: the {group}.* parameters are used by {} studies \
         only; remove it (a {kind} study uses {})",
        users.join(" and "),
        std::iter::once("layout, rail, pad, sleeper, ballast")
            .chain(kind.option_groups().iter().copied())
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

/// Stage 2: checks everything that can be checked without expanding. `base_dir`: the
/// manifest's directory.
pub(crate) fn check(
    raw: &RawManifest,
    map: &SourceMap<'_>,
    base_dir: &Path,
) -> Result<Plan, ManifestError> {
    let mut c = Checker {
        map,
        errors: Vec::new(),
    };
    let header = c.header(raw.study.as_ref());
    let repeats = c.repeats(raw);

    let base = match &raw.base {
        Some(t) => c.settings(t.get_ref(), Section::Base),
        None => Vec::new(),
    };
    let mut dims = Vec::new();
    if let Some(grid) = &raw.grid {
        for m in c.members(grid.get_ref(), Section::Grid) {
            dims.push(Dimension {
                section: Section::Grid,
                members: vec![m],
            });
        }
    }
    for (i, z) in raw.zip.iter().enumerate() {
        let section = Section::Zip(i + 1);
        let members = c.members(z.get_ref(), section);
        if z.get_ref().0.is_empty() {
            c.errors.push(ManifestError::Structure {
                at: c.at(&z.span()),
                key: section.to_string(),
                message: "empty group; list two or more parameters with equal-length lists".into(),
            });
            continue;
        }
        let Some(first) = members.first() else {
            continue;
        };
        let mut ok = true;
        for m in &members[1..] {
            if m.values.len() != first.values.len() {
                ok = false;
                c.errors.push(ManifestError::Value {
                    at: m.at.clone(),
                    section,
                    path: m.path.clone(),
                    problem: format!(
                        "has {} values but \"{}\" has {}; the lists of one [[zip]] group \
                         must have equal lengths",
                        m.values.len(),
                        first.path,
                        first.values.len()
                    ),
                });
            }
        }
        if ok {
            // Equal tuples would give identical cases.
            let mut seen = HashMap::new();
            for i in 0..first.values.len() {
                let key: Vec<String> = members.iter().map(|m| m.values[i].0.to_string()).collect();
                if let Some(j) = seen.insert(key, i) {
                    c.errors.push(ManifestError::Value {
                        at: first.values[i].1.clone(),
                        section,
                        path: first.path.clone(),
                        problem: format!(
                            "entries {} and {} of this group are equal in every parameter; \
                             each combination must be distinct",
                            j + 1,
                            i + 1
                        ),
                    });
                    break;
                }
            }
            dims.push(Dimension { section, members });
        }
    }
    let explicit: Vec<ExplicitCase> = raw
        .case
        .iter()
        .enumerate()
        .map(|(i, t)| ExplicitCase {
            number: i + 1,
            at: c.at(&t.span()),
            settings: c.settings(t.get_ref(), Section::Case(i + 1)),
        })
        .collect();

    // A parameter is fixed in [base] or on one axis.
    let mut owner: HashMap<&str, (Section, &Location)> = HashMap::new();
    for s in &base {
        owner.entry(&s.path).or_insert((Section::Base, &s.at));
    }
    for d in &dims {
        for m in &d.members {
            if let Some((other_section, other)) = owner.get(m.path.as_str()) {
                if *other_section == d.section {
                    continue; // twice in one table: reported by `flatten`
                }
                let advice = match other_section {
                    Section::Base => "an axis replaces the [base] value; remove one of them",
                    _ => {
                        "a parameter can be on one axis only: either a [grid] axis or in one \
                         [[zip]] group (put parameters that vary together in the same group)"
                    }
                };
                c.errors.push(ManifestError::Conflict {
                    at: m.at.clone(),
                    section: d.section,
                    path: m.path.clone(),
                    other: (*other).clone(),
                    other_section: *other_section,
                    advice,
                });
            } else {
                owner.insert(&m.path, (d.section, &m.at));
            }
        }
    }

    // Parameters of another kind's groups would be ignored: refuse them.
    if let Some((_, _, kind)) = &header {
        let mut wrong: Vec<ManifestError> = Vec::new();
        let mut report = |path: &str, at: &Location, section: Section| {
            if let Some(problem) = wrong_kind(*kind, path) {
                wrong.push(ManifestError::Value {
                    at: at.clone(),
                    section,
                    path: path.to_owned(),
                    problem,
                });
            }
        };
        for s in base.iter().chain(explicit.iter().flat_map(|e| &e.settings)) {
            report(&s.path, &s.at, s.section);
        }
        for d in &dims {
            for m in &d.members {
                report(&m.path, &m.at, d.section);
            }
        }
        c.errors.extend(wrong);
    }

    let grid_at = raw
        .grid
        .as_ref()
        .map(|g| map.span(&g.span()))
        .or_else(|| raw.zip.first().map(|z| map.span(&z.span())))
        .or_else(|| raw.base.as_ref().map(|b| map.span(&b.span())))
        .or_else(|| raw.study.as_ref().map(|s| map.span(&s.span())))
        .unwrap_or_else(|| map.at(0));

    c.errors.sort_by(|a, b| a.location().cmp(&b.location()));
    ManifestError::collect(std::mem::take(&mut c.errors))?;
    let (name, description, kind) = header.expect("no errors, so the header is complete");

    let mut varied: Vec<String> = Vec::new();
    let paths = dims
        .iter()
        .flat_map(|d| d.members.iter().map(|m| &m.path))
        .chain(
            explicit
                .iter()
                .flat_map(|e| e.settings.iter().map(|s| &s.path)),
        );
    for p in paths {
        if !varied.contains(p) {
            varied.push(p.clone());
        }
    }
    Ok(Plan {
        name,
        description,
        kind,
        base,
        dims,
        explicit,
        repeats,
        varied,
        grid_at,
        base_dir: base_dir.to_owned(),
    })
}

/// One parameter override in a case.
struct Override<'p> {
    path: &'p str,
    value: &'p toml::Value,
    at: &'p Location,
    section: Section,
}

impl From<&toml::Value> for VariedValue {
    fn from(v: &toml::Value) -> Self {
        match v {
            toml::Value::Float(x) => VariedValue::Float(*x),
            toml::Value::Integer(i) => VariedValue::Int(*i),
            toml::Value::Boolean(b) => VariedValue::Bool(*b),
            toml::Value::String(s) => VariedValue::Str(s.clone()),
            toml::Value::Array(items) => VariedValue::Str(
                items
                    .iter()
                    .map(|i| match i {
                        toml::Value::String(s) => s.clone(),
                        other => other.to_string(),
                    })
                    .collect::<Vec<_>>()
                    .join(","),
            ),
            other => VariedValue::Str(other.to_string()),
        }
    }
}

/// Stage 3: expands the plan into cases, validating each one's parameters.
pub(crate) fn expand(plan: &Plan) -> Result<Vec<Case>, ManifestError> {
    let lens: Vec<usize> = plan.dims.iter().map(Dimension::len).collect();
    let grid_count = if plan.has_grid_cases() {
        lens.iter().try_fold(1usize, |a, &n| a.checked_mul(n))
    } else {
        Some(0)
    };
    let total = grid_count
        .and_then(|g| g.checked_add(plan.explicit.len()))
        .and_then(|n| n.checked_mul(plan.repeats as usize));
    if total.is_none_or(|t| t > MAX_CASES) {
        let sizes = lens
            .iter()
            .map(ToString::to_string)
            .collect::<Vec<_>>()
            .join(" × ");
        return Err(ManifestError::Expansion {
            at: plan.grid_at.clone(),
            message: format!(
                "the study expands to {} cases (axes {sizes}, plus {} [[case]], times {} \
                 repeats); at most {MAX_CASES} are allowed — split it into several studies",
                total.map_or_else(|| "too many".to_owned(), |t| t.to_string()),
                plan.explicit.len(),
                plan.repeats
            ),
        });
    }

    let schema = schema();
    let base: Vec<Override<'_>> = plan
        .base
        .iter()
        .map(|s| Override {
            path: &s.path,
            value: &s.value,
            at: &s.at,
            section: s.section,
        })
        .collect();

    // (origin, overrides beyond base, where to point errors that concern the whole case)
    let mut configs: Vec<(CaseOrigin, Vec<Override<'_>>, Location)> = Vec::new();
    if plan.has_grid_cases() {
        for combo in product(&lens) {
            let mut ov = Vec::new();
            for (d, &i) in plan.dims.iter().zip(&combo) {
                for m in &d.members {
                    ov.push(Override {
                        path: &m.path,
                        value: &m.values[i].0,
                        at: &m.values[i].1,
                        section: d.section,
                    });
                }
            }
            configs.push((CaseOrigin::Grid(combo), ov, plan.grid_at.clone()));
        }
    }
    for e in &plan.explicit {
        let ov = e
            .settings
            .iter()
            .map(|s| Override {
                path: &s.path,
                value: &s.value,
                at: &s.at,
                section: s.section,
            })
            .collect();
        configs.push((CaseOrigin::Explicit(e.number), ov, e.at.clone()));
    }

    let mut errors: Vec<ManifestError> = Vec::new();
    let mut seen_errors: std::collections::HashSet<String> = Default::default();
    let mut push = |errors: &mut Vec<ManifestError>, e: ManifestError| {
        if errors.len() < MAX_ERRORS && seen_errors.insert(e.to_string()) {
            errors.push(e);
        }
    };
    let mut cases = Vec::with_capacity(total.unwrap_or(0));
    let mut first_with_id: HashMap<String, usize> = HashMap::new();
    let mut file_cache = FileCache::new();
    let mut profile_cache = ProfileCache::new();
    for (n, (origin, overrides, origin_at)) in configs.iter().enumerate() {
        let all = || base.iter().chain(overrides.iter());
        let describe = || describe_origin(plan, origin, Some(origin_at));
        let resolved = match schema.resolve(all().map(|o| (o.path, o.value))) {
            Ok(r) => r,
            Err(msg) => {
                push(
                    &mut errors,
                    ManifestError::Expansion {
                        at: origin_at.clone(),
                        message: format!("{}: parameters do not deserialize: {msg}", describe()),
                    },
                );
                continue;
            }
        };
        let Resolved {
            mut params,
            receptance,
            mut time,
            vehicle,
            contact,
        } = resolved;
        time.base_dir = Some(plan.base_dir.clone());
        // A receptance case's rail mesh, unless set, follows its highest frequency (the
        // default of 16 holds to 2.4 kHz vertically, 600 Hz laterally; see
        // `crate::solve::receptance::default_rail_elements_per_bay`). Time cases: below.
        if plan.kind == StudyKind::Receptance && !all().any(|o| o.path == RAIL_MESH_PATH) {
            params.layout.rail_elements_per_bay = receptance.default_rail_elements_per_bay();
        }
        let mut invalid: Vec<InvalidParam> = params.validate().err().unwrap_or_default();
        let mut input_files = Vec::new();
        match plan.kind {
            StudyKind::Receptance => {
                invalid.extend(receptance.validate().err().unwrap_or_default());
            }
            StudyKind::Time => {
                let own = time.validate().err().unwrap_or_default();
                let time_ok = own.is_empty();
                invalid.extend(own);
                let vehicle_errs = vehicle.validate().err().unwrap_or_default();
                let vehicle_ok = vehicle_errs.is_empty();
                invalid.extend(
                    vehicle_errs
                        .iter()
                        .map(|m| invalid_from_message("vehicle", m)),
                );
                invalid.extend(
                    contact
                        .validate()
                        .err()
                        .unwrap_or_default()
                        .iter()
                        .map(|m| invalid_from_message("contact", m)),
                );
                if time_ok {
                    invalid.extend(unused_track_parameter(
                        &time,
                        params.layout.sleepers,
                        all().map(|o| o.path),
                    ));
                }
                let mut files_ok = true;
                if time_ok {
                    match irregularity_files(&time, &mut file_cache) {
                        Ok(files) => input_files = files,
                        Err(ip) => {
                            files_ok = false;
                            invalid.push(ip);
                        }
                    }
                }
                if time_ok && vehicle_ok && files_ok && invalid.is_empty() {
                    invalid.extend(run_length_problem(&params, &time, &vehicle, &input_files));
                }
                if time_ok && vehicle_ok && invalid.is_empty() {
                    match profile_files(&contact, &time, &vehicle, &mut profile_cache) {
                        Ok(files) => input_files.extend(files),
                        Err(ip) => invalid.push(ip),
                    }
                }
            }
        }
        // A time case's rail mesh, unless set, follows the highest frequency its
        // irregularity excites (16, or 32 for short waves; see
        // `crate::solve::time::options::default_rail_elements_per_bay`).
        if plan.kind == StudyKind::Time
            && invalid.is_empty()
            && !all().any(|o| o.path == RAIL_MESH_PATH)
        {
            params.layout.rail_elements_per_bay =
                crate::solve::time::options::default_rail_elements_per_bay(
                    super::excitation_frequency(&time, &input_files),
                );
        }
        for ip in invalid {
            let set_by = all().rfind(|o| o.path == ip.path);
            let e = match set_by {
                Some(o) => ManifestError::Invalid {
                    at: o.at.clone(),
                    section: o.section,
                    path: ip.path,
                    value: ip.value,
                    expected: ip.expected,
                    context: String::new(),
                },
                None => ManifestError::Invalid {
                    at: origin_at.clone(),
                    section: match origin {
                        CaseOrigin::Explicit(k) => Section::Case(*k),
                        CaseOrigin::Grid(_) if plan.dims.is_empty() => Section::Base,
                        CaseOrigin::Grid(_) => plan.dims[0].section,
                    },
                    path: ip.path,
                    value: ip.value,
                    expected: ip.expected,
                    context: default_context(&describe(), all()),
                },
            };
            push(&mut errors, e);
        }
        if !errors.is_empty() {
            continue;
        }
        let resolved = Resolved {
            params,
            receptance,
            time,
            vehicle,
            contact,
        };
        let tree = tree_of(&resolved);
        let Resolved {
            params,
            receptance,
            time,
            vehicle,
            contact,
        } = resolved;
        let varied: Vec<(String, VariedValue)> = plan
            .varied
            .iter()
            .map(|p| {
                let v = super::paths::get(&tree, p).expect("varied paths are leaves");
                (p.clone(), VariedValue::from(v))
            })
            .collect();
        for repeat in 0..plan.repeats {
            let mut case = Case {
                index: cases.len(),
                id: String::new(),
                seed: 0,
                repeat,
                kind: plan.kind,
                params: params.clone(),
                receptance: receptance.clone(),
                time: time.clone(),
                vehicle: vehicle.clone(),
                contact: contact.clone(),
                input_files: input_files.clone(),
                varied: varied.clone(),
                origin: origin.clone(),
            };
            let (id, seed) = case_identity(&case);
            if repeat == 0 {
                if let Some(&first) = first_with_id.get(&id) {
                    let (o1, _, at1) = &configs[first];
                    push(
                        &mut errors,
                        ManifestError::DuplicateCase {
                            at: origin_at.clone(),
                            first: describe_origin(plan, o1, Some(at1)),
                            second: describe_origin(plan, origin, None),
                            id: id.clone(),
                        },
                    );
                } else {
                    first_with_id.insert(id.clone(), n);
                }
            }
            case.id = id;
            case.seed = seed;
            cases.push(case);
        }
    }
    ManifestError::collect(errors)?;
    Ok(cases)
}

/// An [`InvalidParam`] from a model's validation message of the form
/// `group.path[i] = value: what is expected` (the form `VehicleParams::validate` and
/// `ContactParams::validate` use); a message of another form is kept whole, on `group`.
fn invalid_from_message(group: &str, message: &str) -> InvalidParam {
    let parsed = message
        .split_once(" = ")
        .and_then(|(path, rest)| rest.split_once(": ").map(|(v, e)| (path, v, e)))
        .filter(|(path, _, _)| path.starts_with(&format!("{group}.")));
    match parsed {
        Some((path, value, expected)) => {
            // `vehicle.primary_stiffness[2]` is set by the leaf `vehicle.primary_stiffness`.
            let (leaf, entry) = match path.split_once('[') {
                Some((leaf, rest)) => (leaf, format!(" (entry [{rest})")),
                None => (path, String::new()),
            };
            let leaf = if schema().leaf(leaf).is_some() {
                leaf
            } else {
                path
            };
            InvalidParam {
                path: leaf.to_owned(),
                value: if entry.is_empty() {
                    value.to_owned()
                } else {
                    format!("{value}{entry}")
                },
                expected: expected.to_owned(),
            }
        }
        None => InvalidParam {
            path: group.to_owned(),
            value: "…".into(),
            expected: message.to_owned(),
        },
    }
}

/// The run must fit ([`crate::solve::time::run::plan_run`], which the solver applies
/// too): on a finite track `margin` at both ends and every wheel passing the probes in the
/// middle; on the window a window long enough for the vehicle and a distance longer than
/// the lead-in, run-up and the vehicle, within the measured profile.
fn run_length_problem(
    params: &crate::model::params::TrackParams,
    time: &super::TimeOptions,
    vehicle: &crate::model::vehicle::VehicleParams,
    files: &[InputFile],
) -> Option<InvalidParam> {
    let extent = files
        .iter()
        .filter_map(|f| f.extent_m)
        .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)));
    super::run_plan(params, time, vehicle, extent).err()
}

/// A parameter set (to another value than its default) in a time case that the case's
/// track model does not use: the finite track's `layout.sleepers` on the window, the
/// window's `time.window` on a finite track.
fn unused_track_parameter<'a>(
    time: &super::TimeOptions,
    sleepers: usize,
    mut set: impl Iterator<Item = &'a str>,
) -> Option<InvalidParam> {
    use super::TrackMode;
    let (path, why) = match time.track {
        TrackMode::Window => (
            "layout.sleepers",
            "has no effect with time.track = \"window\" (the default): the vehicle runs on a \
             window of time.window sleepers that travels with it; set time.window for the \
             window's length and time.distance for the run's, or time.track = \"finite\" \
             to run on a finite track of layout.sleepers",
        ),
        TrackMode::Finite => (
            "time.window",
            "has no effect with time.track = \"finite\": the track is layout.sleepers \
             long; remove it, or use the travelling window (time.track = \"window\")",
        ),
    };
    // Only a value other than the default: a resolved manifest spells every parameter out,
    // at its default where it has no effect.
    let changed = match time.track {
        TrackMode::Window => sleepers != crate::model::params::Layout::default().sleepers,
        TrackMode::Finite => time.window != crate::solve::time::options::DEFAULT_WINDOW,
    };
    (changed && set.any(|p| p == path)).then(|| InvalidParam {
        path: path.into(),
        value: match time.track {
            TrackMode::Window => sleepers.to_string(),
            TrackMode::Finite => time.window.to_string(),
        },
        expected: why.into(),
    })
}

/// Read and checked irregularity files, by (is a table, path): content hash and a
/// measured profile's extent, or the error.
type FileCache = HashMap<(bool, PathBuf), Result<(String, Option<(f64, f64)>, f64), String>>;

/// Read and checked profile files, by (is a wheel, path): content hash or the error.
type ProfileCache = HashMap<(bool, PathBuf), Result<String, String>>;

/// The wheel and rail profile files of `contact` (profile geometry only), read, parsed
/// and hashed (so that a bad file is reported at load, with its line), and the profiles
/// placed on the track (so that, e.g., a rail without a gauge point is reported at load
/// too).
fn profile_files(
    contact: &crate::model::contact::ContactParams,
    time: &super::TimeOptions,
    vehicle: &crate::model::vehicle::VehicleParams,
    cache: &mut ProfileCache,
) -> Result<Vec<InputFile>, InvalidParam> {
    use crate::model::contact::ContactGeometry;
    use crate::model::contact::profile::{ProfileKind, ProfileSource, parse_bytes};
    if contact.geometry != ContactGeometry::Profiles {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    for (field, text, kind) in [
        (
            "contact.wheel_profile",
            &contact.wheel_profile,
            ProfileKind::Wheel,
        ),
        (
            "contact.rail_profile",
            &contact.rail_profile,
            ProfileKind::Rail,
        ),
    ] {
        let invalid = |expected: String| InvalidParam {
            path: field.into(),
            value: toml::Value::String(text.clone()).to_string(),
            expected,
        };
        let Ok(ProfileSource::File(written)) = ProfileSource::parse(text, kind) else {
            continue;
        };
        let path = time.base_dir_or_cwd().join(&written);
        let result = cache
            .entry((kind == ProfileKind::Wheel, path.clone()))
            .or_insert_with(|| {
                let bytes = std::fs::read(&path)
                    .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                parse_bytes(&bytes, &path, kind).map_err(|e| e.to_string())?;
                Ok(sha256_hex(&bytes))
            });
        match result {
            Ok(sha256) => {
                let written = written.display().to_string();
                if !out.iter().any(|f: &InputFile| f.written == written) {
                    out.push(InputFile {
                        written,
                        path,
                        sha256: sha256.clone(),
                        // A wheel or rail profile does not bound the run.
                        extent_m: None,
                        shortest_wavelength_m: None,
                    });
                }
            }
            Err(e) => return Err(invalid(e.clone())),
        }
    }
    if let Err(e) = contact.wheel_rail(vehicle.wheel_radius, time.base_dir_or_cwd()) {
        return Err(InvalidParam {
            path: "contact.geometry".into(),
            value: "\"profiles\"".into(),
            expected: format!("the profiles cannot be put on the track: {e}"),
        });
    }
    Ok(out)
}

/// The `measured:`/`table:` files of `time.irregularity`, read, parsed (so that a bad file
/// is reported at load) and hashed; each once, in order.
fn irregularity_files(
    time: &super::TimeOptions,
    cache: &mut FileCache,
) -> Result<Vec<InputFile>, InvalidParam> {
    let Some(spec) = parse_irregularity(&time.irregularity).expect("validated") else {
        return Ok(Vec::new());
    };
    let mut out: Vec<InputFile> = Vec::new();
    for term in &spec.terms {
        let (is_table, written) = match term {
            SpecTerm::Table(p) => (true, p),
            SpecTerm::Measured(p) => (false, p),
            _ => continue,
        };
        let path = time.base_dir_or_cwd().join(written);
        let result = cache.entry((is_table, path.clone())).or_insert_with(|| {
            let bytes =
                std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            let (extent, shortest) = if is_table {
                parse_table_csv(&path, &bytes[..])
                    .map(|t| (None, t.band.min_wavelength_m))
                    .map_err(|e| e.to_string())?
            } else {
                use crate::model::irregularity::Profile;
                parse_measured_csv(&path, &bytes[..])
                    .map(|m| (Some(m.range()), 2.0 * m.min_step()))
                    .map_err(|e| e.to_string())?
            };
            Ok((sha256_hex(&bytes), extent, shortest))
        });
        match result {
            Ok((sha256, extent, shortest)) => {
                let written = written.display().to_string();
                if !out.iter().any(|f| f.written == written) {
                    out.push(InputFile {
                        written,
                        path,
                        sha256: sha256.clone(),
                        extent_m: *extent,
                        shortest_wavelength_m: Some(*shortest),
                    });
                }
            }
            Err(e) => {
                return Err(InvalidParam {
                    path: "time.irregularity".into(),
                    value: toml::Value::String(time.irregularity.clone()).to_string(),
                    expected: e.clone(),
                });
            }
        }
    }
    Ok(out)
}

/// " (the default value, in the base case, which sets a = 1 (at f:5:1))".
fn default_context<'a, 'p: 'a>(
    case: &str,
    overrides: impl Iterator<Item = &'a Override<'p>>,
) -> String {
    let set: Vec<String> = overrides
        .map(|o| format!("{} = {} (at {})", o.path, o.value, o.at))
        .collect();
    if set.is_empty() {
        format!(" (the default value, in {case})")
    } else {
        let more = if set.len() > 4 { ", …" } else { "" };
        let shown = set.into_iter().take(4).collect::<Vec<_>>().join(", ");
        format!(" (the default value, in {case}, which sets {shown}{more})")
    }
}

/// "the [grid] case with a = 1, b = "x"", "[[case]] #2 (at f:3:1)", "the base case".
pub(crate) fn describe_origin(plan: &Plan, origin: &CaseOrigin, at: Option<&Location>) -> String {
    match origin {
        CaseOrigin::Grid(combo) if combo.is_empty() => "the base case".into(),
        CaseOrigin::Grid(combo) => {
            let values: Vec<String> = plan
                .dims
                .iter()
                .zip(combo)
                .flat_map(|(d, &i)| {
                    d.members
                        .iter()
                        .map(move |m| format!("{} = {}", m.path, m.values[i].0))
                })
                .collect();
            format!("the grid case with {}", values.join(", "))
        }
        CaseOrigin::Explicit(n) => match at {
            Some(at) => format!("[[case]] #{n} (at {at})"),
            None => format!("[[case]] #{n}"),
        },
    }
}
