//! Parquet output with physical units attached to the columns.
//!
//! Tables are written atomically (see [`crate::output::atomic`]), zstd-compressed, with full
//! column statistics. Units are stored twice, so that every common reader can see them:
//!
//! * as **Arrow field metadata** `{"unit": "<unit>"}` on each column with a unit. Parquet files
//!   written by Arrow-based tools carry the Arrow schema in the footer key `ARROW:schema`;
//!   pyarrow (`pq.read_schema(f).field("f").metadata`), polars (`ParquetReader::schema`) and
//!   Arrow-based tools restore the field metadata from it. polars 0.55 cannot attach custom
//!   field metadata itself, so this module rewrites the serialized Arrow schema polars produces
//!   (a small flatbuffer edit, see the private `arrow_ipc` module) before it is written;
//! * as the Parquet **key-value file metadata** entry `units`, a JSON object
//!   `{"column": "unit", …}`, which any Parquet reader can show (pyarrow's
//!   `schema.metadata[b"units"]` or `pq.read_metadata(f).metadata`, DuckDB's
//!   `parquet_kv_metadata()`).
//!
//! Extra key-value pairs passed to [`write_parquet`] are stored as further file metadata
//! entries. The `units` entry and the extra pairs are also put into the stored Arrow schema's
//! own metadata, because pyarrow shows only that as `schema.metadata` when an Arrow schema is
//! stored. [`read_units`] and [`read_file_metadata`] read them back.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, Cursor};
use std::path::{Path, PathBuf};

use polars::prelude::{
    DataFrame, KeyValueMetadata, ParquetCompression, ParquetReader, ParquetWriter, PolarsError,
    SerReader, StatisticsOptions,
};

use crate::output::atomic::write_atomic;

/// File-metadata key holding the JSON object `{column: unit}`.
pub const UNITS_KEY: &str = "units";
/// Arrow field-metadata key holding a column's unit.
pub const FIELD_UNIT_KEY: &str = "unit";
/// File-metadata key under which Arrow writers store the serialized Arrow schema.
const ARROW_SCHEMA_KEY: &str = "ARROW:schema";

/// Errors from writing or reading Parquet files; each carries the file's path.
///
/// The message includes the underlying error (so `to_string()` tells the whole story); the
/// underlying error is a field, not [`std::error::Error::source`], to avoid printing it twice.
#[derive(Debug, thiserror::Error)]
pub enum ParquetError {
    /// Opening, writing, syncing or renaming the file failed.
    #[error("I/O error on Parquet file {}: {}", path.display(), crate::output::errno::describe(error))]
    Io {
        /// The Parquet file.
        path: PathBuf,
        /// The underlying error.
        error: io::Error,
    },
    /// polars failed to encode or decode the table.
    #[error("Parquet file {}: {error}", path.display())]
    Polars {
        /// The Parquet file.
        path: PathBuf,
        /// The underlying error.
        error: PolarsError,
    },
    /// Invalid units or metadata: a unit for a column that does not exist, a reserved or
    /// duplicated metadata key, or an unreadable `units` entry in a file.
    #[error("Parquet file {}: {message}", path.display())]
    Metadata {
        /// The Parquet file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Writes `df` to `path` as a zstd-compressed Parquet file with full statistics, atomically.
///
/// `units` gives `(column, unit)` pairs, e.g. `("frequency", "Hz")`, `("receptance", "m/N")`;
/// columns without a unit are simply not listed. They are stored as Arrow field metadata and as
/// the JSON file-metadata entry [`UNITS_KEY`] (see the module docs). `metadata` gives further
/// `(key, value)` file-metadata entries (e.g. the program version or the study's parameters as
/// JSON). `df` is taken mutably only because polars may rechunk it.
///
/// # Errors
/// [`ParquetError::Metadata`] if a unit names a column not in `df` or is given twice, or a
/// metadata key is repeated or reserved (`units`, `ARROW:schema`); [`ParquetError::Polars`] if
/// polars cannot encode the frame; [`ParquetError::Io`] for I/O failures. On error no file is
/// left behind at `path` (an existing file is kept).
pub fn write_parquet(
    path: &Path,
    df: &mut DataFrame,
    units: &[(&str, &str)],
    metadata: &[(&str, String)],
) -> Result<(), ParquetError> {
    let polars_err = |error| ParquetError::Polars {
        path: path.to_path_buf(),
        error,
    };
    let kv = key_values(path, df, units, metadata)?;

    let mut polars_failure = None;
    write_atomic(path, |file| {
        let mut w = OsErrorWriter::new(file);
        let r = new_writer(&mut w)
            .with_key_value_metadata(Some(KeyValueMetadata::from_static(kv)))
            .finish(df)
            .map(drop);
        match (r, w.os_error()) {
            (Ok(()), _) => Ok(()),
            // The file system refused a write (a full disk): that error, with its errno,
            // not polars' rewording of it as an encoding failure.
            (Err(_), Some(code)) => Err(io::Error::from_raw_os_error(code)),
            (Err(e), None) => {
                let err = io::Error::other(e.to_string());
                polars_failure = Some(e);
                Err(err)
            }
        }
    })
    .map_err(|source| match polars_failure.take() {
        Some(e) => polars_err(e),
        None => ParquetError::Io {
            path: path.to_path_buf(),
            error: source,
        },
    })
}

/// A Parquet file written in batches of rows as they come, so that a table need never be
/// whole in memory: into a hidden temporary file beside `path` (named as
/// [`write_atomic`]'s are, so the runner's clean-up of interrupted writes covers it), renamed
/// to `path` by [`PartWriter::finish`], deleted if dropped unfinished. The file's metadata
/// (units) is [`write_parquet`]'s; every batch must have the columns of the frame it was
/// created with.
pub struct PartWriter {
    path: PathBuf,
    tmp: tempfile::NamedTempFile,
    writer: polars::io::parquet::write::BatchedWriter<OsErrorWriter<File>>,
    os_error: std::sync::Arc<std::sync::atomic::AtomicI32>,
    rows: usize,
}

impl PartWriter {
    /// Starts `path`'s file for frames with the columns (and dtypes) of `like` (its rows
    /// are not written), with the `units` and `metadata` of [`write_parquet`].
    ///
    /// # Errors
    /// As [`write_parquet`].
    pub fn create(
        path: &Path,
        like: &DataFrame,
        units: &[(&str, &str)],
        metadata: &[(&str, String)],
    ) -> Result<Self, ParquetError> {
        let io_err = |error| ParquetError::Io {
            path: path.to_path_buf(),
            error,
        };
        let kv = key_values(path, like, units, metadata)?;
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        std::fs::create_dir_all(dir).map_err(io_err)?;
        let name = path.file_name().ok_or_else(|| {
            io_err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("not a file path: {}", path.display()),
            ))
        })?;
        let tmp = crate::output::atomic::hidden_temp_file(dir, name).map_err(io_err)?;
        let file = OsErrorWriter::new(tmp.reopen().map_err(io_err)?);
        let os_error = file.os_error.clone();
        let writer = new_writer(file)
            .with_key_value_metadata((!kv.is_empty()).then(|| KeyValueMetadata::from_static(kv)))
            .batched(like.schema())
            .map_err(|error| ParquetError::Polars {
                path: path.to_path_buf(),
                error,
            })?;
        Ok(PartWriter {
            path: path.to_path_buf(),
            tmp,
            writer,
            os_error,
            rows: 0,
        })
    }

