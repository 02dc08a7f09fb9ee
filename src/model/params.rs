//! The typed parameter set of the ballasted track.
//!
//! Defaults are the source paper's Tables A1/A2, corrected as `PHYSICS.md` §1 says. Every
//! field states its unit and where its default comes from: **[A2]** the paper's Table A2 as
//! printed, **[corr]** a correction of the table (reason given), **[assumed]** a value the
//! paper does not give, chosen here (reason given).
//!
//! Any field can be overridden from TOML: every struct is `#[serde(default)]` and
//! `deny_unknown_fields`, so a file that names only `[ballast] vertical_stiffness = 8e7`
//! changes that one value, and a misspelt key is an error that names its line.
//!
//! Coordinates: x along the track, y lateral (to the right), z vertical downwards.

use serde::{Deserialize, Serialize};
use std::cell::Cell;
use std::fmt;

thread_local! {
    static FOR_CASE_ID: Cell<bool> = const { Cell::new(false) };
}

/// Runs `f` (a serialization of the parameters for a case id) with the fields added after
/// case ids were first stored left out while they hold their default, so that a new
/// option changes the id of exactly the cases that set it. Everything else (TOML, the
/// manifests' namespace, `parameters.toml`) always sees every field.
pub fn serialize_for_case_id<R>(f: impl FnOnce() -> R) -> R {
    struct Reset(bool);
    impl Drop for Reset {
        fn drop(&mut self) {
            FOR_CASE_ID.with(|c| c.set(self.0));
        }
    }
    let _reset = Reset(FOR_CASE_ID.with(|c| c.replace(true)));
    f()
}

/// `skip_serializing_if` of fields added after case ids were first stored (see
/// [`serialize_for_case_id`]).
fn omit_default_from_case_id<T: Default + PartialEq>(v: &T) -> bool {
    omit_from_case_id(v, &T::default())
}

/// Whether a field added after case ids were first stored, now `v`, is left out of the
/// serialization under way: inside [`serialize_for_case_id`] and at its default `default`.
pub(crate) fn omit_from_case_id<T: PartialEq>(v: &T, default: &T) -> bool {
    FOR_CASE_ID.with(Cell::get) && v == default
}

/// Complete parameter set for the track model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct TrackParams {
    /// Track layout: number of sleepers, spacing, mesh of the rails.
    pub layout: Layout,
    /// The two rails (identical).
    pub rail: Rail,
    /// Rail pads / fastenings at every rail seat.
    pub pad: Pad,
    /// Sleepers (all identical).
    pub sleeper: Sleeper,
    /// Ballast support under and around the sleepers.
    pub ballast: Ballast,
}

/// Track layout and rail mesh.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Layout {
    /// Number of sleepers (–). Default 60 [assumed]: 35.4 m of track; the receptance
    /// probes sit in the middle, more than 17 m from the free rail ends, where the
    /// pad and ballast damping has decayed the reflected waves (docs/model.md, "Boundary
    /// treatment").
    pub sleepers: usize,
    /// Sleeper spacing, m. Default 0.6 [corr]: the paper prints both 0.6 and 0.545 m; only
    /// 0.6 m gives its 1080 Hz pinned-pinned frequency (PHYSICS.md §1).
    pub spacing: f64,
    /// Rail elements per sleeper bay (–), even and ≥ 2 so that the mid-span and the
    /// over-sleeper points are nodes. The default [measured] depends on the case, by the
    /// convergence study of docs/model.md ("Rail mesh"; the error falls as h², ×4 per
    /// halving); a value set in a manifest (or a `--params` file) is used as set:
    /// - **receptance** cases: the smallest of 16, 32, 64 whose rail receptance is within
    ///   2 % of the converged (Richardson-extrapolated) one up to the sweep's highest
    ///   frequency, every sleeper model, mid-span and over the sleeper, ±2 % of frequency
    ///   around the pinned-pinned peak left out: 16 (0.0375 m elements) up to 2.4 kHz
    ///   vertically and 600 Hz laterally, 32 up to 2.5 kHz and 2.3 kHz, 64 above, which
    ///   holds 2 % to 3 kHz in both directions
    ///   (`crate::solve::receptance::default_rail_elements_per_bay`). The default sweep,
    ///   1–3000 Hz, therefore gets 64.
    /// - **time** cases: 16, or 32 when the irregularity excites above 600 Hz (speed over
    ///   its shortest wavelength: the short-wave spectrum's 0.01 m at any speed above
    ///   22 km/h; `crate::solve::time::options::default_rail_elements_per_bay`). Against 64
    ///   at 200 km/h, 16 is within 2 % over german-low alone in every maximum but the
    ///   unfiltered rail and sleeper vertical accelerations (the unfiltered rail
    ///   accelerations converge with no mesh; use the 300 Hz low-pass values, within
    ///   1.1 %); with short waves 16 is 2.0–2.7 % off in P and Q and 32 is within 1.9 %
    ///   in every maximum but the rigid model's unfiltered rail acceleration over the
    ///   sleeper (−2.01 %). At Δt = 1e-4 s Houbolt damps 2–3 kHz heavily (ξ = 0.17 at
    ///   2 kHz, 0.26 at 3 kHz), which is why 64 buys the time domain nothing.
    /// - [`Layout::default`] (and so `ballast params`, and a model built from the
    ///   defaults in code) holds 16.
    ///
    /// Cost (docs/performance.md): a time step with 16 costs 1.8–4.0× one with 4, a time
    /// case with 32 2.0–2.6× one with 16; a receptance sweep with 64 1.4–1.7× (rigid,
    /// beam) to ~1× (solid) one with 16. A study that needs no kHz accuracy may set 4 or 8 (e.g.
    /// the lateral sweeps in studies/, whose lateral maxima move < 1 % between 4 and 32).
    pub rail_elements_per_bay: usize,
}

