//! Modal Newmark average-acceleration integration with the pseudo-force
//! iteration of HWD05 Sect. 2.3.
//!
//! Modal equations (mass-normalised modes, Eq. 29 projected):
//! `q_i'' + 2 zeta_i omega_i q_i' + omega_i^2 q_i = Q_i(t) + phi_c,i^T f_c`,
//! `Q_i` the modal external force (N kg^-1/2), `f_c` the generalized contact
//! forces on the contact DOFs and `phi_c` the mode shapes at those DOFs.
//!
//! Newmark with beta = 1/4, gamma = 1/2 (unconditionally stable, no
//! numerical damping) is the trapezoidal rule on the first-order form
//! `y' = F y + g p`, `y = (q, q')`: per mode
//! `y_{n+1} = T y_n + h (p_n + p_{n+1})` with `T = (I - dt/2 F)^-1 (I + dt/2 F)`
//! and `h = (I - dt/2 F)^-1 g dt/2`; its first entry is
//! `h_1 = 1 / k_hat`, `k_hat = omega^2 + 2 zeta omega (2/dt) + 4/dt^2`, and
//! `h_2 = (2/dt) h_1`. Since the step is linear in the contact force, the
//! contact DOFs at the end of the step are `u_c = u_c* + G f_c` with `u_c*`
//! the contact-free prediction and `G = phi_c diag(1/k_hat) phi_c^T` the
//! step flexibility; and
//! `v_c = (2/dt)(u_c - u_c,n) - v_c,n` exactly. The pseudo-force loop
//! iterates `f^j = F(u_c* + G f^{j-1}, v_c(f^{j-1}))`, starting from the
//! force extrapolated from the last two steps (`2 f_n - f_{n-1}` where it
//! acted at both, else `f_n`), until
//! `|f^j - f^{j-1}| <= eps_F |f^j|` (Euclidean norms over all contact DOFs),
//! or the iteration cap. Each iteration costs O(n_c^2); the modal
//! coordinates are updated once per step in O(n_modes n_c). Only the
//! contact DOFs are reconstructed inside the loop.
//!
//! ## Implementation
//! The external modal force is a sum of load patterns times scalar load
//! histories, `Q_i(t) = sum_k g_k,i L_k(t)` (for the tube: the lift and drag
//! participations times the lift and drag line loads), so a step needs the
//! scalars `L_k(t_{n+1})` only. The modes are stored in chunks of
//! [`LANES`] (the mode count padded with inert modes), with each chunk's
//! coefficients side by side, and a step makes two passes over them: the
//! prediction and, after the pseudo-force loop, the update with the modal
//! contact force and the energy terms. The shape rows of the contact DOFs
//! are stored per band (a run of chunks over which the same rows are
//! non-zero: with the modes grouped by plane, a plane), so reconstruction
//! and projection touch only non-zero shapes. A step with no contact force
//! at either end takes the prediction as the new state. A linear companion
//! without contact (the support-inactive run) may step inside the
//! prediction pass ([`Integrator::attach_companion`]); [`LinearModal`] is
//! the same system on its own. The passes are written once
//! over four-lane values and compiled twice, with 256-bit AVX registers and
//! with plain arrays for any processor; the AVX version runs where the
//! processor has AVX (checked at run time). Both evaluate the same
//! expressions lane by lane in the same order, without fused multiply-adds,
//! so they give identical numbers.

use crate::contact::SupportContact;

mod force_solve;
mod kernels;

use force_solve::*;
pub use kernels::set_portable_kernels;
use kernels::*;

/// Modes per chunk of the modal kernels.
pub const LANES: usize = 4;

/// Largest number of load patterns of a [`ModalSystem`].
pub const MAX_LOAD_PATTERNS: usize = 2;

type V = [f64; LANES];

/// Modal model seen by the integrator.
#[derive(Debug, Clone)]
pub struct ModalSystem {
    /// Circular frequencies (rad/s).
    pub omega: Vec<f64>,
    /// Damping ratios.
    pub zeta: Vec<f64>,
    /// Mode shapes at the contact DOFs, row major `n_c x n_modes`.
    pub contact_shapes: Vec<f64>,
    /// Number of contact DOFs.
    pub n_contact_dofs: usize,
    /// Modal load patterns `g_k` (each `n_modes` long, at most
    /// [`MAX_LOAD_PATTERNS`]): the modal external force is
    /// `Q_i(t) = sum_k g_k,i L_k(t)`, with the scalars `L_k` given to each
    /// step.
    pub load_patterns: Vec<Vec<f64>>,
}

impl ModalSystem {
    /// Number of modes.
    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }
}

/// Integrator state at one time.
#[derive(Debug, Clone)]
pub struct State {
    /// Step counter.
    pub step: u64,
    /// Time (s).
    pub time_s: f64,
    /// Modal displacements, in mode order, followed by zeros up to a
    /// multiple of [`LANES`].
    pub q: Vec<f64>,
    /// Modal velocities, laid out as `q`.
    pub qd: Vec<f64>,
    /// Contact DOF displacements.
    pub u_c: Vec<f64>,
    /// Contact DOF velocities.
    pub v_c: Vec<f64>,
    /// Converged contact forces.
    pub f_c: Vec<f64>,
    /// Load scalars `L_k` at this time.
    pub loads: [f64; MAX_LOAD_PATTERNS],
    /// Modal contact force at this time (`phi_c^T f_c`), laid out as `q`.
    pub p_contact: Vec<f64>,
    /// `p_contact` is zero (no contact force at this time).
    free: bool,
}

/// Counters of the pseudo-force iteration.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IterationStats {
    /// Steps taken.
    pub steps: u64,
    /// Sum of iterations over steps.
    pub total_iterations: u64,
    /// Largest iteration count of one step.
    pub max_iterations: u32,
    /// Steps whose force solve did not converge, even with the Newton
    /// fallback (a run stops at the first: see `first_failure`).
    pub capped_steps: u64,
    /// Steps whose fixed-point iteration stalled or reached its cap and
    /// were solved by the Newton fallback.
    pub newton_steps: u64,
    /// Newton iterations over those steps.
    pub newton_iterations: u64,
    /// The first unconverged step: its time (s) and the index of the
    /// support with the largest force residual.
    pub first_failure: Option<(f64, usize)>,
}

impl IterationStats {
    /// Mean iterations per step.
    pub fn mean_iterations(&self) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            self.total_iterations as f64 / self.steps as f64
        }
    }
}

