//! The track-fixed outputs along the whole run (`envelope.parquet`): for every sleeper the
//! vehicle passes, the largest |displacement| and |acceleration| (raw and low-pass) of the
//! rails and of the sleeper, vertical and lateral, over the analysis window, and the
//! largest wheel–rail forces while a wheel was over it.
//!
//! **Points** of a sleeper (the probes' points, on both rails): the rail node over the
//! sleeper (`rail_sleeper_*`), the rail node at the mid-span after it (`rail_midspan_*`),
//! the sleeper's centroid (`sleeper_centroid_*`) and the top of the sleeper under each
//! rail seat (`sleeper_seat_*`). A rail or seat column is the larger of the left and right
//! rail's. Accelerations are also low-pass filtered (`_lp`, the same zero-phase filter as
//! the signals, run along each point's history while the sleeper is in the track model).
//!
//! **Over a sleeper**: a wheel is over sleeper j while it is within half a spacing of it
//! (`|x − j·s| ≤ s/2`); `wheel_vertical_force_max/min` are the extremes of P and
//! `wheel_lateral_force_max` that of |Q| over those steps of all wheels; `wheels` counts
//! the wheels (of 8) that were over it during the analysis window — 8 for a sleeper the
//! whole vehicle passed, fewer at the ends of the run. A row is written for every sleeper
//! at least one wheel was over during the analysis window.
//!
//! **During the passage.** The maxima of the track points are taken over the steps of the
//! analysis window at which the vehicle is passing the sleeper: from the handover
//! clearance ([`super::run::PROBE_HANDOVER`], as the window allows) before the front
//! wheelset reaches it to the same distance after the rear wheelset has left it — the
//! span over which the probe chain records a probe. Outside it the response is small, and
//! on the travelling window a sleeper near the window's ends also feels the shifts (the bay
//! dropped at the rear frees the new end node, the one entering at the front ties the old
//! end to a bay at rest: both are small impulses at the ends, whose high-frequency waves
//! would otherwise dominate the raw rail acceleration of the sleepers out there, see
//! docs/performance.md).

use super::scheme::Field;
use super::stream::LowpassBank;
use crate::fem::dofmap::Side;
use crate::model::track::TrackModel;

/// Points of a sleeper bay whose motions are tracked: rail over the sleeper (left, right),
/// rail at the mid-span after it (left, right), sleeper centroid, seat (left, right).
pub const POINTS: usize = 7;
/// Values per point: vertical and lateral displacement, vertical and lateral acceleration.
pub const PER_POINT: usize = 4;
/// Low-pass streams per sleeper: the two accelerations of each point.
const STREAMS: usize = 2 * POINTS;
/// The point groups of the columns: (name prefix, points).
const GROUPS: [(&str, &[usize]); 4] = [
    ("rail_sleeper", &[0, 1]),
    ("rail_midspan", &[2, 3]),
    ("sleeper_centroid", &[4]),
    ("sleeper_seat", &[5, 6]),
];
/// The quantities of a point, in value order.
const QUANTITIES: [&str; 4] = [
    "vertical_displacement",
    "lateral_displacement",
    "vertical_acceleration",
    "lateral_acceleration",
];
/// Track columns: 16 raw (group × quantity), then 8 low-pass (group × acceleration).
pub const TRACK_COLUMNS: usize = 16 + 8;

/// The track columns' names and units, in [`EnvelopeRow::track`] order.
pub fn track_columns() -> Vec<(String, &'static str)> {
    let mut v = Vec::new();
    for (g, _) in GROUPS {
        for q in QUANTITIES {
            let unit = if q.ends_with("displacement") {
                "m"
            } else {
                "m/s^2"
            };
            v.push((format!("{g}_{q}"), unit));
        }
    }
    for (g, _) in GROUPS {
        for q in &QUANTITIES[2..] {
            v.push((format!("{g}_{q}_lp"), "m/s^2"));
        }
    }
    v
}

