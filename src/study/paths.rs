//! The parameter namespace: every leaf of [`TrackParams`], [`VehicleParams`] (`vehicle.*`)
//! and [`ContactParams`] (`contact.*`) plus the solver options `receptance.*` and `time.*`,
//! by dotted path, with its type and default, read off the default parameter sets
//! themselves so that a field added to the model is a manifest path at once.
//!
//! Also: turning a manifest value into the leaf's canonical TOML value (integers widened to
//! floats for float leaves, `-0.0` to `0.0`, a single choice to a list of one for list
//! leaves), "did you mean" suggestions, and resolving a set of overrides into the typed
//! structs.

use super::StudyKind;
use super::error::Problem;
use super::grid::parse_range;
use super::options::{ReceptanceOptions, TimeOptions, parse_irregularity};
use super::raw::{RawTable, RawValue};
use crate::model::contact::ContactParams;
use crate::model::params::TrackParams;
use crate::model::vehicle::VehicleParams;
use std::collections::HashMap;
use std::sync::LazyLock;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The group name of the receptance solver options.
pub(crate) const RECEPTANCE: &str = "receptance";
/// The group name of the time-domain solver options.
pub(crate) const TIME: &str = "time";
/// The group name of the vehicle parameters.
pub(crate) const VEHICLE: &str = "vehicle";
/// The group name of the wheel–rail contact parameters.
pub(crate) const CONTACT: &str = "contact";
/// The leaf whose text is an irregularity specification, checked when read.
const IRREGULARITY: &str = "time.irregularity";

/// The top-level groups beyond the track's, in namespace order.
const EXTRA_GROUPS: [&str; 4] = [RECEPTANCE, TIME, VEHICLE, CONTACT];

/// The top-level groups beyond the track's that a study kind uses (the track's groups are
/// used by every kind).
pub(crate) fn kind_groups(kind: StudyKind) -> &'static [&'static str] {
    match kind {
        StudyKind::Receptance => &[RECEPTANCE],
        StudyKind::Time => &[TIME, VEHICLE, CONTACT],
    }
}

/// The study kinds that use the top-level group `group` (all of them for a track group).
pub(crate) fn kinds_using(group: &str) -> Vec<StudyKind> {
    StudyKind::ALL
        .into_iter()
        .filter(|&k| !EXTRA_GROUPS.contains(&group) || kind_groups(k).contains(&group))
        .collect()
}

/// Everything a set of overrides resolves to: one typed struct per group.
#[derive(Debug, Clone)]
pub(crate) struct Resolved {
    pub params: TrackParams,
    pub receptance: ReceptanceOptions,
    pub time: TimeOptions,
    pub vehicle: VehicleParams,
    pub contact: ContactParams,
}

/// What values a leaf takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LeafKind {
    /// `f64`, finite.
    Float,
    /// Whole number ≥ 0 (`usize` fields).
    UInt,
    /// Whole number, any sign.
    Int,
    /// `true` / `false`.
    Bool,
    /// One of a fixed set of names (a serde enum).
    Choice,
    /// Free text.
    Text,
    /// A list of finite numbers (or a range).
    FloatList,
    /// A list of exactly this many finite numbers (a fixed-size array, e.g. `[f64; 3]`).
    FloatArray(usize),
    /// A list of names from a fixed set (a single name stands for a list of one).
    ChoiceList,
}

/// One parameter.
#[derive(Debug, Clone)]
pub(crate) struct Leaf {
    pub path: String,
    pub kind: LeafKind,
    /// Accepted names, for `Choice` and `ChoiceList`.
    pub choices: Vec<String>,
}

impl Leaf {
    /// The top-level group (`ballast`, `receptance`, `vehicle` …).
    pub fn group(&self) -> &str {
        self.path.split('.').next().unwrap_or(&self.path)
    }

    /// Whether a range table is one value of this leaf (`FloatList`), rather than an axis.
    pub fn is_numeric_scalar(&self) -> bool {
        matches!(self.kind, LeafKind::Float | LeafKind::UInt | LeafKind::Int)
    }

