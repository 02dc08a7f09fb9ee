//! Time-series logs of simulation signals as MCAP files, for Foxglove and the `mcap` readers.
//!
//! A log holds one channel per [`SignalGroup`] (topic), message encoding `json` with a
//! `jsonschema` schema, so that Foxglove's Plot panel can plot every field by a path such as
//! `/wheel.vertical_force_1`. Each message is a flat JSON object: the simulated time in
//! seconds under `"time"`, then the group's fields in their order, e.g.
//! `{"time":0.0125,"vertical_force_1":81234.5,"vertical_force_2":80991.25}`. Numbers are
//! written in their shortest form that parses back to the same `f64` (a correctly rounding
//! parser, such as Python's `json` or Rust's `str::parse`, recovers them bit for bit).
//!
//! * Schema: `{"type":"object","properties":{"time":{"type":"number","description":"s"},
//!   "<field>":{"type":"number","description":"<unit>"},…},"required":[…]}`, named after the
//!   topic.
//! * Channel metadata: `units` → the JSON object `{"<field>": "<unit>", …}` (with `time`).
//! * Message header: `log_time = publish_time = round(time_s · 10⁹)` ns; `sequence` counts the
//!   channel's messages from 0.
//! * One metadata record (name chosen by the caller, e.g. `case`) with the case's parameters.
//! * Zstd-compressed chunks of about 1 MiB, compressed on the calling thread (no worker
//!   threads per writer: many logs are written in parallel under rayon).
//!
//! The file is written atomically: everything goes to a hidden temporary file next to the
//! target (`.<name>.XXXXXX.tmp`), which [`McapLog::finish`] syncs and renames over the target.
//! A crash never leaves a torn log under the target name, and dropping a [`McapLog`] without
//! calling `finish` (e.g. after an error) removes the temporary file and leaves the target
//! untouched.
//!
//! A non-finite value is an error ([`LogError::NonFinite`]) rather than a JSON `null` that
//! Foxglove would silently drop: a diverged simulation is reported, not hidden.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::{self, File};
use std::io::{self, BufWriter};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, McapError, WriteOptions};
use serde_json::ser::{CompactFormatter, Formatter};
use tempfile::TempPath;

/// Target size of the uncompressed chunks (bytes).
pub const CHUNK_SIZE: u64 = 1 << 20;
/// Schema encoding of every channel.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// Channel-metadata key holding the JSON object `{field: unit}`.
pub const UNITS_KEY: &str = "units";
/// The field, present in every message, holding the simulated time in seconds.
pub const TIME_FIELD: &str = "time";

/// Errors from writing an MCAP log; each carries the log's path (the target, not the
/// temporary file).
///
/// The message includes the underlying error (so `to_string()` tells the whole story); the
/// underlying error is a field, not [`std::error::Error::source`], to avoid printing it twice.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// Creating the directory or the temporary file, writing, syncing or renaming failed.
    #[error("I/O error on MCAP log {}: {}", path.display(), crate::output::errno::describe(error))]
    Io {
        /// The log file.
        path: PathBuf,
        /// The underlying error.
        error: io::Error,
    },
    /// The MCAP writer failed (it wraps I/O errors from writing the temporary file too).
    #[error("MCAP log {}: {error}", path.display())]
    Mcap {
        /// The log file.
        path: PathBuf,
        /// The underlying error.
        error: McapError,
    },
    /// A signal group is invalid: a topic or field name that is not allowed, or duplicated.
    #[error("MCAP log {}: {message}", path.display())]
    InvalidGroup {
        /// The log file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// [`McapLog::write`] was given a group index out of range.
    #[error("MCAP log {}: no signal group {group} (the log has {groups})", path.display())]
    UnknownGroup {
        /// The log file.
        path: PathBuf,
        /// The index given.
        group: usize,
        /// How many groups the log has.
        groups: usize,
    },
    /// [`McapLog::write`] was given a number of values other than the group's field count.
    #[error(
        "MCAP log {}: topic {topic}: {got} values given for {expected} fields",
        path.display()
    )]
    WrongLength {
        /// The log file.
        path: PathBuf,
        /// The group's topic.
        topic: String,
        /// The group's number of fields.
        expected: usize,
        /// The number of values given.
        got: usize,
    },
    /// A value is NaN or infinite (the simulation has probably diverged).
    #[error(
        "MCAP log {}: topic {topic}, field {field}: non-finite value {value} at t = {time_s} s \
         (diverged?)",
        path.display()
    )]
    NonFinite {
        /// The log file.
        path: PathBuf,
        /// The group's topic.
        topic: String,
        /// The field holding the value.
        field: String,
        /// The simulated time of the message (s).
        time_s: f64,
        /// The value.
        value: f64,
    },
    /// The time is not finite, negative, or beyond the range of `u64` nanoseconds.
    #[error(
        "MCAP log {}: topic {topic}: invalid time {time_s} s (must be finite, ≥ 0 and \
         < 1.8e10 s)",
        path.display()
    )]
    InvalidTime {
        /// The log file.
        path: PathBuf,
        /// The group's topic.
        topic: String,
        /// The time given (s).
        time_s: f64,
    },
}