impl Default for Layout {
    fn default() -> Self {
        Self {
            sleepers: 60,
            spacing: 0.6,
            rail_elements_per_bay: 16,
        }
    }
}

/// Rail (UIC60 / CHN60 class, 60 kg/m), a 3-D Timoshenko beam.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Rail {
    /// Young's modulus, Pa. Default 2.1e11 [A2].
    pub young_modulus: f64,
    /// Poisson's ratio (–); G = E / 2(1 + ν). Default 0.3 [A2].
    pub poisson_ratio: f64,
    /// Timoshenko shear coefficient κ (–), both bending planes. Default 0.4 [A2].
    pub shear_coefficient: f64,
    /// Mass per unit length, kg/m. Default 60.64 [A2].
    pub mass_per_length: f64,
    /// Steel density, kg/m³; the cross-section area is mass_per_length / density.
    /// Default 7850 [corr]: Table A2's A_r = 7.67e-5 m² is a factor 100 off; 60.64/7850 =
    /// 7.72e-3 m² (PHYSICS.md §1).
    pub density: f64,
    /// Second moment of area about y (vertical bending), m⁴. Default 3.217e-5 [A2].
    pub i_vertical: f64,
    /// Second moment of area about z (lateral bending), m⁴. Default 5.24e-6 [A2].
    pub i_lateral: f64,
    /// Torsional stiffness G·J, N·m²/rad. Default 1.9587e5 [A2, corr unit] (K_r): the
    /// table prints N·m/rad, the unit of a twisting spring of given length; the beam needs
    /// the torsional rigidity (moment per twist per unit length, N·m²/rad); read so, the
    /// value gives J = K_r/G = 2.4e-6 m⁴, a plausible torsion constant of a 60 kg/m rail.
    pub torsional_stiffness: f64,
    /// Polar second moment for the torsional inertia ρ·I₀, m⁴. Default 3.741e-5 [A2]
    /// (= I_y + I_z).
    pub polar_moment: f64,
    /// Height of the rail's neutral axis (where the beam nodes sit) above the rail foot, m.
    /// Default 0.081 [assumed]: CHN60/UIC60 section tables. The pads act at the foot,
    /// this far below the node, which restrains rail roll.
    pub neutral_axis_height: f64,
    /// Total rail height, foot to running surface, m. Default 0.176 [assumed]: CHN60.
    pub height: f64,
    /// Rail foot width, m. Default 0.150 [assumed]: CHN60/UIC60. The vertical pad
    /// stiffness is spread over it, which gives the pad's roll stiffness k_z·b²/12.
    pub foot_width: f64,
    /// Material loss factor η (–) for the receptance (complex stiffness K(1 + iη)).
    /// Default 0 [assumed]: the paper gives no rail damping.
    pub loss_factor: f64,
    /// Rayleigh mass coefficient α, 1/s (C += αM). Default 0 [assumed].
    pub rayleigh_alpha: f64,
    /// Rayleigh stiffness coefficient β, s (C += βK). Default 0 [assumed].
    pub rayleigh_beta: f64,
}

