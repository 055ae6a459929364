//! The pseudo-force solve of one step (HWD05 Sect. 2.3): the fixed-point
//! iteration `f = F(u* + G f)` on the contact DOFs with its a-posteriori
//! convergence test, the free-flight step, and the Aitken and Newton
//! fallbacks (module docs of [`super`]).

use super::SupportContact;

/// `gf = G f` on the active DOFs, from the columns of G whose force is
/// non-zero (out of contact, nothing to do).
#[inline]
pub(super) fn flex_times(cols: &[f64], ranges: &[(usize, usize)], active: &[usize], f: &[f64], gf: &mut [f64]) {
    let na = active.len();
    gf.iter_mut().for_each(|x| *x = 0.0);
    for (j, (&b, &(lo, hi))) in active.iter().zip(ranges).enumerate() {
        let fj = f[b];
        if fj != 0.0 {
            for (g, c) in gf[lo..hi].iter_mut().zip(&cols[j * na + lo..j * na + hi]) {
                *g += c * fj;
            }
        }
    }
}

/// Whether the shape rows (`shapes[c * nm..]`, one per contact DOF) of the
/// `active` DOFs are linearly dependent: more DOFs than modes, or a
/// singular value of the row-normalised matrix (rows of metres and of
/// radians per unit modal coordinate) at round-off, below 1e-12 of the
/// largest. (Rows of nearby nodes are ill-conditioned, not singular: six
/// modes per plane over the six bending DOFs of three nodes 20.6 mm apart
/// give a smallest singular value of 1.5e-11, and the force solve
/// converges there.)
pub(super) fn rank_deficient(shapes: &[f64], nm: usize, active: &[usize]) -> bool {
    let na = active.len();
    if na == 0 {
        return false;
    }
    if na > nm {
        return true;
    }
    let m = nalgebra::DMatrix::from_fn(na, nm, |i, j| {
        let row = &shapes[active[i] * nm..(active[i] + 1) * nm];
        let n = row.iter().map(|x| x * x).sum::<f64>().sqrt();
        row[j] / n
    });
    let sv = m.singular_values();
    let top = sv.max();
    sv.iter().any(|&x| x <= 1e-12 * top)
}

/// Fixed data of the pseudo-force loop.
pub(super) struct PseudoForce<'a> {
    pub(super) active: &'a [usize],
    pub(super) inactive: &'a [usize],
    pub(super) cols: &'a [f64],
    pub(super) ranges: &'a [(usize, usize)],
    pub(super) offsets: &'a [usize],
    pub(super) two_dt: f64,
    pub(super) tol: f64,
    pub(super) max_iter: u32,
    /// Converge on the motion `G f` instead of the force `f`
    /// ([`Integrator::indeterminate_forces`]).
    pub(super) motion_test: bool,
    /// Contraction factor of the fixed-point iteration measured in earlier
    /// steps ([`Contractions::floor`]; 1 before any), the floor of this
    /// step's estimate.
    pub(super) contraction: f64,
    /// Contraction factor of the first iteration's estimate
    /// ([`Contractions::first_estimate`]; infinite: none).
    pub(super) first_contraction: f64,
    /// A measuring step ([`Contractions::should_measure`]): accepted
    /// from its third iteration on (unless the force is reproduced to
    /// round-off).
    pub(super) measure: bool,
}

/// How a step's force solve went.
#[derive(Debug, Clone, Copy)]
pub(super) struct Solve {
    /// Fixed-point iterations (evaluations of the contact forces).
    pub(super) iters: u32,
    /// Newton iterations of the fallback (0 when not needed).
    pub(super) newton: u32,
    /// The force converged to eps_F.
    pub(super) converged: bool,
    /// Index of the support with the largest residual (when unconverged).
    pub(super) worst_support: usize,
    /// Contact work over the step (J).
    pub(super) work: f64,
    /// The contraction factor this step measured (its last two
    /// fixed-point iterations; NaN with fewer than two).
    pub(super) contraction: f64,
    /// The factor of its third or later residual to the one before (NaN
    /// with fewer than three iterations; 1 when the fallbacks ran).
    pub(super) late_contraction: f64,
    /// Its first residual relative to the force, `|F(f_0) - f_0| / |F(f_0)|`
    /// (NaN in free flight).
    pub(super) first_residual: f64,
}