impl LogError {
    /// The error of the MCAP writer for the log at `path`: an operating-system error it
    /// wraps (a full disk) is an [`LogError::Io`], with its errno.
    fn from_mcap(path: &Path, error: McapError) -> LogError {
        match error {
            McapError::Io(error) => LogError::Io {
                path: path.to_owned(),
                error,
            },
            error => LogError::Mcap {
                path: path.to_owned(),
                error,
            },
        }
    }
}

/// A group of signals logged together: one MCAP channel (topic), one message per time step.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SignalGroup {
    /// The topic, e.g. `/wheel`: ASCII letters, digits, `_` and `/`, not empty.
    pub topic: String,
    /// The fields as `(name, unit)`, in message order. Names are ASCII identifiers (letters,
    /// digits and `_`, not starting with a digit), unique within the group and not `time`.
    pub fields: Vec<(String, String)>,
}

impl SignalGroup {
    /// A group from string slices: `SignalGroup::new("/wheel", &[("force", "N")])`.
    pub fn new(topic: &str, fields: &[(&str, &str)]) -> Self {
        SignalGroup {
            topic: topic.to_owned(),
            fields: fields
                .iter()
                .map(|&(n, u)| (n.to_owned(), u.to_owned()))
                .collect(),
        }
    }
}

/// What [`McapLog::finish`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogStats {
    /// Messages written, all channels together.
    pub messages: u64,
    /// Chunks written.
    pub chunks: u32,
    /// Size of the file (bytes).
    pub bytes: u64,
}

/// Per-channel state.
#[derive(Debug)]
struct Channel {
    id: u16,
    topic: String,
    /// The field names (for error messages).
    fields: Vec<String>,
    /// The JSON text before each value: `,"<field>":`.
    keys: Vec<String>,
    next_sequence: u32,
}

/// An MCAP log being written; see the [module documentation](self).
///
/// Call [`finish`](Self::finish) to complete it: dropping it without `finish` discards the log.
pub struct McapLog {
    path: PathBuf,
    // Field order matters for `Drop`: the writer (and its file) before the temporary path.
    writer: Option<mcap::Writer<BufWriter<File>>>,
    tmp: Option<TempPath>,
    channels: Vec<Channel>,
    /// Reused message buffer.
    buf: Vec<u8>,
    messages: u64,
}

impl std::fmt::Debug for McapLog {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapLog")
            .field("path", &self.path)
            .field("channels", &self.channels)
            .field("messages", &self.messages)
            .finish_non_exhaustive()
    }
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn is_topic(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/')
}

/// `s` as a JSON string literal (quotes included).
fn json_string(s: &str) -> String {
    serde_json::Value::from(s).to_string()
}

/// Appends the shortest round-tripping JSON form of a finite `v` (ryu, via serde_json).
fn push_f64(buf: &mut Vec<u8>, v: f64) {
    // Writing into a Vec cannot fail.
    let _ = CompactFormatter.write_f64(buf, v);
}

/// Checks the groups; returns a description of the first problem.
fn validate(groups: &[SignalGroup]) -> Result<(), String> {
    let mut topics = std::collections::BTreeSet::new();
    for g in groups {
        if !is_topic(&g.topic) {
            return Err(format!(
                "invalid topic {:?}: use ASCII letters, digits, '_' and '/'",
                g.topic
            ));
        }
        if !topics.insert(g.topic.as_str()) {
            return Err(format!("topic {} appears twice", g.topic));
        }
        let mut names = std::collections::BTreeSet::new();
        for (name, _) in &g.fields {
            if !is_identifier(name) {
                return Err(format!(
                    "topic {}: invalid field name {name:?}: use ASCII letters, digits and '_', \
                     not starting with a digit",
                    g.topic
                ));
            }
            if name == TIME_FIELD {
                return Err(format!(
                    "topic {}: field name {TIME_FIELD:?} is reserved for the simulated time",
                    g.topic
                ));
            }
            if !names.insert(name.as_str()) {
                return Err(format!("topic {}: field {name} appears twice", g.topic));
            }
        }
    }
    Ok(())
}