    /// The error of a failed write: the file system's (a full disk), if it refused one.
    fn failure(&self, error: PolarsError) -> ParquetError {
        match os_error_of(&self.os_error) {
            None => ParquetError::Polars {
                path: self.path.clone(),
                error,
            },
            Some(code) => ParquetError::Io {
                path: self.path.clone(),
                error: io::Error::from_raw_os_error(code),
            },
        }
    }

    /// Appends the rows of `df` (nothing for an empty frame).
    ///
    /// # Errors
    /// Polars' or the file system's.
    pub fn write(&mut self, df: &DataFrame) -> Result<(), ParquetError> {
        if df.height() == 0 {
            return Ok(());
        }
        self.rows += df.height();
        self.writer.write_batch(df).map_err(|e| self.failure(e))
    }

    /// Rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Ends the file, syncs it and renames it to its path.
    ///
    /// # Errors
    /// Polars' or the file system's; the temporary file is then deleted.
    pub fn finish(self) -> Result<(), ParquetError> {
        let io_err = |path: &Path, error| ParquetError::Io {
            path: path.to_path_buf(),
            error,
        };
        self.writer.finish().map_err(|e| self.failure(e))?;
        self.tmp
            .as_file()
            .sync_all()
            .map_err(|e| io_err(&self.path, e))?;
        let path = self.path.clone();
        self.tmp
            .persist(&path)
            .map_err(|e| io_err(&path, e.error))?;
        if let Some(dir) = path.parent()
            && let Ok(d) = File::open(dir)
        {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

/// The file's key-value metadata for `df`'s columns: the units (as the `units` JSON
/// object and, in the Arrow schema, as each field's `unit`) and `metadata`, checked as
/// [`write_parquet`] documents.
fn key_values(
    path: &Path,
    df: &DataFrame,
    units: &[(&str, &str)],
    metadata: &[(&str, String)],
) -> Result<Vec<(String, String)>, ParquetError> {
    let invalid = |message: String| ParquetError::Metadata {
        path: path.to_path_buf(),
        message,
    };
    let polars_err = |error| ParquetError::Polars {
        path: path.to_path_buf(),
        error,
    };

    let mut unit_map = BTreeMap::new();
    for &(col, unit) in units {
        if df.column(col).is_err() {
            return Err(invalid(format!(
                "unit {unit:?} given for unknown column {col:?}"
            )));
        }
        if unit_map.insert(col, unit).is_some() {
            return Err(invalid(format!("unit given twice for column {col:?}")));
        }
    }
    let mut kv: Vec<(String, String)> = Vec::with_capacity(metadata.len() + 2);
    if !unit_map.is_empty() {
        // Serialising a map of strings cannot fail.
        let json = serde_json::to_string(&unit_map).expect("string map serialises");
        kv.push((UNITS_KEY.to_owned(), json));
    }
    for (key, value) in metadata {
        if *key == UNITS_KEY || *key == ARROW_SCHEMA_KEY {
            return Err(invalid(format!("metadata key {key:?} is reserved")));
        }
        if kv.iter().any(|(k, _)| k == key) {
            return Err(invalid(format!("metadata key {key:?} given twice")));
        }
        kv.push(((*key).to_owned(), value.clone()));
    }

    if !kv.is_empty() {
        // Let polars serialise the Arrow schema (by writing an empty table to memory), then add
        // the units as field metadata and all pairs as schema metadata (pyarrow shows only the
        // latter as `schema.metadata` when an Arrow schema is stored). polars keeps an
        // `ARROW:schema` entry given to it instead of writing its own.
        let schema = arrow_schema_of(&mut df.clear()).map_err(polars_err)?;
        let field_md: BTreeMap<&str, Vec<(&str, &str)>> = unit_map
            .iter()
            .map(|(&col, &unit)| (col, vec![(FIELD_UNIT_KEY, unit)]))
            .collect();
        let schema_md: Vec<(&str, &str)> =
            kv.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        // Should the schema ever not be in the expected form, the pairs are still in the file
        // metadata.
        if let Some(patched) =
            schema.and_then(|s| arrow_ipc::add_metadata(&s, &schema_md, &field_md))
        {
            kv.insert(0, (ARROW_SCHEMA_KEY.to_owned(), patched));
        }
    }

    Ok(kv)
}

/// Passes writes through to `inner`, remembering the first operating-system error (polars
/// reports a failed write as a Parquet error whose text only mentions it), in a cell the
/// owner can read even when polars keeps the writer ([`PartWriter`]).
struct OsErrorWriter<W> {
    inner: W,
    /// The first error's errno, 0 while there is none.
    os_error: std::sync::Arc<std::sync::atomic::AtomicI32>,
}

/// The errno in `cell`, if an error was recorded.
fn os_error_of(cell: &std::sync::atomic::AtomicI32) -> Option<i32> {
    match cell.load(std::sync::atomic::Ordering::SeqCst) {
        0 => None,
        code => Some(code),
    }
}

impl<W> OsErrorWriter<W> {
    fn new(inner: W) -> Self {
        OsErrorWriter {
            inner,
            os_error: std::sync::Arc::new(std::sync::atomic::AtomicI32::new(0)),
        }
    }

    fn os_error(&self) -> Option<i32> {
        os_error_of(&self.os_error)
    }

    fn note<T>(&self, r: io::Result<T>) -> io::Result<T> {
        use std::sync::atomic::Ordering;
        if let Err(e) = &r
            && let Some(code) = e.raw_os_error()
        {
            let _ = self
                .os_error
                .compare_exchange(0, code, Ordering::SeqCst, Ordering::SeqCst);
        }
        r
    }
}

impl<W: io::Write> io::Write for OsErrorWriter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let r = self.inner.write(buf);
        self.note(r)
    }
    fn flush(&mut self) -> io::Result<()> {
        let r = self.inner.flush();
        self.note(r)
    }
}

/// The writer settings used for all files: zstd (default level), full statistics.
fn new_writer<W: io::Write>(w: W) -> ParquetWriter<W> {
    ParquetWriter::new(w)
        .with_compression(ParquetCompression::Zstd(None))
        .with_statistics(StatisticsOptions::full())
}

/// The `ARROW:schema` value polars writes for `df`'s schema (`df` should be empty).
fn arrow_schema_of(df: &mut DataFrame) -> Result<Option<String>, PolarsError> {
    let mut buf = Vec::new();
    new_writer(&mut buf).finish(df)?;
    let mut reader = ParquetReader::new(Cursor::new(buf));
    let md = reader.get_metadata()?;
    Ok(md.key_value_metadata().as_ref().and_then(|kvs| {
        kvs.iter()
            .find(|kv| kv.key == ARROW_SCHEMA_KEY)
            .and_then(|kv| kv.value.clone())
    }))
}

fn open(path: &Path) -> Result<ParquetReader<File>, ParquetError> {
    let file = File::open(path).map_err(|error| ParquetError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    Ok(ParquetReader::new(file))
}

/// Reads the whole Parquet file at `path` into a [`DataFrame`].
///
/// # Errors
/// [`ParquetError::Io`] if the file cannot be opened, [`ParquetError::Polars`] if it cannot be
/// decoded.
pub fn read_parquet(path: &Path) -> Result<DataFrame, ParquetError> {
    open(path)?.finish().map_err(|error| ParquetError::Polars {
        path: path.to_path_buf(),
        error,
    })
}

/// Reads the Parquet file at `path` in slices of at most `rows` rows, in order, handing
/// each to `f`: a file need not be whole in memory (the runner merges long runs' parts so).
///
/// # Errors
/// As for [`read_parquet`], or `f`'s.
pub fn read_parquet_slices<E: From<ParquetError>>(
    path: &Path,
    rows: usize,
    mut f: impl FnMut(DataFrame) -> Result<(), E>,
) -> Result<(), E> {
    let polars_err = |error| ParquetError::Polars {
        path: path.to_path_buf(),
        error,
    };
    let total = open(path)?.get_metadata().map_err(polars_err)?.num_rows;
    let rows = rows.max(1);
    let mut offset = 0;
    loop {
        let len = rows.min(total - offset);
        let df = open(path)?
            .with_slice(Some((offset, len)))
            .finish()
            .map_err(polars_err)?;
        f(df)?;
        offset += len;
        if offset >= total {
            return Ok(());
        }
    }
}

/// Reads the key-value file metadata of the Parquet file at `path` (only the footer is read).
///
/// All entries are returned except the internal `ARROW:schema`; this includes [`UNITS_KEY`]
/// and the extra pairs given to [`write_parquet`]. Entries without a value map to `""`.
///
/// # Errors
/// As for [`read_parquet`].
pub fn read_file_metadata(path: &Path) -> Result<BTreeMap<String, String>, ParquetError> {
    let mut reader = open(path)?;
    let md = reader
        .get_metadata()
        .map_err(|error| ParquetError::Polars {
            path: path.to_path_buf(),
            error,
        })?;
    Ok(md
        .key_value_metadata()
        .iter()
        .flatten()
        .filter(|kv| kv.key != ARROW_SCHEMA_KEY)
        .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
        .collect())
}

/// Reads the column units of the Parquet file at `path` (only the footer is read).
///
/// Returns `{column: unit}` for the columns that have one, taken from the Arrow field metadata
/// key [`FIELD_UNIT_KEY`] and, for columns without it, from the JSON file-metadata entry
/// [`UNITS_KEY`]. A file without units gives an empty map.
///
/// # Errors
/// As for [`read_parquet`]; [`ParquetError::Metadata`] if the `units` entry is not a JSON
/// object of strings.
pub fn read_units(path: &Path) -> Result<BTreeMap<String, String>, ParquetError> {
    let polars_err = |error| ParquetError::Polars {
        path: path.to_path_buf(),
        error,
    };
    let mut reader = open(path)?;
    let schema = reader.schema().map_err(polars_err)?;
    let mut units: BTreeMap<String, String> = schema
        .iter_values()
        .filter_map(|field| {
            let unit = field.metadata.as_ref()?.get(FIELD_UNIT_KEY)?;
            Some((field.name.to_string(), unit.to_string()))
        })
        .collect();

    let md = reader.get_metadata().map_err(polars_err)?;
    let json = md
        .key_value_metadata()
        .iter()
        .flatten()
        .find(|kv| kv.key == UNITS_KEY)
        .and_then(|kv| kv.value.as_deref());
    if let Some(json) = json {
        let from_json: BTreeMap<String, String> =
            serde_json::from_str(json).map_err(|e| ParquetError::Metadata {
                path: path.to_path_buf(),
                message: format!("bad {UNITS_KEY:?} metadata entry: {e}"),
            })?;
        for (col, unit) in from_json {
            units.entry(col).or_insert(unit);
        }
    }
    Ok(units)
}

/// Minimal editing of the serialized Arrow schema stored under `ARROW:schema`.
///
/// The value is base64 of an Arrow IPC message: the continuation marker `0xFFFF_FFFF`, the
/// little-endian length of the flatbuffer, then a flatbuffer holding a `Message` whose header is
/// a `Schema` (see Arrow's `Message.fbs` and `Schema.fbs`). To add `custom_metadata` to
/// top-level `Field`s, a new flatbuffer is built *in front of* an unchanged copy of the old
/// one: new `Message`, `Schema`, field vector, `Field` tables and `KeyValue`s, which refer
/// (with forward offsets, as flatbuffers require) to the old strings, types, children and
/// dictionaries. Flatbuffer offsets are relative, so the old bytes stay valid wherever they are
/// placed, as long as their 8-byte alignment is kept; the old root becomes unused.
mod arrow_ipc {
    use std::collections::BTreeMap;

    /// Slot indices (field ids) in the Arrow flatbuffer tables.
    mod slot {
        pub const MESSAGE_VERSION: u16 = 0; // short
        pub const MESSAGE_HEADER_TYPE: u16 = 1; // ubyte (union tag)
        pub const MESSAGE_HEADER: u16 = 2; // union value
        pub const MESSAGE_BODY_LENGTH: u16 = 3; // long
        pub const MESSAGE_CUSTOM_METADATA: u16 = 4; // [KeyValue]
        pub const SCHEMA_ENDIANNESS: u16 = 0; // short
        pub const SCHEMA_FIELDS: u16 = 1; // [Field]
        pub const SCHEMA_CUSTOM_METADATA: u16 = 2; // [KeyValue]
        pub const SCHEMA_FEATURES: u16 = 3; // [long]
        pub const FIELD_NAME: u16 = 0; // string
        pub const FIELD_NULLABLE: u16 = 1; // bool
        pub const FIELD_TYPE_TYPE: u16 = 2; // ubyte (union tag)
        pub const FIELD_TYPE: u16 = 3; // union value
        pub const FIELD_DICTIONARY: u16 = 4; // DictionaryEncoding
        pub const FIELD_CHILDREN: u16 = 5; // [Field]
        pub const FIELD_CUSTOM_METADATA: u16 = 6; // [KeyValue]
        pub const KEY_VALUE_KEY: u16 = 0; // string
        pub const KEY_VALUE_VALUE: u16 = 1; // string
    }
    /// `MessageHeader` union tag of `Schema`.
    const HEADER_SCHEMA: u8 = 1;

    /// Adds `schema_md` to the schema's custom metadata and `field_md[name]` to that of each
    /// top-level field `name`, in the base64 `ARROW:schema` value `encoded`. Existing entries
    /// with the same keys are replaced, others kept. Returns `None` if there is nothing to add
    /// or the value is not in the expected form.
    pub fn add_metadata(
        encoded: &str,
        schema_md: &[(&str, &str)],
        field_md: &BTreeMap<&str, Vec<(&str, &str)>>,
    ) -> Option<String> {
        let bytes = base64_decode(encoded)?;
        let fb = match bytes.get(..4)? {
            [0xff, 0xff, 0xff, 0xff] => {
                let len = read_u32(&bytes, 4)? as usize;
                bytes.get(8..8 + len)?
            }
            // Legacy form without continuation marker.
            _ => {
                let len = read_u32(&bytes, 0)? as usize;
                bytes.get(4..4 + len)?
            }
        };
        let patched = patch(fb, schema_md, field_md)?;
        let mut out = Vec::with_capacity(patched.len() + 8);
        out.extend_from_slice(&[0xff; 4]);
        out.extend_from_slice(&u32::try_from(patched.len()).ok()?.to_le_bytes());
        out.extend_from_slice(&patched);
        Some(base64_encode(&out))
    }

    /// Builds a `[KeyValue]` vector: the entries of the old vector at `old` (if any) whose keys
    /// are not in `new`, then `new`.
    fn key_values(
        r: &Reader,
        b: &mut Builder,
        old: Option<usize>,
        new: &[(&str, &str)],
    ) -> Option<usize> {
        let mut kvs = Vec::new();
        if let Some(v) = old {
            for kv in r.offset_vector(v)? {
                let key = match r.offset_field(kv, slot::KEY_VALUE_KEY)? {
                    Some(p) => r.string(p)?,
                    None => "",
                };
                if !new.iter().any(|(k, _)| *k == key) {
                    kvs.push(b.old(kv));
                }
            }
        }
        for (key, value) in new {
            let k = b.string(key);
            let v = b.string(value);
            kvs.push(b.table(&[
                (slot::KEY_VALUE_KEY, Value::Offset(k)),
                (slot::KEY_VALUE_VALUE, Value::Offset(v)),
            ]));
        }
        Some(b.offset_vector(&kvs))
    }

    fn patch(
        old: &[u8],
        schema_md: &[(&str, &str)],
        field_md: &BTreeMap<&str, Vec<(&str, &str)>>,
    ) -> Option<Vec<u8>> {
        let r = Reader(old);
        let message = r.deref(0)?;
        if r.scalar_u8(message, slot::MESSAGE_HEADER_TYPE)? != HEADER_SCHEMA {
            return None;
        }
        let schema = r.offset_field(message, slot::MESSAGE_HEADER)??;
        let fields_vec = r.offset_field(schema, slot::SCHEMA_FIELDS)??;
        let fields = r.offset_vector(fields_vec)?;

        let mut b = Builder::with_tail(old);
        let mut new_fields = Vec::with_capacity(fields.len());
        let mut changed = !schema_md.is_empty();
        for &field in &fields {
            let name = match r.offset_field(field, slot::FIELD_NAME)? {
                Some(p) => r.string(p)?,
                None => "",
            };
            let Some(extra) = field_md.get(name) else {
                new_fields.push(b.old(field));
                continue;
            };
            changed = true;
            let old_md = r.offset_field(field, slot::FIELD_CUSTOM_METADATA)?;
            let kv_vec = key_values(&r, &mut b, old_md, extra)?;
            let mut slots = copy_slots(
                &r,
                &b,
                field,
                &[
                    (slot::FIELD_NAME, Kind::Offset),
                    (slot::FIELD_NULLABLE, Kind::U8),
                    (slot::FIELD_TYPE_TYPE, Kind::U8),
                    (slot::FIELD_TYPE, Kind::Offset),
                    (slot::FIELD_DICTIONARY, Kind::Offset),
                    (slot::FIELD_CHILDREN, Kind::Offset),
                ],
            )?;
            slots.push((slot::FIELD_CUSTOM_METADATA, Value::Offset(kv_vec)));
            new_fields.push(b.table(&slots));
        }
        if !changed {
            return None;
        }

        let fields_vec = b.offset_vector(&new_fields);
        let mut schema_slots = copy_slots(
            &r,
            &b,
            schema,
            &[
                (slot::SCHEMA_ENDIANNESS, Kind::I16),
                (slot::SCHEMA_FEATURES, Kind::Offset),
            ],
        )?;
        schema_slots.push((slot::SCHEMA_FIELDS, Value::Offset(fields_vec)));
        let old_md = r.offset_field(schema, slot::SCHEMA_CUSTOM_METADATA)?;
        if old_md.is_some() || !schema_md.is_empty() {
            let kv_vec = key_values(&r, &mut b, old_md, schema_md)?;
            schema_slots.push((slot::SCHEMA_CUSTOM_METADATA, Value::Offset(kv_vec)));
        }
        let schema = b.table(&schema_slots);

        let mut message_slots = copy_slots(
            &r,
            &b,
            message,
            &[
                (slot::MESSAGE_VERSION, Kind::I16),
                (slot::MESSAGE_HEADER_TYPE, Kind::U8),
                (slot::MESSAGE_BODY_LENGTH, Kind::I64),
                (slot::MESSAGE_CUSTOM_METADATA, Kind::Offset),
            ],
        )?;
        message_slots.push((slot::MESSAGE_HEADER, Value::Offset(schema)));
        let message = b.table(&message_slots);
        Some(b.finish(message))
    }

    /// Reads back `(schema metadata, {field: field metadata})` from a base64 `ARROW:schema`
    /// value (test helper).
    #[cfg(test)]
    pub fn read_metadata(encoded: &str) -> Option<(KeyValues, BTreeMap<String, KeyValues>)> {
        let bytes = base64_decode(encoded)?;
        let len = read_u32(&bytes, 4)? as usize;
        let r = Reader(bytes.get(8..8 + len)?);
        let kvs = |table: usize, id: u16| -> Option<KeyValues> {
            let Some(v) = r.offset_field(table, id)? else {
                return Some(vec![]);
            };
            r.offset_vector(v)?
                .into_iter()
                .map(|kv| {
                    let key = r.string(r.offset_field(kv, slot::KEY_VALUE_KEY)??)?;
                    let value = r.string(r.offset_field(kv, slot::KEY_VALUE_VALUE)??)?;
                    Some((key.to_owned(), value.to_owned()))
                })
                .collect()
        };
        let message = r.deref(0)?;
        let schema = r.offset_field(message, slot::MESSAGE_HEADER)??;
        let mut fields = BTreeMap::new();
        for f in r.offset_vector(r.offset_field(schema, slot::SCHEMA_FIELDS)??)? {
            let name = r.string(r.offset_field(f, slot::FIELD_NAME)??)?;
            fields.insert(name.to_owned(), kvs(f, slot::FIELD_CUSTOM_METADATA)?);
        }
        Some((kvs(schema, slot::SCHEMA_CUSTOM_METADATA)?, fields))
    }

    /// Key-value pairs in order.
    #[cfg(test)]
    pub type KeyValues = Vec<(String, String)>;

    #[derive(Clone, Copy)]
    enum Kind {
        U8,
        I16,
        I64,
        Offset,
    }

    /// Copies the present slots of the old table at `table` (scalars by value, offsets
    /// redirected to the old data in the builder's tail).
    fn copy_slots(
        r: &Reader,
        b: &Builder,
        table: usize,
        slots: &[(u16, Kind)],
    ) -> Option<Vec<(u16, Value)>> {
        let mut out = Vec::with_capacity(slots.len() + 1);
        for &(id, kind) in slots {
            let Some(p) = r.slot(table, id)? else {
                continue;
            };
            let value = match kind {
                Kind::U8 => Value::U8(*r.0.get(p)?),
                Kind::I16 => Value::I16(i16::from_le_bytes(r.0.get(p..p + 2)?.try_into().ok()?)),
                Kind::I64 => Value::I64(i64::from_le_bytes(r.0.get(p..p + 8)?.try_into().ok()?)),
                Kind::Offset => Value::Offset(b.old(r.deref(p)?)),
            };
            out.push((id, value));
        }
        Some(out)
    }

    fn read_u32(b: &[u8], p: usize) -> Option<u32> {
        Some(u32::from_le_bytes(
            b.get(p..p.checked_add(4)?)?.try_into().ok()?,
        ))
    }

    /// Bounds-checked reading of a flatbuffer; positions are byte indices.
    struct Reader<'a>(&'a [u8]);

    impl Reader<'_> {
        fn u16(&self, p: usize) -> Option<u16> {
            Some(u16::from_le_bytes(
                self.0.get(p..p.checked_add(2)?)?.try_into().ok()?,
            ))
        }
        /// Follows the `uoffset` stored at `p`.
        fn deref(&self, p: usize) -> Option<usize> {
            let target = p.checked_add(read_u32(self.0, p)? as usize)?;
            (target < self.0.len()).then_some(target)
        }
        /// Position of slot `id` of the table at `table`, `None` inside if absent.
        fn slot(&self, table: usize, id: u16) -> Option<Option<usize>> {
            let soffset = read_u32(self.0, table)? as i32;
            let vtable = usize::try_from(table as i64 - i64::from(soffset)).ok()?;
            let vt_len = self.u16(vtable)? as usize;
            let entry = 4 + 2 * id as usize;
            if entry + 2 > vt_len {
                return Some(None);
            }
            match self.u16(vtable + entry)? {
                0 => Some(None),
                off => Some(Some(table + off as usize)),
            }
        }
        fn offset_field(&self, table: usize, id: u16) -> Option<Option<usize>> {
            match self.slot(table, id)? {
                Some(p) => Some(Some(self.deref(p)?)),
                None => Some(None),
            }
        }
        fn scalar_u8(&self, table: usize, id: u16) -> Option<u8> {
            match self.slot(table, id)? {
                Some(p) => self.0.get(p).copied(),
                None => Some(0),
            }
        }
        /// Targets of a vector of offsets at `v`.
        fn offset_vector(&self, v: usize) -> Option<Vec<usize>> {
            let n = read_u32(self.0, v)? as usize;
            (0..n).map(|k| self.deref(v + 4 + 4 * k)).collect()
        }
        fn string(&self, p: usize) -> Option<&str> {
            let n = read_u32(self.0, p)? as usize;
            std::str::from_utf8(self.0.get(p + 4..(p + 4).checked_add(n)?)?).ok()
        }
    }

