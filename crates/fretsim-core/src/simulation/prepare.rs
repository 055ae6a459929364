//! The model ready to integrate ([`Prepared`]): the unconstrained modes
//! grouped by plane, damping, the time step and its rule, the forcing's
//! modal participation and static part, the forcing records, and the
//! initial modal state.

use super::SimulationError;
use crate::case::{Case, Damping, FlexuralCount, ForcingSource, InitialState, Spectrum};
use crate::excitation::{self};
use crate::integrator::ModalSystem;
use crate::modal::{self, ModalBasis, Plane};
use crate::timestep::{self, TimeStepChoice};
use crate::tube::{Dof, NodeConstraint};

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
pub(super) fn prepare_with(case: &Case, pressed_step: bool) -> Result<Prepared, SimulationError> {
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

/// The modal system of the run: its modes, damping and forcing patterns,
/// with the contact rows of the DOFs `dofs`.
pub(super) fn modal_system(prep: &Prepared, dofs: &[usize]) -> ModalSystem {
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
pub(super) fn static_start(case: &Case, prep: &Prepared) -> Vec<f64> {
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
