//! Stage two of the input path: a raw [`CaseFile`] becomes a validated
//! [`Case`], the [`CaseFile`] with every default filled in (the resolved
//! case), and a list of warnings.
//!
//! Every check failure is a [`CaseError`] naming the field path
//! (`supports[1].friction.mu`, `tube.boundary[0].node`), the value and what
//! is allowed; CSV problems name the file and line. The checks are:
//! finiteness and range of every number; exactly-one-of rules between
//! alternative keys; keys that only make sense for some geometry, contact
//! model, friction law or spectrum; node indices and positions on the mesh;
//! the forced span inside the tube; one support per node; a finite-width
//! support no wider than twice its neighbouring elements; mode counts not
//! above the free DOFs of the tube.
//!
//! This is one function with a context rather than a set of `TryFrom`
//! impls because the conversion needs more than the raw value: the base
//! directory of CSV paths, the mesh (for nodes and spans), and it produces
//! the resolved copy and warnings alongside the core types.

use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::Path;

use fretsim_core::case::{
    Bar, Case, ContactModel, Damping, EdgeContact, Excitation, FlexuralCount, FlowConditions, ForceHistory,
    ForcingSource, Friction, InitialState, ModeSelection, SolverSettings, Spectrum, Support, SupportGeometry,
};
use fretsim_core::timestep::DtRule;
use fretsim_core::tube::{Dof, NodeConstraint, Section, Tube};

use crate::csv::{read_table, StopAt, Table};
use crate::schema::{
    BarSpec, CaseFile, ExcitationSpec, FrictionSpec, HistorySpec, ModesSpec, SolverSpec, SpectrumSpec, SupportSpec,
    TubeSpec,
};
use crate::CaseError;

/// Default seed of the forcing synthesis.
pub const DEFAULT_SEED: u64 = 0;
/// Default Poisson ratio.
pub const DEFAULT_POISSON_RATIO: f64 = 0.3;
/// Default modal damping ratio (1 %).
pub const DEFAULT_DAMPING_RATIO: f64 = 0.01;
/// Default concentrated contact stiffness K (N/m).
pub const DEFAULT_CONTACT_STIFFNESS_N_PER_M: f64 = 1.0e6;
/// Default distributed gap stiffness K_g of the finite-width model (N/m^2).
pub const DEFAULT_GAP_STIFFNESS_N_PER_M2: f64 = 2.0e8;
/// Default friction coefficient (all laws).
pub const DEFAULT_MU: f64 = 0.1;
/// Default limiting velocity of the velocity-limited law (m/s).
pub const DEFAULT_VLFM_V0_M_PER_S: f64 = 1.0e-3;
/// Default stick-test velocity of the force-balance law (m/s).
pub const DEFAULT_FBFM_V0_M_PER_S: f64 = 1.0e-4;
/// Default adherence stiffness of the spring-damper law (N/m).
pub const DEFAULT_SDFM_STIFFNESS_N_PER_M: f64 = 1.0e5;
/// Default adherence damping of the spring-damper law (N s/m): none, the
/// stick spring is damped only by the modal damping of the tube.
pub const DEFAULT_SDFM_DAMPING_N_S_PER_M: f64 = 0.0;
/// Default transient, as a fraction of the duration.
pub const DEFAULT_TRANSIENT_FRACTION: f64 = 0.1;
/// Default pseudo-force tolerance eps_F (docs/theory.md §4: the studies'
/// statistics agree with eps_F = 1e-6 within their standard errors).
pub const DEFAULT_TOLERANCE: f64 = 1.0e-4;
/// Default iteration cap per step.
pub const DEFAULT_MAX_ITERATIONS: usize = 50;
/// Distance (m) within which an `x_m` must match a node, and by which a
/// span may overshoot the tube ends (it is then clipped).
pub const POSITION_TOLERANCE_M: f64 = 1.0e-9;

/// Column names of a tabulated PSD file.
pub const PSD_COLUMNS: [&str; 2] = ["frequency_hz", "psd_n2_per_m2_per_hz"];
/// Column names of a force-history file.
pub const HISTORY_COLUMNS: [&str; 3] = ["t_s", "fy_n_per_m", "fz_n_per_m"];
/// The headers a force-history file may have: [`HISTORY_COLUMNS`], or the
/// common short names, which mean the same columns in the same units (s,
/// N/m).
pub const HISTORY_HEADERS: [&[&str]; 3] = [&HISTORY_COLUMNS, &["t", "fy", "fz"], &["time", "lift", "drag"]];

/// The outcome of a successful validation.
#[derive(Debug, Clone)]
pub struct Validated {
    /// The validated case.
    pub case: Case,
    /// The case file with every default filled in.
    pub resolved: CaseFile,
    /// Allowed but suspicious things.
    pub warnings: Vec<String>,
}

/// Validate `file`; CSV paths are relative to `base_dir`; the default case
/// name is the file stem of `origin`.
pub fn validate(file: &CaseFile, base_dir: &Path, origin: &str) -> Result<Validated, CaseError> {
    let mut cx = Ctx {
        base_dir,
        warnings: Vec::new(),
    };
    let name = match &file.name {
        Some(n) => n.clone(),
        None => Path::new(origin)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| origin.to_string()),
    };
    let seed = file.seed.unwrap_or(DEFAULT_SEED);
    let (tube, tube_r) = cx.tube(&file.tube)?;
    let (modes, damping, modes_r) = cx.modes(&file.modes, &tube)?;
    let mut supports = Vec::with_capacity(file.supports.len());
    let mut supports_r: Vec<SupportSpec> = Vec::with_capacity(file.supports.len());
    let mut by_node: HashMap<usize, usize> = HashMap::new();
    let mut by_name: HashMap<String, usize> = HashMap::new();
    for (i, s) in file.supports.iter().enumerate() {
        let (sup, sup_r, node_field) = cx.support(i, s, &tube)?;
        if let Some(&j) = by_node.get(&sup.node) {
            return Err(invalid(
                node_field,
                show_node_value(s),
                format!(
                    "node {} already carries supports[{j}] ({:?}): one support per node",
                    sup.node,
                    supports_r[j].name.as_deref().unwrap_or_default()
                ),
            ));
        }
        if let Some(&j) = by_name.get(&sup.name) {
            return Err(invalid(
                format!("supports[{i}].name"),
                sup.name.show(),
                format!("already the name of supports[{j}]: support names must be unique"),
            ));
        }
        by_node.insert(sup.node, i);
        by_name.insert(sup.name.clone(), i);
        supports.push(sup);
        supports_r.push(sup_r);
    }
    let (mut solver, mut solver_r) = solver(&file.solver)?;
    let (excitation, excitation_r) = cx.excitation(&file.excitation, &tube, &solver)?;
    // a measured history's default start follows from its first rows
    if let (None, ForcingSource::History(h)) = (&file.solver.initial_state, &excitation.source) {
        let (start, why) = h.default_initial_state();
        if let Some(why) = why {
            cx.warnings.push(format!(
                "excitation.history: {why}: the runs start at rest, undeflected (solver.initial_state = \"rest\"); set solver.initial_state = \"static\" to start in the static deflection under the mean"
            ));
        }
        solver.initial_state = start;
        solver_r.initial_state = Some(start.as_str().to_string());
    }
    let case = Case {
        name: name.clone(),
        tube,
        modes,
        damping,
        supports,
        excitation,
        solver,
        seed,
    };
    let resolved = CaseFile {
        name: Some(name),
        seed: Some(seed),
        tube: tube_r,
        modes: modes_r,
        supports: supports_r,
        excitation: excitation_r,
        solver: solver_r,
    };
    Ok(Validated {
        case,
        resolved,
        warnings: cx.warnings,
    })
}

