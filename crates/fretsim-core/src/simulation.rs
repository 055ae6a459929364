//! The driver: from a validated [`Case`] to a [`SimulationResult`].
//!
//! Steps of a run:
//! 1. unconstrained modes (supports inactive), damping, time step;
//! 2. forcing records per unit length (lift y, drag z) at every step,
//!    synthesised (lift stream 1, drag stream 2 of the case seed) or
//!    interpolated from a measured history; modal forces
//!    `Q_i(t) = g_y,i f_y(t) + g_z,i f_z(t)` with `g = Phi^T b` and `b` the
//!    consistent load vector of a unit line load over the forced span;
//! 3. the linear run with supports inactive under the same forcing, giving
//!    `d_rsi` at each support (the normalising displacement of HWD05 Sect. 3:
//!    the r.m.s. resultant displacement `sqrt(mean(u_y^2 + u_z^2))`, mean
//!    included), which also resolves the clearances given in units of
//!    `d_rsi` ([`resolve_clearances`]);
//! 4. the nonlinear run with the supports, statistics accumulated while
//!    stepping, observers called at the output stride.
//!
//! With two threads allowed, the lift and drag records of step 2 are
//! synthesised at the same time, and steps 3 and 4 run side by side; the
//! numbers do not depend on the thread count. A case with a clearance in
//! units of `d_rsi` runs step 3 before step 4, which needs the clearance.

use crate::case::{
    Case, ContactModel, Damping, EdgeContact, FlexuralCount, ForcingSource, InitialState, Spectrum, SupportGeometry,
};
use crate::contact::{ContactType, SupportContact};
use crate::excitation::{self, ExcitationError};
use crate::integrator::{Integrator, IterationStats, LinearModal, ModalSystem, State};
use crate::memory::MemoryEstimate;
use crate::modal::{self, ModalBasis, ModalError, Plane};
use crate::statics::{supported_static_deflection, StaticEquilibrium};
use crate::stats::{BarAccumulator, DisplacementSums, EpisodeLimit, ForceAccumulator, SupportAccumulator, TypeStats};
pub use crate::stats::{Rms3, Yz};
use crate::timestep::{self, TimeScale, TimeStepChoice};
use crate::tube::{dof_index, Dof, NodeConstraint};
use serde::Serialize;
use std::collections::BTreeMap;

/// Errors of a simulation.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    /// Modal analysis failed.
    #[error("modal analysis: {0}")]
    Modal(#[from] ModalError),
    /// Forcing synthesis failed.
    #[error("forcing: {0}")]
    Excitation(#[from] ExcitationError),
    /// A setting is inconsistent with the modal basis.
    #[error("{field}: {message}")]
    Setting {
        /// Field path.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The run would need more memory than allowed.
    #[error("{0}")]
    Memory(String),
    /// A non-finite number appeared in the response.
    #[error(
        "the response became non-finite at t = {time_s} s (step {step}); reduce dt_s or check the contact stiffness"
    )]
    NonFinite {
        /// Time (s).
        time_s: f64,
        /// Step.
        step: u64,
    },
    /// A step's contact force solve did not converge, even with the Newton
    /// fallback.
    #[error(
        "the contact force solve did not converge to eps_F = {tolerance:e} at t = {time_s} s (support {support:?}, largest residual), neither by the pseudo-force iteration nor by the Newton fallback; reduce solver.dt_s or loosen solver.tolerance"
    )]
    ForceSolve {
        /// Time (s).
        time_s: f64,
        /// Support name.
        support: String,
        /// The tolerance eps_F.
        tolerance: f64,
    },
}

/// Receives the state at the output stride and progress reports.
pub trait Observer {
    /// Called at step 0 and every `output_stride` steps (when > 0).
    fn on_output(&mut self, _view: &StepView<'_>) {}
    /// Called about 200 times per run with the fraction done (of the
    /// nonlinear run, from 0 at its start).
    fn on_progress(&mut self, _fraction: f64) {}
    /// Called as each phase of a run begins: [`PHASE_MODES`],
    /// [`PHASE_FORCING`], [`PHASE_LINEAR`] (when the linear run goes
    /// first), [`PHASE_RUN`] (the stepping, whose progress follows).
    fn on_phase(&mut self, _phase: &str) {}
}

/// Phase of a run: the modal analysis (and the time step).
pub const PHASE_MODES: &str = "modal analysis";
/// Phase of a run: the forcing synthesis.
pub const PHASE_FORCING: &str = "forcing synthesis";
/// Phase of a run: the linear support-inactive run ahead of the nonlinear
/// one (clearances in units of d_rsi).
pub const PHASE_LINEAR: &str = "linear support-inactive run";
/// Phase of a run: the stepping of the nonlinear run.
pub const PHASE_RUN: &str = "run";

/// An observer that does nothing.
pub struct NoObserver;
impl Observer for NoObserver {}

/// What an observer sees of one step.
pub struct StepView<'a> {
    /// Step index.
    pub step: u64,
    /// Time (s).
    pub time_s: f64,
    /// The supports, with their last slot outputs.
    pub supports: &'a [SupportContact],
    /// Contact DOF displacements, concatenated over the supports.
    pub u_c: &'a [f64],
    /// Offset of each support's DOFs in `u_c`.
    pub offsets: &'a [usize],
}

/// Run options.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Threads allowed (1: everything on the calling thread).
    pub threads: usize,
    /// A run whose estimated peak memory ([`crate::memory`]) exceeds this
    /// (bytes) is refused before it allocates.
    pub memory_limit_bytes: u64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            threads: 1,
            memory_limit_bytes: crate::memory::DEFAULT_LIMIT_BYTES,
        }
    }
}