/// The JSON schema and the `units` object of a group (the time field first).
fn schema_and_units(g: &SignalGroup) -> (String, String) {
    let all = std::iter::once((TIME_FIELD, "s"))
        .chain(g.fields.iter().map(|(n, u)| (n.as_str(), u.as_str())));
    let mut properties = String::new();
    let mut required = String::new();
    let mut units = String::from("{");
    for (i, (name, unit)) in all.enumerate() {
        let sep = if i == 0 { "" } else { "," };
        let unit = json_string(unit);
        // Names are identifiers: no escaping needed.
        let _ = write!(
            properties,
            r#"{sep}"{name}":{{"type":"number","description":{unit}}}"#
        );
        let _ = write!(required, r#"{sep}"{name}""#);
        let _ = write!(units, r#"{sep}"{name}":{unit}"#);
    }
    units.push('}');
    let schema =
        format!(r#"{{"type":"object","properties":{{{properties}}},"required":[{required}]}}"#);
    (schema, units)
}

impl McapLog {
    /// Creates the log `path` (and its parent directories) with one channel per group and a
    /// metadata record `metadata_name` holding `metadata`.
    ///
    /// The data go to a hidden temporary file in the same directory until
    /// [`finish`](Self::finish). Group `i` of `groups` is written with
    /// [`write`](Self::write)`(i, …)`.
    ///
    /// # Errors
    /// [`LogError::InvalidGroup`] for a topic or field name that is not allowed or appears
    /// twice (nothing is created then, not even the directory); [`LogError::Io`] or
    /// [`LogError::Mcap`] if the directory or the temporary file cannot be created or written.
    pub fn create(
        path: &Path,
        metadata_name: &str,
        metadata: &BTreeMap<String, String>,
        groups: &[SignalGroup],
    ) -> Result<McapLog, LogError> {
        let io_err = |error| LogError::Io {
            path: path.to_owned(),
            error,
        };
        let mcap_err = |error| LogError::from_mcap(path, error);
        validate(groups).map_err(|message| LogError::InvalidGroup {
            path: path.to_owned(),
            message,
        })?;
        let file_name = path.file_name().ok_or_else(|| {
            io_err(io::Error::new(
                io::ErrorKind::InvalidInput,
                "not a file path",
            ))
        })?;
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        fs::create_dir_all(dir).map_err(io_err)?;

        // Hidden temporary name next to the target, e.g. `.run.mcap.a1B2c3.tmp`.
        let (file, tmp) = crate::output::atomic::hidden_temp_file(dir, file_name)
            .map_err(io_err)?
            .into_parts();

        let mut log = McapLog {
            path: path.to_owned(),
            writer: None,
            tmp: Some(tmp),
            channels: Vec::with_capacity(groups.len()),
            buf: Vec::new(),
            messages: 0,
        };
        // From here on, an error drops `log`, which removes the temporary file.
        let mut writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .chunk_size(Some(CHUNK_SIZE))
            .compression_threads(0)
            .library(concat!("ballast ", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 16, file))
            .map_err(mcap_err)?;
        for g in groups {
            let (schema, units) = schema_and_units(g);
            let schema_id = writer
                .add_schema(&g.topic, SCHEMA_ENCODING, schema.as_bytes())
                .map_err(mcap_err)?;
            let channel_metadata = BTreeMap::from([(UNITS_KEY.to_owned(), units)]);
            let id = writer
                .add_channel(schema_id, &g.topic, MESSAGE_ENCODING, &channel_metadata)
                .map_err(mcap_err)?;
            log.channels.push(Channel {
                id,
                topic: g.topic.clone(),
                fields: g.fields.iter().map(|(n, _)| n.clone()).collect(),
                keys: g.fields.iter().map(|(n, _)| format!(",\"{n}\":")).collect(),
                next_sequence: 0,
            });
        }
        writer
            .write_metadata(&Metadata {
                name: metadata_name.to_owned(),
                metadata: metadata.clone(),
            })
            .map_err(mcap_err)?;
        log.writer = Some(writer);
        Ok(log)
    }

    /// The target path of the log.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one message on group `g` (its index in the `groups` given to
    /// [`create`](Self::create)) at simulated time `time_s` (s): `values` in the order of the
    /// group's fields. `log_time = publish_time = round(time_s · 10⁹)` ns.
    ///
    /// # Errors
    /// [`LogError::UnknownGroup`], [`LogError::WrongLength`], [`LogError::InvalidTime`] or
    /// [`LogError::NonFinite`] (nothing is written then, and the log can go on);
    /// [`LogError::Mcap`] if writing fails (the log is unusable then: drop it).
    pub fn write(&mut self, g: usize, time_s: f64, values: &[f64]) -> Result<(), LogError> {
        let groups = self.channels.len();
        let Some(ch) = self.channels.get_mut(g) else {
            return Err(LogError::UnknownGroup {
                path: self.path.clone(),
                group: g,
                groups,
            });
        };
        if values.len() != ch.keys.len() {
            return Err(LogError::WrongLength {
                path: self.path.clone(),
                topic: ch.topic.clone(),
                expected: ch.keys.len(),
                got: values.len(),
            });
        }
        let ns = (time_s * 1e9).round();
        // 2⁶⁴ is exactly representable; `ns` must be below it.
        if !(time_s.is_finite() && time_s >= 0.0 && ns < 18_446_744_073_709_551_616.0) {
            return Err(LogError::InvalidTime {
                path: self.path.clone(),
                topic: ch.topic.clone(),
                time_s,
            });
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(LogError::NonFinite {
                path: self.path.clone(),
                topic: ch.topic.clone(),
                field: ch.fields[i].clone(),
                time_s,
                value: values[i],
            });
        }
        let ns = ns as u64;

        let buf = &mut self.buf;
        buf.clear();
        buf.extend_from_slice(br#"{"time":"#);
        push_f64(buf, time_s);
        for (key, &v) in ch.keys.iter().zip(values) {
            buf.extend_from_slice(key.as_bytes());
            push_f64(buf, v);
        }
        buf.push(b'}');

        let header = MessageHeader {
            channel_id: ch.id,
            sequence: ch.next_sequence,
            log_time: ns,
            publish_time: ns,
        };
        let writer = self.writer.as_mut().expect("present until finish");
        writer
            .write_to_known_channel(&header, buf)
            .map_err(|error| LogError::from_mcap(&self.path, error))?;
        ch.next_sequence = ch.next_sequence.wrapping_add(1);
        self.messages += 1;
        Ok(())
    }

    /// Completes the log: writes the last chunk and the summary, syncs the temporary file and
    /// renames it over the target.
    ///
    /// # Errors
    /// [`LogError::Mcap`] or [`LogError::Io`]; the temporary file is removed then and an
    /// existing file at the target is left unchanged.
    pub fn finish(self) -> Result<LogStats, LogError> {
        let path = self.path.clone();
        self.finish_as(&path)
    }

    /// Completes the log as [`Self::finish`] does, but renames it to `path` (in the
    /// target's directory) instead of the target: e.g. the log of a failed run, kept
    /// under a name of its own up to the failure.
    ///
    /// # Errors
    /// As [`Self::finish`].
    pub fn finish_as(mut self, path: &Path) -> Result<LogStats, LogError> {
        let path = path.to_owned();
        let io_err = |error| LogError::Io {
            path: path.clone(),
            error,
        };
        let mut writer = self.writer.take().expect("present until finish");
        let summary = writer
            .finish()
            .map_err(|error| LogError::from_mcap(&path, error))?;
        let file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| io_err(e.into_error()))?;
        file.sync_all().map_err(io_err)?;
        let bytes = file.metadata().map_err(io_err)?.len();
        drop(file);
        let tmp = self.tmp.take().expect("present until finish");
        tmp.persist(&path).map_err(|e| io_err(e.error))?;
        // Make the rename durable. Best effort, as in `output::atomic`.
        #[cfg(unix)]
        if let Some(dir) = path.parent() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(LogStats {
            messages: self.messages,
            chunks: summary.stats.map_or(0, |s| s.chunk_count),
            bytes,
        })
    }
}

impl Drop for McapLog {
    fn drop(&mut self) {
        // Abandoned (not finished): skip the summary and the last chunk's compression, which
        // `mcap::Writer`'s own `Drop` would do, and discard the buffered bytes. The temporary
        // file is removed when `tmp` is dropped, after this.
        if let Some(writer) = self.writer.take() {
            let (_file, _unwritten) = writer.into_inner().into_parts();
        }
    }
}