    /// A value to store in a table slot; offsets are builder positions (see [`Builder`]).
    enum Value {
        U8(u8),
        I16(i16),
        I64(i64),
        Offset(usize),
    }

    impl Value {
        fn size(&self) -> usize {
            match self {
                Value::U8(_) => 1,
                Value::I16(_) => 2,
                Value::Offset(_) => 4,
                Value::I64(_) => 8,
            }
        }
    }

    /// Back-to-front flatbuffer builder. Objects are prepended; an object's position is its
    /// distance from the *end* of the buffer, which does not change as more is prepended.
    /// The finished buffer's length is a multiple of 8, so alignment measured from the end
    /// equals alignment from the start.
    struct Builder {
        data: Vec<u8>,
        /// End-relative position of the start of the old buffer.
        old_start: usize,
    }

    impl Builder {
        /// Starts with a copy of `old` (padded at its end so its start stays 8-aligned).
        fn with_tail(old: &[u8]) -> Self {
            let mut data = old.to_vec();
            data.resize(old.len().next_multiple_of(8), 0);
            Builder {
                old_start: data.len(),
                data,
            }
        }

        /// Builder position of byte `p` of the old buffer.
        fn old(&self, p: usize) -> usize {
            self.old_start - p
        }

        fn prepend(&mut self, bytes: &[u8]) {
            self.data.splice(0..0, bytes.iter().copied());
        }