/// Largest contraction factor of the fixed-point iteration for which its
/// a-posteriori error estimate is used (see [`fixed_point_converged`]).
pub(super) const ESTIMATE_MAX_CONTRACTION: f64 = 0.2;

/// Whether the fixed-point iterate `F(f_k)` meets the force tolerance:
/// `dn = |F(f_k) - f_k|^2`, `fnrm = |F(f_k)|^2`, `d_prev` the `dn` of the
/// iteration before (infinite at the first), `floor` the contraction of
/// earlier steps ([`Contractions::floor`]). Either the change itself is
/// within `eps_F` (Sect. 2.3), or the error bound of a contraction with factor `rho`,
/// `|F(f_k) - f*| <= rho / (1 - rho) |F(f_k) - f_k|`, is: `rho` the larger
/// of the measured ratio `|F(f_k) - f_k| / |f_k - f_k-1|` and the earlier
/// step's, used only while below [`ESTIMATE_MAX_CONTRACTION`]. Same
/// accuracy, one evaluation fewer whenever the iteration contracts fast
/// (a stiff contact at the accuracy rule's step contracts by about 0.02 per
/// iteration).
///
/// At the first iteration nothing is measured in the step: the bound is
/// used with `first`, the largest factor the recent steps measured
/// ([`Contractions::first_estimate`]; infinite when they do not vouch
/// for it), so that a step whose first iterate was close enough is
/// accepted after one evaluation.
#[inline]
pub(super) fn fixed_point_converged(dn: f64, fnrm: f64, d_prev: f64, floor: f64, first: f64, tol: f64) -> bool {
    let bound = tol * tol * fnrm;
    if dn <= bound {
        return true;
    }
    let rho = if d_prev.is_finite() && d_prev > 0.0 {
        (dn / d_prev).sqrt().max(floor)
    } else {
        // the first iteration: no contraction measured in this step
        first
    };
    rho < ESTIMATE_MAX_CONTRACTION && dn * (rho / (1.0 - rho)).powi(2) <= bound
}

/// Contraction factors measured in the last [`CONTRACTION_WINDOW`] steps
/// that measured one, for the error estimate of [`fixed_point_converged`].
///
/// The factor of a step's first iteration is not measured in that step,
/// so the estimate there is the largest of the window (one step's ratio
/// of two residuals scatters: 0.004-0.04 in the paper's pressed lattice),
/// and only while the window is full and recent: after
/// [`CONTRACTION_REFRESH`] steps without a measurement, the next contact
/// step is a measuring one and takes a third iteration (if a recent first
/// iterate came close enough to be accepted: [`Contractions::should_measure`]). The window holds
/// the ratio of the third residual to the second (or later ones), not of
/// the second to the first: the contact forces do not contract alike in
/// every direction (a force-balance friction force follows its normal
/// force within one iteration, the normal force contracts by `K G`), and
/// the first residual, which holds both, makes the second ratio an
/// underestimate of the slowest one (by 4 on a pressed mass with friction,
/// tests/first_iteration.rs). A stalled iteration (the fallbacks) counts
/// as a factor of 1, which keeps the first-iteration estimate off until
/// the window has forgotten it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Contractions {
    recent: [f64; CONTRACTION_WINDOW],
    filled: usize,
    next: usize,
    /// The factor last measured, at any iteration (1 before any), part of
    /// the floor of a measured estimate ([`Contractions::floor`]).
    last: f64,
    /// Steps since the last measurement of the window.
    unmeasured: u32,
    /// Contact steps since the last whose first iterate the estimate could
    /// have accepted ([`Contractions::record_first`]).
    implausible: u32,
}

