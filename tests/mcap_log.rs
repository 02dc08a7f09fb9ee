//! MCAP signal logs: written with `output::mcap_log`, read back with the `mcap` crate and,
//! when available, with the Python `mcap` package.

#[path = "common/cli.rs"]
mod cli;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use ballast::output::mcap_log::{LogError, LogStats, McapLog, SignalGroup};

const STEPS: usize = 300;
const DT: f64 = 1e-4;

fn groups() -> Vec<SignalGroup> {
    vec![
        SignalGroup::new(
            "/wheel",
            &[
                ("vertical_force_1", "N"),
                ("vertical_force_2", "N"),
                ("displacement", "m"),
            ],
        ),
        SignalGroup::new(
            "/rail/contact",
            &[
                ("penetration", "m"),
                ("velocity", "m/s"),
                ("accel_z", "m/s²"),
            ],
        ),
    ]
}

fn parameters() -> BTreeMap<String, String> {
    BTreeMap::from([
        ("sleeper.kind".to_owned(), "solid".to_owned()),
        ("vehicle.speed".to_owned(), "27.7778".to_owned()),
    ])
}

/// Awkward values: tiny, huge, negative zero, integers, non-terminating decimals.
fn value(group: usize, step: usize, field: usize) -> f64 {
    let t = step as f64 * DT;
    let base = ((step * 7 + field * 13 + group * 29) as f64 * 0.1).sin();
    match (step + field) % 6 {
        0 => base * 1e5 + 1.0 / 3.0,
        1 => base * 1e-9,
        2 => -0.0,
        3 => (step as f64).powi(3),
        4 => base * 1e300,
        _ => t * 12_345.678_9 + base,
    }
}

/// Writes the test log: group 1 at every other step only.
fn write_log(path: &Path) -> Result<LogStats, LogError> {
    let groups = groups();
    let mut log = McapLog::create(path, "case", &parameters(), &groups)?;
    for step in 0..STEPS {
        let t = step as f64 * DT;
        for (g, group) in groups.iter().enumerate() {
            if g == 1 && !step.is_multiple_of(2) {
                continue;
            }
            let values: Vec<f64> = (0..group.fields.len()).map(|f| value(g, step, f)).collect();
            log.write(g, t, &values)?;
        }
    }
    log.finish()
}

/// The expected messages of group `g`: (log time ns, time, values).
fn expected(g: usize) -> Vec<(u64, f64, Vec<f64>)> {
    let n = groups()[g].fields.len();
    (0..STEPS)
        .filter(|s| g == 0 || s.is_multiple_of(2))
        .map(|s| {
            let t = s as f64 * DT;
            (
                (t * 1e9).round() as u64,
                t,
                (0..n).map(|f| value(g, s, f)).collect(),
            )
        })
        .collect()
}

/// The raw number texts of a flat JSON object, by key, parsed with the correctly rounding
/// `str::parse` (serde_json's default float parser is not guaranteed to round-trip).
fn raw_numbers(json: &str) -> Vec<(String, f64)> {
    let inner = json
        .strip_prefix('{')
        .and_then(|s| s.strip_suffix('}'))
        .unwrap();
    inner
        .split(',')
        .map(|kv| {
            let (k, v) = kv.split_once(':').unwrap();
            (k.trim_matches('"').to_owned(), v.parse::<f64>().unwrap())
        })
        .collect()
}

/// The rolling hash of the bit patterns the Python check computes too.
fn hash_bits(h: u64, v: f64) -> u64 {
    h.wrapping_mul(1_000_003) ^ v.to_bits()
}