/// The model ready to integrate.
pub struct Prepared {
    /// Unconstrained modal basis, modes grouped by plane (y, z, axial,
    /// torsion), ascending frequency within each.
    pub basis: ModalBasis,
    /// Damping ratio per mode.
    pub zeta: Vec<f64>,
    /// Time step (s).
    pub dt_s: f64,
    /// How the time step was chosen, with the time scales of the case.
    pub time_step: TimeStepChoice,
    /// Number of steps.
    pub n_steps: usize,
    /// First analysed step (end of the transient).
    pub first_analysed_step: usize,
    /// Modal participation of a unit lift line load over the span.
    pub g_lift: Vec<f64>,
    /// Modal participation of a unit drag line load over the span.
    pub g_drag: Vec<f64>,
    /// Joint acceptances of the forced span.
    pub joint_acceptances: Vec<f64>,
    /// Highest synthesised frequency (Hz), for turbulence forcing.
    pub max_frequency_hz: f64,
    /// Mean lift and drag force per unit length (N/m): the static part of the
    /// forcing, from which the runs start in static equilibrium.
    pub mean_force_n_per_m: [f64; 2],
    /// Band `(f_lo, f_hi)` (Hz) of the `psd_peak_hz` search: the case's
    /// `solver.psd_peak_band_hz`, or from the lowest to the highest retained
    /// flexural mode frequency (zero-frequency modes left out).
    pub psd_peak_band_hz: (f64, f64),
    /// The longest contact episode (s, exclusive) counted as an impact in
    /// the split of the work rate ([`crate::stats`]): the case's
    /// `solver.impact_max_duration_s`, or half the period of the lowest
    /// flexural mode with supports inactive.
    pub impact_max_duration_s: f64,
    /// Warnings for the user.
    pub warnings: Vec<String>,
}

/// Modal basis and modal quantities for `fretsim modes`.
pub fn modes_of(case: &Case, supports_as: Option<NodeConstraint>) -> Result<(ModalBasis, Vec<f64>), SimulationError> {
    let extra: Vec<(usize, NodeConstraint)> = match supports_as {
        Some(c) => case.supports.iter().map(|s| (s.node, c)).collect(),
        None => Vec::new(),
    };
    let basis = modal::unconstrained_modes(&case.tube, &extra, &case.modes)?;
    let ja = modal::joint_acceptances(&case.tube, &basis, case.excitation.span_m);
    Ok((basis, ja))
}

fn plane_rank(p: Plane) -> u8 {
    match p {
        Plane::Y => 0,
        Plane::Z => 1,
        Plane::Axial => 2,
        Plane::Torsion => 3,
        Plane::Mixed => 4,
    }
}

/// Reorder the modes by plane (stable: ascending frequency within a plane).
fn group_by_plane(basis: ModalBasis, ja: Vec<f64>, zeta: Vec<f64>) -> (ModalBasis, Vec<f64>, Vec<f64>) {
    let mut perm: Vec<usize> = (0..basis.n_modes()).collect();
    perm.sort_by_key(|&i| plane_rank(basis.planes[i]));
    let pick = |v: &[f64]| perm.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let shapes = nalgebra::DMatrix::from_fn(basis.shapes.nrows(), perm.len(), |r, c| basis.shapes[(r, perm[c])]);
    let b = ModalBasis {
        frequencies_hz: pick(&basis.frequencies_hz),
        omega_rad_per_s: pick(&basis.omega_rad_per_s),
        planes: perm.iter().map(|&i| basis.planes[i]).collect(),
        shapes,
        ..basis
    };
    (b, pick(&ja), pick(&zeta))
}

/// Modal basis, damping, time step and forcing participation.
pub fn prepare(case: &Case) -> Result<Prepared, SimulationError> {
    prepare_with(case, true)
}