impl Default for Rail {
    fn default() -> Self {
        Self {
            young_modulus: 2.1e11,
            poisson_ratio: 0.3,
            shear_coefficient: 0.4,
            mass_per_length: 60.64,
            density: 7850.0,
            i_vertical: 3.217e-5,
            i_lateral: 5.24e-6,
            torsional_stiffness: 1.9587e5,
            polar_moment: 3.741e-5,
            neutral_axis_height: 0.081,
            height: 0.176,
            foot_width: 0.150,
            loss_factor: 0.0,
            rayleigh_alpha: 0.0,
            rayleigh_beta: 0.0,
        }
    }
}

/// Rail pad (fastening) at one rail seat: spring-dashpots in x, y, z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Pad {
    /// Longitudinal stiffness, N/m. Default 2.94e7 [assumed]: not in the paper; taken
    /// equal to the lateral value.
    pub longitudinal_stiffness: f64,
    /// Lateral stiffness, N/m. Default 2.94e7 [A2].
    pub lateral_stiffness: f64,
    /// Vertical stiffness, N/m. Default 1.2e8 [A2].
    pub vertical_stiffness: f64,
    /// Longitudinal damping, N·s/m. Default 5.2e4 [assumed]: equal to the lateral value.
    pub longitudinal_damping: f64,
    /// Lateral damping, N·s/m. Default 5.2e4 [A2].
    pub lateral_damping: f64,
    /// Vertical damping, N·s/m. Default 5.0e4 [A2].
    pub vertical_damping: f64,
    /// Length of the pad along the rail, m. The pad acts as a uniform spring bed over
    /// `length` × `rail.foot_width` (integrated at its 2 × 2 Gauss points), which also gives
    /// it the rotational stiffnesses k·l²/12 and k·b²/12. Default 0.17 [assumed]: a typical
    /// 60 kg/m rail pad. 0 puts the pad at points across the foot only, as the paper's eq.
    /// (3), (5), (7) do; that concentrated load makes the solid sleeper's response depend
    /// on its mesh size.
    pub length: f64,
}

impl Default for Pad {
    fn default() -> Self {
        Self {
            longitudinal_stiffness: 2.94e7,
            lateral_stiffness: 2.94e7,
            vertical_stiffness: 1.2e8,
            longitudinal_damping: 5.2e4,
            lateral_damping: 5.2e4,
            vertical_damping: 5.0e4,
            length: 0.17,
        }
    }
}

/// How the sleeper is modelled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum SleeperKind {
    /// Rigid body with 6 DOF (paper eq. 2–4). Right for the low-frequency range, below the
    /// sleeper's first bending mode (~150 Hz supported); cheapest.
    Rigid,
    /// Extensible 3-D Euler–Bernoulli beam along the sleeper (paper eq. 5–6). Captures the
    /// bending modes; the paper's recommended compromise.
    Beam,
    /// 8-node trilinear bricks (paper eq. 7–8). Also captures cross-section deformation;
    /// most expensive. Uses incompatible modes by default (`solid_incompatible_modes`).
    Solid,
}

impl SleeperKind {
    /// All kinds, in the paper's order of increasing detail.
    pub const ALL: [SleeperKind; 3] = [SleeperKind::Rigid, SleeperKind::Beam, SleeperKind::Solid];

    /// The lowercase name used in manifests and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SleeperKind::Rigid => "rigid",
            SleeperKind::Beam => "beam",
            SleeperKind::Solid => "solid",
        }
    }
}

impl fmt::Display for SleeperKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SleeperKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "rigid" => Ok(SleeperKind::Rigid),
            "beam" => Ok(SleeperKind::Beam),
            "solid" => Ok(SleeperKind::Solid),
            _ => Err(format!(
                "unknown sleeper type `{s}`; expected one of: rigid, beam, solid"
            )),
        }
    }
}

