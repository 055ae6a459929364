//! Raw case-file structures, exactly as written in TOML.
//!
//! Stage one of the two-stage input path: these structs only describe the
//! *shape* of a case file. Every struct rejects unknown keys
//! (`deny_unknown_fields`), optional keys are `Option`s, and units are part
//! of the key names (`_m`, `_pa`, `_hz`, ...). Nothing here is range-checked:
//! [`crate::validate`] turns a [`CaseFile`] into a validated
//! [`fretsim_core::case::Case`] and, at the same time, into the
//! [`crate::ResolvedCase`], which is a [`CaseFile`] again with every default
//! written out.
//!
//! The format is documented for users in `docs/case-format.md`; the field
//! docs below are the short form. All quantities are SI. The tube lies along
//! x, lift acts along y, drag along z; bar normal angles are measured from +y
//! toward +z.

use serde::{Deserialize, Serialize};

/// A whole case file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    /// Case name; default: the file stem.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Seed of the forcing synthesis; default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// `[tube]`.
    pub tube: TubeSpec,
    /// `[modes]`.
    pub modes: ModesSpec,
    /// `[[supports]]`, any number.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub supports: Vec<SupportSpec>,
    /// `[excitation]`.
    pub excitation: ExcitationSpec,
    /// `[solver]`.
    pub solver: SolverSpec,
}

/// `[tube]`: mesh, section, material, boundary conditions.
///
/// Mesh: exactly one of `length_m` + `elements`, `element_lengths_m`,
/// `node_x_m`. Section: `wall_m`, or `area_m2` + `second_moment_m4` (+
/// optional `torsion_constant_m4`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeSpec {
    /// Tube length (m), with `elements` equal elements.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
    /// Number of equal elements, with `length_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elements: Option<usize>,
    /// Explicit element lengths (m); the first node is at x = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub element_lengths_m: Option<Vec<f64>>,
    /// Explicit node positions (m), strictly increasing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node_x_m: Option<Vec<f64>>,
    /// Outer diameter D (m): contact geometry and flow diameter.
    pub outer_diameter_m: f64,
    /// Wall thickness (m) of a circular tube.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_m: Option<f64>,
    /// Metal area A (m^2), instead of `wall_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area_m2: Option<f64>,
    /// Second moment of area I (m^4), instead of `wall_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_moment_m4: Option<f64>,
    /// Torsion constant J (m^4), with `area_m2`; default 2 I.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsion_constant_m4: Option<f64>,
    /// Young's modulus E (Pa).
    pub youngs_modulus_pa: f64,
    /// Equivalent mass per unit length (kg/m): tube, internal fluid, added
    /// mass.
    pub mass_per_length_kg_per_m: f64,
    /// Poisson ratio; default 0.3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// Torsional inertia per unit length (kg m); default m (Ro^2 + Ri^2)/2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsional_inertia_kg_m: Option<f64>,
    /// `[[tube.boundary]]`: constrained nodes; unlisted nodes are free.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub boundary: Vec<BoundarySpec>,
}

/// `[[tube.boundary]]`: one constrained node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundarySpec {
    /// Node index (0-based), or give `x_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<usize>,
    /// Node position (m), within 1e-9 m of a node, or give `node`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_m: Option<f64>,
    /// `"clamped"`, `"pinned"` or `"free"`, or give `dofs`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<String>,
    /// Fixed DOFs among `"ux"`, `"uy"`, `"uz"`, `"rx"`, `"sy"`, `"sz"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dofs: Option<Vec<String>>,
}

/// `[modes]`: retained unconstrained modes and their damping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModesSpec {
    /// Lowest flexural modes of each bending plane (or give `total`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_plane: Option<usize>,
    /// Lowest flexural modes of both planes together (or give `per_plane`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub total: Option<usize>,
    /// Axial modes retained; default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial: Option<usize>,
    /// Torsion modes retained; default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub torsion: Option<usize>,
    /// Uniform modal damping ratio; default 0.01.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// One damping ratio per retained mode, ascending frequency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratios: Option<Vec<f64>>,
}

/// `[[supports]]`: one loose support.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    /// Name in outputs; default `support{i}`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Principal contact node (0-based), or give `x_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<usize>,
    /// Position of the principal contact node (m), or give `node`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_m: Option<f64>,
    /// `"drilled_hole"`, `"flat_bar_pair"` or `"lattice"`.
    pub geometry: String,
    /// Radial clearance (m): `drilled_hole` and `flat_bar_pair`; or give
    /// `clearance_over_d_rsi`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance_m: Option<f64>,
    /// Radial clearance in units of `d_rsi` (HWD05's `C_r/d_rsi`), resolved
    /// by the linear support-inactive run: `drilled_hole` and
    /// `flat_bar_pair`, instead of `clearance_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance_over_d_rsi: Option<f64>,
    /// `flat_bar_pair`: normal of the first bar from +y toward +z (deg);
    /// default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal_angle_deg: Option<f64>,
    /// `lattice`: the bars.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bars: Option<Vec<BarSpec>>,
    /// `"point"` (default) or `"finite_width"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// `finite_width`: axial support width (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width_m: Option<f64>,
    /// `finite_width`: distributed gap stiffness (N/m^2); default 2e8.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap_stiffness_n_per_m2: Option<f64>,
    /// `finite_width`: force law at the support edges, `"distributed"`
    /// (default, conservative) or `"hwd05"` (the paper's edge spring).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge_contact: Option<String>,
    /// Concentrated contact stiffness (N/m); default 1e6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_stiffness_n_per_m: Option<f64>,
    /// Hunt-Crossley damping alpha (s/m); default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_alpha_s_per_m: Option<f64>,
    /// `[supports.friction]`; default no friction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<FrictionSpec>,
}