/// One sleeper's row.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeRow {
    /// Sleeper index along the track (its position / spacing).
    pub sleeper: i64,
    /// Position, m along the track.
    pub x_m: f64,
    /// Wheels that were over it during the analysis window (0 … 8).
    pub wheels: u32,
    /// The track maxima ([`track_columns`] order).
    pub track: [f64; TRACK_COLUMNS],
    /// Largest P of a wheel over it, N.
    pub p_max: f64,
    /// Smallest P of a wheel over it, N.
    pub p_min: f64,
    /// Largest |Q| of a wheel over it, N.
    pub q_max: f64,
}

impl EnvelopeRow {
    /// Bytes of a row in [`Self::write_to`]'s form.
    pub const BYTES: usize = 8 + 8 + 4 + 8 * TRACK_COLUMNS + 3 * 8;

    /// Writes the row as fixed-size little-endian fields (exact: the bits of every value),
    /// for a spill file that [`Self::read_from`] reads back.
    ///
    /// # Errors
    /// The writer's.
    pub fn write_to(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        w.write_all(&self.sleeper.to_le_bytes())?;
        w.write_all(&self.x_m.to_le_bytes())?;
        w.write_all(&self.wheels.to_le_bytes())?;
        for v in &self.track {
            w.write_all(&v.to_le_bytes())?;
        }
        for v in [self.p_max, self.p_min, self.q_max] {
            w.write_all(&v.to_le_bytes())?;
        }
        Ok(())
    }

    /// The next row written by [`Self::write_to`], or `None` at the end of the input.
    ///
    /// # Errors
    /// The reader's; [`std::io::ErrorKind::UnexpectedEof`] for a truncated row.
    pub fn read_from(r: &mut impl std::io::Read) -> std::io::Result<Option<Self>> {
        let mut b = [0u8; Self::BYTES];
        let mut got = 0;
        while got < b.len() {
            match r.read(&mut b[got..])? {
                0 if got == 0 => return Ok(None),
                0 => return Err(std::io::ErrorKind::UnexpectedEof.into()),
                n => got += n,
            }
        }
        let mut at = 0;
        let mut take = |n: usize| {
            let s = &b[at..at + n];
            at += n;
            s
        };
        let f = |s: &[u8]| f64::from_le_bytes(s.try_into().expect("8 bytes"));
        let sleeper = i64::from_le_bytes(take(8).try_into().expect("8 bytes"));
        let x_m = f(take(8));
        let wheels = u32::from_le_bytes(take(4).try_into().expect("4 bytes"));
        let track = std::array::from_fn(|_| f(take(8)));
        let (p_max, p_min, q_max) = (f(take(8)), f(take(8)), f(take(8)));
        Ok(Some(EnvelopeRow {
            sleeper,
            x_m,
            wheels,
            track,
            p_max,
            p_min,
            q_max,
        }))
    }
}

/// The DOF combinations of the tracked points of any sleeper: sleeper-local DOF offsets
/// and weights (the sleeper's first DOF is added at use), and the rail node offsets.
#[derive(Debug, Clone)]
pub struct BayPoints {
    ne: usize,
    /// Centroid: (vertical, lateral) combinations.
    centroid: [Vec<(usize, f64)>; 2],
    /// Seat of each side: (vertical, lateral).
    seat: [[Vec<(usize, f64)>; 2]; 2],
}

impl BayPoints {
    /// The points of `model`'s sleepers.
    pub fn new(model: &TrackModel) -> Self {
        let c = model.sleeper.interp([0.0, 0.0, 0.0]);
        let top = -model.params.sleeper.height / 2.0;
        let seat = |side: Side| {
            let s = model.sleeper.interp([0.0, model.seat_y(side), top]);
            [s[2].clone(), s[1].clone()]
        };
        Self {
            ne: model.params.layout.rail_elements_per_bay,
            centroid: [c[2].clone(), c[1].clone()],
            seat: [seat(Side::Left), seat(Side::Right)],
        }
    }