// ---------------------------------------------------------------- helpers

fn invalid(field: impl Into<String>, value: impl Into<String>, allowed: impl Into<String>) -> CaseError {
    CaseError::Invalid {
        field: field.into(),
        value: value.into(),
        allowed: allowed.into(),
    }
}

fn missing(field: impl Into<String>, hint: impl Into<String>) -> CaseError {
    CaseError::Missing {
        field: field.into(),
        hint: hint.into(),
    }
}

/// How a value is written in error messages (close to TOML).
trait Show {
    fn show(&self) -> String;
}
impl Show for f64 {
    /// Shortest round-trip digits; in exponent form when the plain form
    /// would be long (1e300 as `1e300`, not 301 digits).
    fn show(&self) -> String {
        let a = self.abs();
        if a != 0.0 && a.is_finite() && !(1e-15..1e15).contains(&a) {
            format!("{self:e}")
        } else {
            format!("{self}")
        }
    }
}
impl Show for usize {
    fn show(&self) -> String {
        format!("{self}")
    }
}
impl Show for String {
    fn show(&self) -> String {
        format!("{self:?}")
    }
}
impl<T: Show> Show for [T] {
    fn show(&self) -> String {
        const MAX: usize = 6;
        let mut items: Vec<String> = self.iter().take(MAX).map(Show::show).collect();
        if self.len() > MAX {
            items.push(format!("... ({} values)", self.len()));
        }
        format!("[{}]", items.join(", "))
    }
}
impl<T: Show> Show for Vec<T> {
    fn show(&self) -> String {
        self.as_slice().show()
    }
}
impl Show for [f64; 2] {
    fn show(&self) -> String {
        self.as_slice().show()
    }
}
impl Show for BarSpec {
    fn show(&self) -> String {
        let mut s = format!("{{ normal_angle_deg = {}", self.normal_angle_deg);
        if let Some(c) = self.clearance_m {
            s.push_str(&format!(", clearance_m = {c}"));
        }
        if let Some(r) = self.clearance_over_d_rsi {
            s.push_str(&format!(", clearance_over_d_rsi = {r}"));
        }
        s + " }"
    }
}
impl Show for SpectrumSpec {
    fn show(&self) -> String {
        format!("{{ spectrum = {:?}, ... }}", self.spectrum)
    }
}
impl Show for HistorySpec {
    fn show(&self) -> String {
        format!("{{ file = {:?} }}", self.file)
    }
}
impl Show for FrictionSpec {
    fn show(&self) -> String {
        format!("{{ model = {:?}, ... }}", self.model)
    }
}

fn show_node_value(s: &SupportSpec) -> String {
    match (s.node, s.x_m) {
        (Some(n), _) => n.show(),
        (None, Some(x)) => x.show(),
        (None, None) => String::new(),
    }
}

/// A derived number for messages: 6 significant digits.
fn approx(v: f64) -> String {
    format!("{v:.5e}").parse::<f64>().unwrap_or(v).to_string()
}

/// Bar normal angles (deg): ten turns either way. Beyond, the angle's
/// round-off exceeds a degree (at 1e300 every angle gives the same normal).
const ANGLE_RANGE_DEG: Range = Range::Open(-3600.0, 3600.0);

/// Allowed range of a number.
#[derive(Debug, Clone, Copy)]
enum Range {
    /// > 0.
    Positive,
    /// >= 0.
    NonNegative,
    /// Any finite value.
    Finite,
    /// (lo, hi).
    Open(f64, f64),
    /// [lo, hi).
    ClosedOpen(f64, f64),
    /// (0, hi]: positive and within a physical bound, which catches typos
    /// such as 1e300 before they fail deep inside a run.
    PositiveUpTo(f64),
}

impl Range {
    fn contains(self, v: f64) -> bool {
        match self {
            Range::Positive => v > 0.0,
            Range::NonNegative => v >= 0.0,
            Range::Finite => true,
            Range::Open(lo, hi) => v > lo && v < hi,
            Range::ClosedOpen(lo, hi) => v >= lo && v < hi,
            Range::PositiveUpTo(hi) => v > 0.0 && v <= hi,
        }
    }
    fn describe(self) -> String {
        match self {
            Range::Positive => "> 0".into(),
            Range::NonNegative => ">= 0".into(),
            Range::Finite => String::new(),
            Range::Open(lo, hi) => format!("in ({lo}, {hi})"),
            Range::ClosedOpen(lo, hi) => format!("in [{lo}, {hi})"),
            Range::PositiveUpTo(hi) => {
                let h = if hi >= 1e6 { format!("{hi:e}") } else { hi.show() };
                format!("> 0 and <= {h} (the model's physical range)")
            }
        }
    }
}

/// Check that `v` is finite and in `range`.
/// Physical bounds of the tube and contact inputs: generous (a 1 km tube,
/// a 10 m diameter, a modulus of 1e13 Pa, a stiffness of 1e15 N/m or N/m^2)
/// so that they reject typos, not designs.
const MAX_LENGTH_M: f64 = 1.0e3;
const MAX_DIAMETER_M: f64 = 10.0;
const MAX_MODULUS_PA: f64 = 1.0e13;
const MAX_STIFFNESS: f64 = 1.0e15;

fn num(field: &str, v: f64, range: Range) -> Result<f64, CaseError> {
    if v.is_finite() && range.contains(v) {
        return Ok(v);
    }
    let allowed = if v.is_finite() {
        format!("must be {}", range.describe())
    } else {
        format!("must be a finite number {}", range.describe())
            .trim_end()
            .to_string()
    };
    Err(invalid(field, v.show(), allowed))
}

/// [`num`] on an optional value with a default.
fn num_or(field: &str, v: Option<f64>, default: f64, range: Range) -> Result<f64, CaseError> {
    num(field, v.unwrap_or(default), range)
}

/// Among alternative keys (`(path, shown value if given)`), at most one may
/// be given: its index, or `None` when none is.
fn one_of(alternatives: &[(&str, Option<String>)], choices: &str) -> Result<Option<usize>, CaseError> {
    let mut first: Option<usize> = None;
    for (k, (path, value)) in alternatives.iter().enumerate() {
        if let Some(value) = value {
            if let Some(f) = first {
                return Err(invalid(
                    *path,
                    value.clone(),
                    format!("conflicts with {}: give only one of {choices}", alternatives[f].0),
                ));
            }
            first = Some(k);
        }
    }
    Ok(first)
}

/// A clearance given as exactly one of `metres_f` (m) or `ratio_f` (in
/// units of `d_rsi`, resolved by the run): the metres (0 until resolved
/// when the ratio is given) and the ratio. `context` says why it is
/// required.
fn clearance(
    metres_f: &str,
    metres: Option<f64>,
    ratio_f: &str,
    ratio: Option<f64>,
    context: &str,
) -> Result<(f64, Option<f64>), CaseError> {
    match one_of(
        &[(metres_f, metres.map(|v| v.show())), (ratio_f, ratio.map(|v| v.show()))],
        &format!("{metres_f} or {ratio_f}"),
    )? {
        Some(0) => Ok((num(metres_f, metres.unwrap_or_default(), Range::NonNegative)?, None)),
        Some(_) => Ok((0.0, Some(num(ratio_f, ratio.unwrap_or_default(), Range::NonNegative)?))),
        None => Err(missing(
            metres_f,
            format!("{context}: give {metres_f} (m) or {ratio_f} (in units of d_rsi)"),
        )),
    }
}

