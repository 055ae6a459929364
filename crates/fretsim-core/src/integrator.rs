//! Modal Newmark average-acceleration integration with the pseudo-force
//! iteration of HWD05 Sect. 2.3.
//!
//! Modal equations (mass-normalised modes, Eq. 29 projected):
//! `q_i'' + 2 zeta_i omega_i q_i' + omega_i^2 q_i = Q_i(t) + phi_c,i^T f_c`,
//! `Q_i` the modal external force (N kg^-1/2), `f_c` the generalized contact
//! forces on the contact DOFs and `phi_c` the mode shapes at those DOFs.
//!
//! Newmark with beta = 1/4, gamma = 1/2 (unconditionally stable, no
//! numerical damping). Per mode, `q_{n+1} = (p_{n+1} + h_n) / k_hat`, with
//! `k_hat = omega^2 + 2 zeta omega (2/dt) + 4/dt^2` and `h_n` from the state at
//! `t_n`. Since this is linear in the contact force, the contact DOFs at the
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
    /// Modal accelerations.
    pub qdd: Vec<f64>,
    /// Contact DOF displacements.
    pub u_c: Vec<f64>,
    /// Contact DOF velocities.
    pub v_c: Vec<f64>,
    /// Converged contact forces.
    pub f_c: Vec<f64>,
    /// Modal external force at this time.
    pub p_ext: Vec<f64>,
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

/// The modal Newmark pseudo-force integrator.
pub struct Integrator {
    sys: ModalSystem,
    dt: f64,
    k_hat_inv: Vec<f64>,
    flex: Vec<f64>,
    tol: f64,
    max_iter: u32,
    /// Iteration counters.
    pub stats: IterationStats,
    /// Energy accumulators (reset by the driver at the end of the transient).
    pub energy: EnergyTerms,
    // scratch
    q_star: Vec<f64>,
    u_star: Vec<f64>,
    v_star: Vec<f64>,
    u_try: Vec<f64>,
    v_try: Vec<f64>,
    f_old: Vec<f64>,
    f_new: Vec<f64>,
    p_new: Vec<f64>,
    offsets: Vec<usize>,
}

