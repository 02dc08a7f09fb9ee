//! The command line as a user runs it: outputs written and readable, bad input refused
//! with exit code 2 and nothing written.

mod common;

use ballast::output::parquet::{read_parquet, read_units};
use std::path::Path;
use std::process::Command;

fn ballast(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ballast"))
        .args(args)
        .output()
        .expect("run ballast")
}

fn short_track(dir: &Path) -> String {
    let p = dir.join("short.toml");
    std::fs::write(&p, "[layout]\nsleepers = 12\n").unwrap();
    p.display().to_string()
}

/// `ballast receptance` takes the rail mesh from the highest frequency and the direction
/// unless the parameter file sets it (`default_rail_elements_per_bay`; the sweeps of the
/// other test are what it gives to 3 kHz).
#[test]
fn receptance_rail_mesh_follows_the_frequencies_unless_the_file_sets_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let params = short_track(dir.path());
    let set = dir.path().join("set.toml");
    std::fs::write(
        &set,
        "layout.sleepers = 12\nlayout.rail_elements_per_bay = 4\n",
    )
    .unwrap();
    let run = |params: &str, direction: &str, fmax: &str| {
        let o = ballast(&[
            "receptance",
            "--sleeper",
            "rigid",
            "--direction",
            direction,
            "--fmax",
            fmax,
            "--count",
            "3",
            "--params",
            params,
            "--no-plot",
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        err
    };
    for (direction, fmax, mesh) in [
        ("vertical", "2400", 16),
        ("vertical", "2500", 32),
        ("lateral", "600", 16),
        ("lateral", "1000", 32),
    ] {
        let err = run(&params, direction, fmax);
        let want = format!("({mesh} rail elements a bay)");
        assert!(err.contains(&want), "{direction} to {fmax} Hz: {err}");
    }
    let err = run(set.to_str().unwrap(), "lateral", "3000");
    assert!(err.contains("(4 rail elements a bay)"), "{err}");
}

#[test]
fn receptance_writes_table_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let params = short_track(dir.path());
    let o = ballast(&[
        "receptance",
        "--sleeper",
        "rigid,beam,solid",
        "--direction",
        "lateral",
        "--at",
        "sleeper",
        "--count",
        "12",
        "--params",
        &params,
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // Lateral to 3 kHz, the mesh not set in the file: the mesh within 2 % to 3 kHz.
    assert_eq!(err.matches("(64 rail elements a bay)").count(), 3, "{err}");
    let table = out.join("receptance.parquet");
    let df = read_parquet(&table).unwrap();
    // 3 sleeper models × 12 frequencies × 3 points.
    assert_eq!(df.height(), 3 * 12 * 3);
    let names: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    for c in [
        "sleeper",
        "frequency_hz",
        "point",
        "direction",
        "re",
        "im",
        "magnitude",
        "phase",
    ] {
        assert!(
            names.iter().any(|n| n == c),
            "missing column {c}: {names:?}"
        );
    }
    let mag = df.column("magnitude").unwrap().f64().unwrap();
    assert!(
        mag.iter()
            .all(|v| v.is_some_and(|v| v.is_finite() && v > 0.0))
    );
    let units = read_units(&table).unwrap();
    assert_eq!(units.get("frequency_hz").map(String::as_str), Some("Hz"));
    assert_eq!(units.get("magnitude").map(String::as_str), Some("m/N"));
    for point in ["rail", "sleeper_centroid", "sleeper_seat"] {
        for ext in ["svg", "png"] {
            let f = out.join(format!("receptance_lateral_sleeper_{point}.{ext}"));
            assert!(
                std::fs::metadata(&f)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{f:?}"
            );
        }
    }
}

#[test]
fn matrices_command_writes_matrix_market_and_dof_map() {
    use ballast::model::params::{SleeperKind, TrackParams};
    use ballast::model::track::TrackModel;
    use std::collections::HashMap;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("m");
    let params = short_track(dir.path());
    let o = ballast(&[
        "matrices",
        "--sleeper",
        "solid",
        "--params",
        &params,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The library's own assembly of the same parameters is the reference.
    let p = TrackParams::from_toml_str(&std::fs::read_to_string(&params).unwrap()).unwrap();
    let model = TrackModel::build_with_kind(&p, SleeperKind::Solid).unwrap();
    let n = model.ndof();
    let sys = &model.matrices;
    let (col_ptr, row_idx) = (sys.symbolic.col_ptr(), sys.symbolic.row_idx());
    for (name, vals) in [
        ("K", &sys.k),
        ("M", &sys.m),
        ("C", &sys.c),
        ("K_loss", &sys.k_loss),
    ] {
        let (rows, cols, entries) =
            ballast::fem::mmio::read_matrix_market(&out.join(format!("{name}.mtx"))).unwrap();
        assert_eq!((rows, cols), (n, n), "{name}");
        let mut file: HashMap<(usize, usize), f64> = HashMap::new();
        for (i, j, v) in entries {
            assert!(file.insert((i, j), v).is_none(), "{name}: ({i}, {j}) twice");
        }
        // Every stored entry of the assembled matrix, and nothing else. The file holds
        // the lower triangle (the reader mirrors it): bitwise equal there (shortest
        // round-trip printing), and equal to round-off above the diagonal, where the
        // assembled matrix is symmetric to ~1e-13 (the condensed bricks).
        assert_eq!(file.len(), vals.len(), "{name}: entry count");
        let max = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut nonzero = 0;
        for j in 0..n {
            for q in col_ptr[j]..col_ptr[j + 1] {
                let (i, v) = (row_idx[q], vals[q]);
                let got = *file
                    .get(&(i, j))
                    .unwrap_or_else(|| panic!("{name}: ({i}, {j}) missing"));
                if i >= j {
                    assert_eq!(
                        got.to_bits(),
                        v.to_bits(),
                        "{name} ({i}, {j}): {got} vs {v}"
                    );
                } else {
                    assert!(
                        (got - v).abs() <= 1e-12 * max,
                        "{name} ({i}, {j}): {got} vs {v}"
                    );
                }
                nonzero += usize::from(v != 0.0);
            }
        }
        if name != "K_loss" {
            assert!(nonzero > 0, "{name} all zero");
        }
    }
    // dofs.csv: one row per DOF, in the model's DOF order, 1-based index = matrix row.
    let dofs = std::fs::read_to_string(out.join("dofs.csv")).unwrap();
    let mut lines = dofs.lines();
    assert_eq!(
        lines.next(),
        Some("index,body,side_or_sleeper,node,direction,name")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), n);
    for (i, row) in rows.iter().enumerate() {
        let f: Vec<&str> = row.split(',').collect();
        let label = model.dofs.label(i);
        assert_eq!(f.len(), 6, "{row}");
        assert_eq!(f[0], (i + 1).to_string(), "{row}");
        assert_eq!(f[5], label.to_string(), "{row}");
        // The columns agree with the name: `rail_left/node_3/uz` = rail, left, 3, uz.
        let (body, which) = f[5].split_once('/').unwrap().0.split_once('_').unwrap();
        assert_eq!((f[1], f[2]), (body, which), "{row}");
        assert_eq!(
            format!("node_{}/{}", f[3], f[4]),
            f[5].split_once('/').unwrap().1
        );
    }
    // Spot checks of the order against the model's own DOF indices.
    let mid = model.middle_sleeper();
    let node = model.rail_node_midspan(mid);
    let d = model.rail_dof(ballast::fem::dofmap::Side::Right, node, 2);
    assert_eq!(
        rows[d],
        format!("{},rail,right,{node},uz,rail_right/node_{node}/uz", d + 1)
    );
    let s = model.sleeper_dof[mid];
    assert_eq!(
        rows[s],
        format!("{},sleeper,{mid},0,ux,sleeper_{mid}/node_0/ux", s + 1)
    );
    // The parameters written beside the matrices are those they were built from.
    let written = std::fs::read_to_string(out.join("parameters.toml")).unwrap();
    assert_eq!(TrackParams::from_toml_str(&written).unwrap(), model.params);
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let bad_key = dir.path().join("bad.toml");
    std::fs::write(&bad_key, "[ballast]\nvertical_stifness = 1e7\n").unwrap();
    let negative = dir.path().join("neg.toml");
    std::fs::write(&negative, "[ballast]\nvertical_stiffness = -1e7\n").unwrap();
    let o_str = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["receptance", "--sleeper", "wooden", "--out", o_str],
            "expected one of: rigid, beam, solid",
        ),
        (
            vec![
                "receptance",
                "--params",
                bad_key.to_str().unwrap(),
                "--out",
                o_str,
            ],
            // The parameter file names the line and column of the unknown key.
            "bad.toml:2:1: unknown field `vertical_stifness`",
        ),
        (
            vec![
                "receptance",
                "--params",
                negative.to_str().unwrap(),
                "--out",
                o_str,
            ],
            "ballast.vertical_stiffness",
        ),
        (
            vec![
                "receptance",
                "--fmin",
                "100",
                "--fmax",
                "10",
                "--out",
                o_str,
            ],
            "fmin < fmax",
        ),
        (
            vec![
                "receptance",
                "--params",
                "/no/such/file.toml",
                "--out",
                o_str,
            ],
            "cannot read parameter file",
        ),
    ];
    for (args, fragment) in cases {
        let o = ballast(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(fragment),
            "{args:?}: expected `{fragment}` in: {err}"
        );
        assert!(!out.exists(), "{args:?} wrote output");
    }
}

/// A 1:20 cone (a flange beyond reach bounds its tread) and an upright R10 rail crown, as
/// CSV profile files in `dir`.
fn cone_and_narrow_rail(dir: &Path) -> (String, String) {
    let (w, r) = (common::cone_wheel_csv(), common::narrow_crown_rail_csv());
    let (wp, rp) = (dir.join("cone.csv"), dir.join("narrow.csv"));
    std::fs::write(&wp, w).unwrap();
    std::fs::write(&rp, r).unwrap();
    (wp.display().to_string(), rp.display().to_string())
}

/// `ballast contact` end to end. (1) The conical limit from files: a pure 1:20 cone on a
/// narrow crown has Δr = 2·tan γ·y, so conicity.parquet's EN 15302 equivalent conicity
/// and Δr/2y are 0.05 at every amplitude to its flange (within 0.5 %: the roll shifts the
/// crown's contact point by R·φ, relative order λR/b ≈ 0.1 %). (2) The built-in pair:
/// contact.parquet with its columns and units, symmetric at y = 0 (Δr = 0, opposite
/// contact angles), and the four plots.
#[test]
fn contact_command_writes_tables_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let (wheel, rail) = cone_and_narrow_rail(dir.path());
    let out = dir.path().join("cone");
    let o = ballast(&[
        "contact",
        "--wheel",
        &wheel,
        "--rail",
        &rail,
        "--inclination",
        "none",
        "--range",
        "0.008",
        "--step",
        "1e-4",
        "--no-plot",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c = read_parquet(&out.join("conicity.parquet")).unwrap();
    let amp = c.column("amplitude_m").unwrap().f64().unwrap();
    let eq = c.column("equivalent_conicity").unwrap().f64().unwrap();
    let lin = c.column("linear_conicity").unwrap().f64().unwrap();
    let mut checked = 0;
    for i in 0..c.height() {
        let a = amp.get(i).unwrap();
        if a > 6e-3 + 1e-12 {
            continue;
        }
        for v in [eq.get(i).unwrap(), lin.get(i).unwrap()] {
            assert!((v / 0.05 - 1.0).abs() < 5e-3, "ŷ = {a}: {v}");
        }
        checked += 1;
    }
    assert_eq!(checked, 51);
    assert!(!out.join("contact_points.svg").exists());

    let out = dir.path().join("s1002");
    let o = ballast(&["contact", "--step", "2e-4", "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // The flange gap, in the range tests/contact_geometry.rs derives for this pair.
    let gap: f64 = err
        .split("flange contact (two-point contact) at y = ±")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no flange gap in: {err}"));
    assert!(gap > 5.0 && gap < 7.5, "{gap}");
    let table = out.join("contact.parquet");
    let df = read_parquet(&table).unwrap();
    let units = read_units(&table).unwrap();
    for (col, unit) in [
        ("y_m", "m"),
        ("radius_difference_m", "m"),
        ("right_rolling_radius_m", "m"),
        ("left_contact_angle_rad", "rad"),
        ("right_wheel_position_m", "m"),
        ("right_rail_position_m", "m"),
        ("right_semi_axis_a_m", "m"),
        ("right_semi_axis_b_m", "m"),
        ("right_rail_curvature_1_m", "1/m"),
        ("right_two_point", "1"),
    ] {
        assert!(df.column(col).is_ok(), "missing column {col}");
        assert_eq!(units.get(col).map(String::as_str), Some(unit), "{col}");
    }
    let y = df.column("y_m").unwrap().f64().unwrap();
    let i0 = (0..df.height())
        .find(|&i| y.get(i).unwrap().abs() < 1e-12)
        .expect("a row at y = 0");
    let col = |c: &str| df.column(c).unwrap().f64().unwrap().get(i0).unwrap();
    assert!(col("radius_difference_m").abs() < 1e-12);
    assert!((col("left_contact_angle_rad") + col("right_contact_angle_rad")).abs() < 1e-9);
    for f in [
        "radius_difference",
        "contact_angles",
        "contact_points",
        "conicity",
    ] {
        for ext in ["svg", "png"] {
            let p = out.join(format!("{f}.{ext}"));
            assert!(std::fs::metadata(&p).is_ok_and(|m| m.len() > 1000), "{p:?}");
        }
    }
}

/// `ballast contact` with a bad profile file or option: exit code 2, the file and line
/// named, nothing written.
#[test]
fn contact_command_refuses_bad_profiles_and_options() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("worn.csv");
    std::fs::write(&bad, "y_outward_mm,z_down_mm\n-30,0\n-20,oops\n0,0\n").unwrap();
    let out = dir.path().join("never");
    let o_str = out.to_str().unwrap();
    let bad_str = bad.to_str().unwrap();
    let line = format!("{bad_str}:3: ");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["contact", "--wheel", bad_str, "--out", o_str], &line),
        (
            vec!["contact", "--rail", "uic54", "--out", o_str],
            "is not a rail profile",
        ),
        (
            vec!["contact", "--inclination", "1:30", "--out", o_str],
            "expected 1:40, 1:20 or none",
        ),
    ];
    for (args, fragment) in cases {
        let o = ballast(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(fragment),
            "{args:?}: expected `{fragment}` in: {err}"
        );
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}