/// Reject a key that does not apply in this context.
fn unused<T: Show>(field: String, value: &Option<T>, why: &str) -> Result<(), CaseError> {
    match value {
        Some(v) => Err(invalid(field, v.show(), why)),
        None => Ok(()),
    }
}

/// One of a fixed set of names.
fn choice<'s>(field: &str, value: &str, allowed: &[&'s str]) -> Result<&'s str, CaseError> {
    allowed.iter().find(|a| **a == value).copied().ok_or_else(|| {
        let list: Vec<String> = allowed.iter().map(|a| format!("{a:?}")).collect();
        invalid(
            field,
            value.to_string().show(),
            format!("must be one of {}", list.join(", ")),
        )
    })
}

/// Resolve a `node` / `x_m` pair to a node index; also returns the path of
/// the key used.
fn node_index(prefix: &str, node: Option<usize>, x_m: Option<f64>, x: &[f64]) -> Result<(usize, String), CaseError> {
    let node_f = format!("{prefix}.node");
    let x_f = format!("{prefix}.x_m");
    let last = x.len() - 1;
    match one_of(
        &[(&node_f, node.map(|n| n.show())), (&x_f, x_m.map(|v| v.show()))],
        &format!("{node_f} or {x_f}"),
    )? {
        Some(0) => {
            let n = node.unwrap_or_default();
            if n > last {
                return Err(invalid(
                    node_f,
                    n.show(),
                    format!("must be a node index in 0..={last} (the tube has {} elements)", last),
                ));
            }
            Ok((n, node_f))
        }
        Some(_) => {
            let v = num(&x_f, x_m.unwrap_or_default(), Range::Finite)?;
            let (n, d) = x
                .iter()
                .enumerate()
                .map(|(i, xi)| (i, (xi - v).abs()))
                .fold((0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b });
            if d > POSITION_TOLERANCE_M {
                return Err(invalid(
                    x_f,
                    v.show(),
                    format!(
                        "must coincide with a node within {POSITION_TOLERANCE_M:e} m (nearest: node {n} at x = {} m)",
                        approx(x[n])
                    ),
                ));
            }
            Ok((n, x_f))
        }
        None => Err(missing(
            node_f,
            format!("give the node index, or its position as {x_f}"),
        )),
    }
}

/// Check that column `col` of a table is strictly increasing and, with
/// `positive`, > 0; the error names the file, line and column.
fn increasing(path: &Path, t: &Table, col: usize, name: &str, positive: bool) -> Result<(), CaseError> {
    let c = &t.columns[col];
    for i in 0..c.len() {
        let message = if positive && c[i] <= 0.0 {
            "must be > 0".to_string()
        } else if i > 0 && c[i] <= c[i - 1] {
            format!("must be greater than the previous row's {}", c[i - 1])
        } else {
            continue;
        };
        return Err(CaseError::Csv {
            path: path.to_path_buf(),
            line: t.lines[i],
            message: format!("column {} ({name}): {} {message}", col + 1, c[i]),
        });
    }
    Ok(())
}

// ---------------------------------------------------------------- sections

struct Ctx<'a> {
    base_dir: &'a Path,
    warnings: Vec<String>,
}