    fn choice_list(&self) -> String {
        self.choices
            .iter()
            .map(|c| format!("\"{c}\""))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// What this leaf accepts, for "expected …".
    pub fn expected(&self) -> String {
        match self.kind {
            LeafKind::Float => "a number".into(),
            LeafKind::UInt => "a whole number ≥ 0".into(),
            LeafKind::Int => "a whole number".into(),
            LeafKind::Bool => "true or false".into(),
            LeafKind::Choice => format!("one of {}", self.choice_list()),
            LeafKind::Text => "a string".into(),
            LeafKind::FloatList => "a list of numbers, e.g. [10.0, 100.0, 1000.0], or a range \
                 { start = 1.0, stop = 3000.0, count = 300, spacing = \"log\" }"
                .into(),
            LeafKind::ChoiceList => format!("one or a list of {}", self.choice_list()),
            LeafKind::FloatArray(n) => format!(
                "a list of {n} numbers, e.g. [{}]",
                (1..=n)
                    .map(|i| format!("{i}.0"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }

    fn mismatch(&self, raw: &Spanned<RawValue>, in_axis: bool) -> Problem {
        let hint = match raw.get_ref() {
            RawValue::Table(_) if self.is_numeric_scalar() && !in_axis => {
                "; ranges are allowed only as [grid] axes and [[zip]] entries"
            }
            RawValue::Array(_) if !in_axis => {
                "; to vary a parameter, make it a [grid] axis or a [[zip]] entry"
            }
            RawValue::Array(_) | RawValue::Table(_) => {
                "; each element of an axis list is one value of the parameter"
            }
            _ if in_axis && matches!(self.kind, LeafKind::FloatList | LeafKind::FloatArray(_)) => {
                "; this parameter's value is a list, so an axis of it is a list of lists, \
                 e.g. [[…], […]]"
            }
            _ => "",
        };
        Problem::new(
            raw.span(),
            format!(
                "expected {}, found {}{hint}",
                self.expected(),
                raw.get_ref().describe()
            ),
        )
    }

    fn choice(&self, raw: &Spanned<RawValue>, s: &str) -> Result<toml::Value, Problem> {
        if self.choices.iter().any(|c| c == s) {
            Ok(toml::Value::String(s.to_owned()))
        } else {
            Err(Problem::new(
                raw.span(),
                format!(
                    "unknown value \"{s}\"; expected one of {}",
                    self.choice_list()
                ),
            ))
        }
    }

    fn number(&self, raw: &Spanned<RawValue>) -> Result<f64, Problem> {
        match raw.get_ref() {
            RawValue::Integer(i) => Ok(*i as f64),
            RawValue::Float(x) if x.is_finite() => Ok(*x + 0.0),
            RawValue::Float(x) => Err(Problem::new(
                raw.span(),
                format!("must be a finite number, found {}", toml::Value::Float(*x)),
            )),
            other => Err(Problem::new(
                raw.span(),
                format!("expected a number, found {}", other.describe()),
            )),
        }
    }

    /// The canonical value of `raw` for this leaf. `in_axis`: `raw` is one element of an
    /// axis list (only changes the hints).
    pub fn value(&self, raw: &Spanned<RawValue>, in_axis: bool) -> Result<toml::Value, Problem> {
        let v = self.value_of_kind(raw, in_axis)?;
        if self.path == IRREGULARITY
            && let toml::Value::String(s) = &v
        {
            parse_irregularity(s).map_err(|e| Problem::new(raw.span(), e))?;
        }
        Ok(v)
    }

    fn value_of_kind(
        &self,
        raw: &Spanned<RawValue>,
        in_axis: bool,
    ) -> Result<toml::Value, Problem> {
        use toml::Value as V;
        let v = raw.get_ref();
        match (self.kind, v) {
            (LeafKind::Float, RawValue::Integer(_) | RawValue::Float(_)) => {
                self.number(raw).map(V::Float)
            }
            (LeafKind::UInt, RawValue::Integer(i)) if *i >= 0 => Ok(V::Integer(*i)),
            (LeafKind::UInt, RawValue::Integer(i)) => Err(Problem::new(
                raw.span(),
                format!("must be a whole number ≥ 0, found {i}"),
            )),
            (LeafKind::UInt | LeafKind::Int, RawValue::Float(x)) => {
                let hint = if x.is_finite() && x.fract() == 0.0 {
                    format!("; write {x:.0} (no decimal point)")
                } else {
                    String::new()
                };
                Err(Problem::new(
                    raw.span(),
                    format!("expected {}, found {}{hint}", self.expected(), v.describe()),
                ))
            }
            (LeafKind::Int, RawValue::Integer(i)) => Ok(V::Integer(*i)),
            (LeafKind::Bool, RawValue::Boolean(b)) => Ok(V::Boolean(*b)),
            (LeafKind::Choice, RawValue::String(s)) => self.choice(raw, s),
            (LeafKind::Text, RawValue::String(s)) => Ok(V::String(s.clone())),
            (LeafKind::FloatList, RawValue::Array(items)) => items
                .iter()
                .map(|e| self.number(e).map(V::Float))
                .collect::<Result<Vec<_>, _>>()
                .map(V::Array),
            (LeafKind::FloatArray(n), RawValue::Array(items)) if items.len() != n => {
                Err(Problem::new(
                    raw.span(),
                    format!(
                        "expected {}, found a list of {} value{}",
                        self.expected(),
                        items.len(),
                        if items.len() == 1 { "" } else { "s" }
                    ),
                ))
            }
            (LeafKind::FloatArray(_), RawValue::Array(items)) => items
                .iter()
                .map(|e| self.number(e).map(V::Float))
                .collect::<Result<Vec<_>, _>>()
                .map(V::Array),
            (LeafKind::FloatList, RawValue::Table(t)) => Ok(V::Array(
                parse_range(t, raw.span())?
                    .values()
                    .into_iter()
                    .map(V::Float)
                    .collect(),
            )),
            (LeafKind::ChoiceList, RawValue::String(s)) => Ok(V::Array(vec![self.choice(raw, s)?])),
            (LeafKind::ChoiceList, RawValue::Array(items)) => items
                .iter()
                .map(|e| match e.get_ref() {
                    RawValue::String(s) => self.choice(e, s),
                    other => Err(Problem::new(
                        e.span(),
                        format!(
                            "expected one of {}, found {}",
                            self.choice_list(),
                            other.describe()
                        ),
                    )),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(V::Array),
            _ => Err(self.mismatch(raw, in_axis)),
        }
    }

    /// The values of a range table used as an axis of this (numeric scalar) leaf.
    pub fn range_values(
        &self,
        table: &RawTable,
        span: std::ops::Range<usize>,
    ) -> Result<Vec<toml::Value>, Problem> {
        let range = parse_range(table, span.clone())?;
        let values = range.values();
        match self.kind {
            LeafKind::Float => Ok(values.into_iter().map(toml::Value::Float).collect()),
            LeafKind::UInt | LeafKind::Int => values
                .into_iter()
                .map(|x| {
                    let r = x.round();
                    if (x - r).abs() <= 1e-9 * r.abs().max(1.0)
                        && (self.kind == LeafKind::Int || r >= 0.0)
                    {
                        Ok(toml::Value::Integer(r as i64))
                    } else {
                        Err(Problem::new(
                            span.clone(),
                            format!(
                                "the range gives {x}, but this parameter takes {}; use a \
                                 step range with whole numbers or a list",
                                self.expected()
                            ),
                        ))
                    }
                })
                .collect(),
            _ => Err(Problem::new(span, "not a numeric parameter")),
        }
    }
}

/// The namespace.
pub(crate) struct Schema {
    leaves: Vec<Leaf>,
    index: HashMap<String, usize>,
    /// Every proper prefix of a leaf path (`ballast`, `receptance` …), in order.
    groups: Vec<String>,
    /// The default tree (all groups, the solver options included).
    defaults: toml::Table,
}

/// The namespace, built once.
pub(crate) fn schema() -> &'static Schema {
    static SCHEMA: LazyLock<Schema> = LazyLock::new(Schema::build);
    &SCHEMA
}

/// The default tree: the TrackParams groups, then `receptance`, `time`, `vehicle`,
/// `contact`.
fn default_tree() -> toml::Table {
    tree_of(&Resolved {
        params: TrackParams::default(),
        receptance: ReceptanceOptions::default(),
        time: TimeOptions::default(),
        vehicle: VehicleParams::default(),
        contact: ContactParams::default(),
    })
}

/// The extra groups of `r`, each as (name, table), in [`EXTRA_GROUPS`] order.
fn extra_tables(r: &Resolved) -> [(&'static str, toml::Table); 4] {
    fn table<T: serde::Serialize>(what: &str, v: &T) -> toml::Table {
        toml::Table::try_from(v).unwrap_or_else(|e| panic!("{what} serialize: {e}"))
    }
    [
        (RECEPTANCE, table(RECEPTANCE, &r.receptance)),
        (TIME, table(TIME, &r.time)),
        (VEHICLE, table(VEHICLE, &r.vehicle)),
        (CONTACT, table(CONTACT, &r.contact)),
    ]
}

/// Sets `path` in a nested table (the groups exist in the default tree).
fn set(tree: &mut toml::Table, path: &str, value: toml::Value) {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop().expect("non-empty path");
    let mut t = tree;
    for p in parts {
        t = t
            .entry(p)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("group is a table");
    }
    t.insert(last.into(), value);
}

/// Looks `path` up in a nested table.
pub(crate) fn get<'t>(tree: &'t toml::Table, path: &str) -> Option<&'t toml::Value> {
    let mut parts = path.split('.').peekable();
    let mut t = tree;
    while let Some(p) = parts.next() {
        let v = t.get(p)?;
        if parts.peek().is_none() {
            return Some(v);
        }
        t = v.as_table()?;
    }
    None
}

/// Splits a tree into the typed structs.
fn typed(mut tree: toml::Table) -> Result<Resolved, String> {
    fn group<T: serde::de::DeserializeOwned>(
        tree: &mut toml::Table,
        name: &str,
    ) -> Result<T, String> {
        tree.remove(name)
            .unwrap_or_else(|| toml::Value::Table(toml::Table::new()))
            .try_into()
            .map_err(|e: toml::de::Error| format!("{name}: {}", e.message().trim_end()))
    }
    let receptance = group(&mut tree, RECEPTANCE)?;
    let time = group(&mut tree, TIME)?;
    let vehicle = group(&mut tree, VEHICLE)?;
    let contact = group(&mut tree, CONTACT)?;
    let params: TrackParams = toml::Value::Table(tree)
        .try_into()
        .map_err(|e: toml::de::Error| e.message().trim_end().to_owned())?;
    Ok(Resolved {
        params,
        receptance,
        time,
        vehicle,
        contact,
    })
}

/// The tree of typed structs (for reading resolved values back by path).
pub(crate) fn tree_of(r: &Resolved) -> toml::Table {
    let mut t = toml::Table::try_from(&r.params).expect("parameters serialize");
    for (name, table) in extra_tables(r) {
        t.insert(name.into(), toml::Value::Table(table));
    }
    t
}

/// A float list leaf: [`LeafKind::FloatArray`] when the type takes only its default's
/// length (a fixed-size array), else [`LeafKind::FloatList`].
fn float_list_kind(defaults: &toml::Table, path: &str) -> LeafKind {
    let default = get(defaults, path)
        .and_then(toml::Value::as_array)
        .expect("a list leaf");
    let n = default.len();
    let mut longer = default.clone();
    longer.push(toml::Value::Float(1.0));
    let mut tree = defaults.clone();
    set(&mut tree, path, toml::Value::Array(longer));
    if typed(tree).is_ok() {
        LeafKind::FloatList
    } else {
        LeafKind::FloatArray(n)
    }
}

/// The names serde accepts for an enum, read from its "unknown variant" message.
fn enum_choices(defaults: &toml::Table, path: &str, list: bool) -> Option<Vec<String>> {
    const PROBE: &str = "\u{1}probe";
    let mut tree = defaults.clone();
    let probe = toml::Value::String(PROBE.into());
    set(
        &mut tree,
        path,
        if list {
            toml::Value::Array(vec![probe])
        } else {
            probe
        },
    );
    let err = typed(tree).err()?;
    let expected = err.split("expected").nth(1)?;
    let names: Vec<String> = expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_owned)
        .collect();
    (!names.is_empty()).then_some(names)
}

impl Schema {
    fn build() -> Schema {
        let defaults = default_tree();
        // Field order: serialize to text and read the spans back (the map type may sort).
        // Each extra group is serialized as a one-key table, so that its nested tables (if
        // any) get their full header paths.
        let mut text = toml::to_string(&TrackParams::default()).expect("parameters serialize");
        let resolved = typed(defaults.clone()).expect("the defaults deserialize");
        for (name, table) in extra_tables(&resolved) {
            let mut one = toml::Table::new();
            one.insert(name.into(), toml::Value::Table(table));
            text.push('\n');
            text.push_str(&toml::to_string(&one).expect("defaults serialize"));
        }
        let doc = DeTable::parse(&text).expect("serialized defaults parse");
        let mut found = Vec::new();
        fn walk(t: &DeTable<'_>, prefix: &str, out: &mut Vec<(String, &'static str)>) {
            let mut entries: Vec<_> = t.iter().collect();
            entries.sort_by_key(|(k, _)| k.span().start);
            for (k, v) in entries {
                let path = if prefix.is_empty() {
                    k.get_ref().to_string()
                } else {
                    format!("{prefix}.{}", k.get_ref())
                };
                let ty = match v.get_ref() {
                    DeValue::Table(t) => {
                        walk(t, &path, out);
                        continue;
                    }
                    DeValue::Array(a) => match a.iter().next().map(|e| e.get_ref()) {
                        Some(DeValue::Float(_)) => "float list",
                        Some(DeValue::String(_)) => "string list",
                        None => "empty list",
                        _ => panic!(
                            "unsupported list parameter `{path}`: only lists of floats and \
                             of enum names can be manifest parameters"
                        ),
                    },
                    DeValue::Float(_) => "float",
                    DeValue::Integer(_) => "integer",
                    DeValue::Boolean(_) => "bool",
                    DeValue::String(_) => "string",
                    _ => panic!("unsupported parameter type at `{path}`"),
                };
                out.push((path, ty));
            }
        }
        walk(doc.get_ref(), "", &mut found);

        let mut leaves = Vec::new();
        for (path, ty) in found {
            let (kind, choices) = match ty {
                "float" => (LeafKind::Float, Vec::new()),
                "integer" => {
                    let mut tree = defaults.clone();
                    set(&mut tree, &path, toml::Value::Integer(-1));
                    let kind = if typed(tree).is_ok() {
                        LeafKind::Int
                    } else {
                        LeafKind::UInt
                    };
                    (kind, Vec::new())
                }
                "bool" => (LeafKind::Bool, Vec::new()),
                "string" => match enum_choices(&defaults, &path, false) {
                    Some(c) => (LeafKind::Choice, c),
                    None => (LeafKind::Text, Vec::new()),
                },
                "string list" => (
                    LeafKind::ChoiceList,
                    enum_choices(&defaults, &path, true)
                        .unwrap_or_else(|| panic!("`{path}`: lists of free text unsupported")),
                ),
                "float list" => (float_list_kind(&defaults, &path), Vec::new()),
                "empty list" => {
                    let mut tree = defaults.clone();
                    set(
                        &mut tree,
                        &path,
                        toml::Value::Array(vec![toml::Value::Float(1.0)]),
                    );
                    if typed(tree).is_ok() {
                        (LeafKind::FloatList, Vec::new())
                    } else {
                        let c = enum_choices(&defaults, &path, true).unwrap_or_else(|| {
                            panic!("`{path}`: unsupported list parameter (empty by default)")
                        });
                        (LeafKind::ChoiceList, c)
                    }
                }
                _ => unreachable!(),
            };
            leaves.push(Leaf {
                path,
                kind,
                choices,
            });
        }
        let index = leaves
            .iter()
            .enumerate()
            .map(|(i, l)| (l.path.clone(), i))
            .collect();
        let mut groups: Vec<String> = Vec::new();
        for l in &leaves {
            let parts: Vec<&str> = l.path.split('.').collect();
            for n in 1..parts.len() {
                let g = parts[..n].join(".");
                if !groups.contains(&g) {
                    groups.push(g);
                }
            }
        }
        Schema {
            leaves,
            index,
            groups,
            defaults,
        }
    }

    /// All leaves, in the model's field order.
    pub fn leaves(&self) -> &[Leaf] {
        &self.leaves
    }

    /// The leaf at `path`.
    pub fn leaf(&self, path: &str) -> Option<&Leaf> {
        self.index.get(path).map(|&i| &self.leaves[i])
    }

    /// Group paths (`layout`, `rail`, …, `receptance`, `time`, `vehicle`, `contact`).
    pub fn groups(&self) -> &[String] {
        &self.groups
    }

    /// Whether `path` is a group (a proper prefix of leaf paths).
    pub fn is_group(&self, path: &str) -> bool {
        self.groups.iter().any(|g| g == path)
    }

    /// The leaves directly under group `group`, as last segments.
    pub fn members(&self, group: &str) -> Vec<&str> {
        let prefix = format!("{group}.");
        self.leaves
            .iter()
            .filter_map(|l| l.path.strip_prefix(&prefix))
            .collect()
    }

    /// Applies `settings` (later ones win) to the defaults and deserializes.
    pub fn resolve<'s>(
        &self,
        settings: impl IntoIterator<Item = (&'s str, &'s toml::Value)>,
    ) -> Result<Resolved, String> {
        let mut tree = self.defaults.clone();
        for (path, value) in settings {
            set(&mut tree, path, value.clone());
        }
        typed(tree)
    }

    /// The text after "unknown parameter path": a "did you mean", or what is accepted.
    pub fn hint(&self, path: &str) -> String {
        let quoted = |v: &[&str]| {
            v.iter()
                .map(|p| format!("\"{p}\""))
                .collect::<Vec<_>>()
                .join(" or ")
        };
        // Right name, wrong or missing group: "vertical_stiffness", "sleeper.lateral_damping".
        let last = path.rsplit('.').next().unwrap_or(path);
        let same_name: Vec<&str> = self
            .leaves
            .iter()
            .map(|l| l.path.as_str())
            .filter(|p| p.rsplit('.').next() == Some(last))
            .collect();
        if !same_name.is_empty() {
            return format!("; did you mean {}?", quoted(&same_name));
        }
        // A typo.
        let limit = (path.chars().count() / 5).max(2);
        let mut scored: Vec<(usize, &str)> = self
            .leaves
            .iter()
            .map(|l| (strsim::damerau_levenshtein(path, &l.path), l.path.as_str()))
            .filter(|(d, _)| *d <= limit)
            .collect();
        scored.sort();
        if let Some(&(best, _)) = scored.first() {
            let close: Vec<&str> = scored
                .iter()
                .filter(|(d, _)| *d == best)
                .take(3)
                .map(|(_, p)| *p)
                .collect();
            return format!("; did you mean {}?", quoted(&close));
        }
        // Known group, unknown member: list the members.
        if let Some((group, _)) = path.rsplit_once('.')
            && self.is_group(group)
        {
            return format!(
                "; the parameters of {group} are: {}",
                self.members(group).join(", ")
            );
        }
        format!(
            "; parameter paths start with one of: {}",
            self.groups
                .iter()
                .filter(|g| !g.contains('.'))
                .map(|g| format!("{g}."))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn namespace_has_every_track_leaf_and_the_receptance_options() {
        let s = schema();
        let defaults = toml::Table::try_from(TrackParams::default()).unwrap();
        let mut n = 0;
        for (group, t) in &defaults {
            for key in t.as_table().unwrap().keys() {
                assert!(s.leaf(&format!("{group}.{key}")).is_some(), "{group}.{key}");
                n += 1;
            }
        }
        let count = |t: toml::Table| t.len();
        let extra = count(toml::Table::try_from(ReceptanceOptions::default()).unwrap())
            + count(toml::Table::try_from(TimeOptions::default()).unwrap())
            + count(toml::Table::try_from(VehicleParams::default()).unwrap())
            + count(toml::Table::try_from(ContactParams::default()).unwrap());
        assert_eq!(s.leaves().len(), n + extra);
        assert_eq!(
            s.leaf("time.scheme").unwrap().choices,
            ["houbolt", "newmark"]
        );
        let groups = s.leaf("time.log_groups").unwrap();
        assert_eq!(groups.kind, LeafKind::ChoiceList);
        assert_eq!(groups.choices, ["rail", "sleeper", "wheel", "car_body"]);
        assert_eq!(s.leaf("time.irregularity").unwrap().kind, LeafKind::Text);
        assert_eq!(s.leaf("time.seed").unwrap().kind, LeafKind::UInt);
        assert_eq!(s.leaf("time.log").unwrap().kind, LeafKind::Bool);
        assert_eq!(s.leaf("time.dt").unwrap().kind, LeafKind::Float);
        assert_eq!(
            s.leaf("vehicle.car_inertia").unwrap().kind,
            LeafKind::FloatArray(3)
        );
        assert_eq!(s.leaves()[0].path, "layout.sleepers");
        let kind = s.leaf("sleeper.kind").unwrap();
        assert_eq!(kind.kind, LeafKind::Choice);
        assert_eq!(kind.choices, ["rigid", "beam", "solid"]);
        assert_eq!(
            s.leaf("ballast.basis").unwrap().choices,
            ["per_area", "per_sleeper", "per_rail_seat"]
        );
        assert_eq!(
            s.leaf("ballast.tangential_support").unwrap().choices,
            ["bottom", "sides"]
        );
        assert_eq!(s.leaf("layout.sleepers").unwrap().kind, LeafKind::UInt);
        assert_eq!(s.leaf("rail.density").unwrap().kind, LeafKind::Float);
        let dirs = s.leaf("receptance.directions").unwrap();
        assert_eq!(dirs.kind, LeafKind::ChoiceList);
        assert_eq!(dirs.choices, ["vertical", "lateral"]);
        assert_eq!(
            s.leaf("receptance.frequencies").unwrap().kind,
            LeafKind::FloatList
        );
        assert_eq!(s.leaf("receptance.rails").unwrap().kind, LeafKind::Choice);
    }

    #[test]
    fn hints() {
        let s = schema();
        assert_eq!(
            s.hint("ballast.vertical_stifness"),
            "; did you mean \"ballast.vertical_stiffness\"?"
        );
        assert_eq!(
            s.hint("vertical_damping"),
            "; did you mean \"pad.vertical_damping\" or \"ballast.vertical_damping\"?"
        );
        assert!(
            s.hint("ballast.xyzzy_quux")
                .starts_with("; the parameters of ballast are: basis, vertical_stiffness")
        );
        assert!(
            s.hint("track.qqqqqqqqqqqqqq")
                .contains("layout., rail., pad., sleeper., ballast., receptance.")
        );
    }

    #[test]
    fn resolve_applies_overrides_in_order() {
        let s = schema();
        let a = toml::Value::Float(1.0);
        let b = toml::Value::Float(2.0);
        let r = s
            .resolve([
                ("ballast.vertical_stiffness", &a),
                ("ballast.vertical_stiffness", &b),
            ])
            .unwrap();
        assert_eq!(r.params.ballast.vertical_stiffness, 2.0);
    }
}
