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
//! `h_2 = (2/dt) h_1`. The loops over modes are plain element-wise updates
//! that the compiler vectorises. Since the step is linear in the contact
//! force, the contact DOFs at the
//! end of the step are `u_c = u_c* + G f_c` with `u_c*` the contact-free
//! prediction and `G = phi_c diag(1/k_hat) phi_c^T` the step flexibility; and
//! `v_c = (2/dt)(u_c - u_c,n) - v_c,n` exactly. The pseudo-force loop
//! iterates `f^j = F(u_c* + G f^{j-1}, v_c(f^{j-1}))`, starting from the
//! previous step's force, until
//! `|f^j - f^{j-1}| <= eps_F |f^j|` (Euclidean norms over all contact DOFs),
//! or the iteration cap. Each iteration costs O(n_c^2); the modal
//! coordinates are updated once per step in O(n_modes n_c). Only the
//! contact DOFs are reconstructed inside the loop.

use crate::contact::SupportContact;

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
    /// Modal displacements.
    pub q: Vec<f64>,
    /// Modal velocities.
    pub qd: Vec<f64>,
    /// Contact DOF displacements.
    pub u_c: Vec<f64>,
    /// Contact DOF velocities.
    pub v_c: Vec<f64>,
    /// Converged contact forces.
    pub f_c: Vec<f64>,
    /// Modal external force at this time.
    pub p_ext: Vec<f64>,
    /// Modal contact force at this time (`phi_c^T f_c`).
    pub p_contact: Vec<f64>,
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
    /// Steps that reached the iteration cap without converging.
    pub capped_steps: u64,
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

/// Sum of element-wise products with four partial sums (vectorisable).
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// The modal Newmark pseudo-force integrator.
pub struct Integrator {
    sys: ModalSystem,
    dt: f64,
    // per-mode trapezoidal transition y_{n+1} = T y_n + h s
    t11: Vec<f64>,
    t12: Vec<f64>,
    t21: Vec<f64>,
    t22: Vec<f64>,
    h1: Vec<f64>,
    h2: Vec<f64>,
    damping: Vec<f64>,
    flex: Vec<f64>,
    /// G restricted to the active DOFs, dense row major.
    flex_act: Vec<f64>,
    /// Gathered forces on the active DOFs.
    f_act: Vec<f64>,
    /// Contact DOFs that some retained mode moves (the others stay 0).
    active: Vec<usize>,
    /// Per contact DOF, the range of modes where its shape is non-zero.
    ranges: Vec<(usize, usize)>,
    inactive: Vec<usize>,
    tol: f64,
    max_iter: u32,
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
    dq: Vec<f64>,
    f_avg: Vec<f64>,
    d_avg: Vec<f64>,
    offsets: Vec<usize>,
}