impl Ctx<'_> {
    /// Read a CSV named in the case; also returns its absolute path for the
    /// resolved case.
    fn table(
        &self,
        file: &str,
        headers: &[&[&str]],
        stop: Option<StopAt>,
    ) -> Result<(Table, std::path::PathBuf, String), CaseError> {
        let path = self.base_dir.join(file);
        let table = read_table(&path, headers, stop)?;
        let abs = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
        let abs_s = abs.to_string_lossy().into_owned();
        Ok((table, path, abs_s))
    }

    fn tube(&mut self, t: &TubeSpec) -> Result<(Tube, TubeSpec), CaseError> {
        let x = mesh(t)?;
        let mut r = t.clone();

        let od = num(
            "tube.outer_diameter_m",
            t.outer_diameter_m,
            Range::PositiveUpTo(MAX_DIAMETER_M),
        )?;
        let ro = 0.5 * od;
        let wall_alt = t.wall_m.map(|v| v.show());
        let area_alt = t
            .area_m2
            .map(|v| v.show())
            .or(t.second_moment_m4.map(|v| v.show()))
            .or(t.torsion_constant_m4.map(|v| v.show()));
        let area_key = if t.area_m2.is_some() {
            "tube.area_m2"
        } else if t.second_moment_m4.is_some() {
            "tube.second_moment_m4"
        } else {
            "tube.torsion_constant_m4"
        };
        let section = match one_of(
            &[("tube.wall_m", wall_alt), (area_key, area_alt)],
            "tube.wall_m (circular tube) or tube.area_m2 + tube.second_moment_m4",
        )? {
            Some(0) => {
                let w = t.wall_m.unwrap_or_default();
                if !(w.is_finite() && w > 0.0 && w < ro) {
                    return Err(invalid(
                        "tube.wall_m",
                        w.show(),
                        format!("must be > 0 and < outer_diameter_m / 2 = {}", approx(ro)),
                    ));
                }
                Section::circular_tube(od, w)
            }
            Some(_) => {
                let a = t
                    .area_m2
                    .ok_or_else(|| missing("tube.area_m2", "required with tube.second_moment_m4"))?;
                let full = PI * ro * ro;
                let a = num("tube.area_m2", a, Range::Positive)?;
                if a > full {
                    return Err(invalid(
                        "tube.area_m2",
                        a.show(),
                        format!("must not exceed the full disc pi D^2 / 4 = {}", approx(full)),
                    ));
                }
                let i = t
                    .second_moment_m4
                    .ok_or_else(|| missing("tube.second_moment_m4", "required with tube.area_m2"))?;
                let i = num("tube.second_moment_m4", i, Range::Positive)?;
                let j = num_or(
                    "tube.torsion_constant_m4",
                    t.torsion_constant_m4,
                    2.0 * i,
                    Range::Positive,
                )?;
                r.torsion_constant_m4 = Some(j);
                Section {
                    outer_diameter_m: od,
                    area_m2: a,
                    second_moment_m4: i,
                    torsion_constant_m4: j,
                }
            }
            None => {
                return Err(missing(
                    "tube.wall_m",
                    "give tube.wall_m (circular tube), or tube.area_m2 and tube.second_moment_m4",
                ))
            }
        };
        let e = num(
            "tube.youngs_modulus_pa",
            t.youngs_modulus_pa,
            Range::PositiveUpTo(MAX_MODULUS_PA),
        )?;
        let m = num(
            "tube.mass_per_length_kg_per_m",
            t.mass_per_length_kg_per_m,
            Range::Positive,
        )?;
        let nu = num_or(
            "tube.poisson_ratio",
            t.poisson_ratio,
            DEFAULT_POISSON_RATIO,
            Range::Open(-1.0, 0.5),
        )?;
        let ri2 = (ro * ro - section.area_m2 / PI).max(0.0);
        let jm = num_or(
            "tube.torsional_inertia_kg_m",
            t.torsional_inertia_kg_m,
            m * 0.5 * (ro * ro + ri2),
            Range::Positive,
        )?;
        r.poisson_ratio = Some(nu);
        r.torsional_inertia_kg_m = Some(jm);

        let mut constraints = vec![NodeConstraint::FREE; x.len()];
        for (i, b) in t.boundary.iter().enumerate() {
            let prefix = format!("tube.boundary[{i}]");
            let (node, _) = node_index(&prefix, b.node, b.x_m, &x)?;
            let cond_f = format!("{prefix}.condition");
            let dofs_f = format!("{prefix}.dofs");
            let c = match one_of(
                &[
                    (&cond_f, b.condition.as_ref().map(|c| c.show())),
                    (&dofs_f, b.dofs.as_ref().map(|d| d.show())),
                ],
                &format!("{cond_f} or {dofs_f}"),
            )? {
                Some(0) => match choice(
                    &cond_f,
                    b.condition.as_deref().unwrap_or_default(),
                    &["clamped", "pinned", "free"],
                )? {
                    "clamped" => NodeConstraint::CLAMPED,
                    "pinned" => NodeConstraint::PINNED,
                    _ => NodeConstraint::FREE,
                },
                Some(_) => {
                    let mut c = NodeConstraint::FREE;
                    for (j, d) in b.dofs.iter().flatten().enumerate() {
                        let f = format!("{dofs_f}[{j}]");
                        let dof = match choice(&f, d, &["ux", "uy", "uz", "rx", "sy", "sz"])? {
                            "ux" => Dof::Ux,
                            "uy" => Dof::Uy,
                            "uz" => Dof::Uz,
                            "rx" => Dof::Rx,
                            "sy" => Dof::Sy,
                            _ => Dof::Sz,
                        };
                        if c.fixed[dof as usize] {
                            return Err(invalid(f, d.show(), "listed twice"));
                        }
                        c.fixed[dof as usize] = true;
                    }
                    c
                }
                None => {
                    return Err(missing(
                        cond_f,
                        format!(
                            "give condition = \"clamped\" | \"pinned\" | \"free\", or {dofs_f} = [\"ux\", \"uy\", ...]"
                        ),
                    ))
                }
            };
            constraints[node] = constraints[node].union(c);
        }
        let tube = Tube {
            node_x_m: x,
            section,
            youngs_modulus_pa: e,
            poisson_ratio: nu,
            mass_per_length_kg_per_m: m,
            torsional_inertia_kg_m: jm,
            constraints,
        };
        Ok((tube, r))
    }

    fn modes(&mut self, s: &ModesSpec, tube: &Tube) -> Result<(ModeSelection, Damping, ModesSpec), CaseError> {
        let mut r = s.clone();
        let free = |d: Dof| tube.constraints.iter().filter(|c| !c.fixed[d as usize]).count();
        let free_y = free(Dof::Uy) + free(Dof::Sy);
        let free_z = free(Dof::Uz) + free(Dof::Sz);
        let flexural = match one_of(
            &[
                ("modes.per_plane", s.per_plane.map(|n| n.show())),
                ("modes.total", s.total.map(|n| n.show())),
            ],
            "modes.per_plane or modes.total",
        )? {
            Some(0) => {
                let n = s.per_plane.unwrap_or_default();
                let max = free_y.min(free_z);
                if n < 1 || n > max {
                    return Err(invalid(
                        "modes.per_plane",
                        n.show(),
                        format!("must be in 1..={max} (the free bending DOFs of one plane)"),
                    ));
                }
                FlexuralCount::PerPlane(n)
            }
            Some(_) => {
                let n = s.total.unwrap_or_default();
                let max = free_y + free_z;
                if n < 1 || n > max {
                    return Err(invalid(
                        "modes.total",
                        n.show(),
                        format!("must be in 1..={max} (the free bending DOFs of both planes)"),
                    ));
                }
                FlexuralCount::Total(n)
            }
            None => {
                return Err(missing(
                    "modes.per_plane",
                    "give modes.per_plane (flexural modes per bending plane) or modes.total",
                ))
            }
        };
        let axial = s.axial.unwrap_or(0);
        let torsion = s.torsion.unwrap_or(0);
        for (field, n, max, what) in [
            ("modes.axial", axial, free(Dof::Ux), "axial"),
            ("modes.torsion", torsion, free(Dof::Rx), "torsion"),
        ] {
            if n > max {
                return Err(invalid(
                    field,
                    n.show(),
                    format!("must be in 0..={max} (the free {what} DOFs)"),
                ));
            }
        }
        r.axial = Some(axial);
        r.torsion = Some(torsion);
        let damping = match one_of(
            &[
                ("modes.damping_ratio", s.damping_ratio.map(|v| v.show())),
                ("modes.damping_ratios", s.damping_ratios.as_ref().map(|v| v.show())),
            ],
            "modes.damping_ratio (uniform) or modes.damping_ratios (one per mode)",
        )? {
            Some(1) => {
                let v = s.damping_ratios.clone().unwrap_or_default();
                if v.is_empty() {
                    return Err(invalid(
                        "modes.damping_ratios",
                        "[]",
                        "must list one ratio per retained mode",
                    ));
                }
                for (i, z) in v.iter().enumerate() {
                    num(&format!("modes.damping_ratios[{i}]"), *z, Range::ClosedOpen(0.0, 1.0))?;
                }
                Damping::PerMode(v)
            }
            _ => {
                let z = num_or(
                    "modes.damping_ratio",
                    s.damping_ratio,
                    DEFAULT_DAMPING_RATIO,
                    Range::ClosedOpen(0.0, 1.0),
                )?;
                r.damping_ratio = Some(z);
                Damping::Uniform(z)
            }
        };
        self.rigid_body_check(tube, axial > 0, torsion > 0)?;
        Ok((
            ModeSelection {
                flexural,
                axial,
                torsion,
            },
            damping,
            r,
        ))
    }

    /// A bending plane with a rigid-body motion is an error: the static
    /// deflection under the drag and the support-inactive response (hence
    /// `d_rsi`) are unbounded, so no statistic of the run would mean
    /// anything. Rigid axial or torsion modes only warn: nothing forces them
    /// but friction.
    fn rigid_body_check(&mut self, tube: &Tube, axial: bool, torsion: bool) -> Result<(), CaseError> {
        const FIX: &str = "the tube needs [[tube.boundary]] conditions that hold it in both bending planes (clamped at one node, or pinned at two): a rigid-body bending mode makes the static deflection and the support-inactive response (d_rsi) unbounded";
        if tube.constraints.iter().all(|c| *c == NodeConstraint::FREE) {
            return Err(invalid("tube.boundary", "none (a free-free tube)", FIX));
        }
        // Rigid motions w = a + b x of one bending plane are removed when the
        // rows [1, x_i] (translation fixed) and [0, 1] (slope fixed) have rank 2.
        let plane_rank = |u: Dof, s: Dof| {
            let xs: Vec<f64> = tube
                .node_x_m
                .iter()
                .zip(&tube.constraints)
                .filter(|(_, c)| c.fixed[u as usize])
                .map(|(x, _)| *x)
                .collect();
            let slope = tube.constraints.iter().any(|c| c.fixed[s as usize]);
            match (xs.len(), slope) {
                (0, false) => 0,
                (0, true) | (1, false) => 1,
                _ => 2,
            }
        };
        for (plane, u, s) in [("y", Dof::Uy, Dof::Sy), ("z", Dof::Uz, Dof::Sz)] {
            let rank = plane_rank(u, s);
            if rank < 2 {
                return Err(invalid(
                    "tube.boundary",
                    format!(
                        "conditions that leave {} rigid-body mode(s) in the {plane} bending plane",
                        2 - rank
                    ),
                    FIX,
                ));
            }
        }
        for (on, d, what) in [(axial, Dof::Ux, "axial"), (torsion, Dof::Rx, "torsion")] {
            if on && tube.constraints.iter().all(|c| !c.fixed[d as usize]) {
                self.warnings.push(format!(
                    "tube: {what} modes are retained but no node fixes {what} motion: the first is a rigid-body mode"
                ));
            }
        }
        Ok(())
    }

    fn support(&mut self, i: usize, s: &SupportSpec, tube: &Tube) -> Result<(Support, SupportSpec, String), CaseError> {
        let p = format!("supports[{i}]");
        let x = &tube.node_x_m;
        let mut r = s.clone();
        let name = s.name.clone().unwrap_or_else(|| format!("support{i}"));
        r.name = Some(name.clone());
        let (node, node_field) = node_index(&p, s.node, s.x_m, x)?;

        let geometry_f = format!("{p}.geometry");
        let clearance_f = format!("{p}.clearance_m");
        let ratio_f = format!("{p}.clearance_over_d_rsi");
        let mut ratios: Vec<Option<f64>> = Vec::new();
        let angle_f = format!("{p}.normal_angle_deg");
        let bars_f = format!("{p}.bars");
        let geometry = match choice(&geometry_f, &s.geometry, &["drilled_hole", "flat_bar_pair", "lattice"])? {
            g @ ("drilled_hole" | "flat_bar_pair") => {
                unused(bars_f, &s.bars, "only for geometry = \"lattice\"")?;
                let (c, ratio) = clearance(
                    &clearance_f,
                    s.clearance_m,
                    &ratio_f,
                    s.clearance_over_d_rsi,
                    &format!("required for geometry = {g:?}"),
                )?;
                if g == "drilled_hole" {
                    unused(angle_f, &s.normal_angle_deg, "only for geometry = \"flat_bar_pair\"")?;
                    ratios = vec![ratio];
                    SupportGeometry::DrilledHole { clearance_m: c }
                } else {
                    ratios = vec![ratio; 2];
                    let a = num_or(&angle_f, s.normal_angle_deg, 0.0, ANGLE_RANGE_DEG)?;
                    r.normal_angle_deg = Some(a);
                    let a = a.to_radians();
                    SupportGeometry::Bars(vec![
                        Bar {
                            normal_angle_rad: a,
                            clearance_m: c,
                        },
                        Bar {
                            normal_angle_rad: a + PI,
                            clearance_m: c,
                        },
                    ])
                }
            }
            _ => {
                let why = "not used by geometry = \"lattice\": give each [[supports.bars]] its normal_angle_deg and clearance_m (or clearance_over_d_rsi)";
                unused(clearance_f, &s.clearance_m, why)?;
                unused(ratio_f, &s.clearance_over_d_rsi, why)?;
                unused(angle_f, &s.normal_angle_deg, why)?;
                let bars = s
                    .bars
                    .as_ref()
                    .ok_or_else(|| missing(&bars_f, "geometry = \"lattice\" needs at least one [[supports.bars]]"))?;
                if bars.is_empty() {
                    return Err(invalid(bars_f, "[]", "geometry = \"lattice\" needs at least one bar"));
                }
                let mut out = Vec::with_capacity(bars.len());
                for (k, b) in bars.iter().enumerate() {
                    let a = num(
                        &format!("{bars_f}[{k}].normal_angle_deg"),
                        b.normal_angle_deg,
                        ANGLE_RANGE_DEG,
                    )?;
                    let (c, ratio) = clearance(
                        &format!("{bars_f}[{k}].clearance_m"),
                        b.clearance_m,
                        &format!("{bars_f}[{k}].clearance_over_d_rsi"),
                        b.clearance_over_d_rsi,
                        "required for each bar",
                    )?;
                    ratios.push(ratio);
                    out.push(Bar {
                        normal_angle_rad: a.to_radians(),
                        clearance_m: c,
                    });
                }
                SupportGeometry::Bars(out)
            }
        };

        let model_f = format!("{p}.model");
        let width_f = format!("{p}.width_m");
        let gap_f = format!("{p}.gap_stiffness_n_per_m2");
        let model_name = s.model.clone().unwrap_or_else(|| "point".to_string());
        r.model = Some(model_name.clone());
        let model = match choice(&model_f, &model_name, &["point", "finite_width"])? {
            "point" => {
                let why = "only for model = \"finite_width\"";
                unused(width_f, &s.width_m, why)?;
                unused(gap_f, &s.gap_stiffness_n_per_m2, why)?;
                unused(format!("{p}.edge_contact"), &s.edge_contact, why)?;
                ContactModel::Point
            }
            _ => {
                let w = s
                    .width_m
                    .ok_or_else(|| missing(&width_f, "required for model = \"finite_width\""))?;
                let w = num(&width_f, w, Range::Positive)?;
                let left = (node > 0).then(|| x[node] - x[node - 1]);
                let right = (node + 1 < x.len()).then(|| x[node + 1] - x[node]);
                let shortest = left.into_iter().chain(right).fold(f64::INFINITY, f64::min);
                if 0.5 * w > shortest {
                    let side = |v: Option<f64>| v.map_or("none: tube end".to_string(), |l| format!("{} m", approx(l)));
                    return Err(invalid(
                        width_f,
                        w.show(),
                        format!(
                            "half the width ({} m) must not exceed the length of either element next to node {node} (left {}, right {})",
                            approx(0.5 * w),
                            side(left),
                            side(right)
                        ),
                    ));
                }
                if left.is_none() || right.is_none() {
                    self.warnings.push(format!(
                        "{p} ({name:?}): finite-width support at end node {node}: only the half of its width on the tube side can touch the tube"
                    ));
                }
                let g = num_or(
                    &gap_f,
                    s.gap_stiffness_n_per_m2,
                    DEFAULT_GAP_STIFFNESS_N_PER_M2,
                    Range::PositiveUpTo(MAX_STIFFNESS),
                )?;
                r.gap_stiffness_n_per_m2 = Some(g);
                let edge_f = format!("{p}.edge_contact");
                let edge_name = s.edge_contact.clone().unwrap_or_else(|| "distributed".to_string());
                let edge_contact = match choice(&edge_f, &edge_name, &["distributed", "hwd05"])? {
                    "hwd05" => EdgeContact::Hwd05,
                    _ => {
                        if s.contact_stiffness_n_per_m.is_some() {
                            self.warnings.push(format!(
                                "{p}.contact_stiffness_n_per_m ({name:?}) is not used: with edge_contact = \"distributed\" the finite-width support has the gap stiffness only"
                            ));
                        }
                        EdgeContact::Distributed
                    }
                };
                r.edge_contact = Some(edge_name);
                ContactModel::FiniteWidth {
                    width_m: w,
                    gap_stiffness_n_per_m2: g,
                    edge_contact,
                }
            }
        };
        let k = num_or(
            &format!("{p}.contact_stiffness_n_per_m"),
            s.contact_stiffness_n_per_m,
            DEFAULT_CONTACT_STIFFNESS_N_PER_M,
            Range::PositiveUpTo(MAX_STIFFNESS),
        )?;
        let alpha = num_or(
            &format!("{p}.damping_alpha_s_per_m"),
            s.damping_alpha_s_per_m,
            0.0,
            Range::NonNegative,
        )?;
        r.contact_stiffness_n_per_m = Some(k);
        r.damping_alpha_s_per_m = Some(alpha);
        let (friction, friction_r) = friction(&format!("{p}.friction"), s.friction.as_ref())?;
        r.friction = Some(friction_r);

        let c = tube.constraints[node];
        if c.fixed[Dof::Uy as usize] && c.fixed[Dof::Uz as usize] {
            self.warnings.push(format!(
                "{p} ({name:?}) is at node {node}, whose lateral displacements are fixed: it can never make contact"
            ));
        }
        Ok((
            Support {
                name,
                node,
                geometry,
                // empty when every clearance is in metres
                clearance_over_d_rsi: if ratios.iter().any(Option::is_some) {
                    ratios
                } else {
                    Vec::new()
                },
                model,
                contact_stiffness_n_per_m: k,
                damping_alpha_s_per_m: alpha,
                friction,
            },
            r,
            node_field,
        ))
    }

    fn excitation(
        &mut self,
        s: &ExcitationSpec,
        tube: &Tube,
        solver: &SolverSettings,
    ) -> Result<(Excitation, ExcitationSpec), CaseError> {
        let mut r = s.clone();
        let rho = num("excitation.density_kg_per_m3", s.density_kg_per_m3, Range::Positive)?;
        let u = num("excitation.velocity_m_per_s", s.velocity_m_per_s, Range::Positive)?;
        let d = num_or(
            "excitation.diameter_m",
            s.diameter_m,
            tube.section.outer_diameter_m,
            Range::Positive,
        )?;
        r.diameter_m = Some(d);
        let x = &tube.node_x_m;
        let (a, b) = (x[0], x[x.len() - 1]);
        let given = s.span_m.clone().unwrap_or_else(|| vec![a, b]);
        if given.len() != 2 {
            return Err(invalid(
                "excitation.span_m",
                given.show(),
                format!("must be two positions [x0, x1] (m), {} given", given.len()),
            ));
        }
        let span = [given[0], given[1]];
        let tol = POSITION_TOLERANCE_M;
        if !(span[0].is_finite()
            && span[1].is_finite()
            && span[0] >= a - tol
            && span[1] <= b + tol
            && span[0] < span[1])
        {
            return Err(invalid(
                "excitation.span_m",
                span.show(),
                format!(
                    "must be [x0, x1] with {} <= x0 < x1 <= {} (the tube ends, m)",
                    approx(a),
                    approx(b)
                ),
            ));
        }
        r.span_m = Some(span.to_vec());
        let span_m = (span[0].max(a), span[1].min(b));
        let flow = FlowConditions {
            density_kg_per_m3: rho,
            velocity_m_per_s: u,
            diameter_m: d,
        };

        let source = if let Some(h) = &s.history {
            let why = "not allowed with excitation.history (a measured history replaces lift, drag and static drag)";
            unused("excitation.lift".into(), &s.lift, why)?;
            unused("excitation.drag".into(), &s.drag, why)?;
            unused("excitation.static_drag_n_per_m".into(), &s.static_drag_n_per_m, why)?;
            unused("excitation.drag_coefficient".into(), &s.drag_coefficient, why)?;
            unused(
                "excitation.max_frequency_hz".into(),
                &s.max_frequency_hz,
                "only for spectral forcing, not with excitation.history",
            )?;
            // rows past the run are not read: the first one at or after
            // its end is the last needed for the interpolation
            let stop = StopAt {
                column: 0,
                at: solver.duration_s,
            };
            let (t, path, abs) = self.table(&h.file, &HISTORY_HEADERS, Some(stop))?;
            increasing(&path, &t, 0, HISTORY_COLUMNS[0], false)?;
            let mut cols = t.columns.into_iter();
            let time_s = cols.next().unwrap_or_default();
            let (t0, t1) = (time_s[0], time_s[time_s.len() - 1]);
            // a run past the record would be driven by no force at all, and
            // its d_rsi and statistics would mix forced and free motion
            if t0 > 0.0 || t1 < solver.duration_s * (1.0 - 1e-12) {
                return Err(invalid(
                    "excitation.history",
                    format!("{} (t = {} s to {} s)", path.display(), t0.show(), t1.show()),
                    format!(
                        "must cover the whole run, t = 0 to solver.duration_s = {} s: give a longer record, or a duration_s of at most {} s",
                        solver.duration_s.show(),
                        t1.show()
                    ),
                ));
            }
            r.history = Some(HistorySpec { file: abs });
            ForcingSource::History(ForceHistory {
                time_s,
                fy_n_per_m: cols.next().unwrap_or_default(),
                fz_n_per_m: cols.next().unwrap_or_default(),
            })
        } else {
            let static_drag = match one_of(
                &[
                    (
                        "excitation.static_drag_n_per_m",
                        s.static_drag_n_per_m.map(|v| v.show()),
                    ),
                    ("excitation.drag_coefficient", s.drag_coefficient.map(|v| v.show())),
                ],
                "excitation.static_drag_n_per_m or excitation.drag_coefficient",
            )? {
                Some(1) => {
                    let cd = num(
                        "excitation.drag_coefficient",
                        s.drag_coefficient.unwrap_or_default(),
                        Range::NonNegative,
                    )?;
                    0.5 * rho * u * u * d * cd
                }
                _ => {
                    let f = num_or(
                        "excitation.static_drag_n_per_m",
                        s.static_drag_n_per_m,
                        0.0,
                        Range::Finite,
                    )?;
                    r.static_drag_n_per_m = Some(f);
                    f
                }
            };
            let max_frequency_hz = match s.max_frequency_hz {
                Some(f) => Some(num("excitation.max_frequency_hz", f, Range::Positive)?),
                None => None,
            };
            let mut spectra = [None, None];
            for (k, (which, spec)) in [("lift", &s.lift), ("drag", &s.drag)].into_iter().enumerate() {
                if let Some(spec) = spec {
                    let (sp, sr) = self.spectrum(&format!("excitation.{which}"), spec)?;
                    spectra[k] = Some(sp);
                    if k == 0 {
                        r.lift = Some(sr);
                    } else {
                        r.drag = Some(sr);
                    }
                }
            }
            let [lift, drag] = spectra;
            if lift.is_none() && drag.is_none() && static_drag == 0.0 {
                self.warnings.push(
                    "excitation: no forcing (no [excitation.lift], no [excitation.drag], no static drag, no history): the tube stays at rest"
                        .to_string(),
                );
            }
            ForcingSource::Turbulence {
                lift,
                drag,
                static_drag_n_per_m: static_drag,
                max_frequency_hz,
            }
        };
        Ok((Excitation { flow, span_m, source }, r))
    }

    fn spectrum(&mut self, p: &str, s: &SpectrumSpec) -> Result<(Spectrum, SpectrumSpec), CaseError> {
        let kind = choice(
            &format!("{p}.spectrum"),
            &s.spectrum,
            &["smooth", "piecewise_power", "flat_band", "table"],
        )?;
        let f = |k: &str| format!("{p}.{k}");
        let why = format!("not used by spectrum = {kind:?}");
        let mut r = SpectrumSpec {
            spectrum: s.spectrum.clone(),
            phi0: None,
            reduced_cutoff: None,
            beta: None,
            phi01: None,
            beta1: None,
            phi02: None,
            beta2: None,
            f_min_hz: None,
            f_max_hz: None,
            psd_n2_per_m2_per_hz: None,
            file: None,
        };
        // Keys each kind accepts; every other key given is an error.
        let accepted: &[&str] = match kind {
            "smooth" => &["phi0", "reduced_cutoff", "beta"],
            "piecewise_power" => &["reduced_cutoff", "phi01", "beta1", "phi02", "beta2"],
            "flat_band" => &["f_min_hz", "f_max_hz", "psd_n2_per_m2_per_hz"],
            _ => &["file"],
        };
        let numbers = [
            ("phi0", s.phi0),
            ("reduced_cutoff", s.reduced_cutoff),
            ("beta", s.beta),
            ("phi01", s.phi01),
            ("beta1", s.beta1),
            ("phi02", s.phi02),
            ("beta2", s.beta2),
            ("f_min_hz", s.f_min_hz),
            ("f_max_hz", s.f_max_hz),
            ("psd_n2_per_m2_per_hz", s.psd_n2_per_m2_per_hz),
        ];
        for (k, v) in numbers {
            if !accepted.contains(&k) {
                unused(f(k), &v, &why)?;
            }
        }
        if !accepted.contains(&"file") {
            unused(f("file"), &s.file, &why)?;
        }
        let spectrum = match kind {
            "smooth" => {
                let phi0 = num_or(&f("phi0"), s.phi0, 1.5e-3, Range::Positive)?;
                let reduced_cutoff = num_or(&f("reduced_cutoff"), s.reduced_cutoff, 0.1, Range::Positive)?;
                let beta = num_or(&f("beta"), s.beta, 2.7, Range::NonNegative)?;
                r.phi0 = Some(phi0);
                r.reduced_cutoff = Some(reduced_cutoff);
                r.beta = Some(beta);
                Spectrum::Smooth {
                    phi0,
                    reduced_cutoff,
                    beta,
                }
            }
            "piecewise_power" => {
                let reduced_cutoff = num_or(&f("reduced_cutoff"), s.reduced_cutoff, 0.2, Range::Positive)?;
                let phi01 = num_or(&f("phi01"), s.phi01, 5e-3, Range::Positive)?;
                let beta1 = num_or(&f("beta1"), s.beta1, 0.5, Range::NonNegative)?;
                let phi02 = num_or(&f("phi02"), s.phi02, 4e-5, Range::Positive)?;
                let beta2 = num_or(&f("beta2"), s.beta2, 3.5, Range::NonNegative)?;
                r.reduced_cutoff = Some(reduced_cutoff);
                r.phi01 = Some(phi01);
                r.beta1 = Some(beta1);
                r.phi02 = Some(phi02);
                r.beta2 = Some(beta2);
                Spectrum::PiecewisePower {
                    reduced_cutoff,
                    phi01,
                    beta1,
                    phi02,
                    beta2,
                }
            }
            "flat_band" => {
                let req =
                    |k: &str, v: Option<f64>| v.ok_or_else(|| missing(f(k), "required for spectrum = \"flat_band\""));
                let f_min_hz = num(&f("f_min_hz"), req("f_min_hz", s.f_min_hz)?, Range::NonNegative)?;
                let f_max_hz = num(&f("f_max_hz"), req("f_max_hz", s.f_max_hz)?, Range::Positive)?;
                if f_max_hz <= f_min_hz {
                    return Err(invalid(
                        f("f_max_hz"),
                        f_max_hz.show(),
                        format!("must be > {} = {f_min_hz}", f("f_min_hz")),
                    ));
                }
                let psd = num(
                    &f("psd_n2_per_m2_per_hz"),
                    req("psd_n2_per_m2_per_hz", s.psd_n2_per_m2_per_hz)?,
                    Range::Positive,
                )?;
                r.f_min_hz = Some(f_min_hz);
                r.f_max_hz = Some(f_max_hz);
                r.psd_n2_per_m2_per_hz = Some(psd);
                Spectrum::FlatBand {
                    f_min_hz,
                    f_max_hz,
                    psd_n2_per_m2_per_hz: psd,
                }
            }
            _ => {
                let file = s.file.as_ref().ok_or_else(|| {
                    missing(
                        f("file"),
                        "required for spectrum = \"table\": a CSV with columns frequency_hz, psd_n2_per_m2_per_hz",
                    )
                })?;
                let (t, path, abs) = self.table(file, &[&PSD_COLUMNS], None)?;
                increasing(&path, &t, 0, PSD_COLUMNS[0], true)?;
                for (i, v) in t.columns[1].iter().enumerate() {
                    if *v < 0.0 {
                        return Err(CaseError::Csv {
                            path: path.clone(),
                            line: t.lines[i],
                            message: format!("column 2 ({}): {v} must be >= 0", PSD_COLUMNS[1]),
                        });
                    }
                }
                r.file = Some(abs);
                let mut cols = t.columns.into_iter();
                Spectrum::Tabulated {
                    frequency_hz: cols.next().unwrap_or_default(),
                    psd_n2_per_m2_per_hz: cols.next().unwrap_or_default(),
                }
            }
        };
        Ok((spectrum, r))
    }
}

