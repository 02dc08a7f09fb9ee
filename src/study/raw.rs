//! Stage 1, parse: serde shadow types of the manifest, every value with its byte span.
//!
//! The fixed-shape sections (`[study]`, `[repeats]`, the top level) are structs with
//! `deny_unknown_fields`. The parameter tables (`[base]`, `[grid]`, `[[zip]]`, `[[case]]`)
//! have user-chosen keys, so they deserialize into [`RawTable`]: the entries with their
//! spans, in the order they appear in the file (sorted by span, whatever map the TOML
//! library uses internally). Values are [`RawValue`], a plain mirror of TOML's types with a
//! hand-written visitor (no `untagged`): what a value *means* is decided later, in
//! [`super::manifest`], where the parameter it belongs to is known.

use super::error::{Location, ManifestError};
use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;
use std::ops::Range;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// The top level of a manifest.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawManifest {
    pub study: Option<Spanned<RawStudy>>,
    pub base: Option<Spanned<RawTable>>,
    pub grid: Option<Spanned<RawTable>>,
    #[serde(default)]
    pub zip: Vec<Spanned<RawTable>>,
    #[serde(default)]
    pub case: Vec<Spanned<RawTable>>,
    pub repeats: Option<Spanned<RawRepeats>>,
}

/// The sections [`RawManifest`] accepts, for messages.
pub(crate) const SECTIONS: [&str; 6] = ["study", "base", "grid", "zip", "case", "repeats"];

/// `[study]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStudy {
    pub name: Option<Spanned<String>>,
    pub description: Option<Spanned<String>>,
    pub kind: Option<Spanned<String>>,
}

/// `[repeats]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRepeats {
    pub count: Option<Spanned<RawValue>>,
}

/// A table with free keys, entries in file order.
#[derive(Debug, Clone, Default)]
pub(crate) struct RawTable(pub Vec<(Spanned<String>, Spanned<RawValue>)>);

/// Any TOML value, nested values keeping their spans.
#[derive(Debug, Clone)]
pub(crate) enum RawValue {
    Integer(i64),
    Float(f64),
    String(String),
    Boolean(bool),
    Array(Vec<Spanned<RawValue>>),
    Table(RawTable),
}

impl RawValue {
    /// The TOML type name with the value, for "found …" in messages.
    pub fn describe(&self) -> String {
        match self {
            RawValue::Integer(i) => format!("integer {i}"),
            RawValue::Float(x) => format!("float {}", toml::Value::Float(*x)),
            RawValue::String(s) => format!("string {}", toml::Value::String(s.clone())),
            RawValue::Boolean(b) => format!("boolean {b}"),
            RawValue::Array(_) => "a list".into(),
            RawValue::Table(_) => "a table".into(),
        }
    }
}

impl<'de> Deserialize<'de> for RawValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(RawVisitor)
    }
}

impl<'de> Deserialize<'de> for RawTable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        match d.deserialize_map(RawVisitor)? {
            RawValue::Table(t) => Ok(t),
            other => Err(de::Error::custom(format!(
                "expected a table, found {}",
                other.describe()
            ))),
        }
    }
}

struct RawVisitor;

