//! What a run reports ([`SimulationResult`]): solver figures, energy
//! balance, forcing facts, the statistics per support, contact type and
//! bar, the dimensionless presentation of HWD05 Sect. 3, and the PSD of
//! the support displacements.

use super::linear::LinearRun;
use super::prepare::{ForcingRecords, Prepared};
use super::{pressed_contact_opened, NonlinearOutcome, SimulationError};
use crate::case::{Case, ContactModel, EdgeContact, ForcingSource, SupportGeometry};
use crate::contact::ContactType;
use crate::excitation::{self};
use crate::memory::MemoryEstimate;
use crate::stats::{BarAccumulator, ForceAccumulator, TypeStats};
use crate::stats::{Rms3, Yz};
use crate::timestep::{self, TimeScale};
use serde::Serialize;
use std::collections::BTreeMap;

/// Solver figures of a run.
#[derive(Debug, Clone, Serialize)]
pub struct SolverSummary {
    /// Time step (s).
    pub dt_s: f64,
    /// How `dt_s` was chosen: `"paper"`, `"accuracy"` or `"explicit"`
    /// (`solver.dt_s` given).
    pub dt_rule: &'static str,
    /// The time scale that set `dt_s` (absent for an explicit step).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt_limited_by: Option<TimeScale>,
    /// HWD05's step: a tenth of the highest retained period (s).
    pub dt_paper_s: f64,
    /// The accuracy rule's step (s).
    pub dt_accuracy_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Retained modes.
    pub modes: usize,
    /// Mean pseudo-force iterations per step.
    pub mean_iterations: f64,
    /// Largest iteration count of one step (in `summary.json` as
    /// `largest_step_iterations`, apart from the case's cap
    /// `solver.max_iterations`).
    #[serde(rename = "largest_step_iterations")]
    pub max_iterations: u32,
    /// Steps whose force solve did not converge (always 0 in a finished
    /// run: an unconverged step stops the run with an error).
    pub capped_steps: u64,
    /// Steps solved by the Newton fallback after the fixed-point
    /// iteration stalled or reached `solver.max_iterations`.
    pub newton_steps: u64,
    /// Newton iterations over those steps.
    pub newton_iterations: u64,
    /// The retained modes cannot tell the contact DOFs apart (the step
    /// flexibility is singular), so the force solve converged on the tube's
    /// motion and sticking forces are indeterminate
    /// ([`Integrator::indeterminate_forces`](crate::integrator::Integrator::indeterminate_forces)).
    pub indeterminate_forces: bool,
    /// Largest block Gauss-Seidel sweep count of one force-balance
    /// friction solve.
    pub max_coulomb_sweeps: usize,
    /// The impact limit of the work-rate split (s): a contact episode
    /// shorter than this is an impact, a longer one rubbing.
    pub impact_max_duration_s: f64,
    /// The estimated peak memory of the run (bytes), [`crate::memory`].
    pub memory_estimate_bytes: u64,
    /// Why the run was repeated at the impact step: a support that the
    /// accuracy rule took as pressed by its static load had a contact open,
    /// or a clear surface touched, at the pressed step
    /// ([`pressed_contact_opened`]). The figures are those of the repeat,
    /// with every contact at [`timestep::STEPS_PER_CONTACT`]. Absent when
    /// the pressed step held.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pressed_step_rejected: Option<String>,
    /// Newton iterations of the static equilibrium on the supports the
    /// nonlinear run started from ([`crate::statics`]; 0 when the free
    /// tube's static deflection touches no support).
    pub static_start_iterations: u32,
    /// Wall time (s), filled by the caller.
    pub wall_s: f64,
}