/// Node positions from whichever mesh description was given.
fn mesh(t: &TubeSpec) -> Result<Vec<f64>, CaseError> {
    let uniform = t.length_m.map(|v| v.show()).or(t.elements.map(|n| n.show()));
    let uniform_key = if t.length_m.is_some() {
        "tube.length_m"
    } else {
        "tube.elements"
    };
    match one_of(
        &[
            (uniform_key, uniform),
            ("tube.element_lengths_m", t.element_lengths_m.as_ref().map(|v| v.show())),
            ("tube.node_x_m", t.node_x_m.as_ref().map(|v| v.show())),
        ],
        "tube.length_m + tube.elements, tube.element_lengths_m, tube.node_x_m",
    )? {
        Some(0) => {
            let l = t
                .length_m
                .ok_or_else(|| missing("tube.length_m", "required with tube.elements"))?;
            let n = t
                .elements
                .ok_or_else(|| missing("tube.elements", "required with tube.length_m"))?;
            let l = num("tube.length_m", l, Range::PositiveUpTo(MAX_LENGTH_M))?;
            // the cap only keeps the mesh itself from exhausting memory; far
            // smaller meshes are refused by the memory estimate of a run
            const MAX_ELEMENTS: u64 = 1_000_000;
            if n < 1 || n as u64 > MAX_ELEMENTS {
                return Err(invalid(
                    "tube.elements",
                    n.show(),
                    format!("must be in 1..={MAX_ELEMENTS}"),
                ));
            }
            // The core's own uniform mesh, so that a case file and a tube
            // built with `Tube::uniform` agree to the last bit.
            let section = Section::circular_tube(1.0, 0.1);
            Ok(Tube::uniform(l, n, section, 1.0, 1.0).node_x_m)
        }
        Some(1) => {
            let ls = t.element_lengths_m.as_deref().unwrap_or_default();
            if ls.is_empty() {
                return Err(invalid(
                    "tube.element_lengths_m",
                    "[]",
                    "must list at least one element",
                ));
            }
            let mut x = vec![0.0];
            for (i, l) in ls.iter().enumerate() {
                let l = num(&format!("tube.element_lengths_m[{i}]"), *l, Range::Positive)?;
                x.push(x[i] + l);
            }
            Ok(x)
        }
        Some(_) => {
            let x = t.node_x_m.clone().unwrap_or_default();
            if x.len() < 2 {
                return Err(invalid("tube.node_x_m", x.show(), "must list at least two nodes"));
            }
            for i in 0..x.len() {
                let f = format!("tube.node_x_m[{i}]");
                num(&f, x[i], Range::Finite)?;
                if i > 0 && x[i] <= x[i - 1] {
                    return Err(invalid(
                        f,
                        x[i].show(),
                        format!(
                            "must be > tube.node_x_m[{}] = {} (strictly increasing)",
                            i - 1,
                            x[i - 1]
                        ),
                    ));
                }
            }
            Ok(x)
        }
        None => Err(missing(
            "tube.length_m",
            "give tube.length_m with tube.elements, or tube.element_lengths_m, or tube.node_x_m",
        )),
    }
}