/// [`prepare`], with the coarser step of pressed supports allowed or not
/// ([`timestep::choose`]).
fn prepare_with(case: &Case, pressed_step: bool) -> Result<Prepared, SimulationError> {
    let mut warnings = Vec::new();
    let (basis, joint_acceptances) = modes_of(case, None)?;
    let nm = basis.n_modes();
    let zeta = match &case.damping {
        Damping::Uniform(z) => vec![*z; nm],
        Damping::PerMode(v) => {
            if v.len() != nm {
                return Err(SimulationError::Setting {
                    field: "modes.damping_ratios".into(),
                    message: format!("{} values given for {} retained modes", v.len(), nm),
                });
            }
            v.clone()
        }
    };
    // Integrate with the modes grouped by plane (y, z, axial, torsion, in
    // ascending frequency within each): the shape of a contact DOF is then
    // non-zero over one contiguous range of modes only, which the
    // integrator exploits. The order is internal; reports use frequencies.
    let (basis, joint_acceptances, zeta) = group_by_plane(basis, joint_acceptances, zeta);
    let span = case.excitation.span_m;
    let g_lift = modal::modal_participation(
        &basis,
        &crate::beam::line_load_vector(&case.tube, span.0, span.1, Dof::Uy),
    );
    let g_drag = modal::modal_participation(
        &basis,
        &crate::beam::line_load_vector(&case.tube, span.0, span.1, Dof::Uz),
    );
    let time_step = timestep::choose(case, &basis, &g_lift, &g_drag, &zeta, pressed_step);
    let dt_s = time_step.dt_s;
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(SimulationError::Setting {
            field: "solver.dt_s".into(),
            message: "no time step follows from the case (no mode with a frequency, no contact); give solver.dt_s"
                .into(),
        });
    }
    if time_step.rule != "accuracy" && dt_s > time_step.dt_accuracy_s * (1.0 + 1e-9) {
        let why = time_step
            .accuracy_limit
            .as_ref()
            .map(ToString::to_string)
            .unwrap_or_default();
        let what = if time_step.rule == "explicit" {
            format!("solver.dt_s = {dt_s:e} s")
        } else {
            format!("the paper's time step {dt_s:e} s")
        };
        warnings.push(format!(
            "{what} is larger than the accuracy rule's {:e} s ({why}): contacts are under-resolved and the force solve may struggle",
            time_step.dt_accuracy_s
        ));
    }
    let n_steps = (case.solver.duration_s / dt_s).round().max(1.0) as usize;
    let first_analysed_step = ((case.solver.transient_s / dt_s).round() as usize).min(n_steps.saturating_sub(1));
    let f_top = basis
        .frequencies_hz
        .iter()
        .zip(&basis.planes)
        .filter(|(_, p)| matches!(p, Plane::Y | Plane::Z))
        .map(|(f, _)| *f)
        .fold(0.0, f64::max);
    let nyquist = 0.5 / dt_s;
    let max_frequency_hz = match &case.excitation.source {
        ForcingSource::Turbulence { max_frequency_hz, .. } => {
            let f = max_frequency_hz.unwrap_or(1.5 * f_top.max(basis.frequencies_hz.last().copied().unwrap_or(0.0)));
            if f > nyquist {
                if max_frequency_hz.is_some() {
                    warnings.push(format!("excitation.max_frequency_hz = {f} Hz is above the Nyquist frequency of the time step ({nyquist} Hz): capped"));
                }
                nyquist
            } else {
                f
            }
        }
        ForcingSource::History(_) => nyquist,
    };
    let psd_peak_band_hz = match case.solver.psd_peak_band_hz {
        Some((lo, hi)) => {
            if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
                return Err(SimulationError::Setting {
                    field: "solver.psd_peak_band_hz".into(),
                    message: format!("[{lo}, {hi}] must be [f_lo, f_hi] with 0 <= f_lo < f_hi, finite"),
                });
            }
            (lo, hi)
        }
        None => flexural_band(&basis),
    };
    let impact_max_duration_s = match case.solver.impact_max_duration_s {
        Some(x) => {
            if !(x.is_finite() && x > 0.0) {
                return Err(SimulationError::Setting {
                    field: "solver.impact_max_duration_s".into(),
                    message: format!("{x} must be finite and > 0 (s)"),
                });
            }
            x
        }
        None => default_impact_max_duration_s(&basis, case.solver.duration_s),
    };
    if matches!(
        case.modes.flexural,
        FlexuralCount::PerPlane(0) | FlexuralCount::Total(0)
    ) && case.modes.axial + case.modes.torsion == 0
    {
        return Err(SimulationError::Setting {
            field: "modes".into(),
            message: "no mode retained".into(),
        });
    }
    Ok(Prepared {
        basis,
        zeta,
        dt_s,
        time_step,
        n_steps,
        first_analysed_step,
        g_lift,
        g_drag,
        joint_acceptances,
        max_frequency_hz,
        mean_force_n_per_m: mean_force(case),
        psd_peak_band_hz,
        impact_max_duration_s,
        warnings,
    })
}

/// The default impact limit of the work-rate split (s): half the period of
/// the lowest flexural mode with supports inactive (a contact that lasts
/// more than half a vibration cycle of the tube is rubbing, not bouncing);
/// without a flexural mode of non-zero frequency, half the period of the
/// lowest mode of non-zero frequency; without any, the whole duration.
pub fn default_impact_max_duration_s(basis: &ModalBasis, duration_s: f64) -> f64 {
    let (f_flex, _) = flexural_band(basis);
    let f = if f_flex > 0.0 {
        f_flex
    } else {
        basis
            .frequencies_hz
            .iter()
            .copied()
            .filter(|f| *f > 0.0)
            .fold(f64::INFINITY, f64::min)
    };
    if f.is_finite() {
        0.5 / f
    } else {
        duration_s
    }
}

/// From the lowest to the highest frequency of the retained flexural modes
/// (Hz), rigid-body (zero-frequency) modes left out; `(0, 0)` without any.
/// The upper end is at least five times the lowest, so that with a single
/// mode per plane the band is not one frequency and still holds the first
/// support-active mode (a cantilever pinned at its tip: 4.4 times its
/// first free mode, 3.9266^2 / 1.8751^2).
fn flexural_band(basis: &ModalBasis) -> (f64, f64) {
    let f: Vec<f64> = basis
        .frequencies_hz
        .iter()
        .zip(&basis.planes)
        .filter(|(f, p)| matches!(p, Plane::Y | Plane::Z) && **f > 0.0)
        .map(|(f, _)| *f)
        .collect();
    let lo = f.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = f.iter().copied().fold(0.0, f64::max);
    if lo.is_finite() {
        (lo, hi.max(5.0 * lo))
    } else {
        (0.0, 0.0)
    }
}

/// Static (mean) lift and drag per unit length of the forcing (N/m).
fn mean_force(case: &Case) -> [f64; 2] {
    match &case.excitation.source {
        ForcingSource::Turbulence {
            static_drag_n_per_m, ..
        } => [0.0, *static_drag_n_per_m],
        ForcingSource::History(h) => {
            let mean = |v: &[f64]| {
                if v.is_empty() {
                    0.0
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            };
            [mean(&h.fy_n_per_m), mean(&h.fz_n_per_m)]
        }
    }
}

use crate::forcing::{BlockStore, Record, Synthesis};
pub use crate::forcing::{ForcingCursor, ForcingRecords};

/// Build the forcing records for `n_steps + 1` instants.
pub fn forcing_records<'a>(case: &'a Case, prep: &Prepared) -> Result<ForcingRecords<'a>, SimulationError> {
    forcing_records_with(case, prep, 1)
}