/// Energy balance over the analysed record.
#[derive(Debug, Clone, Serialize)]
pub struct EnergySummary {
    /// Mean power of the fluctuating external force (W); the static part
    /// (drag, or the mean of a measured history) is a potential, whose
    /// energy counts in the stored energy.
    #[serde(rename = "input_power_W")]
    pub input_power_w: f64,
    /// Mean dissipated power: modal damping + contact (impact damping and
    /// friction) (W).
    #[serde(rename = "dissipated_power_W")]
    pub dissipated_power_w: f64,
    /// Modal damping part (W).
    #[serde(rename = "modal_damping_power_W")]
    pub modal_damping_power_w: f64,
    /// Contact part: impact damping, friction (W).
    #[serde(rename = "contact_dissipated_power_W")]
    pub contact_dissipated_power_w: f64,
    /// Change of stored energy (tube, potential of the static load, contact
    /// springs) over the record (J).
    #[serde(rename = "stored_energy_change_J")]
    pub stored_energy_change_j: f64,
    /// |input - dissipated - change of stored energy / T| / input: checks the
    /// integrator's bookkeeping (zero to round-off for an exact step).
    pub relative_residual: f64,
}

/// Forcing facts.
#[derive(Debug, Clone, Serialize)]
pub struct ForcingSummary {
    /// r.m.s. turbulence force per unit length F_tur (N/m).
    pub f_tur_n_per_m: f64,
    /// Turbulence input power W_tur (W).
    #[serde(rename = "w_tur_W")]
    pub w_tur_w: f64,
    /// Where W_tur comes from: "eq30" or "linear_run".
    pub w_tur_source: &'static str,
    /// Highest synthesised frequency (Hz).
    pub max_frequency_hz: f64,
    /// Largest relative Parseval error of the synthesis.
    pub parseval_relative_error: f64,
}

/// Dimensionless results of HWD05 Sect. 3 (normalisations of the physics
/// notes).
#[derive(Debug, Clone, Serialize)]
pub struct Dimensionless {
    /// C_r / d_rsi (`d_rsi` with the mean included).
    pub clearance: f64,
    /// F_rms / (F_tur L).
    pub rms_impact_force: f64,
    /// W_N / W_tur.
    pub normal_work_rate: f64,
    /// P_imp / P_tur, P_tur = F_tur (segment contact).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_pressure: Option<f64>,
    /// w / D (finite-width supports).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width_over_diameter: Option<f64>,
    /// The same per contact type.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub by_type: BTreeMap<String, DimensionlessType>,
}

/// Dimensionless results of one contact type.
#[derive(Debug, Clone, Serialize)]
pub struct DimensionlessType {
    /// F_rms / (F_tur L).
    pub rms_impact_force: f64,
    /// W_N / W_tur.
    pub normal_work_rate: f64,
    /// P_imp / P_tur (segment only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_pressure: Option<f64>,
}

/// Results of one support.
#[derive(Debug, Clone, Serialize)]
pub struct SupportSummary {
    /// Name.
    pub name: String,
    /// Node.
    pub node: usize,
    /// Axial position (m).
    pub x_m: f64,
    /// Contact model: "point" or "finite_width".
    pub model: &'static str,
    /// Smallest radial clearance (m).
    pub clearance_m: f64,
    /// `d_rsi` (m), HWD05 Sect. 3: the r.m.s. resultant displacement with
    /// the mean included, `sqrt(mean(u_y^2 + u_z^2))`, at the support node
    /// of the linear tube with supports inactive under the same forcing.
    pub d_rsi_m: f64,
    /// The fluctuating part of `d_rsi` (mean removed), `sqrt(var_y +
    /// var_z)` of the same record (m); the mean of that record is
    /// `linear_support_inactive.mean_displacement_m`.
    pub d_rsi_fluctuating_m: f64,
    /// C_r / d_rsi (`d_rsi` with the mean included).
    pub clearance_over_d_rsi: f64,
    /// Support totals.
    #[serde(flatten)]
    pub total: TypeStats,
    /// r.m.s. displacement at the support node with the mean included,
    /// `sqrt(mean(u^2))` per direction and `sqrt(mean(u_y^2 + u_z^2))` (m).
    pub rms_displacement_m: Rms3,
    /// Standard deviation of the displacement at the support node (mean
    /// removed), per direction and `sqrt(var_y + var_z)` (m).
    pub std_displacement_m: Rms3,
    /// Mean displacement at the support node (m).
    pub mean_displacement_m: Yz,
    /// Dominant peak of the lift displacement PSD within
    /// `psd_peak_band_hz` (Hz); absent when no PSD frequency lies in it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psd_peak_hz: Option<f64>,
    /// Band `[f_lo, f_hi]` (Hz) searched for `psd_peak_hz`.
    pub psd_peak_band_hz: [f64; 2],
    /// Per contact type.
    pub by_type: BTreeMap<String, TypeStats>,
    /// Dimensionless values.
    pub dimensionless: Dimensionless,
    /// Per contact surface: each flat bar of a pair or lattice, in the
    /// case's order, or the single surface of a drilled hole. Their mean
    /// forces, work rates and friction powers add up to the support's.
    pub bars: Vec<BarSummary>,
}