impl Integrator {
    /// New integrator for `sys` with time step `dt` (s), tolerance `eps_F`
    /// and iteration cap. `supports` receive their flexibility blocks.
    pub fn new(sys: ModalSystem, dt: f64, tol: f64, max_iter: u32, supports: &mut [SupportContact]) -> Integrator {
        let nm = sys.n_modes();
        let nc = sys.n_contact_dofs;
        let (mut t11, mut t12, mut t21, mut t22, mut h1, mut h2) = (
            vec![0.0; nm],
            vec![0.0; nm],
            vec![0.0; nm],
            vec![0.0; nm],
            vec![0.0; nm],
            vec![0.0; nm],
        );
        let damping: Vec<f64> = (0..nm).map(|i| 2.0 * sys.zeta[i] * sys.omega[i]).collect();
        for i in 0..nm {
            let w2 = sys.omega[i] * sys.omega[i];
            let c = damping[i];
            let hd = 0.5 * dt;
            // M = I - dt/2 F = [[1, -hd], [hd w2, 1 + hd c]], P = I + dt/2 F
            let det = (1.0 + hd * c) + hd * hd * w2;
            let (m11, m12, m21, m22) = ((1.0 + hd * c) / det, hd / det, -hd * w2 / det, 1.0 / det);
            let (p11, p12, p21, p22) = (1.0, hd, -hd * w2, 1.0 - hd * c);
            t11[i] = m11 * p11 + m12 * p21;
            t12[i] = m11 * p12 + m12 * p22;
            t21[i] = m21 * p11 + m22 * p21;
            t22[i] = m21 * p12 + m22 * p22;
            h1[i] = m12 * hd;
            h2[i] = m22 * hd;
        }
        let active: Vec<usize> = (0..nc)
            .filter(|&c| sys.contact_shapes[c * nm..(c + 1) * nm].iter().any(|&x| x != 0.0))
            .collect();
        let inactive: Vec<usize> = (0..nc).filter(|c| !active.contains(c)).collect();
        let ranges: Vec<(usize, usize)> = (0..nc)
            .map(|c| {
                let row = &sys.contact_shapes[c * nm..(c + 1) * nm];
                let lo = row.iter().position(|&x| x != 0.0).unwrap_or(0);
                let hi = row.iter().rposition(|&x| x != 0.0).map_or(0, |i| i + 1);
                (lo, hi.max(lo))
            })
            .collect();
        let mut flex = vec![0.0; nc * nc];
        for &a in &active {
            for &b in &active {
                flex[a * nc + b] = (0..nm)
                    .map(|i| sys.contact_shapes[a * nm + i] * h1[i] * sys.contact_shapes[b * nm + i])
                    .sum();
            }
        }
        let na = active.len();
        let mut flex_act = vec![0.0; na * na];
        for (i, &a) in active.iter().enumerate() {
            for (j, &b) in active.iter().enumerate() {
                flex_act[i * na + j] = flex[a * nc + b];
            }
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
            s.set_flexibility(&blk);
            o += n;
        }
        offsets.push(o);
        assert_eq!(o, nc, "contact DOF count must match the supports");
        Integrator {
            dt,
            t11,
            t12,
            t21,
            t22,
            h1,
            h2,
            damping,
            flex,
            f_act: vec![0.0; na],
            flex_act,
            active,
            ranges,
            inactive,
            tol,
            max_iter: max_iter.max(1),
            stats: IterationStats::default(),
            energy: EnergyTerms::default(),
            track_energy: true,
            q_star: vec![0.0; nm],
            qd_star: vec![0.0; nm],
            u_star: vec![0.0; nc],
            v_star: vec![0.0; nc],
            u_try: vec![0.0; nc],
            v_try: vec![0.0; nc],
            f_old: vec![0.0; nc],
            f_new: vec![0.0; nc],
            dq: vec![0.0; nm],
            f_avg: vec![0.0; nm],
            d_avg: vec![0.0; nm],
            offsets,
            sys,
        }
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

    /// Initial state: modal displacements `q0`, velocities `qd0`, external
    /// modal force `p0`; contact forces are evaluated at this state.
    pub fn initial_state(
        &mut self,
        q0: Vec<f64>,
        qd0: Vec<f64>,
        p0: Vec<f64>,
        supports: &mut [SupportContact],
    ) -> State {
        let nm = self.sys.n_modes();
        let nc = self.sys.n_contact_dofs;
        let mut st = State {
            step: 0,
            time_s: 0.0,
            u_c: vec![0.0; nc],
            v_c: vec![0.0; nc],
            f_c: vec![0.0; nc],
            q: q0,
            qd: qd0,
            p_ext: p0,
            p_contact: vec![0.0; nm],
        };
        for c in 0..nc {
            let row = &self.sys.contact_shapes[c * nm..(c + 1) * nm];
            st.u_c[c] = dot(row, &st.q);
            st.v_c[c] = dot(row, &st.qd);
        }
        let zero = vec![0.0; nc];
        for (k, s) in supports.iter_mut().enumerate() {
            let (a, b) = (self.offsets[k], self.offsets[k + 1]);
            s.evaluate(
                &st.u_c[a..b],
                &st.v_c[a..b],
                &zero[a..b],
                2.0 / self.dt,
                &mut st.f_c[a..b],
            );
            s.commit();
        }
        project(&self.sys, &self.active, &self.ranges, &st.f_c, &mut st.p_contact);
        st
    }

    /// Advance one step. `p_next` is the modal external force at
    /// `t_{n+1}`. Returns the number of pseudo-force iterations.
    pub fn step(&mut self, st: &mut State, p_next: &[f64], supports: &mut [SupportContact]) -> u32 {
        let nm = self.sys.n_modes();
        let two_dt = 2.0 / self.dt;
        // contact-free prediction: y* = T y_n + h (p_n + p_ext,n+1)
        predict(
            &self.t11,
            &self.t12,
            &self.t21,
            &self.t22,
            &self.h1,
            &self.h2,
            &st.q,
            &st.qd,
            &st.p_ext,
            &st.p_contact,
            p_next,
            &mut self.q_star,
            &mut self.qd_star,
        );
        let mut iters = 0u32;
        if !self.active.is_empty() {
            for &a in &self.active {
                let (lo, hi) = self.ranges[a];
                let row = &self.sys.contact_shapes[a * nm + lo..a * nm + hi];
                self.u_star[a] = dot(row, &self.q_star[lo..hi]);
                // formed once per step from the Newmark relation; the
                // difference u* - u_n is taken outside the loop so that the
                // iterates (and force-balance sticking forces) stay exact
                self.v_star[a] = two_dt * (self.u_star[a] - st.u_c[a]) - st.v_c[a];
            }
            self.f_old.copy_from_slice(&st.f_c);
            loop {
                iters += 1;
                let na = self.active.len();
                for (j, &b) in self.active.iter().enumerate() {
                    self.f_act[j] = self.f_old[b];
                }
                for (i, &a) in self.active.iter().enumerate() {
                    let gf = dot(&self.flex_act[i * na..(i + 1) * na], &self.f_act);
                    self.u_try[a] = self.u_star[a] + gf;
                    self.v_try[a] = self.v_star[a] + two_dt * gf;
                }
                for (k, s) in supports.iter_mut().enumerate() {
                    let (a, b) = (self.offsets[k], self.offsets[k + 1]);
                    s.evaluate(
                        &self.u_try[a..b],
                        &self.v_try[a..b],
                        &self.f_old[a..b],
                        two_dt,
                        &mut self.f_new[a..b],
                    );
                }
                let mut dn = 0.0;
                let mut fnrm = 0.0;
                for &a in &self.active {
                    let d = self.f_new[a] - self.f_old[a];
                    dn += d * d;
                    fnrm += self.f_new[a] * self.f_new[a];
                }
                let converged = dn <= self.tol * self.tol * fnrm;
                std::mem::swap(&mut self.f_old, &mut self.f_new);
                if converged {
                    break;
                }
                if iters >= self.max_iter {
                    self.stats.capped_steps += 1;
                    break;
                }
            }
            // forces on DOFs no mode moves do no work and are dropped
            for &c in &self.inactive {
                self.f_old[c] = 0.0;
            }
            // f_old holds the last evaluated force; the contact DOFs
            // consistent with it:
            let mut work = 0.0;
            let na = self.active.len();
            for (j, &b) in self.active.iter().enumerate() {
                self.f_act[j] = self.f_old[b];
            }
            for (i, &a) in self.active.iter().enumerate() {
                let gf = dot(&self.flex_act[i * na..(i + 1) * na], &self.f_act);
                let u_new = self.u_star[a] + gf;
                // contact work, trapezoidal: the exact discrete work of
                // average-acceleration Newmark
                work += (u_new - st.u_c[a]) * 0.5 * (self.f_old[a] + st.f_c[a]);
                st.u_c[a] = u_new;
                st.v_c[a] = self.v_star[a] + two_dt * gf;
            }
            self.energy.contact_work_j += work;
            for s in supports.iter_mut() {
                s.commit();
            }
            st.f_c.copy_from_slice(&self.f_old);
        }
        project(&self.sys, &self.active, &self.ranges, &st.f_c, &mut st.p_contact);
        // modal update; then the energy terms as vectorisable reductions
        let (input, damp) = if self.track_energy {
            update(
                &self.q_star,
                &self.qd_star,
                &self.h1,
                &self.h2,
                &self.damping,
                &st.p_contact,
                p_next,
                &mut st.q,
                &mut st.qd,
                &mut st.p_ext,
                &mut self.dq,
                &mut self.f_avg,
                &mut self.d_avg,
            );
            (dot(&self.dq, &self.f_avg), dot(&self.dq, &self.d_avg))
        } else {
            update_state(
                &self.q_star,
                &self.qd_star,
                &self.h1,
                &self.h2,
                &st.p_contact,
                p_next,
                &mut st.q,
                &mut st.qd,
                &mut st.p_ext,
            );
            (0.0, 0.0)
        };
        self.energy.input_j += input;
        self.energy.modal_damping_j += damp;
        st.step += 1;
        st.time_s = st.step as f64 * self.dt;
        self.stats.steps += 1;
        self.stats.total_iterations += iters as u64;
        self.stats.max_iterations = self.stats.max_iterations.max(iters);
        iters
    }

    /// Mechanical energy (kinetic + modal strain) of a state (J).
    pub fn mechanical_energy(&self, st: &State) -> f64 {
        (0..self.sys.n_modes())
            .map(|i| 0.5 * st.qd[i] * st.qd[i] + 0.5 * (self.sys.omega[i] * st.q[i]).powi(2))
            .sum()
    }
}

/// Modal contact force `phi_c^T f` over the active contact DOFs.
fn project(sys: &ModalSystem, active: &[usize], ranges: &[(usize, usize)], f: &[f64], out: &mut [f64]) {
    let nm = sys.n_modes();
    out.iter_mut().for_each(|x| *x = 0.0);
    for &c in active {
        let fc = f[c];
        if fc != 0.0 {
            let (lo, hi) = ranges[c];
            let row = &sys.contact_shapes[c * nm + lo..c * nm + hi];
            for (p, phi) in out[lo..hi].iter_mut().zip(row) {
                *p += phi * fc;
            }
        }
    }
}

/// `y* = T y + h (p_n + p_contact,n + p_ext,n+1)` per mode. The kernels are
/// free functions taking each array as its own slice parameter, so that the
/// compiler knows they do not alias and vectorises the loops.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn predict(
    t11: &[f64],
    t12: &[f64],
    t21: &[f64],
    t22: &[f64],
    h1: &[f64],
    h2: &[f64],
    q: &[f64],
    qd: &[f64],
    pe: &[f64],
    pc: &[f64],
    pn: &[f64],
    qs: &mut [f64],
    qds: &mut [f64],
) {
    let n = qs.len();
    let (t11, t12, t21, t22, h1, h2) = (&t11[..n], &t12[..n], &t21[..n], &t22[..n], &h1[..n], &h2[..n]);
    let (q, qd, pe, pc, pn, qds) = (&q[..n], &qd[..n], &pe[..n], &pc[..n], &pn[..n], &mut qds[..n]);
    for i in 0..n {
        let s = pe[i] + pc[i] + pn[i];
        qs[i] = t11[i] * q[i] + t12[i] * qd[i] + h1[i] * s;
        qds[i] = t21[i] * q[i] + t22[i] * qd[i] + h2[i] * s;
    }
}