/// Sleeper: a prismatic concrete monoblock, the same body for all three models.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sleeper {
    /// Element type. Default `beam` [assumed]: the paper's recommended model.
    pub kind: SleeperKind,
    /// Total mass, kg. Default 250 [corr]: Table A2 gives 125 kg for half a sleeper; the
    /// same total for all three models, so differences come from elasticity alone. The
    /// density is mass / (length·width·height).
    pub mass: f64,
    /// Length across the track, m. Default 2.6 [assumed]: a standard monoblock.
    pub length: f64,
    /// Width along the track (x), m. Default 0.273 [A2] (w_s).
    pub width: f64,
    /// Height (z), m. Default 0.23 [assumed]: a typical monoblock at the rail seat.
    /// Table A2's beam section (A_s = 0.0828 m², I = 8.942e-4 / 3.6501e-4 m⁴) is that of
    /// a 0.23 × 0.36 m rectangle, inconsistent with w_s = 0.273 m and with 250 kg; the beam
    /// here uses the section of the same width × height block as the solid model.
    pub height: f64,
    /// Young's modulus, Pa. Default 2.0e10 [A2] (E_s).
    pub young_modulus: f64,
    /// Poisson's ratio (–). Default 0.2 [assumed]: concrete.
    pub poisson_ratio: f64,
    /// Lateral position of each rail seat from the sleeper centre, m (seats at ±this).
    /// Default 0.7175 [assumed]: half the 1435 mm gauge (PHYSICS.md §1).
    pub rail_seat_offset: f64,
    /// Beam elements along the sleeper (`beam`). Default 6 [assumed]: the paper finds 4–6
    /// enough (its Fig. 3).
    pub beam_elements: usize,
    /// Bricks along the sleeper length (`solid`). Default 16 [assumed]: 8-node bricks
    /// converge slowly (error ∝ h²); with 16 the first free–free bending mode is within
    /// 1 % and the third (in the track, ~550 Hz) within ~7 % of their converged values,
    /// with 6 they are 4 % and ~40 % high (docs/model.md, "element count").
    pub solid_elements_length: usize,
    /// Bricks across the sleeper width, x (`solid`). Default 1 [assumed]: the paper's mesh.
    pub solid_elements_width: usize,
    /// Bricks through the height, z (`solid`). Default 1 [assumed]: the paper's mesh.
    pub solid_elements_height: usize,
    /// Bricks with Wilson–Taylor incompatible modes (`solid`). Default true [assumed]:
    /// the plain fully integrated trilinear brick locks in bending (6×1×1 bricks put the
    /// first free–free bending mode at 202 Hz instead of ~124 Hz); engineering codes'
    /// 8-node solids (e.g. ANSYS SOLID45/185 with extra shapes) use incompatible modes.
    /// `false` gives the plain element.
    pub solid_incompatible_modes: bool,
    /// Material loss factor η (–) for the receptance. Default 0 [assumed].
    pub loss_factor: f64,
    /// Rayleigh mass coefficient α, 1/s. Default 0 [assumed].
    pub rayleigh_alpha: f64,
    /// Rayleigh stiffness coefficient β, s. Default 0 [assumed].
    pub rayleigh_beta: f64,
}

impl Default for Sleeper {
    fn default() -> Self {
        Self {
            kind: SleeperKind::Beam,
            mass: 250.0,
            length: 2.6,
            width: 0.273,
            height: 0.23,
            young_modulus: 2.0e10,
            poisson_ratio: 0.2,
            rail_seat_offset: 0.7175,
            beam_elements: 6,
            solid_elements_length: 16,
            solid_elements_width: 1,
            solid_elements_height: 1,
            solid_incompatible_modes: true,
            loss_factor: 0.0,
            rayleigh_alpha: 0.0,
            rayleigh_beta: 0.0,
        }
    }
}

impl Sleeper {
    /// Density of the sleeper material that gives `mass`, kg/m³.
    pub fn density(&self) -> f64 {
        self.mass / (self.length * self.width * self.height)
    }
}

/// How the ballast support coefficients are to be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupportBasis {
    /// Bed modulus per unit of the sleeper's effective support area (N/m³, N·s/m³),
    /// integrated over that area as the paper's eq. (4), (6), (8) do. The default: only
    /// this reading gives the paper's ~40 Hz first peak and ~1.7 mm sleeper displacement.
    PerArea,
    /// Stiffness of the whole sleeper (N/m, N·s/m), spread evenly over the support area.
    PerSleeper,
    /// Stiffness under each rail seat, i.e. each half sleeper (N/m, N·s/m): the literal
    /// reading of Table A2 (5.29e7 N/m per seat), which gives ~88 Hz and ~0.8 mm.
    PerRailSeat,
}