    /// The values of sleeper `i` of `model` for displacement `x` and acceleration `a`:
    /// point p's [vertical, lateral displacement, vertical, lateral acceleration] at
    /// `4p …`. A sleeper without a mid-span after it (the last) gives 0 there.
    pub fn values<A: Field + ?Sized>(
        &self,
        model: &TrackModel,
        i: usize,
        x: &[f64],
        a: &A,
    ) -> [f64; 28] {
        let mut v = [0.0; POINTS * PER_POINT];
        let put = |v: &mut [f64; 28], p: usize, dz: usize, dy: usize| {
            v[4 * p] = x[dz];
            v[4 * p + 1] = x[dy];
            v[4 * p + 2] = a.at(dz);
            v[4 * p + 3] = a.at(dy);
        };
        let last = i + 1 >= model.params.layout.sleepers;
        for side in Side::BOTH {
            let s = side.index();
            let nd = &model.rail_node_dof[s];
            let over = nd[i * self.ne];
            put(&mut v, s, over + 2, over + 1);
            if !last {
                let mid = nd[i * self.ne + self.ne / 2];
                put(&mut v, 2 + s, mid + 2, mid + 1);
            }
        }
        let first = model.sleeper_dof[i];
        fn combo<Y: Field + ?Sized>(c: &[(usize, f64)], first: usize, y: &Y) -> f64 {
            c.iter().map(|&(j, w)| w * y.at(first + j)).sum()
        }
        for d in 0..2 {
            v[16 + d] = combo(&self.centroid[d], first, x);
            v[16 + 2 + d] = combo(&self.centroid[d], first, a);
            for s in 0..2 {
                v[20 + 4 * s + d] = combo(&self.seat[s][d], first, x);
                v[20 + 4 * s + 2 + d] = combo(&self.seat[s][d], first, a);
            }
        }
        v
    }
}

/// When the vehicle is passing a sleeper: the car-body centre (at `c0 + n·step_m` at
/// step n) within `half` of it.
#[derive(Debug, Clone, Copy)]
pub struct Passage {
    /// Car-body centre at step 0, m.
    pub c0: f64,
    /// Travel per step, m.
    pub step_m: f64,
    /// Half the passage, m: half the wheelset span plus the handover clearance.
    pub half: f64,
}

impl Passage {
    #[inline]
    fn contains(&self, x: f64, step: usize) -> bool {
        (x - (self.c0 + step as f64 * self.step_m)).abs() <= self.half
    }
}

/// One sleeper's accumulation.
#[derive(Debug, Clone)]
struct Slot {
    sleeper: i64,
    /// Global step of its first sample.
    entry: usize,
    track: [f64; TRACK_COLUMNS],
    wheels: u8,
    p_max: f64,
    p_min: f64,
    q_max: f64,
    bank: LowpassBank,
    acc: [f64; STREAMS],
}

impl Slot {
    fn reset(&mut self, sleeper: i64, entry: usize) {
        self.sleeper = sleeper;
        self.entry = entry;
        self.track = [0.0; TRACK_COLUMNS];
        self.wheels = 0;
        self.p_max = f64::NEG_INFINITY;
        self.p_min = f64::INFINITY;
        self.q_max = 0.0;
        self.bank.reset();
    }

    /// Takes the low-pass outputs of `r` (samples of this slot).
    fn take_lowpass(
        &mut self,
        r: std::ops::Range<usize>,
        analysis_start: usize,
        passage: &Passage,
        x: f64,
    ) {
        for k in r {
            let step = self.entry + k;
            if step < analysis_start || !passage.contains(x, step) {
                continue;
            }
            let o = self.bank.output(k);
            for (g, (_, points)) in GROUPS.iter().enumerate() {
                for d in 0..2 {
                    let col = 16 + 2 * g + d;
                    for &p in points.iter() {
                        self.track[col] = self.track[col].max(o[2 * p + d].abs());
                    }
                }
            }
        }
    }