/// `q = q* + h1 pc`, `qd = qd* + h2 pc`, with the increments and averages
/// the energy terms need.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn update(
    qs: &[f64],
    qds: &[f64],
    h1: &[f64],
    h2: &[f64],
    c: &[f64],
    pc: &[f64],
    pn: &[f64],
    q: &mut [f64],
    qd: &mut [f64],
    pe: &mut [f64],
    dq: &mut [f64],
    fa: &mut [f64],
    fd: &mut [f64],
) {
    let n = q.len();
    let (qs, qds, h1, h2, c, pc, pn) = (&qs[..n], &qds[..n], &h1[..n], &h2[..n], &c[..n], &pc[..n], &pn[..n]);
    let (qd, pe, dq, fa, fd) = (&mut qd[..n], &mut pe[..n], &mut dq[..n], &mut fa[..n], &mut fd[..n]);
    for i in 0..n {
        let q_new = qs[i] + h1[i] * pc[i];
        let qd_new = qds[i] + h2[i] * pc[i];
        dq[i] = q_new - q[i];
        fa[i] = 0.5 * (pn[i] + pe[i]);
        fd[i] = 0.5 * c[i] * (qd_new + qd[i]);
        q[i] = q_new;
        qd[i] = qd_new;
        pe[i] = pn[i];
    }
}

/// [`update`] without the energy terms.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn update_state(
    qs: &[f64],
    qds: &[f64],
    h1: &[f64],
    h2: &[f64],
    pc: &[f64],
    pn: &[f64],
    q: &mut [f64],
    qd: &mut [f64],
    pe: &mut [f64],
) {
    let n = q.len();
    let (qs, qds, h1, h2, pc, pn) = (&qs[..n], &qds[..n], &h1[..n], &h2[..n], &pc[..n], &pn[..n]);
    let (qd, pe) = (&mut qd[..n], &mut pe[..n]);
    for i in 0..n {
        q[i] = qs[i] + h1[i] * pc[i];
        qd[i] = qds[i] + h2[i] * pc[i];
        pe[i] = pn[i];
    }
}
