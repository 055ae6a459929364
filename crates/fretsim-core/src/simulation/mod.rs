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

use crate::case::{Case, InitialState};
use crate::contact::SupportContact;
use crate::excitation::ExcitationError;
use crate::integrator::{Integrator, IterationStats, State};
use crate::memory::MemoryEstimate;
use crate::modal::ModalError;
use crate::statics::{supported_static_deflection, StaticEquilibrium};
use crate::stats::{EpisodeLimit, SupportAccumulator};
pub use crate::stats::{Rms3, Yz};
use crate::timestep;
use crate::tube::Dof;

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

mod linear;
mod prepare;
mod summary;

pub use linear::{apply_clearance_ratios, has_clearance_ratios, linear_run, resolve_clearances, LinearRun};
pub use prepare::{default_impact_max_duration_s, forcing_records, forcing_records_with, modes_of, prepare, Prepared};
pub use prepare::{ForcingCursor, ForcingRecords};
pub use summary::*;

use linear::{linear_energy, linear_system, LinearTracker};
use prepare::{modal_system, prepare_with, static_start};
use summary::{summarise, welch_segment};

/// Sampling of the PSD record: block averages giving a Nyquist frequency of
/// at least this (Hz).
const PSD_NYQUIST_HZ: f64 = 2500.0;

pub(super) struct NonlinearOutcome {
    /// The static equilibrium on the supports the run started from.
    static_start: StaticEquilibrium,
    acc: Vec<SupportAccumulator>,
    max_coulomb_sweeps: usize,
    indeterminate_forces: bool,
    stats: IterationStats,
    energy: EnergySummary,
    /// The scale of the contact's energy terms over the analysed record,
    /// `|W_c| + U_start + U_end` (J): the contact work and the springs'
    /// stored energy at the record's ends, which the contact dissipation
    /// is the difference of (the floor of the passivity check where the
    /// input is zero).
    contact_energy_scale_j: f64,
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
    let u_end = contact_energy(&supports);
    let d_springs = u_end - u_start;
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
        contact_energy_scale_j: en.contact_work_j.abs() + u_start.abs() + u_end.abs(),
    })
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