/// Results of one contact surface of a support (a flat bar, or the
/// surface of a drilled hole), named as the support-level statistics.
#[derive(Debug, Clone, Serialize)]
pub struct BarSummary {
    /// Index of the bar in the support (0-based, the case's order).
    pub bar: usize,
    /// Outward normal angle from +y toward +z (deg); absent for a drilled
    /// hole, whose normal follows the tube.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal_angle_deg: Option<f64>,
    /// Radial clearance of this surface (m).
    pub clearance_m: f64,
    /// This clearance over the support's `d_rsi`.
    pub clearance_over_d_rsi: f64,
    /// Totals of this surface.
    #[serde(flatten)]
    pub total: TypeStats,
    /// Per contact type.
    pub by_type: BTreeMap<String, TypeStats>,
    /// Dimensionless values (same normalisations as the support's).
    pub dimensionless: Dimensionless,
}

/// Welch PSD of the support displacements.
#[derive(Debug, Clone, Default)]
pub struct PsdTable {
    /// Frequencies (Hz).
    pub frequency_hz: Vec<f64>,
    /// Per support: lift and drag PSD (m^2/Hz).
    pub supports: Vec<[Vec<f64>; 2]>,
}

/// Everything a run produces.
#[derive(Debug, Clone, Serialize)]
pub struct SimulationResult {
    /// Solver figures.
    pub solver: SolverSummary,
    /// Energy balance.
    pub energy: EnergySummary,
    /// Forcing facts.
    pub forcing: ForcingSummary,
    /// The linear support-inactive run.
    pub linear_support_inactive: LinearRun,
    /// Per support.
    pub supports: Vec<SupportSummary>,
    /// Warnings.
    pub warnings: Vec<String>,
    /// PSD of the support displacements (written separately).
    #[serde(skip)]
    pub psd: PsdTable,
}

/// An angle back in degrees from the radians of the case, rounded to 1e-9
/// degree so that the degrees the case gave come back as written (30, not
/// 29.999999999999996).
fn round_degrees(deg: f64) -> f64 {
    (deg * 1e9).round() / 1e9
}

/// Smallest clearance of a support.
pub fn support_clearance(g: &SupportGeometry) -> f64 {
    match g {
        SupportGeometry::DrilledHole { clearance_m } => *clearance_m,
        SupportGeometry::Bars(b) => b.iter().map(|b| b.clearance_m).fold(f64::INFINITY, f64::min),
    }
}