/// Energy terms accumulated over a window of steps (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EnergyTerms {
    /// Work of the external force.
    pub input_j: f64,
    /// Energy dissipated by modal damping.
    pub modal_damping_j: f64,
    /// Work done on the tube by the contact forces (negative: energy taken
    /// out, elastic storage included).
    pub contact_work_j: f64,
}

/// The modal Newmark pseudo-force integrator. (`Clone` takes its whole
/// state, the force solve's memory of recent contraction factors
/// included: a clone steps as the original would.)
#[derive(Debug, Clone)]
pub struct Integrator {
    sys: ModalSystem,
    dt: f64,
    coef: Vec<ModeChunk>,
    bands: Vec<Band>,
    segs: Vec<Segment>,
    n_pad: usize,
    flex: Vec<f64>,
    /// G restricted to the active DOFs, by column.
    flex_cols: Vec<f64>,
    /// Non-zero range of each column of `flex_cols`.
    col_ranges: Vec<(usize, usize)>,
    /// `G f` on the active DOFs.
    gf: Vec<f64>,
    /// Contact DOFs that some retained mode moves (the others stay 0),
    /// ordered by their first moving mode.
    active: Vec<usize>,
    inactive: Vec<usize>,
    /// `G` is singular on the active DOFs: the force solve converges on the
    /// motion ([`Integrator::indeterminate_forces`]).
    motion_test: bool,
    res: Vec<f64>,
    g_res: Vec<f64>,
    tol: f64,
    max_iter: u32,
    /// Contraction factors of the fixed-point iteration in recent steps.
    contractions: ByConfiguration,
    /// Iteration counters.
    pub stats: IterationStats,
    /// Energy accumulators (reset by the driver at the end of the transient).
    pub energy: EnergyTerms,
    /// Accumulate the input and modal-damping work (on by default; a run
    /// that needs no energy balance may turn it off).
    pub track_energy: bool,
    // scratch
    q_star: Vec<f64>,
    qd_star: Vec<f64>,
    u_star: Vec<f64>,
    v_star: Vec<f64>,
    u_try: Vec<f64>,
    v_try: Vec<f64>,
    f_old: Vec<f64>,
    f_new: Vec<f64>,
    /// Converged contact force of the step before the current state's.
    f_last: Vec<f64>,
    offsets: Vec<usize>,
    companion: Option<Companion>,
    static_loads: [f64; MAX_LOAD_PATTERNS],
    /// `Q_s` per mode.
    static_modal: Vec<f64>,
}

/// A linear system without contact stepped inside the integrator's
/// prediction pass (same modes, same forcing), observing some DOFs.
#[derive(Debug, Clone)]
struct Companion {
    q: Vec<f64>,
    qd: Vec<f64>,
    bands: Vec<Band>,
    observed: Vec<f64>,
}

impl Integrator {
    /// New integrator for `sys` with time step `dt` (s), tolerance `eps_F`
    /// and iteration cap. `supports` receive their flexibility blocks.
    ///
    /// # Panics
    /// If `sys` has more than [`MAX_LOAD_PATTERNS`] load patterns, or the
    /// supports' DOF count differs from `sys.n_contact_dofs`.
    pub fn new(sys: ModalSystem, dt: f64, tol: f64, max_iter: u32, supports: &mut [SupportContact]) -> Integrator {
        let nm = sys.n_modes();
        let nc = sys.n_contact_dofs;
        let (coef, h1) = mode_chunks(&sys.omega, &sys.zeta, &sys.load_patterns, dt);
        let bands = bands(&sys.contact_shapes, nc, nm);
        // the active DOFs ordered by their first moving mode: with the modes
        // grouped by plane, each plane's DOFs are contiguous and a column
        // of G is non-zero over one contiguous range
        let first_mode = |c: usize| sys.contact_shapes[c * nm..(c + 1) * nm].iter().position(|&x| x != 0.0);
        let mut active: Vec<usize> = (0..nc).filter(|&c| first_mode(c).is_some()).collect();
        active.sort_by_key(|&c| first_mode(c));
        let inactive: Vec<usize> = (0..nc).filter(|c| !active.contains(c)).collect();
        let mut flex = vec![0.0; nc * nc];
        for &a in &active {
            for &b in &active {
                flex[a * nc + b] = (0..nm)
                    .map(|i| sys.contact_shapes[a * nm + i] * h1[i] * sys.contact_shapes[b * nm + i])
                    .sum();
            }
        }
        let na = active.len();
        // column j of G over the active DOFs, and its non-zero range
        let mut flex_cols = vec![0.0; na * na];
        let mut col_ranges = Vec::with_capacity(na);
        for (j, &b) in active.iter().enumerate() {
            for (i, &a) in active.iter().enumerate() {
                flex_cols[j * na + i] = flex[a * nc + b];
            }
            let col = &flex_cols[j * na..(j + 1) * na];
            let lo = col.iter().position(|&x| x != 0.0).unwrap_or(0);
            let hi = col.iter().rposition(|&x| x != 0.0).map_or(lo, |i| i + 1);
            col_ranges.push((lo, hi));
        }
        let mut offsets = Vec::with_capacity(supports.len() + 1);
        let mut o = 0;
        for s in supports.iter_mut() {
            offsets.push(o);
            let n = s.n_dofs();
            let mut blk = vec![0.0; n * n];
            for a in 0..n {
                for b in 0..n {
                    blk[a * n + b] = flex[(o + a) * nc + o + b];
                }
            }
            let own: Vec<usize> = active.iter().copied().filter(|&c| c >= o && c < o + n).collect();
            s.set_flexibility(&blk, rank_deficient(&sys.contact_shapes, nm, &own));
            o += n;
        }
        offsets.push(o);
        assert_eq!(o, nc, "contact DOF count must match the supports");
        let n_pad = n_chunks(nm) * LANES;
        let motion_test = rank_deficient(&sys.contact_shapes, nm, &active);
        Integrator {
            dt,
            segs: segments(&bands, coef.len()),
            coef,
            bands,
            n_pad,
            flex,
            gf: vec![0.0; na],
            flex_cols,
            col_ranges,
            active,
            inactive,
            motion_test,
            res: vec![0.0; nc],
            g_res: vec![0.0; na],
            tol,
            max_iter: max_iter.max(1),
            contractions: ByConfiguration::default(),
            stats: IterationStats::default(),
            energy: EnergyTerms::default(),
            track_energy: true,
            q_star: vec![0.0; n_pad],
            qd_star: vec![0.0; n_pad],
            u_star: vec![0.0; nc],
            v_star: vec![0.0; nc],
            u_try: vec![0.0; nc],
            v_try: vec![0.0; nc],
            f_old: vec![0.0; nc],
            f_new: vec![0.0; nc],
            f_last: vec![0.0; nc],
            offsets,
            companion: None,
            static_loads: [0.0; MAX_LOAD_PATTERNS],
            static_modal: vec![0.0; nm],
            sys,
        }
    }