/// Measured contraction factors that vouch for a first-iteration estimate.
pub(super) const CONTRACTION_WINDOW: usize = 8;
/// Steps without a measured contraction after which the first-iteration
/// estimate is withheld and the next contact step measures one.
pub(super) const CONTRACTION_REFRESH: u32 = 32;
/// A measuring step is taken only if one of this many contact steps
/// before it had a first residual the estimate could have accepted.
pub(super) const PLAUSIBLE_MEMORY: u32 = 16;
/// The factor a first residual is judged by while the window holds none:
/// a typical one of a stiff contact at the accuracy rule's step.
pub(super) const TYPICAL_CONTRACTION: f64 = 0.05;
/// A residual this small relative to the force (squared: `dn` against
/// `|F|^2`) is round-off: a ratio of it measures nothing.
pub(super) const ROUND_OFF_RESIDUAL: f64 = 1e-24;

impl Default for Contractions {
    fn default() -> Self {
        Contractions {
            recent: [f64::INFINITY; CONTRACTION_WINDOW],
            filled: 0,
            next: 0,
            last: 1.0,
            unmeasured: u32::MAX,
            implausible: u32::MAX,
        }
    }
}

impl Contractions {
    /// The floor of a measured estimate: the factor last measured, and at
    /// least the largest of the window; 1 (no estimate) while the window
    /// holds none. (The factor last measured may be a step's ratio of its
    /// second residual to its first, which underestimates the slowest
    /// direction, see above. With it alone as the floor, forces accepted
    /// at the second evaluation came up to 2.39 eps_F off the fixed point
    /// with stick-slip in a V (0.99 with this floor, but 2.26 at the
    /// strongest pull; tests/first_iteration.rs) and up to 2.97 eps_F in
    /// the first steps of the paper's pressed lattice (1.99 with this
    /// floor), at the same evaluations per step; docs/theory.md §4.)
    pub(super) fn floor(&self) -> f64 {
        if self.filled == 0 {
            return 1.0;
        }
        self.recent[..self.filled].iter().fold(self.last, |m, &r| m.max(r))
    }

    /// The next contact step must measure the window's factor (take a
    /// third iteration): the window is not full, or not recent.
    pub(super) fn needs_measurement(&self) -> bool {
        self.filled < CONTRACTION_WINDOW || self.unmeasured >= CONTRACTION_REFRESH
    }

    /// A contact step should measure the window's factor: it
    /// [needs one](Contractions::needs_measurement), and a recent step's
    /// first iterate was close enough that the estimate would have taken it.
    /// (At a tolerance the first iterate never meets, a measuring step's
    /// third evaluation would buy nothing.)
    pub(super) fn should_measure(&self) -> bool {
        self.needs_measurement() && self.plausible()
    }

    /// One of the last [`PLAUSIBLE_MEMORY`] contact steps had a first
    /// residual the estimate could have accepted.
    pub(super) fn plausible(&self) -> bool {
        self.implausible < PLAUSIBLE_MEMORY
    }

    /// Record a contact step's first residual relative to its force (NaN:
    /// none), against the tolerance: plausible when the window's factor
    /// (or [`TYPICAL_CONTRACTION`] while it has none) would have accepted
    /// it.
    pub(super) fn record_first(&mut self, first_residual: f64, tol: f64) {
        if first_residual.is_nan() {
            return;
        }
        let rho = match self.first_estimate() {
            r if r < ESTIMATE_MAX_CONTRACTION => r,
            _ => TYPICAL_CONTRACTION,
        };
        if first_residual * rho / (1.0 - rho) <= tol {
            self.implausible = 0;
        } else {
            self.implausible = self.implausible.saturating_add(1);
        }
    }

    /// The factor of the first iteration's estimate: the largest of the
    /// window, or infinity (no estimate) while
    /// [`Contractions::needs_measurement`].
    pub(super) fn first_estimate(&self) -> f64 {
        if self.needs_measurement() {
            return f64::INFINITY;
        }
        self.recent.iter().fold(0.0f64, |m, &r| m.max(r))
    }

    /// `steps` steps measured nothing in this window's configuration.
    pub(super) fn age_by(&mut self, steps: u64) {
        let n = u32::try_from(steps).unwrap_or(u32::MAX);
        self.unmeasured = self.unmeasured.saturating_add(n);
    }