fn friction(p: &str, s: Option<&FrictionSpec>) -> Result<(Friction, FrictionSpec), CaseError> {
    let none = FrictionSpec {
        model: "none".to_string(),
        mu: None,
        mu_static: None,
        mu_dynamic: None,
        v0_m_per_s: None,
        stiffness_n_per_m: None,
        damping_n_s_per_m: None,
    };
    let Some(s) = s else {
        return Ok((Friction::None, none));
    };
    let f = |k: &str| format!("{p}.{k}");
    let kind = choice(
        &f("model"),
        &s.model,
        &["none", "velocity_limited", "spring_damper", "force_balance"],
    )?;
    let why = format!("not used by friction model = {kind:?}");
    let accepted: &[&str] = match kind {
        "none" => &[],
        "velocity_limited" => &["mu", "v0_m_per_s"],
        "spring_damper" => &[
            "mu",
            "mu_static",
            "mu_dynamic",
            "stiffness_n_per_m",
            "damping_n_s_per_m",
        ],
        _ => &["mu", "mu_static", "mu_dynamic", "v0_m_per_s"],
    };
    for (k, v) in [
        ("mu", s.mu),
        ("mu_static", s.mu_static),
        ("mu_dynamic", s.mu_dynamic),
        ("v0_m_per_s", s.v0_m_per_s),
        ("stiffness_n_per_m", s.stiffness_n_per_m),
        ("damping_n_s_per_m", s.damping_n_s_per_m),
    ] {
        if !accepted.contains(&k) {
            unused(f(k), &v, &why)?;
        }
    }
    let mut r = FrictionSpec {
        model: kind.to_string(),
        ..none
    };
    // Static and dynamic coefficients of the stick-slip laws.
    let stick_slip = |r: &mut FrictionSpec| -> Result<(f64, f64), CaseError> {
        let mu = num_or(&f("mu"), s.mu, DEFAULT_MU, Range::NonNegative)?;
        let ms = num_or(&f("mu_static"), s.mu_static, mu, Range::NonNegative)?;
        let md = num_or(&f("mu_dynamic"), s.mu_dynamic, mu, Range::NonNegative)?;
        if ms < md {
            return Err(invalid(
                f("mu_static"),
                ms.show(),
                format!("must be >= {} = {md}", f("mu_dynamic")),
            ));
        }
        r.mu_static = Some(ms);
        r.mu_dynamic = Some(md);
        Ok((ms, md))
    };
    let friction = match kind {
        "none" => Friction::None,
        "velocity_limited" => {
            let mu = num_or(&f("mu"), s.mu, DEFAULT_MU, Range::NonNegative)?;
            let v0 = num_or(&f("v0_m_per_s"), s.v0_m_per_s, DEFAULT_VLFM_V0_M_PER_S, Range::Positive)?;
            r.mu = Some(mu);
            r.v0_m_per_s = Some(v0);
            Friction::VelocityLimited { mu, v0_m_per_s: v0 }
        }
        "spring_damper" => {
            let (mu_static, mu_dynamic) = stick_slip(&mut r)?;
            let k = num_or(
                &f("stiffness_n_per_m"),
                s.stiffness_n_per_m,
                DEFAULT_SDFM_STIFFNESS_N_PER_M,
                Range::Positive,
            )?;
            let c = num_or(
                &f("damping_n_s_per_m"),
                s.damping_n_s_per_m,
                DEFAULT_SDFM_DAMPING_N_S_PER_M,
                Range::NonNegative,
            )?;
            r.stiffness_n_per_m = Some(k);
            r.damping_n_s_per_m = Some(c);
            Friction::SpringDamper {
                mu_static,
                mu_dynamic,
                stiffness_n_per_m: k,
                damping_n_s_per_m: c,
            }
        }
        _ => {
            let (mu_static, mu_dynamic) = stick_slip(&mut r)?;
            let v0 = num_or(&f("v0_m_per_s"), s.v0_m_per_s, DEFAULT_FBFM_V0_M_PER_S, Range::Positive)?;
            r.v0_m_per_s = Some(v0);
            Friction::ForceBalance {
                mu_static,
                mu_dynamic,
                v0_m_per_s: v0,
            }
        }
    };
    Ok((friction, r))
}

