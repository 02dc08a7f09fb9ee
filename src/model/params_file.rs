//! Parameter override files (`--params FILE`): their bytes read as text (any encoding
//! [`super::text`] accepts: UTF-8 with or without a byte-order mark, UTF-16 with one; LF
//! or CRLF line ends), parsed as TOML onto the defaults ([`TrackParams::from_toml_str`])
//! and validated ([`TrackParams::validate`]), every problem located where the file sets
//! the value: `soft.toml:3:22: ballast.vertical_stiffness = -1: must be a finite number > 0`.

use super::params::TrackParams;
use super::text::{decode, escape_controls, line_column};
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// A problem in a parameter file: where (the file as named, 1-based line and column in
/// characters) and what.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}:{column}: {message}")]
pub struct ParamsFileError {
    /// The file, as given.
    pub file: String,
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
    /// What is wrong and what would be accepted.
    pub message: String,
}

/// The parameters of the override file `file` whose contents are `bytes`: the defaults
/// with the file's values, validated.
///
/// # Errors
/// Every problem found (at least one), each located: undecodable text, a TOML syntax
/// error, an unknown key or a value of the wrong type (the first), or every value out of
/// its range.
pub fn parse_params_file(file: &str, bytes: &[u8]) -> Result<TrackParams, Vec<ParamsFileError>> {
    let at = |text: &str, offset: usize, message: String| {
        let (line, column) = line_column(text, offset);
        ParamsFileError {
            file: file.to_owned(),
            line,
            column,
            message: escape_controls(&message).into_owned(),
        }
    };
    let text = decode(bytes).map_err(|e| {
        vec![ParamsFileError {
            file: file.to_owned(),
            line: e.line,
            column: e.column,
            message: e.message,
        }]
    })?;
    let text = text.as_ref();
    let doc = DeTable::parse(text).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        vec![at(
            text,
            offset,
            format!("TOML syntax error: {}", e.message().trim_end()),
        )]
    })?;
    let params = TrackParams::from_toml_str(text).map_err(|e| {
        let offset = e.span().map_or(0, |s| s.start);
        vec![at(text, offset, e.message().trim_end().to_owned())]
    })?;
    params.validate().map_err(|errs| {
        errs.into_iter()
            .map(|ip| match value_offset(doc.get_ref(), &ip.path) {
                Some(offset) => at(text, offset, format!("{}: {}", ip.path, ip.expected)),
                None => at(
                    text,
                    0,
                    format!(
                        "{} = {} (not set in this file: a default, with this file's other \
                         values): {}",
                        ip.path, ip.value, ip.expected
                    ),
                ),
            })
            .collect::<Vec<_>>()
    })?;
    Ok(params)
}

/// Whether the override file whose contents are `bytes` sets the parameter at the dotted
/// `path` (e.g. `layout.rail_elements_per_bay`), for defaults that depend on whether the
/// user chose a value. False for a file that does not parse (its errors are
/// [`parse_params_file`]'s to report).
pub fn file_sets(bytes: &[u8], path: &str) -> bool {
    let Ok(text) = decode(bytes) else {
        return false;
    };
    DeTable::parse(text.as_ref()).is_ok_and(|doc| value_offset(doc.get_ref(), path).is_some())
}

/// Byte offset of the value at dotted `path` in `table`, if the file sets it.
fn value_offset(table: &DeTable<'_>, path: &str) -> Option<usize> {
    let mut table = table;
    let mut segments = path.split('.').peekable();
    while let Some(seg) = segments.next() {
        let value: &Spanned<DeValue<'_>> = table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == seg)
            .map(|(_, v)| v)?;
        if segments.peek().is_none() {
            return Some(value.span().start);
        }
        match value.get_ref() {
            DeValue::Table(t) => table = t,
            _ => return None,
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn errors(text: &[u8]) -> Vec<String> {
        parse_params_file("p.toml", text)
            .unwrap_err()
            .iter()
            .map(ToString::to_string)
            .collect()
    }

    #[test]
    fn values_apply_and_every_problem_is_located_at_its_key() {
        let p = parse_params_file("p.toml", b"[ballast]\nvertical_stiffness = 8e7\n").unwrap();
        assert_eq!(p.ballast.vertical_stiffness, 8e7);
        let e = errors(b"[rail]\nyoung_modulus = -2e11\n\n[ballast]\nvertical_stiffness = 0.0\n");
        assert_eq!(e.len(), 2, "{e:?}");
        assert!(
            e[0].starts_with("p.toml:2:17: rail.young_modulus: must be"),
            "{e:?}"
        );
        assert!(e[1].starts_with("p.toml:5:22: ballast.vertical_stiffness"));
        let e = errors(b"[rail]\nyoung_modulus = 2e11\nyoungs = 1\n");
        assert!(
            e[0].starts_with("p.toml:3:1: unknown field `youngs`"),
            "{e:?}"
        );
        let e = errors(b"[rail]\nyoung_modulus = \"x\"\n");
        assert!(e[0].starts_with("p.toml:2:17: "), "{e:?}");
        let e = errors(b"[rail\n");
        assert!(e[0].starts_with("p.toml:1:"), "{e:?}");
        assert!(e[0].contains("TOML syntax error"), "{e:?}");
        // Dotted keys at the top level are found too.
        let e = errors(b"rail.young_modulus = -1.0\n");
        assert!(e[0].starts_with("p.toml:1:22: rail.young_modulus"), "{e:?}");
    }

    #[test]
    fn crlf_bom_tabs_and_utf16_are_read_and_other_bytes_refused_located() {
        let want = parse_params_file("p.toml", b"[ballast]\nvertical_stiffness = 8e7\n").unwrap();
        for text in [
            &b"[ballast]\r\nvertical_stiffness = 8e7\r\n"[..],
            b"\xEF\xBB\xBF[ballast]\nvertical_stiffness = 8e7\n",
            b"[ballast]\n\tvertical_stiffness\t=\t8e7\t# tabs\n",
        ] {
            assert_eq!(parse_params_file("p.toml", text).unwrap(), want);
        }
        let utf16: Vec<u8> = [0xFF, 0xFE]
            .into_iter()
            .chain(
                "[ballast]\r\nvertical_stiffness = 8e7\r\n"
                    .encode_utf16()
                    .flat_map(u16::to_le_bytes),
            )
            .collect();
        assert_eq!(parse_params_file("p.toml", &utf16).unwrap(), want);
        let e = errors(b"# r\xE9glage\n[ballast]\n");
        assert!(e[0].starts_with("p.toml:1:4: not valid UTF-8"), "{e:?}");
        // A lone CR is no TOML line end.
        let e = errors(b"[ballast]\rvertical_stiffness = 8e7\n");
        assert!(e[0].starts_with("p.toml:1:"), "{e:?}");
    }
}