    fn row(&self, spacing: f64) -> Option<EnvelopeRow> {
        (self.wheels != 0).then(|| EnvelopeRow {
            sleeper: self.sleeper,
            x_m: self.sleeper as f64 * spacing,
            wheels: self.wheels.count_ones(),
            track: self.track,
            p_max: self.p_max,
            p_min: self.p_min,
            q_max: self.q_max,
        })
    }
}

/// The envelope of a run: one slot per sleeper of the track model, reused as the window
/// moves (the slot of absolute sleeper j is `j mod W`).
pub struct Envelope {
    slots: Vec<Slot>,
    points: BayPoints,
    spacing: f64,
    analysis_start: usize,
    passage: Passage,
    /// Rows of the sleepers that have left the track model (and, after
    /// [`Self::finish`], of all).
    pub rows: Vec<EnvelopeRow>,
}

impl Envelope {
    /// The envelope of a run on `model` whose first sleeper is absolute sleeper `first`,
    /// sampled every `dt` s with the low-pass at `lowpass` Hz, analysed from
    /// `analysis_start`, the maxima of the track points during the `passage`; `capacity`:
    /// expected rows.
    pub fn new(
        model: &TrackModel,
        first: i64,
        dt: f64,
        lowpass: f64,
        analysis_start: usize,
        passage: Passage,
        capacity: usize,
    ) -> Self {
        let w = model.params.layout.sleepers;
        // The envelope's maxima need no round-off equality: a start error of e^(−20).
        let bank = LowpassBank::new(STREAMS, 1.0 / dt, lowpass, 20.0);
        let mut slots: Vec<Slot> = (0..w)
            .map(|_| Slot {
                sleeper: 0,
                entry: 0,
                track: [0.0; TRACK_COLUMNS],
                wheels: 0,
                p_max: 0.0,
                p_min: 0.0,
                q_max: 0.0,
                bank: bank.clone(),
                acc: [0.0; STREAMS],
            })
            .collect();
        for i in 0..w {
            let j = first + i as i64;
            slots[j.rem_euclid(w as i64) as usize].reset(j, 0);
        }
        Self {
            slots,
            points: BayPoints::new(model),
            spacing: model.params.layout.spacing,
            analysis_start,
            passage,
            rows: Vec::with_capacity(capacity),
        }
    }

    /// The bay points (for the probes).
    pub fn points(&self) -> &BayPoints {
        &self.points
    }

    fn slot_of(&self, j: i64) -> usize {
        j.rem_euclid(self.slots.len() as i64) as usize
    }

    /// Takes the state of step `step`: displacement `x`, acceleration `a` of `model` whose
    /// first sleeper is absolute sleeper `first`; the wheels at `wheel_x` (m along the
    /// track) with loads `p` and lateral forces `q`.
    #[allow(clippy::too_many_arguments)]
    pub fn update<A: Field + ?Sized>(
        &mut self,
        model: &TrackModel,
        first: i64,
        step: usize,
        x: &[f64],
        a: &A,
        wheel_x: &[f64; 8],
        p: &[f64; 8],
        q: &[f64; 8],
    ) {
        let w = self.slots.len();
        let analysed = step >= self.analysis_start;
        let passage = self.passage;
        for i in 0..w {
            let j = first + i as i64;
            let xj = j as f64 * self.spacing;
            let si = self.slot_of(j);
            let v = self.points.values(model, i, x, a);
            let slot = &mut self.slots[si];
            if analysed && passage.contains(xj, step) {
                for (g, (_, points)) in GROUPS.iter().enumerate() {
                    for qi in 0..4 {
                        let col = 4 * g + qi;
                        for &pt in points.iter() {
                            slot.track[col] = slot.track[col].max(v[4 * pt + qi].abs());
                        }
                    }
                }
            }
            for pt in 0..POINTS {
                slot.acc[2 * pt] = v[4 * pt + 2];
                slot.acc[2 * pt + 1] = v[4 * pt + 3];
            }
            let r = slot.bank.push(&slot.acc);
            slot.take_lowpass(r, self.analysis_start, &passage, xj);
        }
        if analysed {
            for k in 0..8 {
                let j = (wheel_x[k] / self.spacing).round() as i64;
                let i = j - first;
                if i < 0 || i as usize >= w {
                    continue;
                }
                let si = self.slot_of(j);
                let slot = &mut self.slots[si];
                slot.wheels |= 1 << k;
                slot.p_max = slot.p_max.max(p[k]);
                slot.p_min = slot.p_min.min(p[k]);
                slot.q_max = slot.q_max.max(q[k].abs());
            }
        }
    }

