//! Rail profiles as functions of the distance along the track: the [`Profile`] trait and
//! [`SampledProfile`], the sampled form shared by synthesized and measured profiles.

/// The four rail irregularities returned by [`Profile::at`], in this order.
pub const CHANNELS: [&str; 4] = [
    "left_vertical",
    "right_vertical",
    "left_lateral",
    "right_lateral",
];

/// Track irregularity as seen by a wheel at distance `s` along the track.
pub trait Profile {
    /// `[left vertical, right vertical, left lateral, right lateral]` irregularity, m, at
    /// distance `s` (m). Vertical positive = rail top below its design position (+z,
    /// downwards); lateral positive = rail displaced to the right (+y).
    fn at(&self, s: f64) -> [f64; 4];

    /// The distances (first, last), m, over which the profile is defined by data; outside,
    /// [`at`](Self::at) holds the value at the nearer end.
    fn range(&self) -> (f64, f64);
}

/// A profile known at increasing distances, linearly interpolated in between and held
/// constant beyond the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledProfile {
    distance: Vec<f64>,
    values: [Vec<f64>; 4],
    /// `Some((origin, step))` when `distance[j] = origin + j·step` (direct indexing).
    uniform: Option<(f64, f64)>,
}

impl SampledProfile {
    /// A profile from strictly increasing, finite `distance` (m, at least one point) and
    /// the four [`CHANNELS`] (m), each as long as `distance`.
    ///
    /// # Errors
    /// A message if lengths differ, there is no point, or the distances are not finite
    /// and strictly increasing.
    pub fn new(distance: Vec<f64>, values: [Vec<f64>; 4]) -> Result<Self, String> {
        if distance.is_empty() {
            return Err("a profile needs at least one point".into());
        }
        if let Some(c) = values.iter().position(|v| v.len() != distance.len()) {
            return Err(format!(
                "{}: {} values for {} distances",
                CHANNELS[c],
                values[c].len(),
                distance.len()
            ));
        }
        if distance.iter().any(|d| !d.is_finite()) {
            return Err("distances must be finite".into());
        }
        if let Some(i) = (1..distance.len()).find(|&i| distance[i] <= distance[i - 1]) {
            return Err(format!(
                "distances must increase: {} after {}",
                distance[i],
                distance[i - 1]
            ));
        }
        Ok(SampledProfile {
            distance,
            values,
            uniform: None,
        })
    }

    /// The shortest distance between neighbouring samples, m (infinite for one sample):
    /// half the shortest wavelength the profile resolves.
    pub fn min_step(&self) -> f64 {
        if let Some((_, step)) = self.uniform {
            return step;
        }
        self.distance
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min)
    }

    /// A profile sampled at `origin + j·step`, j = 0 … n−1 (`step` > 0, n ≥ 1 equal
    /// lengths; checked with debug assertions).
    pub fn uniform(origin: f64, step: f64, values: [Vec<f64>; 4]) -> Self {
        let n = values[0].len();
        debug_assert!(step > 0.0 && n >= 1 && values.iter().all(|v| v.len() == n));
        let distance = (0..n).map(|j| origin + j as f64 * step).collect();
        SampledProfile {
            distance,
            values,
            uniform: Some((origin, step)),
        }
    }

    /// The sample distances, m.
    pub fn distance(&self) -> &[f64] {
        &self.distance
    }

    /// Channel `i` of [`CHANNELS`] at the sample distances, m.
    pub fn channel(&self, i: usize) -> &[f64] {
        &self.values[i]
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.distance.len()
    }

    /// Whether there are no samples (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.distance.is_empty()
    }

    /// The interval index `i` and weight `t` with s between distance[i] and
    /// distance[i+1]: value = (1−t)·v[i] + t·v[i+1]; (0, 0) for a single point.
    fn locate(&self, s: f64) -> (usize, f64) {
        let n = self.distance.len();
        if n == 1 || s <= self.distance[0] {
            return (0, 0.0);
        }
        if s >= self.distance[n - 1] {
            return (n - 2, 1.0);
        }
        let i = match self.uniform {
            Some((origin, step)) => {
                let x = (s - origin) / step;
                // A position on a node (up to rounding) returns the node's value exactly.
                let r = x.round();
                if (x - r).abs() < 1e-9 {
                    let j = r as usize;
                    return if j + 1 < n { (j, 0.0) } else { (n - 2, 1.0) };
                }
                (x.floor() as usize).min(n - 2)
            }
            None => self.distance.partition_point(|&d| d <= s) - 1,
        };
        let (d0, d1) = (self.distance[i], self.distance[i + 1]);
        (i, (s - d0) / (d1 - d0))
    }
}

impl Profile for SampledProfile {
    fn at(&self, s: f64) -> [f64; 4] {
        let (i, t) = self.locate(s);
        std::array::from_fn(|c| {
            let v = &self.values[c];
            if v.len() == 1 || t == 0.0 {
                v[i]
            } else if t == 1.0 {
                v[i + 1]
            } else {
                v[i] + t * (v[i + 1] - v[i])
            }
        })
    }

    fn range(&self) -> (f64, f64) {
        (self.distance[0], self.distance[self.distance.len() - 1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_interpolation_and_ends() {
        let p = SampledProfile::new(
            vec![0.0, 1.0, 3.0],
            [
                vec![0.0, 1.0, 3.0],
                vec![0.0, -1.0, -3.0],
                vec![1.0, 1.0, 1.0],
                vec![0.0, 2.0, 0.0],
            ],
        )
        .unwrap();
        assert_eq!(p.at(0.5), [0.5, -0.5, 1.0, 1.0]);
        assert_eq!(p.at(2.0), [2.0, -2.0, 1.0, 1.0]);
        assert_eq!(p.at(-1.0), [0.0, 0.0, 1.0, 0.0]);
        assert_eq!(p.at(9.0), [3.0, -3.0, 1.0, 0.0]);
        assert_eq!(p.at(1.0), [1.0, -1.0, 1.0, 2.0]);
        assert!(SampledProfile::new(vec![0.0, 0.0], Default::default()).is_err());
    }

    #[test]
    fn uniform_matches_general() {
        let v: Vec<f64> = (0..101).map(|j| (j as f64 * 0.37).sin()).collect();
        let u = SampledProfile::uniform(5.0, 0.25, std::array::from_fn(|_| v.clone()));
        let g =
            SampledProfile::new(u.distance().to_vec(), std::array::from_fn(|_| v.clone())).unwrap();
        for k in 0..1000 {
            let s = 4.0 + k as f64 * 0.0313;
            let (a, b) = (u.at(s), g.at(s));
            assert!((a[0] - b[0]).abs() < 1e-12, "{s}");
        }
        // Nodes are returned exactly.
        for (j, vj) in v.iter().enumerate() {
            assert_eq!(u.at(5.0 + j as f64 * 0.25)[0], *vj);
        }
    }
}