        /// Pads so that an object of `len` bytes prepended next starts `align`-aligned.
        fn align_for(&mut self, len: usize, align: usize) {
            let pad = (self.data.len() + len).next_multiple_of(align) - (self.data.len() + len);
            self.prepend(&vec![0; pad]);
        }

        fn string(&mut self, s: &str) -> usize {
            let len = 4 + s.len() + 1;
            self.align_for(len, 4);
            let mut bytes = Vec::with_capacity(len);
            bytes.extend_from_slice(&(s.len() as u32).to_le_bytes());
            bytes.extend_from_slice(s.as_bytes());
            bytes.push(0);
            self.prepend(&bytes);
            self.data.len()
        }

        fn offset_vector(&mut self, targets: &[usize]) -> usize {
            let len = 4 + 4 * targets.len();
            self.align_for(len, 4);
            let start = self.data.len() + len;
            let mut bytes = Vec::with_capacity(len);
            bytes.extend_from_slice(&(targets.len() as u32).to_le_bytes());
            for (k, &t) in targets.iter().enumerate() {
                let at = start - 4 - 4 * k;
                bytes.extend_from_slice(&((at - t) as u32).to_le_bytes());
            }
            self.prepend(&bytes);
            self.data.len()
        }

        /// Prepends a table with the given slots, and its vtable just in front of it.
        fn table(&mut self, slots: &[(u16, Value)]) -> usize {
            // Lay out fields largest first after the 4-byte vtable offset.
            let mut order: Vec<&(u16, Value)> = slots.iter().collect();
            order.sort_by_key(|(_, v)| std::cmp::Reverse(v.size()));
            let mut field_offsets = Vec::with_capacity(order.len());
            let mut cur = 4usize;
            for (_, v) in &order {
                cur = cur.next_multiple_of(v.size());
                field_offsets.push(cur);
                cur += v.size();
            }
            let size = cur;
            let align = order
                .iter()
                .map(|(_, v)| v.size())
                .max()
                .unwrap_or(4)
                .max(4);
            self.align_for(size, align);
            let table_pos = self.data.len() + size;

            let n_slots = slots
                .iter()
                .map(|(id, _)| *id as usize + 1)
                .max()
                .unwrap_or(0);
            let vt_len = 4 + 2 * n_slots;
            let mut vtable = vec![0u8; vt_len];
            vtable[0..2].copy_from_slice(&(vt_len as u16).to_le_bytes());
            vtable[2..4].copy_from_slice(&(size as u16).to_le_bytes());

            let mut table = vec![0u8; size];
            // The vtable directly precedes the table: vtable = table - vt_len.
            table[0..4].copy_from_slice(&(vt_len as i32).to_le_bytes());
            for ((id, v), &off) in order.iter().zip(&field_offsets) {
                let e = 4 + 2 * *id as usize;
                vtable[e..e + 2].copy_from_slice(&(off as u16).to_le_bytes());
                match v {
                    Value::U8(x) => table[off] = *x,
                    Value::I16(x) => table[off..off + 2].copy_from_slice(&x.to_le_bytes()),
                    Value::I64(x) => table[off..off + 8].copy_from_slice(&x.to_le_bytes()),
                    Value::Offset(t) => {
                        let at = table_pos - off;
                        table[off..off + 4].copy_from_slice(&((at - t) as u32).to_le_bytes());
                    }
                }
            }
            self.prepend(&table);
            self.prepend(&vtable);
            table_pos
        }