pub(super) fn summarise(
    case: &Case,
    prep: &Prepared,
    forcing: &ForcingRecords,
    linear: LinearRun,
    nl: NonlinearOutcome,
    memory: MemoryEstimate,
) -> Result<SimulationResult, SimulationError> {
    let analysed = prep.n_steps - prep.first_analysed_step;
    let t = analysed.max(1) as f64 * prep.dt_s;
    let (w_tur, w_src) = match forcing.w_tur_w {
        Some(w) => (w, "eq30"),
        None => (linear.input_power_w.unwrap_or(0.0), "linear_run"),
    };
    let f_tur_l = forcing.f_tur_n_per_m * case.tube.length_m();
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    let mut psd = PsdTable::default();
    let mut supports = Vec::new();
    let mut band_warning = None;
    for (i, (s, acc)) in case.supports.iter().zip(&nl.acc).enumerate() {
        let total = acc.total.finish(t, false);
        let finite = matches!(s.model, ContactModel::FiniteWidth { .. });
        let types: &[ContactType] = if finite {
            &[ContactType::Segment, ContactType::Edge]
        } else {
            &[ContactType::Point]
        };
        let split = |by: &[ForceAccumulator; 3]| {
            let mut by_type = BTreeMap::new();
            let mut dim_types = BTreeMap::new();
            for &ty in types {
                let ts = by[ty.index()].finish(t, ty == ContactType::Segment);
                dim_types.insert(
                    ty.as_str().to_string(),
                    DimensionlessType {
                        rms_impact_force: ratio(ts.rms_impact_force_n, f_tur_l),
                        normal_work_rate: ratio(ts.normal_work_rate_w, w_tur),
                        contact_pressure: ts.rms_contact_pressure_n_per_m.map(|p| ratio(p, forcing.f_tur_n_per_m)),
                    },
                );
                by_type.insert(ty.as_str().to_string(), ts);
            }
            (by_type, dim_types)
        };
        let (by_type, dim_types) = split(&acc.by_type);
        let d_rsi = linear.rms_displacement_m[i].resultant;
        let clearance = support_clearance(&s.geometry);
        let width_over_diameter = match s.model {
            ContactModel::FiniteWidth { width_m, .. } => Some(width_m / case.tube.section.outer_diameter_m),
            ContactModel::Point => None,
        };
        let surfaces: Vec<(Option<f64>, f64)> = match &s.geometry {
            SupportGeometry::DrilledHole { clearance_m } => vec![(None, *clearance_m)],
            SupportGeometry::Bars(b) => b
                .iter()
                .map(|b| (Some(round_degrees(b.normal_angle_rad.to_degrees())), b.clearance_m))
                .collect(),
        };
        let empty = BarAccumulator::default();
        let bars = surfaces
            .iter()
            .enumerate()
            .map(|(k, &(angle, c))| {
                let b = acc.bars.get(k).unwrap_or(&empty);
                let bt = b.total.finish(t, false);
                let (by_type, dim_types) = split(&b.by_type);
                let seg_p = by_type
                    .get("segment")
                    .and_then(|t: &TypeStats| t.rms_contact_pressure_n_per_m);
                BarSummary {
                    bar: k,
                    normal_angle_deg: angle,
                    clearance_m: c,
                    clearance_over_d_rsi: ratio(c, d_rsi),
                    dimensionless: Dimensionless {
                        clearance: ratio(c, d_rsi),
                        rms_impact_force: ratio(bt.rms_impact_force_n, f_tur_l),
                        normal_work_rate: ratio(bt.normal_work_rate_w, w_tur),
                        contact_pressure: seg_p.map(|p| ratio(p, forcing.f_tur_n_per_m)),
                        width_over_diameter,
                        by_type: dim_types,
                    },
                    total: bt,
                    by_type,
                }
            })
            .collect();
        let disp = acc.displacement();
        // PSD of the support displacement
        let [(freq, py), (_, pz)] = acc.psd();
        let (f_lo, f_hi) = prep.psd_peak_band_hz;
        let peak = excitation::psd_peak_frequency(&freq, &py, f_lo, f_hi);
        if peak.is_none() && i == 0 {
            band_warning = Some(format!(
                "no frequency of the support displacement PSD (0 to {:.1} Hz, step {:.3} Hz) lies in the psd_peak_hz band [{f_lo}, {f_hi}] Hz: no psd_peak_hz; set solver.psd_peak_band_hz",
                freq.last().copied().unwrap_or(0.0),
                freq.get(1).copied().unwrap_or(0.0)
            ));
        }
        if psd.frequency_hz.is_empty() {
            psd.frequency_hz = freq;
        }
        psd.supports.push([py, pz]);
        let seg_p = by_type
            .get("segment")
            .and_then(|t: &TypeStats| t.rms_contact_pressure_n_per_m);
        supports.push(SupportSummary {
            name: s.name.clone(),
            node: s.node,
            x_m: case.tube.node_x_m[s.node],
            model: if finite { "finite_width" } else { "point" },
            clearance_m: clearance,
            d_rsi_m: d_rsi,
            d_rsi_fluctuating_m: linear.std_displacement_m[i].resultant,
            clearance_over_d_rsi: ratio(clearance, d_rsi),
            dimensionless: Dimensionless {
                clearance: ratio(clearance, d_rsi),
                rms_impact_force: ratio(total.rms_impact_force_n, f_tur_l),
                normal_work_rate: ratio(total.normal_work_rate_w, w_tur),
                contact_pressure: seg_p.map(|p| ratio(p, forcing.f_tur_n_per_m)),
                width_over_diameter,
                by_type: dim_types,
            },
            bars,
            total,
            rms_displacement_m: disp.rms(),
            std_displacement_m: disp.std(),
            mean_displacement_m: disp.mean(),
            psd_peak_hz: peak,
            psd_peak_band_hz: [f_lo, f_hi],
            by_type,
        });
    }
    let mut warnings = prep.warnings.clone();
    warnings.extend(band_warning);
    if !nl.static_start.converged {
        warnings.push(format!(
            "the static equilibrium of the tube on its supports was not found ({} Newton iterations, \
             relative force residual {:.2e}): the nonlinear run started from the free tube's static \
             deflection, inside a support, and its transient begins with the release of that penetration \
             (docs/theory.md §3)",
            nl.static_start.iterations, nl.static_start.relative_residual
        ));
    }
    // passivity: contact and friction can only take energy out of the tube
    // (beyond 1 % of the input, or, where that is smaller, beyond what the
    // force tolerance leaves of the contact's energy terms over the record:
    // with no fluctuating force the contact dissipation is a difference of
    // stored energies and work that are accurate to eps_F, and round-off of
    // either sign)
    let input_w = nl.energy.input_power_w;
    let floor = (0.01 * input_w.abs()).max(case.solver.tolerance * nl.contact_energy_scale_j / t);
    if nl.energy.contact_dissipated_power_w < -floor {
        let edge_laws: Vec<&str> = case
            .supports
            .iter()
            .filter(|s| {
                matches!(
                    s.model,
                    ContactModel::FiniteWidth {
                        edge_contact: EdgeContact::Hwd05,
                        ..
                    }
                )
            })
            .map(|s| s.name.as_str())
            .collect();
        let cause = if edge_laws.is_empty() {
            String::new()
        } else {
            format!(
                "; supports {edge_laws:?} use edge_contact = \"hwd05\", whose switch between the edge spring and the gap stiffness is not conservative"
            )
        };
        // (a share of the input only where there is one)
        let share = if input_w != 0.0 {
            format!(
                " ({:.1} %)",
                100.0 * nl.energy.contact_dissipated_power_w / input_w.abs()
            )
        } else {
            " (no fluctuating force)".to_string()
        };
        warnings.push(format!(
            "passivity: the contact put energy into the tube: contact dissipated power {:.3e} W against an input power of {:.3e} W{share}{cause}",
            nl.energy.contact_dissipated_power_w, input_w,
        ));
    }
    for s in &supports {
        if s.total.friction_power_w < -floor {
            warnings.push(format!(
                "passivity: friction at support {:?} did net work on the tube: friction power {:.3e} W against an input power of {:.3e} W",
                s.name, s.total.friction_power_w, input_w
            ));
        }
    }
    // a support the time step took as pressed whose contact opened after
    // all (its contacts then had half the steps an impact needs): [`run`]
    // repeats the run at the impact step
    let mut rejected = Vec::new();
    if prep.time_step.rule == "accuracy" {
        for p in &prep.time_step.pressed {
            let name = &supports[p.support].name;
            let ratios: Vec<f64> = supports[p.support].bars.iter().map(|b| b.total.contact_ratio).collect();
            // the step with this support's contacts at the full steps
            let fine = prep
                .time_step
                .scales
                .iter()
                .filter(|t| t.support == Some(p.support))
                .map(|t| t.time_scale_s / timestep::STEPS_PER_CONTACT)
                .fold(prep.dt_s, f64::min);
            if let Some(w) = pressed_contact_opened(p, name, &ratios, fine) {
                rejected.push(w);
            }
        }
    }
    // forcing that the user asked for but that has no fluctuating part
    if let ForcingSource::Turbulence { lift, drag, .. } = &case.excitation.source {
        if (lift.is_some() || drag.is_some()) && forcing.f_tur_n_per_m == 0.0 {
            warnings.push(format!(
                "the fluctuating force is zero: the turbulence spectra have no power below the synthesis cut-off of {:.1} Hz (a spectrum above it, or a table of zeros); the run has the static drag only",
                prep.max_frequency_hz
            ));
        }
    }
    // linear theory far outside its range: a static deflection of a tenth
    // of the tube's length at a support
    let length = case.tube.length_m();
    for (s, m) in case.supports.iter().zip(&linear.mean_displacement_m) {
        let d = m.y.hypot(m.z);
        if d > 0.1 * length {
            warnings.push(format!(
                "the static deflection at support {:?} is {d:.3e} m, {:.0} % of the tube's length: far outside the small-deflection beam theory of the model; check the static forcing (excitation.drag_coefficient, static_drag_n_per_m, the history's mean)",
                s.name,
                100.0 * d / length
            ));
        }
    }
    // a record that is not yet stationary: the tube's stored energy still
    // changes by much of the input work (the start-up transient decays
    // with 1 / (zeta omega) of the lowest mode)
    let analysed_s = analysed as f64 * prep.dt_s;
    let input_j = nl.energy.input_power_w * analysed_s;
    if input_j > 0.0 && nl.energy.stored_energy_change_j.abs() > 0.25 * input_j {
        let decay = prep
            .basis
            .omega_rad_per_s
            .iter()
            .zip(&prep.zeta)
            .filter(|(w, z)| **w > 0.0 && **z > 0.0)
            .map(|(w, z)| 1.0 / (z * w))
            .fold(0.0, f64::max);
        let decay = if decay > 0.0 {
            format!("the slowest mode decays in {decay:.3} s")
        } else {
            "no mode is damped, so the start-up transient does not decay".to_string()
        };
        warnings.push(format!(
            "the stored energy of the tube changed by {:.3e} J over the analysed record, {:.0} % of the input work: the record is not stationary yet; lengthen solver.transient_s (now {} s; {decay}) or solver.duration_s",
            nl.energy.stored_energy_change_j,
            100.0 * nl.energy.stored_energy_change_j.abs() / input_j,
            case.solver.transient_s,
        ));
    }
    if nl.indeterminate_forces {
        warnings.push(format!(
            "the {} retained modes cannot tell the supports' contact DOFs apart (their shape rows are linearly dependent, e.g. a bending slope that follows the displacement): the force solve converged on the tube's motion, and the split of sticking friction forces between contacts is indeterminate (their power, zero, and every sliding force are not); retain more modes",
            prep.basis.n_modes()
        ));
    }
    Ok(SimulationResult {
        solver: SolverSummary {
            dt_s: prep.dt_s,
            dt_rule: prep.time_step.rule,
            dt_limited_by: prep.time_step.limit.clone(),
            dt_paper_s: prep.time_step.dt_paper_s,
            dt_accuracy_s: prep.time_step.dt_accuracy_s,
            steps: nl.stats.steps,
            modes: prep.basis.n_modes(),
            mean_iterations: nl.stats.mean_iterations(),
            max_iterations: nl.stats.max_iterations,
            capped_steps: nl.stats.capped_steps,
            newton_steps: nl.stats.newton_steps,
            newton_iterations: nl.stats.newton_iterations,
            indeterminate_forces: nl.indeterminate_forces,
            max_coulomb_sweeps: nl.max_coulomb_sweeps,
            impact_max_duration_s: prep.impact_max_duration_s,
            memory_estimate_bytes: memory.total_bytes(),
            pressed_step_rejected: (!rejected.is_empty()).then(|| rejected.join("; ")),
            static_start_iterations: nl.static_start.iterations,
            wall_s: 0.0,
        },
        energy: nl.energy,
        forcing: ForcingSummary {
            f_tur_n_per_m: forcing.f_tur_n_per_m,
            w_tur_w: w_tur,
            w_tur_source: w_src,
            max_frequency_hz: prep.max_frequency_hz,
            parseval_relative_error: forcing.parseval_relative_error(),
        },
        linear_support_inactive: linear,
        supports,
        warnings,
        psd,
    })
}

/// Welch segment length: a power of two near one second of record, at most
/// a quarter of the record (so that several segments are averaged).
pub(super) fn welch_segment(len: usize, dt: f64) -> usize {
    let target = (1.0 / dt).min(len as f64 / 4.0).max(16.0);
    let mut n = 16usize;
    while (n * 2) as f64 <= target {
        n *= 2;
    }
    n.min(len.max(2))
}