#[test]
fn log_round_trips_through_mcap_reader() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nested/dir/run.mcap");
    let stats = write_log(&path).unwrap();
    let n0 = STEPS;
    let n1 = STEPS / 2;
    assert_eq!(stats.messages, (n0 + n1) as u64);
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(stats.bytes, bytes.len() as u64);
    // Only the target is left in the directory: no temporary file.
    let names: Vec<_> = std::fs::read_dir(path.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["run.mcap"]);

    // Summary: channels, schemas, statistics, chunks, metadata index.
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    let st = summary.stats.as_ref().unwrap();
    assert_eq!(st.message_count, (n0 + n1) as u64);
    assert_eq!(st.channel_count, 2);
    assert_eq!(st.metadata_count, 1);
    assert_eq!(st.chunk_count, stats.chunks);
    assert!(!summary.chunk_indexes.is_empty());
    for ci in &summary.chunk_indexes {
        assert_eq!(ci.compression, "zstd");
        assert!(ci.compressed_size < ci.uncompressed_size);
    }
    let mut by_topic = HashMap::new();
    for ch in summary.channels.values() {
        by_topic.insert(ch.topic.clone(), ch.clone());
        assert_eq!(ch.message_encoding, "json");
        let schema = ch.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "jsonschema");
        assert_eq!(schema.name, ch.topic);
    }
    for (g, group) in groups().iter().enumerate() {
        let ch = &by_topic[&group.topic];
        let n = if g == 0 { n0 } else { n1 };
        assert_eq!(st.channel_message_counts[&ch.id], n as u64);
        // Schema: an object with every field (and time) a required number, unit as description.
        let schema: serde_json::Value =
            serde_json::from_slice(&ch.schema.as_ref().unwrap().data).unwrap();
        assert_eq!(schema["type"], "object");
        let mut names = vec!["time".to_owned()];
        names.extend(group.fields.iter().map(|(n, _)| n.clone()));
        assert_eq!(schema["required"], serde_json::json!(names));
        assert_eq!(schema["properties"]["time"]["type"], "number");
        assert_eq!(schema["properties"]["time"]["description"], "s");
        // Units in the channel metadata.
        let units: BTreeMap<String, String> = serde_json::from_str(&ch.metadata["units"]).unwrap();
        assert_eq!(units["time"], "s");
        for (name, unit) in &group.fields {
            assert_eq!(schema["properties"][name]["type"], "number");
            assert_eq!(schema["properties"][name]["description"], unit.as_str());
            assert_eq!(&units[name], unit);
        }
        assert_eq!(units.len(), group.fields.len() + 1);
    }
    assert_eq!(by_topic.len(), 2);

    // Metadata record.
    assert_eq!(summary.metadata_indexes.len(), 1);
    assert_eq!(summary.metadata_indexes[0].name, "case");
    let md = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    assert_eq!(md.name, "case");
    assert_eq!(md.metadata, parameters());

    // Messages: order, sequence, times, values bit for bit.
    let mut got: HashMap<String, Vec<mcap::Message>> = HashMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        got.entry(m.channel.topic.clone()).or_default().push(m);
    }
    for (g, group) in groups().iter().enumerate() {
        let msgs = &got[&group.topic];
        let exp = expected(g);
        assert_eq!(msgs.len(), exp.len());
        for (i, (m, (ns, t, vals))) in msgs.iter().zip(&exp).enumerate() {
            assert_eq!(m.sequence, i as u32);
            assert_eq!(m.log_time, *ns);
            assert_eq!(m.publish_time, *ns);
            let text = std::str::from_utf8(&m.data).unwrap();
            // Valid JSON, all numbers.
            let obj: serde_json::Map<String, serde_json::Value> =
                serde_json::from_str(text).unwrap();
            assert_eq!(obj.len(), vals.len() + 1);
            assert!(obj.values().all(|v| v.is_number()), "{text}");
            // Bit-exact values, in field order after the time.
            let raw = raw_numbers(text);
            assert_eq!(raw[0].0, "time");
            assert_eq!(raw[0].1.to_bits(), t.to_bits());
            for ((name, v), ((fname, _), want)) in
                raw[1..].iter().zip(group.fields.iter().zip(vals))
            {
                assert_eq!(name, fname);
                assert_eq!(v.to_bits(), want.to_bits(), "{name} in {text}");
            }
        }
    }
    // Awkward numbers are written compactly (ryu), not as 300-digit decimals.
    let longest = got.values().flatten().map(|m| m.data.len()).max().unwrap();
    assert!(longest < 200, "longest message {longest} bytes");
}

#[test]
fn non_finite_value_is_an_error_and_drop_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("diverged.mcap");
    let groups = groups();
    let mut log = McapLog::create(&path, "case", &parameters(), &groups).unwrap();
    log.write(0, 0.0, &[1.0, 2.0, 3.0]).unwrap();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let err = log.write(0, 1e-4, &[1.0, bad, 3.0]).unwrap_err();
        match &err {
            LogError::NonFinite {
                path: p,
                topic,
                field,
                ..
            } => {
                assert_eq!(p, &path);
                assert_eq!(topic, "/wheel");
                assert_eq!(field, "vertical_force_2");
            }
            other => panic!("unexpected error {other}"),
        }
        let msg = err.to_string();
        assert!(
            msg.contains("diverged.mcap") && msg.contains("vertical_force_2"),
            "{msg}"
        );
    }
    // Other misuse is reported too, and does not spoil the log.
    assert!(matches!(
        log.write(0, 0.0, &[1.0, 2.0]),
        Err(LogError::WrongLength {
            expected: 3,
            got: 2,
            ..
        })
    ));
    assert!(matches!(
        log.write(2, 0.0, &[]),
        Err(LogError::UnknownGroup {
            group: 2,
            groups: 2,
            ..
        })
    ));
    for t in [f64::NAN, -1.0, 1e20] {
        assert!(matches!(
            log.write(1, t, &[0.0; 3]),
            Err(LogError::InvalidTime { .. })
        ));
    }
    log.write(1, 2e-4, &[0.0; 3]).unwrap();
    // While writing: only the hidden temporary file exists.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
    assert!(
        names[0].starts_with(".diverged.mcap.") && names[0].ends_with(".tmp"),
        "{names:?}"
    );
    drop(log);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    assert!(!path.exists());
}