fn solver(s: &SolverSpec) -> Result<(SolverSettings, SolverSpec), CaseError> {
    let duration = num("solver.duration_s", s.duration_s, Range::Positive)?;
    let transient = s.transient_s.unwrap_or(DEFAULT_TRANSIENT_FRACTION * duration);
    if !(transient.is_finite() && transient >= 0.0 && transient < duration) {
        return Err(invalid(
            "solver.transient_s",
            transient.show(),
            format!("must be >= 0 and < solver.duration_s = {duration}"),
        ));
    }
    let dt = match s.dt_s {
        Some(dt) => {
            if !(dt.is_finite() && dt > 0.0 && dt < duration) {
                return Err(invalid(
                    "solver.dt_s",
                    dt.show(),
                    format!("must be a finite number > 0 and < solver.duration_s = {duration}"),
                ));
            }
            Some(dt)
        }
        None => None,
    };
    let dt_rule = match s.dt_rule.as_deref() {
        None | Some("accuracy") => DtRule::Accuracy,
        Some("paper") => DtRule::Paper,
        Some(other) => {
            return Err(invalid(
                "solver.dt_rule",
                format!("{other:?}"),
                "must be \"accuracy\" or \"paper\"",
            ))
        }
    };
    let tolerance = num_or(
        "solver.tolerance",
        s.tolerance,
        DEFAULT_TOLERANCE,
        Range::Open(0.0, 1.0),
    )?;
    let max_iterations = s.max_iterations.unwrap_or(DEFAULT_MAX_ITERATIONS);
    if max_iterations < 1 {
        return Err(invalid("solver.max_iterations", max_iterations.show(), "must be >= 1"));
    }
    let output_stride = s.output_stride.unwrap_or(0);
    let psd_peak_band_hz = match s.psd_peak_band_hz {
        Some(b @ [lo, hi]) => {
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
                return Err(invalid(
                    "solver.psd_peak_band_hz",
                    b.show(),
                    "must be [f_lo, f_hi] with 0 <= f_lo < f_hi (Hz), finite",
                ));
            }
            Some((lo, hi))
        }
        None => None,
    };
    let impact_max_duration_s = match s.impact_max_duration_s {
        Some(x) => Some(num("solver.impact_max_duration_s", x, Range::Positive)?),
        None => None,
    };
    let initial_state =
        match s.initial_state.as_deref() {
            None | Some("static") => InitialState::Static,
            Some("rest") => InitialState::Rest,
            Some(other) => return Err(invalid(
                "solver.initial_state",
                format!("{other:?}"),
                "must be \"static\" (at rest in the static deflection under the mean force) or \"rest\" (undeflected)",
            )),
        };
    let settings = SolverSettings {
        initial_state,
        duration_s: duration,
        transient_s: transient,
        dt_s: dt,
        dt_rule,
        tolerance,
        max_iterations,
        output_stride,
        psd_peak_band_hz,
        impact_max_duration_s,
    };
    let r = SolverSpec {
        duration_s: duration,
        transient_s: Some(transient),
        dt_s: dt,
        dt_rule: Some(dt_rule.as_str().to_string()),
        tolerance: Some(tolerance),
        max_iterations: Some(max_iterations),
        output_stride: Some(output_stride),
        psd_peak_band_hz: s.psd_peak_band_hz,
        impact_max_duration_s,
        initial_state: Some(initial_state.as_str().to_string()),
    };
    Ok((settings, r))
}