    /// Record a step's factors: `last` the ratio of its last two
    /// residuals, `late` that of its third or later residual to the one
    /// before (NaN: not measured).
    pub(super) fn record(&mut self, last: f64, late: f64) {
        if !last.is_nan() {
            self.last = last;
        }
        if late.is_nan() {
            self.unmeasured = self.unmeasured.saturating_add(1);
            return;
        }
        self.recent[self.next] = late;
        self.next = (self.next + 1) % CONTRACTION_WINDOW;
        self.filled = (self.filled + 1).min(CONTRACTION_WINDOW);
        self.unmeasured = 0;
    }
}

/// The key of the supports' committed contact configuration
/// ([`SupportContact::configuration_key`], combined over the supports: a
/// collision only lets two configurations share their factors).
pub(super) fn configuration_key(supports: &[SupportContact]) -> u64 {
    supports
        .iter()
        .fold(0u64, |key, s| combine_keys(key, s.configuration_key()))
}

/// The key of the supports so far, `key`, with one more support's.
#[inline]
pub(super) fn combine_keys(key: u64, support_key: u64) -> u64 {
    key.wrapping_mul(0x0000_0100_0000_01b3) ^ support_key
}

/// Contact configurations whose contraction factors are kept apart
/// ([`ByConfiguration`]).
pub(super) const CONFIGURATIONS: usize = 8;

/// The [`Contractions`] of each of the last [`CONFIGURATIONS`] contact
/// configurations ([`SupportContact::configuration_key`] over the
/// supports): a step's first-iteration estimate and its measurement policy
/// come from the factors measured in the configuration the step starts
/// in, and a step's measured factors go to the configuration it ends in.
/// The map of the contact forces contracts by a different factor in each
/// configuration (a mass on two stops: twice the factor of one), so a
/// window measured in one does not vouch for a step in another (with one
/// window for all, a force accepted after one evaluation was 1.8 eps_F off
/// the fixed point where a second stop engages behind the first,
/// tests/first_iteration.rs). Every step counts towards the staleness of
/// every configuration's window ([`CONTRACTION_REFRESH`]); the least
/// recently seen configuration makes room for a new one.
#[derive(Debug, Clone)]
pub(super) struct ByConfiguration {
    keys: [u64; CONFIGURATIONS],
    sets: [Contractions; CONFIGURATIONS],
    /// The step count each set has been aged to (0: a slot never used).
    seen: [u64; CONFIGURATIONS],
    /// Steps recorded.
    steps: u64,
    /// The slot of the last lookup.
    last: usize,
}

impl Default for ByConfiguration {
    fn default() -> Self {
        ByConfiguration {
            keys: [0; CONFIGURATIONS],
            sets: [Contractions::default(); CONFIGURATIONS],
            seen: [0; CONFIGURATIONS],
            steps: 0,
            last: 0,
        }
    }
}

impl ByConfiguration {
    /// The slot of configuration `key`, its window aged by the steps
    /// recorded in other configurations since it was last seen; the least
    /// recently seen slot, reset as for the first step, when `key` is not
    /// kept.
    #[inline]
    pub(super) fn slot(&mut self, key: u64) -> usize {
        if self.seen[self.last] == self.steps + 1 && self.keys[self.last] == key {
            // the configuration of the last lookup, already aged
            return self.last;
        }
        self.slot_slow(key)
    }

    /// [`ByConfiguration::slot`] but for the last lookup's configuration.
    fn slot_slow(&mut self, key: u64) -> usize {
        let hit = |b: &Self, i: usize| b.seen[i] > 0 && b.keys[i] == key;
        let i = if hit(self, self.last) {
            self.last
        } else if let Some(i) = (0..CONFIGURATIONS).find(|&i| hit(self, i)) {
            i
        } else {
            let i = (0..CONFIGURATIONS).min_by_key(|&i| self.seen[i]).unwrap_or(0);
            self.keys[i] = key;
            self.sets[i] = Contractions::default();
            self.seen[i] = self.steps + 1;
            i
        };
        // (seen is one past the step count the window has been aged to)
        let missed = self.steps + 1 - self.seen[i];
        if missed > 0 {
            self.sets[i].age_by(missed);
            self.seen[i] = self.steps + 1;
        }
        self.last = i;
        i
    }