#[test]
fn existing_log_is_kept_until_finish() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    std::fs::write(&path, b"old").unwrap();
    let log = McapLog::create(&path, "case", &parameters(), &groups()).unwrap();
    drop(log);
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    write_log(&path).unwrap();
    assert!(std::fs::read(&path).unwrap().starts_with(b"\x89MCAP0\r\n"));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn invalid_groups_are_rejected_before_anything_is_created() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub/run.mcap");
    let cases = [
        (
            SignalGroup::new("/wheel", &[("vertical force", "N")]),
            "vertical force",
        ),
        (SignalGroup::new("/wheel", &[("1st", "N")]), "1st"),
        (SignalGroup::new("/wheel", &[("kraft_ü", "N")]), "kraft_ü"),
        (SignalGroup::new("/wheel", &[("time", "s")]), "reserved"),
        (
            SignalGroup::new("/wheel", &[("a", "N"), ("a", "N")]),
            "twice",
        ),
        (SignalGroup::new("", &[("a", "N")]), "topic"),
        (SignalGroup::new("/wheel.left", &[("a", "N")]), "topic"),
    ];
    for (group, needle) in cases {
        let err = McapLog::create(&path, "case", &parameters(), &[group]).unwrap_err();
        assert!(matches!(err, LogError::InvalidGroup { .. }), "{err}");
        assert!(err.to_string().contains(needle), "{err}");
    }
    let twice = [
        SignalGroup::new("/a", &[("x", "m")]),
        SignalGroup::new("/a", &[("y", "m")]),
    ];
    let err = McapLog::create(&path, "case", &parameters(), &twice).unwrap_err();
    assert!(err.to_string().contains("twice"), "{err}");
    assert!(!dir.path().join("sub").exists());
}

/// Reads the log with the Python `mcap` package (what Foxglove-adjacent tooling uses).
const PY_CHECK: &str = r#"
import json, struct, sys
from mcap.reader import make_reader

out = {"topics": {}, "metadata": {}, "compression": []}
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f)
    summary = reader.get_summary()
    out["compression"] = sorted({c.compression for c in summary.chunk_indexes})
    for md in reader.iter_metadata():
        out["metadata"][md.name] = dict(md.metadata)
    for schema, channel, message in reader.iter_messages():
        t = out["topics"].setdefault(channel.topic, {
            "count": 0, "schema_encoding": schema.encoding,
            "message_encoding": channel.message_encoding,
            "units": json.loads(channel.metadata["units"]),
            "seq_ok": True, "time_ok": True, "hash": 0, "first": None,
        })
        obj = json.loads(message.data)
        if t["first"] is None:
            t["first"] = list(obj.keys())
        t["seq_ok"] &= message.sequence == t["count"]
        t["time_ok"] &= message.log_time == message.publish_time == round(obj["time"] * 1e9)
        for v in obj.values():
            bits = struct.unpack("<Q", struct.pack("<d", v))[0]
            t["hash"] = ((t["hash"] * 1000003) & 0xFFFFFFFFFFFFFFFF) ^ bits
        t["count"] += 1
print(json.dumps(out))
"#;

#[test]
fn python_mcap_reads_the_log() {
    // CI installs the `mcap` package (see .ci/run) and sets CI; elsewhere the test is
    // skipped when it is missing.
    if !cli::python_has(&["mcap"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write_log(&path).unwrap();
    let out: serde_json::Value = serde_json::from_slice(&cli::python(PY_CHECK, &[&path])).unwrap();
    assert_eq!(out["compression"], serde_json::json!(["zstd"]));
    let params: BTreeMap<String, String> =
        serde_json::from_value(out["metadata"]["case"].clone()).unwrap();
    assert_eq!(params, parameters());
    assert_eq!(out["topics"].as_object().unwrap().len(), 2);
    for (g, group) in groups().iter().enumerate() {
        let t = &out["topics"][&group.topic];
        let exp = expected(g);
        assert_eq!(t["count"], exp.len());
        assert_eq!(t["schema_encoding"], "jsonschema");
        assert_eq!(t["message_encoding"], "json");
        assert_eq!(t["seq_ok"], true);
        assert_eq!(t["time_ok"], true);
        assert_eq!(t["units"]["time"], "s");
        let mut keys = vec!["time".to_owned()];
        for (name, unit) in &group.fields {
            assert_eq!(t["units"][name], unit.as_str());
            keys.push(name.clone());
        }
        assert_eq!(t["first"], serde_json::json!(keys));
        let mut h = 0u64;
        for (_, time, vals) in &exp {
            h = hash_bits(h, *time);
            for v in vals {
                h = hash_bits(h, *v);
            }
        }
        assert_eq!(
            t["hash"].as_u64(),
            Some(h),
            "bit-exact values on {}",
            group.topic
        );
    }
}
