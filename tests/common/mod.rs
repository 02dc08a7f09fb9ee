//! Shared helpers for the verification tests.
#![allow(dead_code)]

use ballast::model::params::TrackParams;
use nalgebra::DMatrix;

/// Natural frequencies (Hz, ascending) of the generalized problem K φ = ω² M φ (dense,
/// M symmetric positive definite), with the mode shapes as columns.
pub fn generalized_modes(k: &DMatrix<f64>, m: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let l = m.clone().cholesky().expect("M positive definite").unpack();
    let li = l.clone().try_inverse().expect("L invertible");
    let a = &li * k * li.transpose();
    let a = (&a + a.transpose()) * 0.5;
    let eig = a.symmetric_eigen();
    let mut idx: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    idx.sort_by(|&i, &j| eig.eigenvalues[i].partial_cmp(&eig.eigenvalues[j]).unwrap());
    let freqs = idx
        .iter()
        .map(|&i| eig.eigenvalues[i].max(0.0).sqrt() / (2.0 * std::f64::consts::PI))
        .collect();
    let phi_t = li.transpose() * &eig.eigenvectors;
    let mut shapes = DMatrix::zeros(phi_t.nrows(), idx.len());
    for (c, &i) in idx.iter().enumerate() {
        shapes.set_column(c, &phi_t.column(i));
    }
    (freqs, shapes)
}

/// The default parameters on a track of `sleepers` sleepers.
pub fn params_with(sleepers: usize) -> TrackParams {
    let mut p = TrackParams::default();
    p.layout.sleepers = sleepers;
    p
}

/// Index of the largest value.
pub fn argmax(v: &[f64]) -> usize {
    v.iter()
        .enumerate()
        .max_by(|a, b| a.1.partial_cmp(b.1).unwrap())
        .unwrap()
        .0
}

/// Index of the smallest value.
pub fn argmin(v: &[f64]) -> usize {
    v.iter()
        .enumerate()
        .min_by(|a, b| a.1.partial_cmp(b.1).unwrap())
        .unwrap()
        .0
}

/// Frequency of the maximum of |y| on a grid, refined by a parabola through the three
/// points around it (log-magnitude).
pub fn peak_frequency(f: &[f64], y: &[f64]) -> f64 {
    let i = argmax(y).clamp(1, f.len() - 2);
    let (a, b, c) = (y[i - 1].ln(), y[i].ln(), y[i + 1].ln());
    let denom = a - 2.0 * b + c;
    if denom == 0.0 {
        return f[i];
    }
    let off = 0.5 * (a - c) / denom;
    f[i] + off * (f[i + 1] - f[i - 1]) / 2.0
}

/// A fresh directory `<CARGO_TARGET_TMPDIR>/<group>/<prefix>-XXXX` that outlives the test
/// (so a failure can be inspected); directories of the group older than an hour, left by
/// earlier test runs, are removed first. `cargo clean` removes them all.
pub fn scratch_dir(group: &str, prefix: &str) -> std::path::PathBuf {
    use std::time::{Duration, SystemTime};
    let root = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(group);
    std::fs::create_dir_all(&root).unwrap();
    for e in std::fs::read_dir(&root).unwrap().flatten() {
        let old = e
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| SystemTime::now().duration_since(t).ok())
            .is_some_and(|age| age > Duration::from_secs(3600));
        if old {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
    tempfile::Builder::new()
        .prefix(&format!("{prefix}-"))
        .tempdir_in(&root)
        .unwrap()
        .keep()
}