    /// The factors of slot `i` ([`ByConfiguration::slot`]).
    pub(super) fn at(&mut self, i: usize) -> &mut Contractions {
        &mut self.sets[i]
    }

    /// Record a step's factors in slot `i` ([`Contractions::record`]): the
    /// step ages every other configuration's window.
    pub(super) fn record(&mut self, i: usize, last: f64, late: f64) {
        self.sets[i].record(last, late);
        self.steps += 1;
        self.seen[i] = self.steps + 1;
    }
}

/// Fixed-point iterations after which a slowly contracting iteration
/// (worse than 0.9 per iteration over three iterations) hands over to the
/// Newton fallback.
pub(super) const STALL_AFTER: u32 = 12;
/// Newton iteration cap of the fallback.
pub(super) const NEWTON_MAX: u32 = 40;
/// Iteration cap of the Aitken-relaxed fallback.
pub(super) const AITKEN_MAX: u32 = 100;

/// A step's contact-free prediction and the scratch of its force solve:
/// what every evaluation of the contact forces within the step needs.
pub(super) struct Trial<'a> {
    pub(super) u_star: &'a [f64],
    pub(super) v_star: &'a [f64],
    pub(super) u_try: &'a mut [f64],
    pub(super) v_try: &'a mut [f64],
    pub(super) gf: &'a mut [f64],
    /// Force residual (all contact DOFs) and `G` times it (active DOFs),
    /// for the motion test.
    pub(super) res: &'a mut [f64],
    pub(super) g_res: &'a mut [f64],
}

/// One evaluation of the contact forces for the iterate `f`: the contact
/// DOFs `u* + G f`, `v* + (2/dt) G f`, and the supports' forces there into
/// `f_out`. Returns the squared norms `|f_out - f|^2` and `|f_out|^2` over
/// the active DOFs; with the motion test, those of `G (f_out - f)` and
/// `G f_out`.
#[inline]
pub(super) fn evaluate_at(
    p: &PseudoForce<'_>,
    t: &mut Trial<'_>,
    f: &[f64],
    f_out: &mut [f64],
    supports: &mut [SupportContact],
) -> (f64, f64) {
    let Trial {
        u_star,
        v_star,
        u_try,
        v_try,
        gf,
        res,
        g_res,
    } = t;
    let two_dt = p.two_dt;
    flex_times(p.cols, p.ranges, p.active, f, gf);
    for (&a, &g) in p.active.iter().zip(gf.iter()) {
        u_try[a] = u_star[a] + g;
        v_try[a] = v_star[a] + two_dt * g;
    }
    for (k, s) in supports.iter_mut().enumerate() {
        let (a, b) = (p.offsets[k], p.offsets[k + 1]);
        s.evaluate(&u_try[a..b], &v_try[a..b], &f[a..b], two_dt, &mut f_out[a..b]);
    }
    if p.motion_test {
        for &a in p.active {
            res[a] = f_out[a] - f[a];
        }
        flex_times(p.cols, p.ranges, p.active, res, g_res);
        let dn = g_res.iter().map(|g| g * g).sum();
        flex_times(p.cols, p.ranges, p.active, f_out, g_res);
        let fnrm = g_res.iter().map(|g| g * g).sum();
        return (dn, fnrm);
    }
    let mut dn = 0.0;
    let mut fnrm = 0.0;
    for &a in p.active {
        let d = f_out[a] - f[a];
        dn += d * d;
        fnrm += f_out[a] * f_out[a];
    }
    (dn, fnrm)
}

/// Whether every support is surely free at the contact-free prediction
/// `u_star` ([`SupportContact::free_flight`], which also clears their
/// outputs as an evaluation would).
pub(super) fn free_flight(p: &PseudoForce<'_>, u_star: &[f64], supports: &mut [SupportContact]) -> bool {
    supports
        .iter_mut()
        .enumerate()
        .all(|(k, s)| s.free_flight(&u_star[p.offsets[k]..p.offsets[k + 1]]))
}