    /// The retained modes cannot tell the moving contact DOFs apart: their
    /// shape rows are linearly dependent (fewer modes than moving contact
    /// DOFs, e.g. one mode per plane and the bending slope of a
    /// finite-width support), so the step flexibility `G` is singular. A
    /// force in its null space moves no mode and does no work, and between
    /// sticking contacts (force balance in a wedge) it is statically
    /// indeterminate: the iteration could wander there for ever. The force
    /// solve then converges on the motion, `|G (F - f)| <= eps_F |G F|`:
    /// the displacements, the normal forces and every sliding force are
    /// determined, only sticking forces are not.
    pub fn indeterminate_forces(&self) -> bool {
        self.motion_test
    }

    /// Step, inside the prediction pass, a linear companion without
    /// contact: the same modes and forcing from modal displacements `q0`
    /// and velocities `qd0`, observing the DOFs whose shape rows are
    /// `obs_shapes` (row major, `n_obs x n_modes`). Its numbers are those of
    /// a [`LinearModal`] with the same data (without energy terms).
    pub fn attach_companion(&mut self, obs_shapes: &[f64], n_obs: usize, q0: &[f64], qd0: &[f64]) {
        let mut c = Companion {
            q: pad(q0, self.n_pad),
            qd: pad(qd0, self.n_pad),
            bands: bands(obs_shapes, n_obs, self.sys.n_modes()),
            observed: vec![0.0; n_obs],
        };
        reconstruct(&c.bands, chunks(&c.q), &mut c.observed);
        self.companion = Some(c);
    }

    /// The companion's observed DOFs at the current time, if attached.
    pub fn companion_observed(&self) -> Option<&[f64]> {
        self.companion.as_ref().map(|c| c.observed.as_slice())
    }

    /// Time step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The modal system.
    pub fn system(&self) -> &ModalSystem {
        &self.sys
    }

    /// Step flexibility matrix G (row major, n_c x n_c).
    pub fn flexibility(&self) -> &[f64] {
        &self.flex
    }

    /// Initial state: modal displacements `q0`, velocities `qd0`, load
    /// scalars `loads0` (one per load pattern); contact forces are
    /// evaluated at this state.
    pub fn initial_state(
        &mut self,
        q0: Vec<f64>,
        qd0: Vec<f64>,
        loads0: &[f64],
        supports: &mut [SupportContact],
    ) -> State {
        let nc = self.sys.n_contact_dofs;
        let mut st = State {
            step: 0,
            time_s: 0.0,
            u_c: vec![0.0; nc],
            v_c: vec![0.0; nc],
            f_c: vec![0.0; nc],
            q: pad(&q0, self.n_pad),
            qd: pad(&qd0, self.n_pad),
            loads: loads_of(loads0),
            p_contact: vec![0.0; self.n_pad],
            free: true,
        };
        reconstruct(&self.bands, chunks(&st.q), &mut st.u_c);
        reconstruct(&self.bands, chunks(&st.qd), &mut st.v_c);
        for (k, s) in supports.iter_mut().enumerate() {
            let (a, b) = (self.offsets[k], self.offsets[k + 1]);
            // the normal forces first, as the force before the state: the
            // state already carries them, so a force-balance contact's
            // programme sees no change of force in it and its friction
            // opposes the state's own velocity only. (With a zero force
            // before, the normal forces' jump from zero moved the contact
            // DOFs by (2/dt) G f_n in the programme: a tube at rest in the V
            // of a lattice started with its friction at capacity against a
            // motion it never had, and kept it while sticking.)
            s.evaluate_normal(&st.u_c[a..b], &st.v_c[a..b], &mut st.f_c[a..b]);
            let before = st.f_c[a..b].to_vec();
            s.evaluate(&st.u_c[a..b], &st.v_c[a..b], &before, 2.0 / self.dt, &mut st.f_c[a..b]);
            s.commit(&st.u_c[a..b]);
        }
        for &c in &self.inactive {
            st.f_c[c] = 0.0;
        }
        project_bands(&self.bands, &st.f_c, chunks_mut(&mut st.p_contact));
        st.free = st.f_c.iter().all(|&x| x == 0.0);
        // the first step's iteration starts from this force
        self.f_last.copy_from_slice(&st.f_c);
        st
    }