/// One synthesised record of `n` samples: the record, its target variance
/// and the relative Parseval error of what was synthesised up front (0 for
/// an absent spectrum). A record that fits in one synthesis block is
/// synthesised whole; a longer one gets its block 0 now, the others as the
/// runs read them.
#[allow(clippy::too_many_arguments)]
fn synthesised(
    plan: &excitation::SynthesisPlan,
    spectrum: &Option<Spectrum>,
    case: &Case,
    n: usize,
    dt: f64,
    fmax: f64,
    stream: u64,
) -> Result<(Record, f64, f64), SimulationError> {
    match spectrum {
        None => Ok((Record::Zero, 0.0, 0.0)),
        Some(sp) => {
            // synthesise a record of a fast FFT length (2^a 3^b 5^c 7^d) and
            // keep the first n samples; Parseval is checked on the whole
            // synthesised record (on each block of a blocked one)
            let synthesis = Synthesis {
                spectrum: sp.clone(),
                flow: case.excitation.flow,
                dt_s: dt,
                max_frequency_hz: fmax,
                seed: case.seed,
                stream,
                layout: excitation::BlockLayout::new(n),
                plan: plan.clone(),
            };
            let (mut samples, target, perr) = synthesis.block(0)?;
            if synthesis.layout.n_blocks == 1 {
                samples.truncate(n);
                Ok((Record::Whole(samples), target, perr))
            } else {
                Ok((
                    Record::Blocks(Box::new(BlockStore::new(synthesis, samples, perr))),
                    target,
                    perr,
                ))
            }
        }
    }
}

/// [`forcing_records`] with up to `threads` threads: with two or more,
/// lift and drag are synthesised at the same time (each stream is
/// independent of the other, so the records do not depend on it).
pub fn forcing_records_with<'a>(
    case: &'a Case,
    prep: &Prepared,
    threads: usize,
) -> Result<ForcingRecords<'a>, SimulationError> {
    let n = prep.n_steps + 1;
    let dt = prep.dt_s;
    let flow = case.excitation.flow;
    match &case.excitation.source {
        ForcingSource::Turbulence {
            lift,
            drag,
            static_drag_n_per_m,
            ..
        } => {
            let fmax = prep.max_frequency_hz;
            // lift and drag have the same length: one FFT plan, shared
            let plan = excitation::RealFftPlanner::new().plan_fft_inverse(excitation::BlockLayout::new(n).block_len);
            let (lift_r, drag_r) = if threads > 1 && lift.is_some() && drag.is_some() {
                std::thread::scope(|s| {
                    let h = s.spawn(|| synthesised(&plan, drag, case, n, dt, fmax, 2));
                    let l = synthesised(&plan, lift, case, n, dt, fmax, 1);
                    (l, h.join().expect("drag synthesis thread panicked"))
                })
            } else {
                (
                    synthesised(&plan, lift, case, n, dt, fmax, 1),
                    synthesised(&plan, drag, case, n, dt, fmax, 2),
                )
            };
            let (lift_rec, var_l, perr_l) = lift_r?;
            let (drag_rec, var_d, perr_d) = drag_r?;
            let perr = perr_l.max(perr_d);
            // W_tur, Eq. (30), one-sided per-Hz PSD: sum S(f_i) J_i^2 L/(4 m)
            let l = case.tube.length_m();
            let m = case.tube.mass_per_length_kg_per_m;
            let mut w = 0.0;
            for i in 0..prep.basis.n_modes() {
                let f = prep.basis.frequencies_hz[i];
                if f > fmax {
                    continue;
                }
                let s = match prep.basis.planes[i] {
                    Plane::Y => lift.as_ref().map(|s| s.psd(f, &flow)),
                    Plane::Z => drag.as_ref().map(|s| s.psd(f, &flow)),
                    _ => None,
                };
                if let Some(s) = s {
                    let j = prep.joint_acceptances[i];
                    w += s * j * j * l / (4.0 * m);
                }
            }
            Ok(ForcingRecords {
                lift: lift_rec,
                drag: drag_rec,
                static_drag_n_per_m: *static_drag_n_per_m,
                history: None,
                dt_s: dt,
                parseval_relative_error: perr,
                f_tur_n_per_m: (var_l + var_d).sqrt(),
                w_tur_w: Some(w),
            })
        }
        ForcingSource::History(h) => {
            let mut records = ForcingRecords {
                lift: Record::Zero,
                drag: Record::Zero,
                static_drag_n_per_m: 0.0,
                history: Some(h),
                dt_s: dt,
                parseval_relative_error: 0.0,
                f_tur_n_per_m: 0.0,
                w_tur_w: None,
            };
            // the variance of the interpolated records, mean first
            let mut c = records.cursor();
            let mut sum = [0.0; 2];
            for k in 0..n {
                let f = c.loads(k);
                sum[0] += f[0];
                sum[1] += f[1];
            }
            let mean = [sum[0] / n as f64, sum[1] / n as f64];
            let mut c = records.cursor();
            let mut var = [0.0; 2];
            for k in 0..n {
                let f = c.loads(k);
                var[0] += (f[0] - mean[0]).powi(2);
                var[1] += (f[1] - mean[1]).powi(2);
            }
            records.f_tur_n_per_m = (var[0] / n as f64 + var[1] / n as f64).sqrt();
            Ok(records)
        }
    }
}