/// Aitken-relaxed fixed-point iteration `f <- f + w R(f)`, `R = F(f) - f`,
/// the relaxation `w` updated from the last two residuals
/// (`w_k+1 = -w_k R_k . (R_k+1 - R_k) / |R_k+1 - R_k|^2`): the first fallback
/// of a fixed-point iteration that oscillates (a contraction factor below
/// -1, e.g. friction and normal force feeding each other in a wedge). On
/// return `f` holds the last evaluated force and `f_eval` the iterate it
/// was evaluated at. Returns the iterations and whether it converged.
pub(super) fn aitken(
    p: &PseudoForce<'_>,
    t: &mut Trial<'_>,
    f: &mut [f64],
    f_eval: &mut [f64],
    supports: &mut [SupportContact],
) -> (u32, bool) {
    let nc = f.len();
    let mut r_old = vec![0.0; nc];
    let mut r_new = vec![0.0; nc];
    let mut omega: f64 = 0.5;
    let mut it = 0;
    let mut converged = false;
    while it < AITKEN_MAX {
        it += 1;
        let (dn, fn2) = evaluate_at(p, t, f, f_eval, supports);
        if dn <= p.tol * p.tol * fn2 {
            converged = true;
            break;
        }
        for &a in p.active {
            r_new[a] = f_eval[a] - f[a];
        }
        if it > 1 {
            let (mut num, mut den) = (0.0, 0.0);
            for &a in p.active {
                let d = r_new[a] - r_old[a];
                num += r_old[a] * d;
                den += d * d;
            }
            if den > 0.0 {
                omega = (-omega * num / den).clamp(1e-3, 1.0);
            }
        }
        for &a in p.active {
            f[a] += omega * r_new[a];
        }
        std::mem::swap(&mut r_old, &mut r_new);
    }
    // f_eval = F(f_k) and f = f_k (converged), or f = f_k + w R_k: make f
    // the evaluated force and f_eval the iterate
    if converged {
        f.swap_with_slice(f_eval);
    } else {
        for &a in p.active {
            f_eval[a] = f[a] - omega * r_old[a];
            let last = f_eval[a] + r_old[a];
            f[a] = last;
        }
    }
    (it, converged)
}