    /// Advance one step. `loads_next` are the load scalars at `t_{n+1}`.
    /// Returns the number of pseudo-force iterations.
    pub fn step(&mut self, st: &mut State, loads_next: &[f64], supports: &mut [SupportContact]) -> u32 {
        let two_dt = 2.0 / self.dt;
        let next = loads_of(loads_next);
        let lsum = load_sums(st.loads, next);
        // contact-free prediction: y* = T y_n + h (Q_n + Q_n+1 + p_c,n),
        // and the contact DOFs there, u* = phi_c q*
        predict_pass(
            &self.coef,
            &self.segs,
            &self.bands,
            chunks(&st.q),
            chunks(&st.qd),
            chunks(&st.p_contact),
            lsum,
            chunks_mut(&mut self.q_star),
            chunks_mut(&mut self.qd_star),
            &mut self.u_star,
            self.companion
                .as_mut()
                .map(|c| (chunks_mut(&mut c.q), chunks_mut(&mut c.qd))),
        );
        if let Some(c) = self.companion.as_mut() {
            reconstruct(&c.bands, chunks(&c.q), &mut c.observed);
        }
        let mut iters = 0u32;
        if !self.active.is_empty() {
            // the factors measured in the configuration the step starts in
            let start_key = configuration_key(supports);
            let slot = self.contractions.slot(start_key);
            let c = self.contractions.at(slot);
            let (floor, first, measure) = (
                c.floor(),
                if self.motion_test || !c.plausible() {
                    f64::INFINITY
                } else {
                    c.first_estimate()
                },
                !self.motion_test && c.should_measure(),
            );
            let out = pseudo_force(
                PseudoForce {
                    active: &self.active,
                    inactive: &self.inactive,
                    cols: &self.flex_cols,
                    ranges: &self.col_ranges,
                    offsets: &self.offsets,
                    two_dt,
                    tol: self.tol,
                    max_iter: self.max_iter,
                    motion_test: self.motion_test,
                    contraction: floor,
                    // (not on the motion: the map of indeterminate forces
                    // does not contract along the directions `G` cannot
                    // see, and one evaluation there lets the contact's
                    // energy drift; measured: -1.4e-9 W against an input of
                    // 1.2e-12 W with one mode per plane in the pressed
                    // lattice)
                    // (nor where no recent first iterate came close: the
                    // configuration check would be spent for nothing)
                    first_contraction: first,
                    measure,
                },
                &self.u_star,
                &mut self.v_star,
                &mut self.u_try,
                &mut self.v_try,
                &mut self.f_old,
                &mut self.f_new,
                &mut self.f_last,
                &mut self.gf,
                (&mut self.res, &mut self.g_res),
                &mut st.u_c,
                &mut st.v_c,
                &mut st.f_c,
                supports,
            );
            iters = out.iters;
            self.contractions.at(slot).record_first(out.first_residual, self.tol);
            // (the factors the step measured belong to the configuration it
            // ended in)
            let end_key = configuration_key(supports);
            let end = if end_key == start_key {
                slot
            } else {
                self.contractions.slot(end_key)
            };
            self.contractions.record(end, out.contraction, out.late_contraction);
            if out.newton > 0 {
                self.stats.newton_steps += 1;
                self.stats.newton_iterations += out.newton as u64;
            }
            if !out.converged {
                self.stats.capped_steps += 1;
                if self.stats.first_failure.is_none() {
                    self.stats.first_failure = Some((st.time_s + self.dt, out.worst_support));
                }
            }
            self.energy.contact_work_j += out.work;
        }
        let free = st.f_c.iter().all(|&x| x == 0.0);
        let sums = if free && st.free {
            // no contact force at either end of the step: y = y*, and
            // p_contact stays zero
            std::mem::swap(&mut st.q, &mut self.q_star);
            std::mem::swap(&mut st.qd, &mut self.qd_star);
            if self.track_energy {
                energy_pass(
                    &self.coef,
                    chunks(&st.q),
                    chunks(&self.q_star),
                    chunks(&st.qd),
                    chunks(&self.qd_star),
                )
            } else {
                [0.0; 3]
            }
        } else {
            update_pass(
                &self.coef,
                &self.bands,
                &st.f_c,
                chunks(&self.q_star),
                chunks(&self.qd_star),
                chunks_mut(&mut st.p_contact),
                chunks_mut(&mut st.q),
                chunks_mut(&mut st.qd),
                self.track_energy,
            )
        };
        st.free = free;
        if self.track_energy {
            let (input, damp) = step_energy(sums, lsum, self.static_loads);
            self.energy.input_j += input;
            self.energy.modal_damping_j += damp;
        }
        st.loads = next;
        st.step += 1;
        st.time_s = st.step as f64 * self.dt;
        self.stats.steps += 1;
        self.stats.total_iterations += iters as u64;
        self.stats.max_iterations = self.stats.max_iterations.max(iters);
        iters
    }

    /// Treat the constant part `loads` of the load scalars as a potential:
    /// the input work then counts the fluctuating part only, and the
    /// mechanical energy includes the potential of the static load (see
    /// [`Integrator::mechanical_energy`]). The work of a constant force on
    /// the vibration is an exchange with that potential, zero on average,
    /// but over a finite record it is as large as the static load times the
    /// change of the dynamic displacement. Default: zero.
    pub fn set_static_loads(&mut self, loads: &[f64]) {
        self.static_loads = loads_of(loads);
        self.static_modal = static_modal_force(&self.sys.load_patterns, self.static_loads, self.sys.n_modes());
    }

    /// Mechanical energy of a state (J): kinetic + modal strain
    /// `sum (qd^2 + omega^2 q^2) / 2`, minus the potential of the static
    /// loads `sum Q_s q` (zero unless [`Integrator::set_static_loads`]).
    pub fn mechanical_energy(&self, st: &State) -> f64 {
        mechanical_energy(&self.sys.omega, &self.static_modal, &st.q, &st.qd)
    }
}

fn mechanical_energy(omega: &[f64], static_modal: &[f64], q: &[f64], qd: &[f64]) -> f64 {
    omega
        .iter()
        .zip(static_modal)
        .zip(q)
        .zip(qd)
        .map(|(((w, qs), q), qd)| 0.5 * qd * qd + 0.5 * (w * q).powi(2) - qs * q)
        .sum()
}

/// A linear modal system without contact, stepped with the same
/// trapezoidal rule, observing some DOFs: the support-inactive run.
pub struct LinearModal {
    coef: Vec<ModeChunk>,
    bands: Vec<Band>,
    segs: Vec<Segment>,
    omega: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    loads: [f64; MAX_LOAD_PATTERNS],
    observed: Vec<f64>,
    /// Accumulate the input and modal-damping work.
    pub track_energy: bool,
    /// Energy accumulators (`contact_work_j` stays 0).
    pub energy: EnergyTerms,
    patterns: Vec<Vec<f64>>,
    static_loads: [f64; MAX_LOAD_PATTERNS],
    static_modal: Vec<f64>,
}

impl LinearModal {
    /// The modes of `sys` (its contact rows are the observed DOFs), time
    /// step `dt` (s), initial modal displacements and velocities, and the
    /// load scalars at t = 0.
    ///
    /// # Panics
    /// If `sys` has more than [`MAX_LOAD_PATTERNS`] load patterns.
    pub fn new(sys: &ModalSystem, dt: f64, q0: &[f64], qd0: &[f64], loads0: &[f64]) -> LinearModal {
        let nm = sys.n_modes();
        let (coef, _) = mode_chunks(&sys.omega, &sys.zeta, &sys.load_patterns, dt);
        let n_pad = n_chunks(nm) * LANES;
        let bands = bands(&sys.contact_shapes, sys.n_contact_dofs, nm);
        let mut lin = LinearModal {
            segs: segments(&bands, coef.len()),
            coef,
            bands,
            omega: sys.omega.clone(),
            q: pad(q0, n_pad),
            qd: pad(qd0, n_pad),
            loads: loads_of(loads0),
            observed: vec![0.0; sys.n_contact_dofs],
            track_energy: true,
            energy: EnergyTerms::default(),
            patterns: sys.load_patterns.clone(),
            static_loads: [0.0; MAX_LOAD_PATTERNS],
            static_modal: vec![0.0; nm],
        };
        reconstruct(&lin.bands, chunks(&lin.q), &mut lin.observed);
        lin
    }