/// Result of the linear support-inactive run, per support node over the
/// analysed record; per direction `rms^2 = mean^2 + std^2`.
#[derive(Debug, Clone, Serialize)]
pub struct LinearRun {
    /// r.m.s. displacement with the mean included (m); the resultant
    /// `sqrt(mean(u_y^2 + u_z^2))` is HWD05's `d_rsi`.
    pub rms_displacement_m: Vec<Rms3>,
    /// Standard deviation of the displacement (mean removed) (m); the
    /// resultant `sqrt(var_y + var_z)` is the fluctuating part of `d_rsi`.
    pub std_displacement_m: Vec<Rms3>,
    /// Mean displacement (m): the static deflection under the mean forcing
    /// (the static drag).
    pub mean_displacement_m: Vec<Yz>,
    /// Mean input power over the analysed record (W); tracked for a
    /// measured force history only (it is then W_tur).
    #[serde(rename = "input_power_W", skip_serializing_if = "Option::is_none")]
    pub input_power_w: Option<f64>,
    /// Mean power dissipated by modal damping (W), with `input_power_w`.
    #[serde(rename = "dissipated_power_W", skip_serializing_if = "Option::is_none")]
    pub dissipated_power_w: Option<f64>,
}

impl LinearRun {
    /// `d_rsi` of each support (m): the r.m.s. resultant displacement, mean
    /// included.
    pub fn d_rsi_m(&self) -> Vec<f64> {
        self.rms_displacement_m.iter().map(|r| r.resultant).collect()
    }
}

fn modal_system(prep: &Prepared, dofs: &[usize]) -> ModalSystem {
    let basis = &prep.basis;
    let nm = basis.n_modes();
    let mut contact_shapes = vec![0.0; dofs.len() * nm];
    for (c, &d) in dofs.iter().enumerate() {
        for i in 0..nm {
            contact_shapes[c * nm + i] = basis.shapes[(d, i)];
        }
    }
    ModalSystem {
        omega: basis.omega_rad_per_s.clone(),
        zeta: prep.zeta.clone(),
        contact_shapes,
        n_contact_dofs: dofs.len(),
        load_patterns: vec![prep.g_lift.clone(), prep.g_drag.clone()],
    }
}

/// Initial modal displacements: the static deflection of the free tube
/// under the mean forcing (the static drag), `q_i = Q_mean,i / omega_i^2`
/// for the elastic modes. Starting there avoids a free decay of the static
/// deflection polluting the statistics when the transient is short.
fn static_start(case: &Case, prep: &Prepared) -> Vec<f64> {
    if case.solver.initial_state == InitialState::Rest {
        return vec![0.0; prep.basis.n_modes()];
    }
    (0..prep.basis.n_modes())
        .map(|i| {
            let w = prep.basis.omega_rad_per_s[i];
            if w > 0.0 {
                (prep.g_lift[i] * prep.mean_force_n_per_m[0] + prep.g_drag[i] * prep.mean_force_n_per_m[1]) / (w * w)
            } else {
                0.0
            }
        })
        .collect()
}

/// The modes and forcing of the linear support-inactive run, observing `uy`
/// and `uz` at each support node.
fn linear_system(case: &Case, prep: &Prepared) -> ModalSystem {
    let dofs: Vec<usize> = case
        .supports
        .iter()
        .flat_map(|s| [dof_index(s.node, Dof::Uy), dof_index(s.node, Dof::Uz)])
        .collect();
    modal_system(prep, &dofs)
}

/// Sums of the observed support displacements of the linear run.
struct LinearStats {
    /// Per support.
    sums: Vec<DisplacementSums>,
    count: u64,
    first_analysed: usize,
}

impl LinearStats {
    /// Accumulate the observed `[y, z]` per support at step `k`.
    #[inline]
    fn observe(&mut self, k: usize, u: &[f64]) {
        if k > self.first_analysed {
            self.count += 1;
            for (s, u) in self.sums.iter_mut().zip(u.chunks_exact(2)) {
                s.add(u[0], u[1]);
            }
        }
    }
}

/// Statistics of the linear support-inactive tube, stepped by its own
/// [`LinearModal`] (alone, or beside the nonlinear run when its energy is
/// needed) or as the companion of the nonlinear integrator (`lin` is then
/// `None`); the numbers are the same.
struct LinearTracker<'f> {
    lin: Option<(LinearModal, ForcingCursor<'f>)>,
    stats: LinearStats,
}

impl<'f> LinearTracker<'f> {
    fn new(case: &Case, prep: &Prepared, forcing: &'f ForcingRecords<'f>, track_energy: bool) -> Self {
        let nm = prep.basis.n_modes();
        let mut cursor = forcing.cursor();
        let mut lin = LinearModal::new(
            &linear_system(case, prep),
            prep.dt_s,
            &static_start(case, prep),
            &vec![0.0; nm],
            &cursor.loads(0),
        );
        // the linear run's input power serves only as W_tur for a measured
        // history (and its check); spare the work otherwise
        lin.track_energy = track_energy;
        lin.set_static_loads(&prep.mean_force_n_per_m);
        LinearTracker {
            lin: Some((lin, cursor)),
            ..Self::companion(case, prep)
        }
    }

    /// A tracker fed by the companion of the nonlinear integrator.
    fn companion(case: &Case, prep: &Prepared) -> Self {
        LinearTracker {
            lin: None,
            stats: LinearStats {
                sums: vec![DisplacementSums::default(); case.supports.len()],
                count: 0,
                first_analysed: prep.first_analysed_step,
            },
        }
    }

    /// Accumulate the companion's observations at step `k`.
    #[inline]
    fn observe(&mut self, k: usize, u: &[f64]) {
        self.stats.observe(k, u);
    }

    /// Step its own linear system to step `k` and observe it.
    #[inline]
    fn step(&mut self, k: usize) {
        let Some((lin, cursor)) = self.lin.as_mut() else { return };
        lin.step(&cursor.loads(k));
        if k == self.stats.first_analysed {
            lin.energy = Default::default();
        }
        self.stats.observe(k, lin.observed());
    }