impl SupportBasis {
    /// Factor that turns the given coefficient into a bed modulus (per m²) for a support
    /// area `area` (m², whole sleeper).
    pub fn to_per_area(self, area: f64) -> f64 {
        match self {
            SupportBasis::PerArea => 1.0,
            SupportBasis::PerSleeper => 1.0 / area,
            SupportBasis::PerRailSeat => 2.0 / area,
        }
    }
}

/// Where the ballast's tangential (longitudinal x and lateral y) spring-dashpots act on
/// the sleeper; the vertical ones are always on the bottom over the support zones.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TangentialSupport {
    /// On the sleeper bottom, over the same support zones and area as the vertical bed
    /// modulus (z = height/2). The default: the model's behaviour before the option
    /// existed, with the paper's ~40 Hz lateral first peak (docs/model.md, "Ballast").
    #[default]
    Bottom,
    /// On the sleeper's vertical mid-plane (x = 0), over the whole length and the whole
    /// height, as the paper's eq. (4) (N_x, N_y integrated over a y–z face) and eq. (6)
    /// (k_x·l_H, k_y·l_H along the sleeper axis) do and as PHYSICS.md §2 reads them ("on
    /// its sides"). Centred at mid-height, so a lateral force on it exerts no roll moment
    /// about the centroid.
    Sides,
}

/// Ballast support: continuous spring-dashpots on the sleeper bottom over the effective
/// support area (the tangential ones optionally on the sleeper's sides), plus shear
/// spring-dashpots between neighbouring sleepers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ballast {
    /// How the stiffness and damping coefficients below are read. Default `per_area`
    /// [corr] (PHYSICS.md §1).
    pub basis: SupportBasis,
    /// Vertical support stiffness; N/m³ with `per_area`. Default 5.29e7 [A2, corr unit].
    pub vertical_stiffness: f64,
    /// Vertical support damping; N·s/m³ with `per_area`. Default 2.0e4 [A2, corr unit].
    pub vertical_damping: f64,
    /// Lateral support stiffness; N/m³ with `per_area`. Default 5.0e7 [A2, corr unit].
    pub lateral_stiffness: f64,
    /// Lateral support damping; N·s/m³ with `per_area`. Default 2.0e4 [A2, corr unit].
    pub lateral_damping: f64,
    /// Longitudinal support stiffness; N/m³ with `per_area`. Default 5.0e7 [assumed]:
    /// not in the paper; equal to the lateral value.
    pub longitudinal_stiffness: f64,
    /// Longitudinal support damping; N·s/m³ with `per_area`. Default 2.0e4 [assumed].
    pub longitudinal_damping: f64,
    /// Where the longitudinal and lateral coefficients above act: `bottom` (over the
    /// bottom support zones, `support_length` × `sleeper.width`) or `sides` (the vertical
    /// mid-plane, `sleeper.length` × `sleeper.height`); the `per_sleeper` and
    /// `per_rail_seat` bases spread a coefficient over the area it acts on. Default
    /// `bottom` [assumed]: the paper's eq. (4), (6) put these springs on vertical faces
    /// (`sides`), but `bottom` is the model's original reading, whose lateral first peak
    /// matches the paper's Fig. 6 (docs/model.md, "Ballast"). Left out of the case id
    /// while at its default, so that the ids of existing cases did not change.
    #[serde(skip_serializing_if = "omit_default_from_case_id")]
    pub tangential_support: TangentialSupport,
    /// Effective support length of a sleeper (both rail seats together), m. The support
    /// acts over two zones of half this length centred under the rail seats, across the
    /// full sleeper width, on the sleeper bottom; the middle of the sleeper is unsupported
    /// as in a maintained track. Default 1.90 [A2]: support area 1.90 × 0.273 = 0.519 m².
    pub support_length: f64,
    /// Shear stiffness between neighbouring sleepers, N/m, one spring under each rail seat
    /// acting on the relative vertical motion. Default 7.84e7 [A2] (k_w).
    pub shear_stiffness: f64,
    /// Shear damping between neighbouring sleepers, N·s/m. Default 8.0e4 [A2] (c_w).
    pub shear_damping: f64,
}