/// `[[supports.bars]]`: one flat bar of a lattice support.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BarSpec {
    /// Outward normal angle from +y toward +z (deg).
    pub normal_angle_deg: f64,
    /// Clearance along the normal (m); or give `clearance_over_d_rsi`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance_m: Option<f64>,
    /// Clearance along the normal in units of the support's `d_rsi`,
    /// instead of `clearance_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance_over_d_rsi: Option<f64>,
}

/// `[supports.friction]`: friction law and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionSpec {
    /// `"none"`, `"velocity_limited"`, `"spring_damper"` or
    /// `"force_balance"`.
    pub model: String,
    /// Coefficient: `velocity_limited` (default 0.1); for the other two a
    /// shorthand default of both `mu_static` and `mu_dynamic`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu: Option<f64>,
    /// Static coefficient (`spring_damper`, `force_balance`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_static: Option<f64>,
    /// Dynamic coefficient (`spring_damper`, `force_balance`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_dynamic: Option<f64>,
    /// Limiting velocity (m/s): `velocity_limited` (default 1e-3),
    /// `force_balance` (default 1e-4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v0_m_per_s: Option<f64>,
    /// `spring_damper`: adherence stiffness (N/m); default 1e5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_n_per_m: Option<f64>,
    /// `spring_damper`: adherence damping (N s/m); default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_n_s_per_m: Option<f64>,
}

/// `[excitation]`: flow conditions and forcing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExcitationSpec {
    /// Fluid density (kg/m^3).
    pub density_kg_per_m3: f64,
    /// Flow velocity (m/s).
    pub velocity_m_per_s: f64,
    /// Normalisation diameter (m); default the tube outer diameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_m: Option<f64>,
    /// Forced span `[x0, x1]` (m); default the whole tube.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub span_m: Option<Vec<f64>>,
    /// Highest synthesised frequency (Hz); absent: chosen by the solver.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_frequency_hz: Option<f64>,
    /// Static drag per unit length (N/m); default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub static_drag_n_per_m: Option<f64>,
    /// Drag coefficient Cd, static drag = 0.5 rho U^2 D Cd (instead of
    /// `static_drag_n_per_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_coefficient: Option<f64>,
    /// `[excitation.lift]`: lift PSD; absent: no lift forcing.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift: Option<SpectrumSpec>,
    /// `[excitation.drag]`: fluctuating drag PSD; absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag: Option<SpectrumSpec>,
    /// `[excitation.history]`: measured force history instead of spectra.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history: Option<HistorySpec>,
}

/// `[excitation.lift]` / `[excitation.drag]`: one force PSD.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpectrumSpec {
    /// `"smooth"`, `"piecewise_power"`, `"flat_band"` or `"table"`.
    pub spectrum: String,
    /// `smooth`: phi0 (default 1.5e-3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi0: Option<f64>,
    /// `smooth` (default 0.1), `piecewise_power` (default 0.2): fRc.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reduced_cutoff: Option<f64>,
    /// `smooth`: roll-off exponent (default 2.7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// `piecewise_power`: phi01 (default 5e-3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi01: Option<f64>,
    /// `piecewise_power`: beta1 (default 0.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta1: Option<f64>,
    /// `piecewise_power`: phi02 (default 4e-5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phi02: Option<f64>,
    /// `piecewise_power`: beta2 (default 3.5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta2: Option<f64>,
    /// `flat_band`: lower band edge (Hz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_min_hz: Option<f64>,
    /// `flat_band`: upper band edge (Hz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f_max_hz: Option<f64>,
    /// `flat_band`: PSD level ((N/m)^2/Hz).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psd_n2_per_m2_per_hz: Option<f64>,
    /// `table`: CSV file with columns `frequency_hz, psd_n2_per_m2_per_hz`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

/// `[excitation.history]`: a measured force history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HistorySpec {
    /// CSV file with columns `t_s, fy_n_per_m, fz_n_per_m`.
    pub file: String,
}

/// `[solver]`: time integration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// Simulated duration (s), transient included.
    pub duration_s: f64,
    /// Transient excluded from statistics (s); default 0.1 duration.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub transient_s: Option<f64>,
    /// Time step (s); absent: the step of `dt_rule`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt_s: Option<f64>,
    /// Rule of the default time step: `"accuracy"` (default) or `"paper"`
    /// (a tenth of the highest retained period).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt_rule: Option<String>,
    /// Pseudo-force tolerance eps_F; default 1e-4.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Iteration cap per step; default 50.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<usize>,
    /// Time-history stride; default 0 (none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_stride: Option<usize>,
    /// Band `[f_lo, f_hi]` (Hz) of the `psd_peak_hz` search; absent: from
    /// the lowest to the highest retained flexural mode frequency.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psd_peak_band_hz: Option<[f64; 2]>,
    /// The longest contact episode (s) counted as an impact in the split of
    /// the work rate; absent: half the period of the lowest flexural mode
    /// with supports inactive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub impact_max_duration_s: Option<f64>,
    /// `"static"` or `"rest"`: where the runs start; absent: static for
    /// spectra, from the first rows of a measured history.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_state: Option<String>,
}