/// Newton's method on the condensed contact problem `R(f) = F(f) - f = 0`
/// (`F` the contact forces at the DOFs `u* + G f`), the fallback of a
/// fixed-point iteration that stalls: the Jacobian `I - dF/df` by forward
/// differences over the active DOFs (the friction memory of the supports
/// restored around each), a backtracking line search on `|R|`. On entry
/// `f` is the last iterate; on return `f` holds the last evaluated force
/// `F(f_k)` and the supports' outputs are those of that evaluation.
/// Returns the Newton iterations and whether `|R| <= eps_F |F|` was
/// reached.
pub(super) fn newton(
    p: &PseudoForce<'_>,
    t: &mut Trial<'_>,
    f: &mut [f64],
    f_eval: &mut [f64],
    supports: &mut [SupportContact],
) -> (u32, bool) {
    let na = p.active.len();
    let nc = f.len();
    let mut phi = vec![0.0; nc];
    let mut f_try = vec![0.0; nc];
    let mut jac = nalgebra::DMatrix::<f64>::zeros(na, na);
    let (mut dn, mut fn2) = evaluate_at(p, t, f, &mut phi, supports);
    let mut converged = dn <= p.tol * p.tol * fn2;
    let mut it = 0;
    while !converged && it < NEWTON_MAX {
        it += 1;
        let memory: Vec<_> = supports.iter().map(|s| s.memory()).collect();
        let restore = |sup: &mut [SupportContact]| {
            for (s, m) in sup.iter_mut().zip(&memory) {
                s.set_memory(m);
            }
        };
        let fmax = p
            .active
            .iter()
            .fold(0.0f64, |m, &a| m.max(f[a].abs()).max(phi[a].abs()));
        for (j, &b) in p.active.iter().enumerate() {
            let h = 1e-7 * f[b].abs().max(1e-4 * fmax).max(1e-300);
            f_try.copy_from_slice(f);
            f_try[b] += h;
            restore(supports);
            evaluate_at(p, t, &f_try, f_eval, supports);
            for (i, &a) in p.active.iter().enumerate() {
                let d = (f_eval[a] - phi[a]) / h;
                jac[(i, j)] = if i == j { 1.0 - d } else { -d };
            }
        }
        let rhs = nalgebra::DVector::from_fn(na, |i, _| phi[p.active[i]] - f[p.active[i]]);
        let Some(step) = jac.clone().lu().solve(&rhs) else {
            restore(supports);
            break;
        };
        // backtracking on |R|
        let r0 = dn.sqrt();
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..12 {
            f_try.copy_from_slice(f);
            for (i, &a) in p.active.iter().enumerate() {
                f_try[a] += alpha * step[i];
            }
            restore(supports);
            let (d, n2) = evaluate_at(p, t, &f_try, f_eval, supports);
            if d.sqrt() <= (1.0 - 1e-4 * alpha) * r0 || d <= p.tol * p.tol * n2 {
                f.copy_from_slice(&f_try);
                phi.copy_from_slice(f_eval);
                dn = d;
                fn2 = n2;
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            // no descent: keep the iterate, evaluated once more so that the
            // supports' memory is that of `f`
            restore(supports);
            let (d, n2) = evaluate_at(p, t, f, &mut phi, supports);
            dn = d;
            fn2 = n2;
            converged = dn <= p.tol * p.tol * fn2;
            break;
        }
        converged = dn <= p.tol * p.tol * fn2;
    }
    // on return f_eval holds the last iterate, so that F(f) - f is the
    // residual the caller reports
    f_eval.copy_from_slice(f);
    f.copy_from_slice(&phi);
    (it, converged)
}

/// The pseudo-force iteration of a step from the contact-free prediction
/// `u*`: on return the state's contact DOFs, velocities and forces are
/// those of the step's end. The fixed-point iteration of HWD05 Sect. 2.3
/// first; when it stalls or reaches its cap, [`newton`] on the condensed
/// problem. A free function over slices, so that the compiler keeps every
/// array in registers.
#[allow(clippy::too_many_arguments)]
pub(super) fn pseudo_force(
    p: PseudoForce<'_>,
    u_star: &[f64],
    v_star: &mut [f64],
    u_try: &mut [f64],
    v_try: &mut [f64],
    f_a: &mut [f64],
    f_b: &mut [f64],
    f_last: &mut [f64],
    gf: &mut [f64],
    scratch: (&mut [f64], &mut [f64]),
    u_c: &mut [f64],
    v_c: &mut [f64],
    f_c: &mut [f64],
    supports: &mut [SupportContact],
) -> Solve {
    let two_dt = p.two_dt;
    if f_c.iter().all(|&x| x == 0.0) && free_flight(&p, u_star, supports) {
        // free flight: no force at the start of the step (so a first
        // iterate of zero, G f = 0) and none at the prediction: the general
        // path's single evaluation, to the bit, without the products by G
        for &a in p.active {
            v_c[a] = two_dt * (u_star[a] - u_c[a]) - v_c[a];
            u_c[a] = u_star[a];
        }
        f_last.iter_mut().for_each(|x| *x = 0.0);
        for (k, s) in supports.iter_mut().enumerate() {
            s.commit_free(&u_c[p.offsets[k]..p.offsets[k + 1]]);
        }
        return Solve {
            iters: 1,
            newton: 0,
            converged: true,
            worst_support: 0,
            work: 0.0,
            contraction: f64::NAN,
            late_contraction: f64::NAN,
            first_residual: f64::NAN,
        };
    }
    for &a in p.active {
        // formed once per step from the Newmark relation; the difference
        // u* - u_n is taken outside the loop so that the iterates (and
        // force-balance sticking forces) stay exact
        v_star[a] = two_dt * (u_star[a] - u_c[a]) - v_c[a];
    }
    let (mut f_old, mut f_new) = (f_a, f_b);
    // first iterate: the force extrapolated from the last two steps where
    // it acted at both, else the last step's force
    for ((g, &f), &fp) in f_old.iter_mut().zip(f_c.iter()).zip(f_last.iter()) {
        *g = if f != 0.0 && fp != 0.0 { f + (f - fp) } else { f };
    }
    f_last.copy_from_slice(f_c);
    let mut iters = 0u32;
    let mut newton_iters = 0u32;
    let mut converged;
    let mut history = [f64::INFINITY; 4];
    let mut contraction = f64::NAN;
    let mut late_contraction = f64::NAN;
    let mut first_residual = f64::NAN;
    let mut t = Trial {
        u_star,
        v_star,
        u_try,
        v_try,
        gf,
        res: scratch.0,
        g_res: scratch.1,
    };
    loop {
        iters += 1;
        let (dn, fnrm) = evaluate_at(&p, &mut t, f_old, f_new, supports);
        let d_prev = history[3];
        if iters == 1 {
            // (no force before the step nor at its prediction: a free
            // flight the free-flight test could not prove; like a
            // free-flight step, it tells nothing of how close a contact
            // step's first iterate comes, and records nothing)
            first_residual = if fnrm > 0.0 {
                (dn / fnrm).sqrt()
            } else if dn == 0.0 {
                f64::NAN
            } else {
                0.0
            };
        }
        if d_prev.is_finite() && d_prev > 0.0 {
            contraction = (dn / d_prev).sqrt();
            if iters >= 3 && d_prev > ROUND_OFF_RESIDUAL * fnrm {
                late_contraction = contraction;
            }
        }
        // the recent steps' factor vouches for the first iteration only in
        // the contact configuration they measured it in
        let first = if iters == 1
            && p.first_contraction < ESTIMATE_MAX_CONTRACTION
            && supports.iter().all(|s| s.configuration_unchanged())
        {
            p.first_contraction
        } else {
            f64::INFINITY
        };
        converged = fixed_point_converged(dn, fnrm, d_prev, p.contraction, first, p.tol)
            && (!p.measure || iters >= 3 || dn <= ROUND_OFF_RESIDUAL * fnrm);
        std::mem::swap(&mut f_old, &mut f_new);
        if converged {
            break;
        }
        history.rotate_left(1);
        history[3] = dn;
        // contraction worse than 0.9 per iteration over three iterations
        let stalled = iters >= STALL_AFTER && history[3] > 0.729 * 0.729 * history[0];
        if stalled || iters >= p.max_iter {
            let (n, ok) = aitken(&p, &mut t, f_old, f_new, supports);
            newton_iters = n;
            converged = ok;
            if !ok {
                let (n, ok) = newton(&p, &mut t, f_old, f_new, supports);
                newton_iters += n.max(1);
                converged = ok;
            }
            late_contraction = 1.0;
            break;
        }
    }
    let mut worst_support = 0;
    if !converged {
        // the support with the largest residual, for the error message
        let mut worst = -1.0;
        for k in 0..supports.len() {
            let r: f64 = (p.offsets[k]..p.offsets[k + 1])
                .map(|a| (f_old[a] - f_new[a]).powi(2))
                .sum();
            if r > worst {
                worst = r;
                worst_support = k;
            }
        }
    }
    // forces on DOFs no mode moves do no work and are dropped
    for &c in p.inactive {
        f_old[c] = 0.0;
    }
    // f_old holds the last evaluated force; the contact DOFs consistent
    // with it:
    flex_times(p.cols, p.ranges, p.active, f_old, gf);
    let mut work = 0.0;
    for (&a, &g) in p.active.iter().zip(gf.iter()) {
        let u_new = u_star[a] + g;
        // contact work, trapezoidal: the exact discrete work of
        // average-acceleration Newmark
        work += (u_new - u_c[a]) * 0.5 * (f_old[a] + f_c[a]);
        u_c[a] = u_new;
        v_c[a] = v_star[a] + two_dt * g;
    }
    for (k, s) in supports.iter_mut().enumerate() {
        let (a, b) = (p.offsets[k], p.offsets[k + 1]);
        s.end_of_step(&u_c[a..b], &v_c[a..b]);
        s.commit(&u_c[a..b]);
    }
    f_c.copy_from_slice(f_old);
    Solve {
        iters,
        newton: newton_iters,
        converged,
        worst_support,
        work,
        contraction,
        late_contraction,
        first_residual,
    }
}