    /// As [`Integrator::set_static_loads`].
    pub fn set_static_loads(&mut self, loads: &[f64]) {
        self.static_loads = loads_of(loads);
        self.static_modal = static_modal_force(&self.patterns, self.static_loads, self.omega.len());
    }

    /// Advance one step to the load scalars `loads_next`.
    pub fn step(&mut self, loads_next: &[f64]) {
        let next = loads_of(loads_next);
        let lsum = load_sums(self.loads, next);
        let sums = linear_pass(
            &self.coef,
            &self.segs,
            &self.bands,
            lsum,
            chunks_mut(&mut self.q),
            chunks_mut(&mut self.qd),
            &mut self.observed,
            self.track_energy,
        );
        if self.track_energy {
            let (input, damp) = step_energy(sums, lsum, self.static_loads);
            self.energy.input_j += input;
            self.energy.modal_damping_j += damp;
        }
        self.loads = next;
    }

    /// The observed DOFs' displacements at the current time.
    pub fn observed(&self) -> &[f64] {
        &self.observed
    }

    /// Modal displacements (layout of [`State::q`]).
    pub fn q(&self) -> &[f64] {
        &self.q
    }

    /// Mechanical energy (J), as [`Integrator::mechanical_energy`].
    pub fn mechanical_energy(&self) -> f64 {
        mechanical_energy(&self.omega, &self.static_modal, &self.q, &self.qd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scalar contraction `f <- c + a f` (fixed point `c / (1 - a)`), as
    /// the pseudo-force loop runs it: the iterate accepted by
    /// [`fixed_point_converged`] is within `eps_F` of the fixed point, never
    /// later than the plain test `|F(f) - f| <= eps_F |F(f)|` would accept
    /// one, and for the fast contraction of a stiff contact one iteration
    /// before it; for a slow one (or a slow earlier step) the estimate is
    /// not used.
    /// The acceptance threshold is the contraction bound itself,
    /// `rho / (1 - rho) |F(f) - f| <= eps_F |F(f)|`, on either side of it
    /// (rho = 0.1: 1.11 times the change), and the estimate is used below
    /// rho = 0.2 only.
    #[test]
    fn the_contraction_estimate_is_the_bound_rho_over_one_minus_rho() {
        let (tol, fnrm) = (1e-6, 4.0);
        let bound = tol * tol * fnrm;
        let factor = (0.1f64 / 0.9).powi(2);
        for (side, accept) in [(1.05, false), (0.95, true)] {
            // dn with dn (rho / (1 - rho))^2 = side * bound, rho = 0.1
            let dn = side * bound / factor;
            let d_prev = dn / 0.01;
            assert_eq!(
                fixed_point_converged(dn, fnrm, d_prev, 0.0, f64::INFINITY, tol),
                accept,
                "{side}"
            );
        }
        // rho exactly at the limit, by measurement or by the floor: the
        // plain test only
        let dn = 2.0 * bound;
        assert!(!fixed_point_converged(dn, fnrm, dn / 0.04, 0.0, f64::INFINITY, tol));
        assert!(!fixed_point_converged(
            dn,
            fnrm,
            dn / 1e-6,
            ESTIMATE_MAX_CONTRACTION,
            f64::INFINITY,
            tol
        ));
        assert!(fixed_point_converged(dn, fnrm, dn / 1e-6, 0.0, f64::INFINITY, tol));
        // the first iteration of a step: the plain test only
        assert!(!fixed_point_converged(dn, fnrm, f64::INFINITY, 0.0, f64::INFINITY, tol));
        assert!(fixed_point_converged(
            0.5 * bound,
            fnrm,
            f64::INFINITY,
            0.0,
            f64::INFINITY,
            tol
        ));
    }

    #[test]
    fn the_contraction_estimate_accepts_early_and_within_the_tolerance() {
        let tol = 1e-6;
        // (contraction factor, earlier step's factor): negative factors
        // oscillate, as friction and normal force can in a wedge
        for (a, floor) in [
            (0.02, 1.0),
            (-0.03, 0.0),
            (0.1, 0.05),
            (0.15, 0.0),
            (0.5, 0.0),
            (0.02, 0.3),
        ] {
            let (c, fstar) = (2.0e-2, 2.0e-2 / (1.0 - a));
            let run = |estimate: bool| {
                let (mut f, mut d_prev) = (0.0f64, f64::INFINITY);
                for k in 1..100 {
                    let g = c + a * f;
                    let dn = (g - f) * (g - f);
                    let ok = if estimate {
                        fixed_point_converged(dn, g * g, d_prev, floor, f64::INFINITY, tol)
                    } else {
                        dn <= tol * tol * g * g
                    };
                    if ok {
                        return (k, g);
                    }
                    d_prev = dn;
                    f = g;
                }
                panic!("no convergence");
            };
            let (k_est, f_est) = run(true);
            let (k_plain, f_plain) = run(false);
            let err = |f: f64| ((f - fstar) / fstar).abs();
            assert!(err(f_est) <= tol, "a = {a}: error {:e}", err(f_est));
            assert!(err(f_plain) <= tol, "a = {a}: error {:e}", err(f_plain));
            // the bound holds with rho = |a| and is used below 0.2
            let fast = a.abs().max(floor) < ESTIMATE_MAX_CONTRACTION;
            if fast {
                assert!(k_est <= k_plain, "a = {a}: {k_est} vs {k_plain} iterations");
                if a.abs() <= 0.03 {
                    // the stiff contacts' factor: one evaluation fewer
                    assert_eq!(k_est + 1, k_plain, "a = {a}: {k_est} vs {k_plain} iterations");
                }
            } else {
                assert_eq!(k_est, k_plain, "a = {a}: the estimate must not be used");
            }
        }
    }

    /// The first iteration of a step, with the factor the recent steps
    /// measured: accepted exactly when `rho / (1 - rho) |F(f_0) - f_0| <=
    /// eps_F |F(f_0)|` (on either side of it), never with a factor of 0.2
    /// or more, nor without one (infinite).
    #[test]
    fn the_first_iteration_uses_the_recent_steps_factor() {
        let (tol, fnrm) = (1e-4, 9.0);
        let bound = tol * tol * fnrm;
        for rho in [0.004f64, 0.03, 0.15] {
            let factor = (rho / (1.0 - rho)).powi(2);
            for (side, accept) in [(1.02, false), (0.98, true)] {
                let dn = side * bound / factor;
                assert_eq!(
                    fixed_point_converged(dn, fnrm, f64::INFINITY, 1.0, rho, tol),
                    accept,
                    "rho {rho}, side {side}"
                );
            }
        }
        let dn = 1.5 * bound;
        assert!(fixed_point_converged(dn, fnrm, f64::INFINITY, 1.0, 0.1, tol));
        assert!(!fixed_point_converged(
            dn,
            fnrm,
            f64::INFINITY,
            1.0,
            ESTIMATE_MAX_CONTRACTION,
            tol
        ));
        assert!(!fixed_point_converged(dn, fnrm, f64::INFINITY, 1.0, f64::INFINITY, tol));
        // from the second iteration on, the measured ratio, not the recent one
        assert!(!fixed_point_converged(dn, fnrm, dn / 0.25, 0.0, 0.001, tol));
    }

    /// The first-iteration factor is the largest of the last eight
    /// measured late ratios (third residual to second, or later), offered
    /// only once eight were measured and until eight steps in a row
    /// measure none (then the next step must measure); the floor of a
    /// measured estimate is the last ratio of any step, late or not, but
    /// never below the largest of the window, and 1 while the window is
    /// empty.
    #[test]
    fn the_first_iteration_factor_is_the_largest_recent_one_while_recent() {
        let mut c = Contractions::default();
        assert_eq!(c.floor(), 1.0);
        assert_eq!(c.first_estimate(), f64::INFINITY);
        assert!(c.needs_measurement());
        // steps of two iterations before any late ratio: no floor yet
        c.record(0.003, f64::NAN);
        assert_eq!(c.floor(), 1.0);
        let factors = [0.01, 0.02, 0.005, 0.04, 0.01, 0.02, 0.03];
        let mut largest = 0.0f64;
        for &r in &factors {
            c.record(r, r);
            largest = largest.max(r);
            assert_eq!(c.first_estimate(), f64::INFINITY, "after {r}");
            assert!(c.needs_measurement());
            assert_eq!(c.floor(), largest, "after {r}");
        }
        c.record(0.015, 0.015);
        assert!(!c.needs_measurement());
        assert_eq!(c.first_estimate(), 0.04);
        assert_eq!(c.floor(), 0.04);
        // a step of two iterations: its ratio does not lower the floor
        // below the window, a larger one raises it
        c.record(0.001, f64::NAN);
        assert_eq!(c.floor(), 0.04);
        assert_eq!(c.first_estimate(), 0.04);
        c.record(0.06, f64::NAN);
        assert_eq!(c.floor(), 0.06);
        assert_eq!(c.first_estimate(), 0.04);
        // the 0.04 leaves the window after eight more
        for _ in 0..4 {
            c.record(0.002, 0.002);
        }
        assert_eq!(c.first_estimate(), 0.03);
        for _ in 0..4 {
            c.record(0.002, 0.002);
        }
        assert_eq!(c.first_estimate(), 0.002);
        // a stalled step (late factor 1) is remembered for eight measurements
        c.record(0.95, 1.0);
        assert_eq!(c.first_estimate(), 1.0);
        for _ in 0..7 {
            c.record(0.002, 0.002);
        }
        assert_eq!(c.first_estimate(), 1.0);
        c.record(0.002, 0.002);
        assert_eq!(c.first_estimate(), 0.002);
        // steps without a late measurement: the estimate for eight of
        // them, withheld from then on, back at the next measurement
        for k in 0..CONTRACTION_REFRESH {
            assert_eq!(c.first_estimate(), 0.002, "{k} unmeasured");
            assert!(!c.needs_measurement());
            c.record(f64::NAN, f64::NAN);
            assert_eq!(c.floor(), 0.002);
        }
        assert_eq!(c.first_estimate(), f64::INFINITY);
        assert!(c.needs_measurement());
        c.record(0.004, f64::NAN);
        assert!(c.needs_measurement());
        c.record(0.003, 0.003);
        assert_eq!(c.first_estimate(), 0.003);
    }

    /// Each contact configuration has its own window: eight factors
    /// measured in configuration 1 are offered there and not in
    /// configuration 2, which starts empty; steps recorded in 2 age 1's
    /// window (withheld after [`CONTRACTION_REFRESH`] of them); beyond
    /// [`CONFIGURATIONS`] configurations the least recently seen one is
    /// forgotten.
    #[test]
    fn each_configuration_keeps_its_own_factors() {
        let mut b = ByConfiguration::default();
        let one = b.slot(1);
        for _ in 0..CONTRACTION_WINDOW {
            b.record(one, 0.01, 0.01);
        }
        let one = b.slot(1);
        assert_eq!(b.at(one).first_estimate(), 0.01);
        let two = b.slot(2);
        assert_ne!(one, two);
        assert_eq!(b.at(two).first_estimate(), f64::INFINITY);
        assert!(b.at(two).needs_measurement());
        for _ in 0..CONTRACTION_WINDOW {
            b.record(two, 0.04, 0.04);
        }
        // each its own
        let two = b.slot(2);
        assert_eq!(b.at(two).first_estimate(), 0.04);
        let one = b.slot(1);
        assert_eq!(b.at(one).first_estimate(), 0.01, "eight steps in 2 leave 1 recent");
        // steps in configuration 2 age configuration 1
        let two = b.slot(2);
        for _ in 0..CONTRACTION_REFRESH - CONTRACTION_WINDOW as u32 {
            b.record(two, f64::NAN, f64::NAN);
        }
        let one = b.slot(1);
        assert_eq!(
            b.at(one).first_estimate(),
            f64::INFINITY,
            "stale after 32 steps elsewhere"
        );
        // for 2 itself those were 24 steps without a measurement: still
        // recent, stale after eight more
        let two = b.slot(2);
        assert_eq!(b.at(two).first_estimate(), 0.04);
        for _ in 0..CONTRACTION_WINDOW {
            b.record(two, f64::NAN, f64::NAN);
        }
        let two = b.slot(2);
        assert_eq!(b.at(two).first_estimate(), f64::INFINITY);
        // as the force solve uses it, a lookup and a record a step: a
        // window ages by one step a step, stale after 32 steps without a
        // measurement, not sooner
        let mut b = ByConfiguration::default();
        for _ in 0..CONTRACTION_WINDOW {
            let i = b.slot(7);
            b.record(i, 0.03, 0.03);
        }
        for k in 0..CONTRACTION_REFRESH {
            let i = b.slot(7);
            assert_eq!(b.at(i).first_estimate(), 0.03, "{k} steps without a measurement");
            b.record(i, f64::NAN, f64::NAN);
        }
        let i = b.slot(7);
        assert_eq!(b.at(i).first_estimate(), f64::INFINITY);
        // more configurations than slots: the least recently seen goes
        // (the floor, the factor recorded, tells a kept set from a new one)
        let mut b = ByConfiguration::default();
        for key in 0..CONFIGURATIONS as u64 {
            let i = b.slot(key);
            b.record(i, 0.02, 0.02);
        }
        let i = b.slot(0);
        assert_eq!(b.at(i).floor(), 0.02);
        // 0 was just seen: key 1 is the least recent and makes room
        let i = b.slot(100);
        assert_eq!(b.at(i).floor(), 1.0);
        for key in [0, 2, 7] {
            let i = b.slot(key);
            assert_eq!(b.at(i).floor(), 0.02, "key {key} kept");
        }
        let i = b.slot(1);
        assert_eq!(b.at(i).floor(), 1.0, "key 1 was forgotten");
    }

    /// The supports' keys combined tell apart every pair of keys of two
    /// supports in the states of their first two slots (0-63 each: 3 bits
    /// a slot); one support's key is its own, and a third support's key
    /// changes the whole.
    #[test]
    fn combined_keys_tell_every_pair_of_supports_apart() {
        let mut seen = std::collections::HashMap::new();
        for a in 0..64u64 {
            for b in 0..64u64 {
                let k = combine_keys(combine_keys(0, a), b);
                if let Some(other) = seen.insert(k, (a, b)) {
                    panic!("({a}, {b}) and {other:?} share the key {k}");
                }
            }
        }
        assert_eq!(combine_keys(0, 5), 5, "one support: its own key");
        let two = combine_keys(combine_keys(0, 3), 4);
        assert_ne!(combine_keys(two, 1), combine_keys(two, 2));
    }

    /// A step measures the window's factor (a third evaluation) only while
    /// one of the last [`PLAUSIBLE_MEMORY`] contact steps had a first
    /// residual the estimate could have accepted: `r rho / (1 - rho) <=
    /// eps_F`, with the window's factor, or 0.05 while it holds none.
    #[test]
    fn a_step_measures_only_where_one_evaluation_could_do() {
        let mut c = Contractions::default();
        assert!(c.needs_measurement());
        assert!(!c.should_measure(), "nothing plausible seen yet");
        let typical = TYPICAL_CONTRACTION / (1.0 - TYPICAL_CONTRACTION);
        // just inside and just outside the bound at eps_F = 1e-4
        c.record_first(0.99e-4 / typical, 1e-4);
        assert!(c.should_measure());
        c.record_first(f64::NAN, 1e-4);
        assert!(c.should_measure(), "free flight changes nothing");
        for k in 0..PLAUSIBLE_MEMORY {
            assert!(c.should_measure(), "{k} implausible steps");
            c.record_first(1.01e-4 / typical, 1e-4);
        }
        assert!(!c.should_measure());
        // the same residuals at eps_F = 1e-6: never plausible
        let mut c = Contractions::default();
        for _ in 0..100 {
            c.record_first(1e-3, 1e-6);
        }
        assert!(!c.should_measure());
        // with a full window, its largest factor judges: 3e-3 at rho = 0.01
        // passes 1e-4 (3.03e-5), at the typical 0.05 it would not (1.58e-4)
        for _ in 0..CONTRACTION_WINDOW {
            c.record(0.01, 0.01);
        }
        assert!(!c.needs_measurement());
        assert!(!c.plausible());
        c.record_first(3e-3, 1e-4);
        assert!(c.plausible());
        let mut d = Contractions::default();
        d.record_first(3e-3, 1e-4);
        assert!(!d.plausible());
    }

    #[test]
    fn bands_follow_the_nonzero_rows() {
        // 10 modes: row 0 non-zero on modes 0..5, row 1 on 5..10, row 2 nowhere
        let nm = 10;
        let mut shapes = vec![0.0; 3 * nm];
        for (i, x) in shapes[..5].iter_mut().enumerate() {
            *x = 1.0 + i as f64;
        }
        for i in 5..nm {
            shapes[nm + i] = -(i as f64);
        }
        let b = bands(&shapes, 3, nm);
        // chunks: 0 (modes 0-3: row 0), 1 (4-7: rows 0, 1), 2 (8-9: row 1)
        assert_eq!(b.len(), 3);
        assert_eq!((b[0].lo, b[0].hi, b[0].rows.clone()), (0, 1, vec![0]));
        assert_eq!((b[1].lo, b[1].hi, b[1].rows.clone()), (1, 2, vec![0, 1]));
        assert_eq!((b[2].lo, b[2].hi, b[2].rows.clone()), (2, 3, vec![1]));
        // reconstruction equals the plain dot product
        let x: Vec<f64> = (0..12)
            .map(|i| if i < nm { 0.1 * i as f64 - 0.3 } else { 0.0 })
            .collect();
        let mut out = vec![7.0; 3];
        reconstruct(&b, chunks(&x), &mut out);
        for r in 0..2 {
            let exact: f64 = (0..nm).map(|i| shapes[r * nm + i] * x[i]).sum();
            assert!((out[r] - exact).abs() < 1e-14, "row {r}: {} vs {exact}", out[r]);
        }
        assert_eq!(out[2], 7.0, "a row in no band is left alone");
        // projection equals phi^T f
        let f = [2.0, -0.5, 100.0];
        let mut pc = vec![0.0; 12];
        project_bands(&b, &f, chunks_mut(&mut pc));
        for i in 0..nm {
            let exact = shapes[i] * f[0] + shapes[nm + i] * f[1];
            assert!((pc[i] - exact).abs() < 1e-14, "mode {i}: {} vs {exact}", pc[i]);
        }
    }

    #[test]
    fn fused_reconstruction_equals_the_separate_pass() {
        // 14 modes; rows 0-9 on modes 0..8 (a band of 10 rows: the wide
        // path), rows 10-12 on modes 8..14 (3 rows: fused)
        let nm = 14;
        let nr = 13;
        let mut shapes = vec![0.0; nr * nm];
        for r in 0..nr {
            let modes = if r < 10 { 0..8 } else { 8..nm };
            for i in modes {
                shapes[r * nm + i] = ((r * 7 + i * 3) % 11) as f64 * 0.1 - 0.45;
            }
        }
        let b = bands(&shapes, nr, nm);
        assert_eq!(b.len(), 2);
        assert_eq!((b[0].rows.len(), b[1].rows.len()), (10, 3));
        let omega: Vec<f64> = (0..nm).map(|i| 50.0 * (i + 1) as f64).collect();
        let patterns = vec![vec![0.2; nm], vec![-0.1; nm]];
        let (coef, _) = mode_chunks(&omega, &vec![0.01; nm], &patterns, 1e-4);
        let segs = segments(&b, coef.len());
        let q: Vec<f64> = (0..16)
            .map(|i| if i < nm { 1e-3 * (i as f64 - 6.5) } else { 0.0 })
            .collect();
        let qd: Vec<f64> = (0..16)
            .map(|i| if i < nm { 0.1 - 0.01 * i as f64 } else { 0.0 })
            .collect();
        let pc = vec![0.0; 16];
        let (mut qs, mut qds) = (vec![0.0; 16], vec![0.0; 16]);
        let mut u = vec![0.0; nr];
        predict_pass(
            &coef,
            &segs,
            &b,
            chunks(&q),
            chunks(&qd),
            chunks(&pc),
            [0.3, 0.7],
            chunks_mut(&mut qs),
            chunks_mut(&mut qds),
            &mut u,
            None,
        );
        let mut separate = vec![0.0; nr];
        reconstruct(&b, chunks(&qs), &mut separate);
        assert_eq!(u, separate, "the fused and separate sums are the same sums");
        for r in 0..nr {
            let exact: f64 = (0..nm).map(|i| shapes[r * nm + i] * qs[i]).sum();
            assert!((u[r] - exact).abs() <= 1e-15, "row {r}: {} vs {exact}", u[r]);
        }
        // and the portable kernel gives the same numbers as the dispatched one
        let (mut qs2, mut qds2) = (vec![0.0; 16], vec![0.0; 16]);
        let mut u2 = vec![0.0; nr];
        predict_generic::<Portable>(
            &coef,
            &segs,
            &b,
            chunks(&q),
            chunks(&qd),
            chunks(&pc),
            [0.3, 0.7],
            chunks_mut(&mut qs2),
            chunks_mut(&mut qds2),
            &mut u2,
            None,
        );
        assert_eq!((qs, qds, u), (qs2, qds2, u2));
    }

    #[test]
    fn linear_modal_matches_the_integrator_without_contact() {
        let omega = vec![100.0, 700.0, 2500.0, 9000.0, 15000.0];
        let nm = omega.len();
        let g0: Vec<f64> = (0..nm).map(|i| 0.3 - 0.1 * i as f64).collect();
        let g1: Vec<f64> = (0..nm).map(|i| 0.05 * (i as f64 + 1.0)).collect();
        let obs: Vec<f64> = (0..nm).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let sys = ModalSystem {
            omega: omega.clone(),
            zeta: vec![0.02; nm],
            contact_shapes: obs.clone(),
            n_contact_dofs: 1,
            load_patterns: vec![g0, g1],
        };
        let dt = 1e-5;
        let load = |k: usize| [(k as f64 * 0.01).sin(), 0.5 + (k as f64 * 0.003).cos()];
        let mut lin = LinearModal::new(&sys, dt, &[1e-4; 5], &[0.0; 5], &load(0));
        let free = ModalSystem {
            contact_shapes: vec![],
            n_contact_dofs: 0,
            ..sys
        };
        let mut integ = Integrator::new(free, dt, 1e-9, 1, &mut []);
        let mut st = integ.initial_state(vec![1e-4; 5], vec![0.0; 5], &load(0), &mut []);
        for k in 1..2000 {
            lin.step(&load(k));
            integ.step(&mut st, &load(k), &mut []);
        }
        for i in 0..nm {
            assert!((lin.q()[i] - st.q[i]).abs() <= 1e-15 * st.q[i].abs().max(1e-12));
        }
        let u: f64 = (0..nm).map(|i| obs[i] * st.q[i]).sum();
        assert!((lin.observed()[0] - u).abs() < 1e-15);
        let rel = (lin.energy.input_j - integ.energy.input_j).abs() / integ.energy.input_j.abs();
        assert!(
            rel < 1e-12,
            "input work {} vs {}",
            lin.energy.input_j,
            integ.energy.input_j
        );
    }

    #[test]
    fn companion_gives_the_numbers_of_a_linear_modal() {
        // a contact system (one DOF, a stiff stop) carrying a linear
        // companion that observes two rows; against a separate LinearModal
        use crate::case::Friction;
        let omega = vec![120.0, 800.0, 3100.0, 9000.0, 21000.0, 40000.0];
        let nm = omega.len();
        let g0: Vec<f64> = (0..nm).map(|i| 0.4 - 0.07 * i as f64).collect();
        let g1: Vec<f64> = (0..nm).map(|i| 0.02 * (i as f64 + 1.0)).collect();
        let obs: Vec<f64> = (0..2 * nm).map(|j| ((j * 5) % 7) as f64 * 0.3 - 0.9).collect();
        let lin_sys = ModalSystem {
            omega: omega.clone(),
            zeta: vec![0.01; nm],
            contact_shapes: obs.clone(),
            n_contact_dofs: 2,
            load_patterns: vec![g0, g1],
        };
        let mut shapes = vec![0.0; 6 * nm];
        for (i, x) in shapes[nm..2 * nm].iter_mut().enumerate() {
            *x = 0.5 / (1.0 + i as f64); // the uy row
        }
        let mut supports = vec![crate::canonical::single_node_stop(1e-6, 1e6, 0.0, Friction::None)];
        let sys = ModalSystem {
            contact_shapes: shapes,
            n_contact_dofs: 6,
            ..lin_sys.clone()
        };
        let dt = 2e-6;
        let load = |k: usize| [2e-3 * (k as f64 * 0.002).sin(), 1e-3 * (k as f64 * 0.0013).cos()];
        let (q0, qd0) = (vec![1e-6; nm], vec![0.0; nm]);
        let mut integ = Integrator::new(sys, dt, 1e-9, 50, &mut supports);
        integ.attach_companion(&obs, 2, &q0, &qd0);
        let mut st = integ.initial_state(q0.clone(), qd0.clone(), &load(0), &mut supports);
        let mut lin = LinearModal::new(&lin_sys, dt, &q0, &qd0, &load(0));
        lin.track_energy = false;
        let mut contact_steps = 0;
        for k in 1..20_000 {
            integ.step(&mut st, &load(k), &mut supports);
            lin.step(&load(k));
            if st.f_c.iter().any(|&f| f != 0.0) {
                contact_steps += 1;
            }
            assert_eq!(integ.companion_observed().unwrap(), lin.observed(), "step {k}");
        }
        assert!(contact_steps > 0, "the contact system should touch the stop");
    }
}