impl Default for Ballast {
    fn default() -> Self {
        Self {
            basis: SupportBasis::PerArea,
            vertical_stiffness: 5.29e7,
            vertical_damping: 2.0e4,
            lateral_stiffness: 5.0e7,
            lateral_damping: 2.0e4,
            longitudinal_stiffness: 5.0e7,
            longitudinal_damping: 2.0e4,
            tangential_support: TangentialSupport::Bottom,
            support_length: 1.90,
            shear_stiffness: 7.84e7,
            shear_damping: 8.0e4,
        }
    }
}

/// A parameter value that failed validation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("`{path}` = {value}: {expected}")]
pub struct InvalidParam {
    /// Dotted key path, e.g. `ballast.vertical_stiffness`.
    pub path: String,
    /// The offending value, as written.
    pub value: String,
    /// What would be accepted.
    pub expected: String,
}

impl InvalidParam {
    /// All problems in one line each, for a message.
    pub fn describe_all(errs: &[InvalidParam]) -> String {
        errs.iter()
            .map(|e| e.to_string())
            .collect::<Vec<_>>()
            .join("; ")
    }
}

impl TrackParams {
    /// The unit of the numeric leaf at dotted `path` (`ballast.vertical_stiffness` →
    /// `N/m^3` with the `per_area` basis, `N/m` otherwise), as the field docs state;
    /// `None` for counts, choices and paths that are not a leaf. Written in the ASCII form
    /// of the tables' units (`m^4`, `N*s/m`).
    pub fn unit_of(&self, path: &str) -> Option<&'static str> {
        let per_area = self.ballast.basis == SupportBasis::PerArea;
        Some(match path {
            "layout.spacing"
            | "rail.height"
            | "rail.foot_width"
            | "rail.neutral_axis_height"
            | "pad.length"
            | "sleeper.length"
            | "sleeper.width"
            | "sleeper.height"
            | "sleeper.rail_seat_offset"
            | "ballast.support_length" => "m",
            "rail.young_modulus" | "sleeper.young_modulus" => "Pa",
            "rail.mass_per_length" => "kg/m",
            "rail.density" => "kg/m^3",
            "rail.i_vertical" | "rail.i_lateral" | "rail.polar_moment" => "m^4",
            "rail.torsional_stiffness" => "N*m^2/rad",
            "rail.rayleigh_alpha" | "sleeper.rayleigh_alpha" => "1/s",
            "rail.rayleigh_beta" | "sleeper.rayleigh_beta" => "s",
            "rail.poisson_ratio"
            | "rail.shear_coefficient"
            | "rail.loss_factor"
            | "sleeper.poisson_ratio"
            | "sleeper.loss_factor" => "1",
            "pad.longitudinal_stiffness"
            | "pad.lateral_stiffness"
            | "pad.vertical_stiffness"
            | "ballast.shear_stiffness" => "N/m",
            "pad.longitudinal_damping"
            | "pad.lateral_damping"
            | "pad.vertical_damping"
            | "ballast.shear_damping" => "N*s/m",
            "sleeper.mass" => "kg",
            "ballast.vertical_stiffness"
            | "ballast.lateral_stiffness"
            | "ballast.longitudinal_stiffness" => {
                if per_area {
                    "N/m^3"
                } else {
                    "N/m"
                }
            }
            "ballast.vertical_damping"
            | "ballast.lateral_damping"
            | "ballast.longitudinal_damping" => {
                if per_area {
                    "N*s/m^3"
                } else {
                    "N*s/m"
                }
            }
            _ => return None,
        })
    }

    /// Parses a TOML override file: only the keys present change the defaults.
    pub fn from_toml_str(text: &str) -> Result<Self, toml::de::Error> {
        toml::from_str(text)
    }

    /// The parameter set as TOML (all fields), e.g. to start an override file.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("parameters always serialize")
    }

    /// Checks every value against its physical range; returns all problems found.
    pub fn validate(&self) -> Result<(), Vec<InvalidParam>> {
        let mut errs = Vec::new();
        let mut positive = |path: &str, v: f64| {
            if !(v.is_finite() && v > 0.0) {
                errs.push(InvalidParam {
                    path: path.into(),
                    value: format!("{v}"),
                    expected: "must be a finite number > 0".into(),
                });
            }
        };
        let l = &self.layout;
        positive("layout.spacing", l.spacing);
        let r = &self.rail;
        positive("rail.young_modulus", r.young_modulus);
        positive("rail.shear_coefficient", r.shear_coefficient);
        positive("rail.mass_per_length", r.mass_per_length);
        positive("rail.density", r.density);
        positive("rail.i_vertical", r.i_vertical);
        positive("rail.i_lateral", r.i_lateral);
        positive("rail.torsional_stiffness", r.torsional_stiffness);
        positive("rail.polar_moment", r.polar_moment);
        positive("rail.neutral_axis_height", r.neutral_axis_height);
        positive("rail.height", r.height);
        positive("rail.foot_width", r.foot_width);
        let p = &self.pad;
        positive("pad.longitudinal_stiffness", p.longitudinal_stiffness);
        positive("pad.lateral_stiffness", p.lateral_stiffness);
        positive("pad.vertical_stiffness", p.vertical_stiffness);
        let s = &self.sleeper;
        positive("sleeper.mass", s.mass);
        positive("sleeper.length", s.length);
        positive("sleeper.width", s.width);
        positive("sleeper.height", s.height);
        positive("sleeper.young_modulus", s.young_modulus);
        positive("sleeper.rail_seat_offset", s.rail_seat_offset);
        let b = &self.ballast;
        positive("ballast.vertical_stiffness", b.vertical_stiffness);
        positive("ballast.lateral_stiffness", b.lateral_stiffness);
        positive("ballast.longitudinal_stiffness", b.longitudinal_stiffness);
        positive("ballast.support_length", b.support_length);

        let mut non_negative = |path: &str, v: f64| {
            if !(v.is_finite() && v >= 0.0) {
                errs.push(InvalidParam {
                    path: path.into(),
                    value: format!("{v}"),
                    expected: "must be a finite number ≥ 0".into(),
                });
            }
        };
        non_negative("rail.loss_factor", r.loss_factor);
        non_negative("rail.rayleigh_alpha", r.rayleigh_alpha);
        non_negative("rail.rayleigh_beta", r.rayleigh_beta);
        non_negative("pad.longitudinal_damping", p.longitudinal_damping);
        non_negative("pad.length", p.length);
        non_negative("pad.lateral_damping", p.lateral_damping);
        non_negative("pad.vertical_damping", p.vertical_damping);
        non_negative("sleeper.loss_factor", s.loss_factor);
        non_negative("sleeper.rayleigh_alpha", s.rayleigh_alpha);
        non_negative("sleeper.rayleigh_beta", s.rayleigh_beta);
        non_negative("ballast.vertical_damping", b.vertical_damping);
        non_negative("ballast.lateral_damping", b.lateral_damping);
        non_negative("ballast.longitudinal_damping", b.longitudinal_damping);
        non_negative("ballast.shear_stiffness", b.shear_stiffness);
        non_negative("ballast.shear_damping", b.shear_damping);

        let mut check = |ok: bool, path: &str, value: String, expected: &str| {
            if !ok {
                errs.push(InvalidParam {
                    path: path.into(),
                    value,
                    expected: expected.into(),
                });
            }
        };
        check(
            l.sleepers >= 5,
            "layout.sleepers",
            l.sleepers.to_string(),
            "need at least 5 sleepers (the probes sit in the middle of the track)",
        );
        check(
            l.rail_elements_per_bay >= 2 && l.rail_elements_per_bay.is_multiple_of(2),
            "layout.rail_elements_per_bay",
            l.rail_elements_per_bay.to_string(),
            "must be even and ≥ 2, so that mid-span and over-sleeper points are nodes",
        );
        check(
            (0.0..0.5).contains(&r.poisson_ratio),
            "rail.poisson_ratio",
            r.poisson_ratio.to_string(),
            "must be in [0, 0.5)",
        );
        check(
            (0.0..0.5).contains(&s.poisson_ratio),
            "sleeper.poisson_ratio",
            s.poisson_ratio.to_string(),
            "must be in [0, 0.5)",
        );
        check(
            r.neutral_axis_height < r.height,
            "rail.neutral_axis_height",
            r.neutral_axis_height.to_string(),
            "must be below the rail height",
        );
        check(
            s.rail_seat_offset + r.foot_width / 2.0 < s.length / 2.0,
            "sleeper.rail_seat_offset",
            s.rail_seat_offset.to_string(),
            "the rail foot must sit on the sleeper (offset + foot_width/2 < length/2)",
        );
        check(
            b.support_length <= s.length,
            "ballast.support_length",
            b.support_length.to_string(),
            "must not exceed sleeper.length",
        );
        for (path, n) in [
            ("sleeper.beam_elements", s.beam_elements),
            ("sleeper.solid_elements_length", s.solid_elements_length),
            ("sleeper.solid_elements_width", s.solid_elements_width),
            ("sleeper.solid_elements_height", s.solid_elements_height),
        ] {
            check(
                (1..=64).contains(&n),
                path,
                n.to_string(),
                "must be between 1 and 64",
            );
        }
        if errs.is_empty() { Ok(()) } else { Err(errs) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_follow_the_field_docs_and_the_support_basis() {
        let mut p = TrackParams::default();
        assert_eq!(p.unit_of("ballast.vertical_stiffness"), Some("N/m^3"));
        assert_eq!(p.unit_of("ballast.lateral_damping"), Some("N*s/m^3"));
        assert_eq!(p.unit_of("pad.vertical_stiffness"), Some("N/m"));
        assert_eq!(p.unit_of("rail.i_vertical"), Some("m^4"));
        assert_eq!(p.unit_of("sleeper.beam_elements"), None);
        assert_eq!(p.unit_of("sleeper.kind"), None);
        assert_eq!(p.unit_of("no.such"), None);
        p.ballast.basis = SupportBasis::PerSleeper;
        assert_eq!(p.unit_of("ballast.vertical_stiffness"), Some("N/m"));
        assert_eq!(p.unit_of("ballast.vertical_damping"), Some("N*s/m"));
    }

    #[test]
    fn defaults_validate_and_roundtrip_through_toml() {
        let p = TrackParams::default();
        p.validate().unwrap();
        let text = p.to_toml_string();
        assert_eq!(TrackParams::from_toml_str(&text).unwrap(), p);
    }

    #[test]
    fn partial_override_keeps_other_defaults() {
        let p = TrackParams::from_toml_str("[ballast]\nvertical_stiffness = 8e7\n").unwrap();
        assert_eq!(p.ballast.vertical_stiffness, 8e7);
        assert_eq!(p.rail, Rail::default());
    }

    #[test]
    fn tangential_support_is_read_from_toml() {
        let p = TrackParams::from_toml_str("[ballast]\ntangential_support = \"sides\"\n").unwrap();
        assert_eq!(p.ballast.tangential_support, TangentialSupport::Sides);
        assert_eq!(
            TrackParams::default().ballast.tangential_support,
            TangentialSupport::Bottom
        );
        let err = TrackParams::from_toml_str("[ballast]\ntangential_support = \"side\"\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("bottom") && err.contains("sides"), "{err}");
        // `ballast params` prints it (the default is not skipped outside case ids).
        assert!(
            TrackParams::default()
                .to_toml_string()
                .contains("tangential_support")
        );
    }

    #[test]
    fn unknown_key_names_its_line() {
        let err = TrackParams::from_toml_str("[rail]\nyoung_modulus = 2e11\nyoungs = 1\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 3"), "{err}");
        assert!(err.contains("youngs"), "{err}");
    }

    #[test]
    fn derived_default_values_match_physics_md() {
        let p = TrackParams::default();
        // A_r = m / ρ = 7.72e-3 m² (PHYSICS.md §1).
        assert!((p.rail.mass_per_length / p.rail.density - 7.725e-3).abs() < 1e-5);
        // Support area 1.90 × 0.273 m².
        assert!((p.ballast.support_length * p.sleeper.width - 0.5187).abs() < 1e-4);
    }

    #[test]
    fn validation_collects_every_problem() {
        let mut p = TrackParams::default();
        p.ballast.vertical_stiffness = -1.0;
        p.layout.rail_elements_per_bay = 3;
        p.rail.young_modulus = f64::NAN;
        let errs = p.validate().unwrap_err();
        let paths: Vec<_> = errs.iter().map(|e| e.path.as_str()).collect();
        assert!(paths.contains(&"ballast.vertical_stiffness"));
        assert!(paths.contains(&"layout.rail_elements_per_bay"));
        assert!(paths.contains(&"rail.young_modulus"));
    }
}