    fn finish(self, dt: f64) -> LinearRun {
        let st = &self.stats;
        let n = st.count.max(1) as f64;
        let t = n * dt;
        let tracked = self.lin.as_ref().map(|(l, _)| l).filter(|l| l.track_energy);
        LinearRun {
            rms_displacement_m: st.sums.iter().map(DisplacementSums::rms).collect(),
            std_displacement_m: st.sums.iter().map(DisplacementSums::std).collect(),
            mean_displacement_m: st.sums.iter().map(DisplacementSums::mean).collect(),
            input_power_w: tracked.map(|l| l.energy.input_j / t),
            dissipated_power_w: tracked.map(|l| l.energy.modal_damping_j / t),
        }
    }
}

/// The linear run tracks its energy only when its input power is needed:
/// as W_tur of a measured force history.
fn linear_energy(case: &Case) -> bool {
    matches!(case.excitation.source, ForcingSource::History(_))
}

/// The linear run with supports inactive: displacement statistics at the
/// support nodes over the analysed record.
pub fn linear_run(case: &Case, prep: &Prepared, forcing: &ForcingRecords) -> LinearRun {
    let mut lin = LinearTracker::new(case, prep, forcing, linear_energy(case));
    for k in 1..=prep.n_steps {
        lin.step(k);
    }
    lin.finish(prep.dt_s)
}

/// Whether some clearance of the case is given in units of `d_rsi`
/// ([`Support::clearance_over_d_rsi`](crate::case::Support::clearance_over_d_rsi)).
/// Checks that each support's list has one entry per clearance (or none).
pub fn has_clearance_ratios(case: &Case) -> Result<bool, SimulationError> {
    let mut any = false;
    for (i, s) in case.supports.iter().enumerate() {
        let r = &s.clearance_over_d_rsi;
        let n = s.geometry.clearance_m().len();
        if !r.is_empty() && r.len() != n {
            return Err(SimulationError::Setting {
                field: format!("supports[{i}].clearance_over_d_rsi"),
                message: format!(
                    "{} entries for the {n} clearance(s) of support {:?}: give one per clearance (None where it is in metres) or none",
                    r.len(),
                    s.name
                ),
            });
        }
        any |= r.iter().any(Option::is_some);
    }
    Ok(any)
}

/// Set every clearance given in units of `d_rsi` to `ratio * d_rsi_m[i]`
/// (m), `d_rsi_m[i]` the `d_rsi` of support `i` ([`LinearRun::d_rsi_m`]).
/// The ratios stay in the case, so the result is the same whenever the
/// case is resolved again with the same `d_rsi`.
pub fn apply_clearance_ratios(case: &mut Case, d_rsi_m: &[f64]) -> Result<(), SimulationError> {
    has_clearance_ratios(case)?;
    for (i, s) in case.supports.iter_mut().enumerate() {
        if !s.clearance_over_d_rsi.iter().any(Option::is_some) {
            continue;
        }
        let d = d_rsi_m.get(i).copied().unwrap_or(f64::NAN);
        if !(d.is_finite() && d > 0.0) {
            return Err(SimulationError::Setting {
                field: format!("supports[{i}].clearance_over_d_rsi"),
                message: format!(
                    "d_rsi of support {:?} is {d} m (no forcing moves its node): a clearance in units of d_rsi is undefined; give it in metres",
                    s.name
                ),
            });
        }
        for (k, r) in s.clearance_over_d_rsi.iter().enumerate() {
            if let Some(r) = r {
                s.geometry.set_clearance_m(k, r * d);
            }
        }
    }
    Ok(())
}

/// Why the pressed step of a support that the accuracy rule took as pressed
/// by its static load ([`timestep::PressedSupport`]) does not hold, when a
/// surface's contact ratio over the analysed record (`contact_ratio`, per
/// surface) says otherwise: a pressed surface out of contact at some step,
/// or a clear one touched; `fine_dt_s` is the step that resolves its
/// impacts, at which [`run`] repeats the run. `None` when the run bore the
/// classification out.
pub fn pressed_contact_opened(
    p: &timestep::PressedSupport,
    name: &str,
    contact_ratio: &[f64],
    fine_dt_s: f64,
) -> Option<String> {
    let mut wrong = Vec::new();
    for (k, (&pressed, &ratio)) in p.pressed.iter().zip(contact_ratio).enumerate() {
        if pressed && ratio < 1.0 {
            wrong.push(format!(
                "surface {k} pressed but in contact {:.4} % of the time",
                100.0 * ratio
            ));
        } else if !pressed && ratio > 0.0 {
            wrong.push(format!(
                "surface {k} clear but touched {:.4} % of the time",
                100.0 * ratio
            ));
        }
    }
    if wrong.is_empty() {
        return None;
    }
    Some(format!(
        "support {name:?} was taken as pressed by its static load (margin {:.1} sigma of the support-inactive response), with {} steps per contact time scale instead of {}; but {}: the run was repeated at the impact step, dt = {fine_dt_s:.4e} s",
        p.margin_sigma,
        timestep::STEPS_PER_PRESSED_CONTACT,
        timestep::STEPS_PER_CONTACT,
        wrong.join(", ")
    ))
}

/// Resolve the clearances given in units of `d_rsi` to metres: runs the
/// linear support-inactive tube under the case's forcing ([`prepare`],
/// [`forcing_records`], [`linear_run`]) when some clearance needs it, and
/// applies [`apply_clearance_ratios`]. Returns `d_rsi` of each support
/// (m), or `None` (nothing run) when every clearance is in metres.
/// [`run`] resolves the same way from its own linear run, to the same
/// numbers.
pub fn resolve_clearances(case: &mut Case) -> Result<Option<Vec<f64>>, SimulationError> {
    if !has_clearance_ratios(case)? {
        return Ok(None);
    }
    let prep = prepare(case)?;
    let forcing = forcing_records(case, &prep)?;
    let d_rsi = linear_run(case, &prep, &forcing).d_rsi_m();
    forcing.check()?;
    apply_clearance_ratios(case, &d_rsi)?;
    Ok(Some(d_rsi))
}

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
    /// ([`Integrator::indeterminate_forces`]).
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