impl Integrator {
    /// New integrator for `sys` with time step `dt` (s), tolerance `eps_F`
    /// and iteration cap. `supports` receive their flexibility blocks.
    pub fn new(sys: ModalSystem, dt: f64, tol: f64, max_iter: u32, supports: &mut [SupportContact]) -> Integrator {
        let nm = sys.n_modes();
        let nc = sys.n_contact_dofs;
        let k_hat_inv: Vec<f64> = (0..nm)
            .map(|i| {
                let w = sys.omega[i];
                1.0 / (w * w + 2.0 * sys.zeta[i] * w * 2.0 / dt + 4.0 / (dt * dt))
            })
            .collect();
        let mut flex = vec![0.0; nc * nc];
        for a in 0..nc {
            for b in 0..nc {
                flex[a * nc + b] = (0..nm)
                    .map(|i| sys.contact_shapes[a * nm + i] * k_hat_inv[i] * sys.contact_shapes[b * nm + i])
                    .sum();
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
            k_hat_inv,
            flex,
            tol,
            max_iter: max_iter.max(1),
            stats: IterationStats::default(),
            energy: EnergyTerms::default(),
            q_star: vec![0.0; nm],
            u_star: vec![0.0; nc],
            v_star: vec![0.0; nc],
            u_try: vec![0.0; nc],
            v_try: vec![0.0; nc],
            f_old: vec![0.0; nc],
            f_new: vec![0.0; nc],
            p_new: vec![0.0; nm],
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
    /// force `p0`; contact forces are evaluated and the accelerations set
    /// from the equations of motion.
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
            qdd: vec![0.0; nm],
            q: q0,
            qd: qd0,
            p_ext: p0,
        };
        self.contact_dofs(&st.q, &mut st.u_c);
        self.contact_dofs(&st.qd, &mut st.v_c);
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
        for i in 0..nm {
            let w = self.sys.omega[i];
            let pc = self.project(i, &st.f_c);
            st.qdd[i] = st.p_ext[i] + pc - 2.0 * self.sys.zeta[i] * w * st.qd[i] - w * w * st.q[i];
        }
        st
    }

    fn contact_dofs(&self, q: &[f64], out: &mut [f64]) {
        let nm = self.sys.n_modes();
        for (c, o) in out.iter_mut().enumerate() {
            let row = &self.sys.contact_shapes[c * nm..(c + 1) * nm];
            *o = row.iter().zip(q).map(|(a, b)| a * b).sum();
        }
    }

    #[inline]
    fn project(&self, mode: usize, f: &[f64]) -> f64 {
        let nm = self.sys.n_modes();
        f.iter()
            .enumerate()
            .map(|(c, fc)| self.sys.contact_shapes[c * nm + mode] * fc)
            .sum()
    }

    /// Advance one step. `p_next` is the modal external force at
    /// `t_{n+1}`. Returns the number of pseudo-force iterations.
    pub fn step(&mut self, st: &mut State, p_next: &[f64], supports: &mut [SupportContact]) -> u32 {
        let nm = self.sys.n_modes();
        let nc = self.sys.n_contact_dofs;
        let dt = self.dt;
        let a0 = 4.0 / (dt * dt);
        let a1 = 4.0 / dt;
        let two_dt = 2.0 / dt;
        // contact-free prediction
        for i in 0..nm {
            let c = 2.0 * self.sys.zeta[i] * self.sys.omega[i];
            let h = a0 * st.q[i] + a1 * st.qd[i] + st.qdd[i] + c * (two_dt * st.q[i] + st.qd[i]);
            self.q_star[i] = (p_next[i] + h) * self.k_hat_inv[i];
        }
        let mut iters = 0u32;
        if nc > 0 {
            {
                let (q_star, u_star) = (&self.q_star, &mut self.u_star);
                for (c, o) in u_star.iter_mut().enumerate() {
                    let row = &self.sys.contact_shapes[c * nm..(c + 1) * nm];
                    *o = row.iter().zip(q_star).map(|(a, b)| a * b).sum();
                }
            }
            // contact-free velocity prediction, formed once per step: the
            // difference u* - u_n cancels digits when the displacement is
            // large, and doing it inside the loop would make the iterates
            // (and force-balance sticking forces) noisy
            for a in 0..nc {
                self.v_star[a] = two_dt * (self.u_star[a] - st.u_c[a]) - st.v_c[a];
            }
            self.f_old.copy_from_slice(&st.f_c);
            loop {
                iters += 1;
                // trial contact DOF state with the previous iterate's force
                for a in 0..nc {
                    let g = &self.flex[a * nc..(a + 1) * nc];
                    let gf: f64 = g.iter().zip(&self.f_old).map(|(x, y)| x * y).sum();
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
                for a in 0..nc {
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
            // f_old holds the last evaluated force; the contact DOFs
            // consistent with it:
            for a in 0..nc {
                let g = &self.flex[a * nc..(a + 1) * nc];
                let gf: f64 = g.iter().zip(&self.f_old).map(|(x, y)| x * y).sum();
                let u_new = self.u_star[a] + gf;
                let v_new = self.v_star[a] + two_dt * gf;
                // contact work, trapezoidal: the exact discrete work of
                // average-acceleration Newmark
                self.energy.contact_work_j += (u_new - st.u_c[a]) * 0.5 * (self.f_old[a] + st.f_c[a]);
                st.u_c[a] = u_new;
                st.v_c[a] = v_new;
            }
            for s in supports.iter_mut() {
                s.commit();
            }
            st.f_c.copy_from_slice(&self.f_old);
        }
        // modal update: projected contact force, contiguous over modes
        self.p_new.iter_mut().for_each(|x| *x = 0.0);
        for (c, fc) in st.f_c.iter().enumerate() {
            if *fc != 0.0 {
                let row = &self.sys.contact_shapes[c * nm..(c + 1) * nm];
                for (p, phi) in self.p_new.iter_mut().zip(row) {
                    *p += phi * fc;
                }
            }
        }
        for i in 0..nm {
            let q_new = self.q_star[i] + self.p_new[i] * self.k_hat_inv[i];
            let dq = q_new - st.q[i];
            let qd_new = two_dt * dq - st.qd[i];
            let qdd_new = a0 * dq - a1 * st.qd[i] - st.qdd[i];
            let c = 2.0 * self.sys.zeta[i] * self.sys.omega[i];
            self.energy.input_j += dq * 0.5 * (p_next[i] + st.p_ext[i]);
            self.energy.modal_damping_j += dq * c * 0.5 * (qd_new + st.qd[i]);
            st.q[i] = q_new;
            st.qd[i] = qd_new;
            st.qdd[i] = qdd_new;
        }
        st.p_ext.copy_from_slice(p_next);
        st.step += 1;
        st.time_s = st.step as f64 * dt;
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