impl<'de> Visitor<'de> for RawVisitor {
    type Value = RawValue;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a TOML value")
    }
    fn visit_bool<E: de::Error>(self, v: bool) -> Result<RawValue, E> {
        Ok(RawValue::Boolean(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawValue, E> {
        Ok(RawValue::Integer(v))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawValue, E> {
        i64::try_from(v).map(RawValue::Integer).map_err(|_| {
            E::custom(format!(
                "integer {v} is out of range (TOML integers are 64-bit)"
            ))
        })
    }
    fn visit_i128<E: de::Error>(self, v: i128) -> Result<RawValue, E> {
        i64::try_from(v).map(RawValue::Integer).map_err(|_| {
            E::custom(format!(
                "integer {v} is out of range (TOML integers are 64-bit)"
            ))
        })
    }
    fn visit_u128<E: de::Error>(self, v: u128) -> Result<RawValue, E> {
        i64::try_from(v).map(RawValue::Integer).map_err(|_| {
            E::custom(format!(
                "integer {v} is out of range (TOML integers are 64-bit)"
            ))
        })
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawValue, E> {
        Ok(RawValue::Float(v))
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<RawValue, E> {
        Ok(RawValue::String(v.to_owned()))
    }
    fn visit_string<E: de::Error>(self, v: String) -> Result<RawValue, E> {
        Ok(RawValue::String(v))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawValue, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element::<Spanned<RawValue>>()? {
            items.push(item);
        }
        Ok(RawValue::Array(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawValue, A::Error> {
        let mut entries = Vec::new();
        while let Some(key) = map.next_key::<Spanned<String>>()? {
            let value = map.next_value::<Spanned<RawValue>>()?;
            entries.push((key, value));
        }
        // File order, whether or not the TOML map preserves it.
        entries.sort_by_key(|(k, _)| k.span().start);
        Ok(RawValue::Table(RawTable(entries)))
    }
}

/// Turns byte offsets into [`Location`]s.
pub(crate) struct SourceMap<'a> {
    file: String,
    text: &'a str,
    line_starts: Vec<usize>,
}

impl<'a> SourceMap<'a> {
    pub fn new(file: String, text: &'a str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Self {
            file,
            text,
            line_starts,
        }
    }

    /// Line and column (1-based, columns in characters) of byte `offset`.
    pub fn at(&self, offset: usize) -> Location {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line];
        let column = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        Location {
            file: self.file.clone(),
            line: line + 1,
            column: column + 1,
        }
    }

    /// Location of the start of `span`.
    pub fn span(&self, span: &Range<usize>) -> Location {
        self.at(span.start)
    }
}

/// Parses `text` into the shadow types. Syntax errors, unknown sections and serde's type
/// errors come back located, with the key path found from the span.
pub(crate) fn parse(text: &str, map: &SourceMap<'_>) -> Result<RawManifest, ManifestError> {
    let doc = DeTable::parse(text).map_err(|e| {
        let mut message = e.message().trim_end().to_owned();
        // toml says only "duplicate key": name it (the span is the repeated key).
        if message == "duplicate key"
            && let Some(key) = e.span().and_then(|s| text.get(s)).map(str::trim)
            && !key.is_empty()
            && !key.contains('\n')
        {
            message = format!("duplicate key {key}: a key may appear once in a table");
        }
        ManifestError::Syntax {
            at: map.at(e.span().map_or(0, |s| s.start)),
            message,
        }
    })?;
    check_top_level(doc.get_ref(), map)?;
    check_no_datetimes(doc.get_ref(), map, &mut Vec::new())?;
    toml::from_str::<RawManifest>(text).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        let path = key_path_at(doc.get_ref(), offset);
        let mut message = e
            .message()
            .trim_end()
            .replace("unknown field", "unknown key")
            .replace("expected struct RawStudy", "expected a table")
            .replace("expected struct RawRepeats", "expected a table");
        if let Some(Seg::Key(first)) = path.first()
            && (first == "zip" || first == "case")
            && message.contains("expected a sequence")
        {
            message = format!(
                "must be an array of tables: write [[{first}]] (double brackets), one per {}",
                if first == "zip" { "group" } else { "case" }
            );
        }
        if let [Seg::Key(table), Seg::Key(key)] = path.as_slice()
            && table == "study"
            && SECTIONS.contains(&key.as_str())
        {
            let header = if key == "zip" || key == "case" {
                format!("[[{key}]]")
            } else {
                format!("[{key}]")
            };
            message.push_str(&format!(
                "; keys after [study] belong to [study]: start the section with the header \
                 {header} on a line of its own"
            ));
        }
        ManifestError::Structure {
            at: map.at(offset),
            key: display_key_path(&path),
            message,
        }
    })
}

/// Unknown top-level keys, with a "did you mean" and a pointer for parameters written
/// outside a section.
fn check_top_level(doc: &DeTable<'_>, map: &SourceMap<'_>) -> Result<(), ManifestError> {
    let mut keys: Vec<_> = doc.iter().collect();
    keys.sort_by_key(|(k, _)| k.span().start);
    let mut errors = Vec::new();
    for (key, value) in keys {
        let name: &str = key.get_ref();
        if SECTIONS.contains(&name) {
            continue;
        }
        let is_table = matches!(value.get_ref(), DeValue::Table(_));
        let what = if is_table { "section" } else { "key" };
        let groups = super::paths::schema().groups();
        let message = if groups.iter().any(|g| g == name) || name.contains('.') {
            let example = if name.contains('.') {
                name.to_owned()
            } else {
                format!("{name}.…")
            };
            format!(
                "unknown {what}; parameters are set inside [base] (or as [grid], [[zip]] and \
                 [[case]] entries) by their dotted path, e.g. [base] \"{example}\" = …"
            )
        } else {
            let close = SECTIONS
                .iter()
                .map(|s| (strsim::damerau_levenshtein(s, name), *s))
                .filter(|(d, _)| *d <= 2)
                .min()
                .map(|(_, s)| format!(" did you mean [{s}]?"))
                .unwrap_or_default();
            format!(
                "unknown {what};{close} expected one of [study], [base], [grid], [[zip]], \
                 [[case]], [repeats]"
            )
        };
        errors.push(ManifestError::Structure {
            at: map.span(&key.span()),
            key: if is_table {
                format!("[{name}]")
            } else {
                name.to_owned()
            },
            message,
        });
    }
    ManifestError::collect(errors)
}

/// TOML dates and times are never parameter values (and would reach the shadow types as
/// an internal marker table): refuse them up front, located.
fn check_no_datetimes(
    t: &DeTable<'_>,
    map: &SourceMap<'_>,
    path: &mut Vec<Seg>,
) -> Result<(), ManifestError> {
    fn value(
        v: &Spanned<DeValue<'_>>,
        map: &SourceMap<'_>,
        path: &mut Vec<Seg>,
    ) -> Result<(), ManifestError> {
        match v.get_ref() {
            DeValue::Datetime(_) => Err(ManifestError::Structure {
                at: map.span(&v.span()),
                key: display_key_path(path),
                message: "a date or time is not accepted here; parameters are numbers, \
                          strings, booleans or lists of them"
                    .into(),
            }),
            DeValue::Table(t) => check_no_datetimes(t, map, path),
            DeValue::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    path.push(Seg::Index(i));
                    value(e, map, path)?;
                    path.pop();
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
    let mut entries: Vec<_> = t.iter().collect();
    entries.sort_by_key(|(k, _)| k.span().start);
    for (k, v) in entries {
        path.push(Seg::Key(k.get_ref().to_string()));
        value(v, map, path)?;
        path.pop();
    }
    Ok(())
}

#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// The deepest key path whose key or value span contains `offset`.
fn key_path_at(table: &DeTable<'_>, offset: usize) -> Vec<Seg> {
    fn in_value(v: &Spanned<DeValue<'_>>, offset: usize) -> Option<Vec<Seg>> {
        match v.get_ref() {
            DeValue::Table(t) => in_table(t, offset),
            DeValue::Array(a) => a.iter().enumerate().find_map(|(i, e)| {
                let deeper = in_value(e, offset);
                if deeper.is_some() || e.span().contains(&offset) {
                    let mut p = vec![Seg::Index(i)];
                    p.extend(deeper.unwrap_or_default());
                    Some(p)
                } else {
                    None
                }
            }),
            _ => None,
        }
    }
    fn in_table(t: &DeTable<'_>, offset: usize) -> Option<Vec<Seg>> {
        t.iter().find_map(|(k, v)| {
            let deeper = in_value(v, offset);
            if deeper.is_some() || k.span().contains(&offset) || v.span().contains(&offset) {
                let mut p = vec![Seg::Key(k.get_ref().to_string())];
                p.extend(deeper.unwrap_or_default());
                Some(p)
            } else {
                None
            }
        })
    }
    in_table(table, offset).unwrap_or_default()
}

/// `[study] name`, `[[zip]] #2 "a.b"`, `[repeats] count`: parameter sections quote the
/// (dotted) parameter path as the rest of the messages do.
fn display_key_path(path: &[Seg]) -> String {
    let (head, section, rest) = match path {
        [Seg::Key(s), Seg::Index(i), tail @ ..] => (format!("[[{s}]] #{}", i + 1), s, tail),
        [Seg::Key(s), tail @ ..] => (format!("[{s}]"), s, tail),
        _ => return "(top level)".into(),
    };
    let mut tail = String::new();
    for seg in rest {
        match seg {
            Seg::Key(k) if tail.is_empty() => tail.push_str(k),
            Seg::Key(k) => {
                tail.push('.');
                tail.push_str(k);
            }
            Seg::Index(i) => tail.push_str(&format!("[{i}]")),
        }
    }
    if tail.is_empty() {
        head
    } else if ["base", "grid", "zip", "case"].contains(&section.as_str()) {
        format!("{head} \"{tail}\"")
    } else {
        format!("{head} {tail}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_keep_file_order_and_spans() {
        let text = "[grid]\nzz = [1]\n\"b.c\" = [2]\naa = [3]\n";
        let raw: RawManifest = toml::from_str(text).unwrap();
        let grid = raw.grid.unwrap().into_inner();
        let keys: Vec<&str> = grid.0.iter().map(|(k, _)| k.get_ref().as_str()).collect();
        assert_eq!(keys, ["zz", "b.c", "aa"]);
        let map = SourceMap::new("m.toml".into(), text);
        assert_eq!(map.span(&grid.0[1].0.span()).to_string(), "m.toml:3:1");
    }

    #[test]
    fn columns_count_characters() {
        let text = "a = \"é\"\nb = 1\n";
        let map = SourceMap::new("f".into(), text);
        let b = text.find('b').unwrap();
        assert_eq!((map.at(b).line, map.at(b).column), (2, 1));
        let one = text.find('1').unwrap();
        assert_eq!(map.at(one).column, 5);
        let quote = text.rfind('"').unwrap();
        assert_eq!(map.at(quote).column, 7);
    }
}