        /// Prepends the root offset to `root` and returns the finished buffer.
        fn finish(mut self, root: usize) -> Vec<u8> {
            self.align_for(4, 8);
            let at = self.data.len() + 4;
            self.prepend(&((at - root) as u32).to_le_bytes());
            debug_assert_eq!(self.data.len() % 8, 0);
            self.data
        }
    }

    const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

    /// Standard base64 with padding.
    pub fn base64_encode(bytes: &[u8]) -> String {
        let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
        for chunk in bytes.chunks(3) {
            let b = [
                chunk[0],
                *chunk.get(1).unwrap_or(&0),
                *chunk.get(2).unwrap_or(&0),
            ];
            let n = u32::from(b[0]) << 16 | u32::from(b[1]) << 8 | u32::from(b[2]);
            for k in 0..4 {
                if k <= chunk.len() {
                    out.push(B64[(n >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }

    /// Standard base64, padding optional; `None` on invalid input.
    pub fn base64_decode(s: &str) -> Option<Vec<u8>> {
        let s = s.trim_end_matches('=').as_bytes();
        let mut out = Vec::with_capacity(s.len() * 3 / 4);
        for chunk in s.chunks(4) {
            if chunk.len() == 1 {
                return None;
            }
            let mut n = 0u32;
            for (k, &c) in chunk.iter().enumerate() {
                let v = B64.iter().position(|&x| x == c)? as u32;
                n |= v << (18 - 6 * k);
            }
            let bytes = n.to_be_bytes();
            out.extend_from_slice(&bytes[1..chunk.len()]);
        }
        Some(out)
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn base64_roundtrip() {
            assert_eq!(base64_encode(b""), "");
            assert_eq!(base64_encode(b"f"), "Zg==");
            assert_eq!(base64_encode(b"fo"), "Zm8=");
            assert_eq!(base64_encode(b"foo"), "Zm9v");
            assert_eq!(base64_encode(b"foobar"), "Zm9vYmFy");
            for n in 0..40u8 {
                let v: Vec<u8> = (0..n).map(|i| i.wrapping_mul(97).wrapping_add(n)).collect();
                assert_eq!(base64_decode(&base64_encode(&v)).unwrap(), v);
            }
            assert!(base64_decode("Zm9v!").is_none());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use polars::prelude::{Column, DataType};

    fn sample() -> DataFrame {
        DataFrame::new(
            4,
            vec![
                Column::new("frequency".into(), vec![1.0, 10.0, f64::NAN, 3000.0]),
                Column::new(
                    "receptance".into(),
                    vec![Some(1.5e-9), None, Some(-2.0e-10), Some(f64::INFINITY)],
                ),
                Column::new(
                    "sample".into(),
                    vec![Some(1i64), Some(-7), None, Some(i64::MAX)],
                ),
                Column::new("mode".into(), vec![0u32, 1, 2, u32::MAX]),
                Column::new(
                    "label".into(),
                    vec![Some("pinned–pinned"), None, Some(""), Some("sleeper")],
                ),
                Column::new(
                    "converged".into(),
                    vec![Some(true), Some(false), None, Some(true)],
                ),
            ],
        )
        .unwrap()
    }

    /// Same names, types and values; floats compared bitwise (so NaN equals NaN).
    fn assert_same(a: &DataFrame, b: &DataFrame) {
        assert_eq!(a.shape(), b.shape());
        for (x, y) in a.columns().iter().zip(b.columns()) {
            assert_eq!(x.name(), y.name());
            assert_eq!(x.dtype(), y.dtype());
            if x.dtype() == &DataType::Float64 {
                let bits = |c: &Column| -> Vec<Option<u64>> {
                    c.f64()
                        .unwrap()
                        .iter()
                        .map(|v| v.map(f64::to_bits))
                        .collect()
                };
                assert_eq!(bits(x), bits(y), "{}", x.name());
            } else {
                assert!(x.equals_missing(y), "{}: {x:?} vs {y:?}", x.name());
            }
        }
    }

    const UNITS: [(&str, &str); 3] = [("frequency", "Hz"), ("receptance", "m/N"), ("mode", "-")];

    #[test]
    fn roundtrip_with_units_and_metadata() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out/results.parquet");
        let mut df = sample();
        let meta = [
            ("ballast_version", "0.1.0".to_owned()),
            ("study", "{\"n\":3}".to_owned()),
        ];
        write_parquet(&path, &mut df, &UNITS, &meta).unwrap();

        let back = read_parquet(&path).unwrap();
        assert_eq!(back.shape(), (4, 6));
        assert_eq!(back.get_column_names(), df.get_column_names());
        let dtypes: Vec<DataType> = back.dtypes();
        assert_eq!(
            dtypes,
            vec![
                DataType::Float64,
                DataType::Float64,
                DataType::Int64,
                DataType::UInt32,
                DataType::String,
                DataType::Boolean,
            ]
        );
        assert_same(&back, &df);
        let rec = back.column("receptance").unwrap().f64().unwrap();
        assert_eq!(rec.get(0), Some(1.5e-9));
        assert_eq!(rec.get(1), None);
        assert!(
            back.column("frequency")
                .unwrap()
                .f64()
                .unwrap()
                .get(2)
                .unwrap()
                .is_nan()
        );
        assert_eq!(back.column("label").unwrap().null_count(), 1);
        assert_eq!(back.column("converged").unwrap().null_count(), 1);

        let units = read_units(&path).unwrap();
        let expected: BTreeMap<String, String> = UNITS
            .iter()
            .map(|&(c, u)| (c.to_owned(), u.to_owned()))
            .collect();
        assert_eq!(units, expected);

        let md = read_file_metadata(&path).unwrap();
        assert_eq!(md["ballast_version"], "0.1.0");
        assert_eq!(md["study"], "{\"n\":3}");
        let json: BTreeMap<String, String> = serde_json::from_str(&md[UNITS_KEY]).unwrap();
        assert_eq!(json, expected);
        assert!(!md.contains_key(ARROW_SCHEMA_KEY));

        // Only the target is left in the directory.
        let names: Vec<_> = std::fs::read_dir(path.parent().unwrap()).unwrap().collect();
        assert_eq!(names.len(), 1);
    }

    #[test]
    fn units_are_arrow_field_metadata() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.parquet");
        write_parquet(&path, &mut sample(), &UNITS, &[]).unwrap();
        let schema = open(&path).unwrap().schema().unwrap();
        for field in schema.iter_values() {
            let unit = field
                .metadata
                .as_ref()
                .and_then(|m| m.get(FIELD_UNIT_KEY))
                .map(|u| u.as_str());
            let expected = UNITS
                .iter()
                .find(|(c, _)| *c == field.name)
                .map(|(_, u)| *u);
            assert_eq!(unit, expected, "{}", field.name);
        }
        // Nullability and types survive the schema rewrite.
        assert_eq!(schema.len(), 6);
        assert!(schema.iter_values().all(|f| f.is_nullable));
    }

    #[test]
    fn units_from_json_only() {
        // A file written without field metadata (e.g. by another tool) still yields units.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("j.parquet");
        let kv = vec![(UNITS_KEY.to_owned(), r#"{"frequency":"Hz"}"#.to_owned())];
        write_atomic(&path, |f| {
            new_writer(f)
                .with_key_value_metadata(Some(KeyValueMetadata::from_static(kv)))
                .finish(&mut sample())
                .map(drop)
                .map_err(io::Error::other)
        })
        .unwrap();
        let units = read_units(&path).unwrap();
        assert_eq!(units.len(), 1);
        assert_eq!(units["frequency"], "Hz");
    }

    #[test]
    fn no_units() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("n.parquet");
        write_parquet(&path, &mut sample(), &[], &[]).unwrap();
        assert!(read_units(&path).unwrap().is_empty());
        assert!(read_file_metadata(&path).unwrap().is_empty());
        assert_eq!(read_parquet(&path).unwrap().height(), 4);
    }

    #[test]
    fn empty_frame_roundtrip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.parquet");
        let mut df = sample().clear();
        write_parquet(&path, &mut df, &UNITS, &[]).unwrap();
        let back = read_parquet(&path).unwrap();
        assert_eq!(back.shape(), (0, 6));
        assert_eq!(read_units(&path).unwrap().len(), 3);
    }

    #[test]
    fn invalid_arguments_write_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.parquet");
        type Case<'a> = (&'a [(&'a str, &'a str)], Vec<(&'a str, String)>);
        let cases: [Case; 4] = [
            (&[("nope", "Hz")], vec![]),
            (&[("mode", "-"), ("mode", "1")], vec![]),
            (&[], vec![(UNITS_KEY, "{}".to_owned())]),
            (&[], vec![("a", "1".to_owned()), ("a", "2".to_owned())]),
        ];
        for (units, meta) in cases {
            let err = write_parquet(&path, &mut sample(), units, &meta).unwrap_err();
            assert!(matches!(err, ParquetError::Metadata { .. }), "{err:?}");
            assert!(err.to_string().contains("bad.parquet"), "{err}");
        }
        assert!(!path.exists());
    }

    #[test]
    fn missing_file_is_io_error() {
        let err = read_parquet(Path::new("/nonexistent/x.parquet")).unwrap_err();
        assert!(matches!(err, ParquetError::Io { .. }), "{err:?}");
        let err = read_units(Path::new("/nonexistent/x.parquet")).unwrap_err();
        assert!(matches!(err, ParquetError::Io { .. }), "{err:?}");
    }

    /// The stored `ARROW:schema` value of a file.
    fn stored_arrow_schema(path: &Path) -> String {
        let mut reader = open(path).unwrap();
        let md = reader.get_metadata().unwrap();
        let kvs = md.key_value_metadata().as_ref().unwrap();
        let kv = kvs.iter().find(|kv| kv.key == ARROW_SCHEMA_KEY).unwrap();
        kv.value.clone().unwrap()
    }

    #[test]
    fn metadata_is_also_arrow_schema_metadata() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.parquet");
        let meta = [("ballast_version", "0.1.0".to_owned())];
        write_parquet(&path, &mut sample(), &UNITS, &meta).unwrap();
        let (schema_md, fields) = arrow_ipc::read_metadata(&stored_arrow_schema(&path)).unwrap();
        let units_json = serde_json::to_string(&BTreeMap::from(UNITS)).unwrap();
        assert_eq!(
            schema_md,
            [
                (UNITS_KEY.to_owned(), units_json),
                ("ballast_version".to_owned(), "0.1.0".to_owned())
            ]
        );
        assert_eq!(fields.len(), 6);
        assert_eq!(fields["frequency"], [("unit".to_owned(), "Hz".to_owned())]);
        assert!(fields["label"].is_empty());

        // Metadata without units also goes into the Arrow schema.
        write_parquet(&path, &mut sample(), &[], &meta).unwrap();
        let (schema_md, fields) = arrow_ipc::read_metadata(&stored_arrow_schema(&path)).unwrap();
        assert_eq!(schema_md.len(), 1);
        assert!(fields.values().all(|m| m.is_empty()));
        assert_eq!(
            read_file_metadata(&path).unwrap()["ballast_version"],
            "0.1.0"
        );
        assert!(read_units(&path).unwrap().is_empty());
    }

    #[test]
    fn schema_patch_keeps_existing_metadata_and_is_idempotent() {
        let mut df = sample();
        let original = arrow_schema_of(&mut df.clear()).unwrap().unwrap();
        let md1: BTreeMap<&str, Vec<(&str, &str)>> =
            [("mode", vec![("unit", "-"), ("note", "x")])].into();
        let once = arrow_ipc::add_metadata(&original, &[("a", "1"), ("b", "2")], &md1).unwrap();
        // Replacing `unit` and `b` on an already patched schema keeps `note` and `a`.
        let md2: BTreeMap<&str, Vec<(&str, &str)>> = [("mode", vec![("unit", "1")])].into();
        let twice = arrow_ipc::add_metadata(&once, &[("b", "3")], &md2).unwrap();
        let (schema_md, fields) = arrow_ipc::read_metadata(&twice).unwrap();
        let pairs = |v: &[(&str, &str)]| -> Vec<(String, String)> {
            v.iter()
                .map(|&(k, v)| (k.to_owned(), v.to_owned()))
                .collect()
        };
        assert_eq!(schema_md, pairs(&[("a", "1"), ("b", "3")]));
        assert_eq!(fields["mode"], pairs(&[("note", "x"), ("unit", "1")]));

        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.parquet");
        let kv = vec![(ARROW_SCHEMA_KEY.to_owned(), twice)];
        write_atomic(&path, |f| {
            new_writer(f)
                .with_key_value_metadata(Some(KeyValueMetadata::from_static(kv)))
                .finish(&mut df)
                .map(drop)
                .map_err(io::Error::other)
        })
        .unwrap();
        // polars reads the rewritten schema, with the field metadata.
        let schema = open(&path).unwrap().schema().unwrap();
        let mode = schema.get("mode").unwrap();
        let m = mode.metadata.as_ref().unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m.get("unit").map(|s| s.as_str()), Some("1"));
        assert_eq!(m.get("note").map(|s| s.as_str()), Some("x"));
        assert_same(&read_parquet(&path).unwrap(), &df);
        // Nothing to add: no new schema.
        let none: BTreeMap<&str, Vec<(&str, &str)>> = [("zzz", vec![("unit", "1")])].into();
        assert!(arrow_ipc::add_metadata(&original, &[], &none).is_none());
    }
}