/// Sampling of the PSD record: block averages giving a Nyquist frequency of
/// at least this (Hz).
const PSD_NYQUIST_HZ: f64 = 2500.0;

struct NonlinearOutcome {
    /// The static equilibrium on the supports the run started from.
    static_start: StaticEquilibrium,
    acc: Vec<SupportAccumulator>,
    max_coulomb_sweeps: usize,
    indeterminate_forces: bool,
    stats: IterationStats,
    energy: EnergySummary,
}

fn nonlinear_run(
    case: &Case,
    prep: &Prepared,
    forcing: &ForcingRecords,
    observer: &mut dyn Observer,
    mut linear: Option<&mut LinearTracker<'_>>,
) -> Result<NonlinearOutcome, SimulationError> {
    let nm = prep.basis.n_modes();
    let mut supports: Vec<SupportContact> = case
        .supports
        .iter()
        .map(|s| SupportContact::new(&case.tube, s))
        .collect();
    let mut dofs = Vec::new();
    let mut offsets = vec![0];
    for s in &supports {
        dofs.extend(s.global_dofs());
        offsets.push(dofs.len());
    }
    let sys = modal_system(prep, &dofs);
    let q0 = static_start(case, prep);
    // the nonlinear run starts at rest on its supports (crate::statics;
    // the normal forces need nothing of the integrator); where the
    // equilibrium is not found, from the free deflection
    let static_start = if case.solver.initial_state == InitialState::Static {
        supported_static_deflection(&sys.omega, &sys.contact_shapes, &offsets, &q0, &mut supports)
    } else {
        StaticEquilibrium::unsupported(q0.clone(), dofs.len())
    };
    let mut integ = Integrator::new(
        sys,
        prep.dt_s,
        case.solver.tolerance,
        case.solver.max_iterations as u32,
        &mut supports,
    );
    // the static part of the forcing is a potential (energy balance)
    integ.set_static_loads(&prep.mean_force_n_per_m);
    if let Some(l) = linear.as_deref() {
        if l.lin.is_none() {
            let obs = linear_system(case, prep);
            integ.attach_companion(&obs.contact_shapes, obs.n_contact_dofs, &q0, &vec![0.0; nm]);
        }
    }
    let mut cursor = forcing.cursor();
    let q_start = if static_start.converged {
        static_start.q.clone()
    } else {
        q0
    };
    let mut st: State = integ.initial_state(q_start, vec![0.0; nm], &cursor.loads(0), &mut supports);
    let decimation = ((0.5 / PSD_NYQUIST_HZ) / prep.dt_s).floor().max(1.0) as usize;
    let analysed = prep.n_steps - prep.first_analysed_step;
    // the PSD record's length is known up front, so its Welch estimate is
    // accumulated while stepping
    let psd_len = analysed / decimation;
    let psd_dt = decimation as f64 * prep.dt_s;
    let segment = welch_segment(psd_len, psd_dt);
    let mut acc: Vec<SupportAccumulator> = supports
        .iter()
        .map(|_| {
            SupportAccumulator::new(decimation, psd_len, psd_dt, segment).with_episode_limit(EpisodeLimit {
                dt_s: prep.dt_s,
                max_duration_s: prep.impact_max_duration_s,
            })
        })
        .collect();
    let stride = case.solver.output_stride;
    if stride > 0 {
        observer.on_output(&StepView {
            step: 0,
            time_s: 0.0,
            supports: &supports,
            u_c: &st.u_c,
            offsets: &offsets,
        });
    }
    let progress_every = (prep.n_steps / 200).max(1);
    let contact_energy =
        |sup: &[SupportContact]| -> f64 { sup.iter().flat_map(|s| s.outputs()).map(|o| o.energy_j).sum() };
    let mut e_start = integ.mechanical_energy(&st);
    let mut u_start = contact_energy(&supports);
    observer.on_phase(PHASE_RUN);
    for k in 1..=prep.n_steps {
        integ.step(&mut st, &cursor.loads(k), &mut supports);
        if let Some((time_s, i)) = integ.stats.first_failure {
            return Err(SimulationError::ForceSolve {
                time_s,
                support: supports[i].name.clone(),
                tolerance: case.solver.tolerance,
            });
        }
        if let Some(l) = linear.as_deref_mut() {
            match integ.companion_observed() {
                Some(u) => l.observe(k, u),
                None => l.step(k),
            }
        }
        if k == prep.first_analysed_step {
            integ.energy = Default::default();
            e_start = integ.mechanical_energy(&st);
            u_start = contact_energy(&supports);
        }
        if k > prep.first_analysed_step {
            for (a, (s, o)) in acc.iter_mut().zip(supports.iter().zip(&offsets)) {
                let pc = o + s.pcn_offset();
                a.add(
                    s.outputs(),
                    st.u_c[pc + Dof::Uy as usize],
                    st.u_c[pc + Dof::Uz as usize],
                );
            }
        }
        if stride > 0 && k % stride == 0 {
            observer.on_output(&StepView {
                step: k as u64,
                time_s: st.time_s,
                supports: &supports,
                u_c: &st.u_c,
                offsets: &offsets,
            });
        }
        if k % progress_every == 0 {
            if !st.q.iter().all(|x| x.is_finite()) {
                return Err(SimulationError::NonFinite {
                    time_s: st.time_s,
                    step: st.step,
                });
            }
            observer.on_progress(k as f64 / prep.n_steps as f64);
        }
    }
    // the contacts still open at the end of the record count by their
    // duration so far
    for a in &mut acc {
        a.close_episodes();
    }
    if !st.q.iter().chain(&st.qd).all(|x| x.is_finite()) {
        return Err(SimulationError::NonFinite {
            time_s: st.time_s,
            step: st.step,
        });
    }
    let t = (analysed.max(1)) as f64 * prep.dt_s;
    let en = integ.energy;
    let d_mech = integ.mechanical_energy(&st) - e_start;
    let d_springs = contact_energy(&supports) - u_start;
    // contact work = -(change of contact spring energy + contact dissipation)
    let contact_diss = -en.contact_work_j - d_springs;
    let dissipated = en.modal_damping_j + contact_diss;
    let d_store = d_mech + d_springs;
    // = |input - modal damping + contact work - change of tube energy|, an
    // exact discrete identity of average-acceleration Newmark
    let residual_abs = (en.input_j - dissipated - d_store).abs();
    let energy = EnergySummary {
        input_power_w: en.input_j / t,
        dissipated_power_w: dissipated / t,
        modal_damping_power_w: en.modal_damping_j / t,
        contact_dissipated_power_w: contact_diss / t,
        stored_energy_change_j: d_store,
        relative_residual: if en.input_j.abs() > 0.0 {
            residual_abs / en.input_j.abs()
        } else {
            residual_abs
        },
    };
    Ok(NonlinearOutcome {
        static_start,
        acc,
        max_coulomb_sweeps: supports.iter().map(|s| s.max_coulomb_sweeps).max().unwrap_or(0),
        indeterminate_forces: integ.indeterminate_forces(),
        stats: integ.stats,
        energy,
    })
}

