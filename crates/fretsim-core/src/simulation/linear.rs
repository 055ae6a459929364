//! The linear support-inactive run: the displacement statistics at the
//! support nodes (HWD05's `d_rsi`, the r.m.s. resultant displacement with
//! the mean included), and the clearances given in units of `d_rsi`.

use super::prepare::{forcing_records, modal_system, prepare, static_start, ForcingCursor, ForcingRecords, Prepared};
use super::SimulationError;
use crate::case::{Case, ForcingSource};
use crate::integrator::{LinearModal, ModalSystem};
use crate::stats::DisplacementSums;
use crate::stats::{Rms3, Yz};
use crate::tube::{dof_index, Dof};
use serde::Serialize;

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

/// The modes and forcing of the linear support-inactive run, observing `uy`
/// and `uz` at each support node.
pub(super) fn linear_system(case: &Case, prep: &Prepared) -> ModalSystem {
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
pub(super) struct LinearTracker<'f> {
    pub(super) lin: Option<(LinearModal, ForcingCursor<'f>)>,
    stats: LinearStats,
}

impl<'f> LinearTracker<'f> {
    pub(super) fn new(case: &Case, prep: &Prepared, forcing: &'f ForcingRecords<'f>, track_energy: bool) -> Self {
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
    pub(super) fn companion(case: &Case, prep: &Prepared) -> Self {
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
    pub(super) fn observe(&mut self, k: usize, u: &[f64]) {
        self.stats.observe(k, u);
    }

    /// Step its own linear system to step `k` and observe it.
    #[inline]
    pub(super) fn step(&mut self, k: usize) {
        let Some((lin, cursor)) = self.lin.as_mut() else { return };
        lin.step(&cursor.loads(k));
        if k == self.stats.first_analysed {
            lin.energy = Default::default();
        }
        self.stats.observe(k, lin.observed());
    }

    pub(super) fn finish(self, dt: f64) -> LinearRun {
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
pub(super) fn linear_energy(case: &Case) -> bool {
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

/// Resolve the clearances given in units of `d_rsi` to metres: runs the
/// linear support-inactive tube under the case's forcing ([`prepare`],
/// [`forcing_records`], [`linear_run`]) when some clearance needs it, and
/// applies [`apply_clearance_ratios`]. Returns `d_rsi` of each support
/// (m), or `None` (nothing run) when every clearance is in metres.
/// [`run`](super::run) resolves the same way from its own linear run, to the same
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