    /// The window moves by one bay before step `next`: absolute sleeper `leaving` leaves at
    /// the rear (its row is written), `entering` enters at the front.
    pub fn shift(&mut self, leaving: i64, entering: i64, next: usize) {
        let si = self.slot_of(leaving);
        debug_assert_eq!(si, self.slot_of(entering));
        self.close(si);
        self.slots[si].reset(entering, next);
    }

    fn close(&mut self, si: usize) {
        let start = self.analysis_start;
        let passage = self.passage;
        let slot = &mut self.slots[si];
        let xj = slot.sleeper as f64 * self.spacing;
        let r = slot.bank.finish();
        slot.take_lowpass(r, start, &passage, xj);
        if let Some(row) = slot.row(self.spacing) {
            self.rows.push(row);
        }
    }

    /// The run has ended: the rows of the sleepers still in the track model; all rows in
    /// track order.
    pub fn finish(&mut self) {
        for si in 0..self.slots.len() {
            self.close(si);
        }
        self.rows.sort_by_key(|r| r.sleeper);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spill form gives back every row to the bit (signed zeros, subnormals, the
    /// extremes) and refuses a truncated one.
    #[test]
    fn rows_round_trip_through_the_spill_form_to_the_bit() {
        let rows: Vec<EnvelopeRow> = (0..3)
            .map(|k| EnvelopeRow {
                sleeper: -5 + 7 * k,
                x_m: 0.6 * k as f64 - 3.0,
                wheels: 8 - k as u32,
                track: std::array::from_fn(|j| match j % 4 {
                    0 => -0.0,
                    1 => f64::MIN_POSITIVE / 3.0,
                    2 => f64::MAX,
                    _ => (j as f64 + 0.1) * (k as f64 + 1.0),
                }),
                p_max: 1.5e5 + k as f64,
                p_min: -2.5,
                q_max: 4.25e4,
            })
            .collect();
        let mut buf = Vec::new();
        for r in &rows {
            r.write_to(&mut buf).unwrap();
        }
        assert_eq!(buf.len(), rows.len() * EnvelopeRow::BYTES);
        let mut rd = &buf[..];
        let mut back = Vec::new();
        while let Some(r) = EnvelopeRow::read_from(&mut rd).unwrap() {
            back.push(r);
        }
        assert_eq!(back.len(), rows.len());
        for (a, b) in rows.iter().zip(&back) {
            assert_eq!(a.sleeper, b.sleeper);
            assert_eq!(a.wheels, b.wheels);
            let bits = |r: &EnvelopeRow| {
                let mut v: Vec<u64> = r.track.iter().map(|x| x.to_bits()).collect();
                v.extend([r.x_m, r.p_max, r.p_min, r.q_max].map(f64::to_bits));
                v
            };
            assert_eq!(bits(a), bits(b));
        }
        let mut cut = &buf[..EnvelopeRow::BYTES + 5];
        assert!(EnvelopeRow::read_from(&mut cut).unwrap().is_some());
        assert!(EnvelopeRow::read_from(&mut cut).is_err());
    }
}