/// Run a case: linear support-inactive run and nonlinear run, statistics.
///
/// When the accuracy rule took a support as pressed by its static load and
/// a contact opened there after all, the run is repeated with every contact
/// at the impact step, and [`SolverSummary::pressed_step_rejected`] says
/// why.
pub fn run(
    case: &Case,
    options: RunOptions,
    observer: &mut (dyn Observer + Send),
) -> Result<SimulationResult, SimulationError> {
    let first = run_with(case, options, observer, true)?;
    let Some(why) = first.solver.pressed_step_rejected.clone() else {
        return Ok(first);
    };
    // a pressed contact opened: the whole run again, every contact at the
    // impact step (the forcing records too, synthesised for that step)
    let mut again = run_with(case, options, observer, false)?;
    again.solver.pressed_step_rejected = Some(why);
    Ok(again)
}

/// [`run`], with the pressed step allowed or not ([`timestep::choose`]).
fn run_with(
    case: &Case,
    options: RunOptions,
    observer: &mut (dyn Observer + Send),
    pressed_step: bool,
) -> Result<SimulationResult, SimulationError> {
    let limit = options.memory_limit_bytes;
    MemoryEstimate::of_modes(case)
        .check(limit)
        .map_err(SimulationError::Memory)?;
    observer.on_phase(PHASE_MODES);
    let prep = prepare_with(case, pressed_step)?;
    let memory = MemoryEstimate::of_run(case, prep.n_steps, options.threads);
    memory.check(limit).map_err(SimulationError::Memory)?;
    observer.on_phase(PHASE_FORCING);
    let forcing = forcing_records_with(case, &prep, options.threads)?;
    if has_clearance_ratios(case)? {
        // the clearances follow from d_rsi: the linear run goes first
        observer.on_phase(PHASE_LINEAR);
        let linear = linear_run(case, &prep, &forcing);
        forcing.check()?;
        let mut resolved = case.clone();
        apply_clearance_ratios(&mut resolved, &linear.d_rsi_m())?;
        let nl = nonlinear_run(&resolved, &prep, &forcing, observer, None)?;
        forcing.check()?;
        return summarise(&resolved, &prep, &forcing, linear, nl, memory);
    }
    let (linear, nonlinear) = if options.threads > 1 {
        std::thread::scope(|s| {
            let h = s.spawn(|| linear_run(case, &prep, &forcing));
            let nl = nonlinear_run(case, &prep, &forcing, observer, None);
            (h.join().expect("linear run thread panicked"), nl)
        })
    } else {
        // one thread: the linear tube steps in the same loop, as the
        // integrator's companion or on its own when its energy is needed
        // (identical arithmetic either way, so identical numbers)
        let mut lin = if linear_energy(case) {
            LinearTracker::new(case, &prep, &forcing, true)
        } else {
            LinearTracker::companion(case, &prep)
        };
        let nl = nonlinear_run(case, &prep, &forcing, observer, Some(&mut lin));
        (lin.finish(prep.dt_s), nl)
    };
    let nl = nonlinear?;
    forcing.check()?;
    summarise(case, &prep, &forcing, linear, nl, memory)
}

fn summarise(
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
    let input_w = nl.energy.input_power_w;
    let floor = 0.01 * input_w.abs();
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
        warnings.push(format!(
            "passivity: the contact put energy into the tube: contact dissipated power {:.3e} W against an input power of {:.3e} W ({:.1} %){cause}",
            nl.energy.contact_dissipated_power_w,
            input_w,
            100.0 * nl.energy.contact_dissipated_power_w / input_w.abs().max(f64::MIN_POSITIVE)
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
    let analysed_s = (prep.n_steps - prep.first_analysed_step) as f64 * prep.dt_s;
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
fn welch_segment(len: usize, dt: f64) -> usize {
    let target = (1.0 / dt).min(len as f64 / 4.0).max(16.0);
    let mut n = 16usize;
    while (n * 2) as f64 <= target {
        n *= 2;
    }
    n.min(len.max(2))
}
