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

/// Per-chunk coefficients of the trapezoidal step
/// `y_{n+1} = T y_n + h s`, with the damping `2 zeta omega` and the load
/// patterns.
#[derive(Debug, Clone, Copy, Default)]
struct ModeChunk {
    t11: V,
    t12: V,
    t21: V,
    t22: V,
    h1: V,
    h2: V,
    damping: V,
    g: [V; MAX_LOAD_PATTERNS],
}

/// Shape rows of some DOFs over a run of chunks `lo..hi` where exactly
/// these rows are non-zero.
#[derive(Debug, Clone)]
struct Band {
    lo: usize,
    hi: usize,
    rows: Vec<usize>,
    /// `phi[(chunk - lo) * rows.len() + r]`: the rows of a chunk side by side.
    phi: Vec<V>,
}

fn n_chunks(n_modes: usize) -> usize {
    n_modes.div_ceil(LANES)
}

/// Trapezoidal coefficients per mode, chunked; returns also `h1` per mode.
fn mode_chunks(omega: &[f64], zeta: &[f64], patterns: &[Vec<f64>], dt: f64) -> (Vec<ModeChunk>, Vec<f64>) {
    assert!(
        patterns.len() <= MAX_LOAD_PATTERNS,
        "at most {MAX_LOAD_PATTERNS} load patterns"
    );
    let nm = omega.len();
    let mut chunks = vec![ModeChunk::default(); n_chunks(nm)];
    let mut h1s = vec![0.0; nm];
    for i in 0..nm {
        let w2 = omega[i] * omega[i];
        let c = 2.0 * zeta[i] * omega[i];
        let hd = 0.5 * dt;
        // M = I - dt/2 F = [[1, -hd], [hd w2, 1 + hd c]], P = I + dt/2 F
        let det = (1.0 + hd * c) + hd * hd * w2;
        let (m11, m12, m21, m22) = ((1.0 + hd * c) / det, hd / det, -hd * w2 / det, 1.0 / det);
        let (p11, p12, p21, p22) = (1.0, hd, -hd * w2, 1.0 - hd * c);
        let k = &mut chunks[i / LANES];
        let l = i % LANES;
        k.t11[l] = m11 * p11 + m12 * p21;
        k.t12[l] = m11 * p12 + m12 * p22;
        k.t21[l] = m21 * p11 + m22 * p21;
        k.t22[l] = m21 * p12 + m22 * p22;
        k.h1[l] = m12 * hd;
        k.h2[l] = m22 * hd;
        k.damping[l] = c;
        for (p, g) in patterns.iter().enumerate() {
            k.g[p][l] = g[i];
        }
        h1s[i] = m12 * hd;
    }
    (chunks, h1s)
}

/// Bands of the rows of `shapes` (row major, `n_rows x n_modes`).
fn bands(shapes: &[f64], n_rows: usize, n_modes: usize) -> Vec<Band> {
    let nch = n_chunks(n_modes);
    let value = |r: usize, i: usize| if i < n_modes { shapes[r * n_modes + i] } else { 0.0 };
    let rows_of = |ch: usize| -> Vec<usize> {
        (0..n_rows)
            .filter(|&r| (0..LANES).any(|l| value(r, ch * LANES + l) != 0.0))
            .collect()
    };
    let mut out: Vec<Band> = Vec::new();
    let mut ch = 0;
    while ch < nch {
        let rows = rows_of(ch);
        let mut hi = ch + 1;
        while hi < nch && rows_of(hi) == rows {
            hi += 1;
        }
        if !rows.is_empty() {
            let len = hi - ch;
            let mut phi = vec![[0.0; LANES]; rows.len() * len];
            for (r, &row) in rows.iter().enumerate() {
                for c in ch..hi {
                    for (l, p) in phi[(c - ch) * rows.len() + r].iter_mut().enumerate() {
                        *p = value(row, c * LANES + l);
                    }
                }
            }
            out.push(Band { lo: ch, hi, rows, phi });
        }
        ch = hi;
    }
    out
}

fn pad(v: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n];
    out[..v.len()].copy_from_slice(v);
    out
}

fn chunks(v: &[f64]) -> &[V] {
    v.as_chunks::<LANES>().0
}

fn chunks_mut(v: &mut [f64]) -> &mut [V] {
    v.as_chunks_mut::<LANES>().0
}

/// Four-lane arithmetic of the modal kernels. Every implementation computes
/// each lane with the same IEEE operations (no fused multiply-add), so all
/// give identical numbers.
trait Lanes {
    type F: Copy;
    fn load(p: &V) -> Self::F;
    fn store(p: &mut V, x: Self::F);
    fn splat(x: f64) -> Self::F;
    fn add(a: Self::F, b: Self::F) -> Self::F;
    fn sub(a: Self::F, b: Self::F) -> Self::F;
    fn mul(a: Self::F, b: Self::F) -> Self::F;
    fn array(x: Self::F) -> V;
    /// `(x0 + x1) + (x2 + x3)`.
    #[inline(always)]
    fn hsum(x: Self::F) -> f64 {
        let a = Self::array(x);
        (a[0] + a[1]) + (a[2] + a[3])
    }
}

/// Plain arrays: any target.
struct Portable;

impl Lanes for Portable {
    type F = V;
    #[inline(always)]
    fn load(p: &V) -> V {
        *p
    }
    #[inline(always)]
    fn store(p: &mut V, x: V) {
        *p = x;
    }
    #[inline(always)]
    fn splat(x: f64) -> V {
        [x; LANES]
    }
    #[inline(always)]
    fn add(a: V, b: V) -> V {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
    }
    #[inline(always)]
    fn sub(a: V, b: V) -> V {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
    }
    #[inline(always)]
    fn mul(a: V, b: V) -> V {
        [a[0] * b[0], a[1] * b[1], a[2] * b[2], a[3] * b[3]]
    }
    #[inline(always)]
    fn array(x: V) -> V {
        x
    }
}

/// 256-bit AVX registers; used only where the processor has AVX (checked at
/// run time), inside functions compiled with that feature.
#[cfg(target_arch = "x86_64")]
struct Avx;

#[cfg(target_arch = "x86_64")]
impl Lanes for Avx {
    type F = std::arch::x86_64::__m256d;
    #[inline(always)]
    fn load(p: &V) -> Self::F {
        // SAFETY: only called from `avx` kernels, reached after the run-time
        // check; `p` is a valid 4 x f64 array (unaligned load)
        unsafe { std::arch::x86_64::_mm256_loadu_pd(p.as_ptr()) }
    }
    #[inline(always)]
    fn store(p: &mut V, x: Self::F) {
        // SAFETY: as for `load`
        unsafe { std::arch::x86_64::_mm256_storeu_pd(p.as_mut_ptr(), x) }
    }
    #[inline(always)]
    fn splat(x: f64) -> Self::F {
        // SAFETY: as for `load`
        unsafe { std::arch::x86_64::_mm256_set1_pd(x) }
    }
    #[inline(always)]
    fn add(a: Self::F, b: Self::F) -> Self::F {
        // SAFETY: as for `load`
        unsafe { std::arch::x86_64::_mm256_add_pd(a, b) }
    }
    #[inline(always)]
    fn sub(a: Self::F, b: Self::F) -> Self::F {
        // SAFETY: as for `load`
        unsafe { std::arch::x86_64::_mm256_sub_pd(a, b) }
    }
    #[inline(always)]
    fn mul(a: Self::F, b: Self::F) -> Self::F {
        // SAFETY: as for `load`
        unsafe { std::arch::x86_64::_mm256_mul_pd(a, b) }
    }
    #[inline(always)]
    fn array(x: Self::F) -> V {
        let mut out = [0.0; LANES];
        // SAFETY: as for `load`
        unsafe { std::arch::x86_64::_mm256_storeu_pd(out.as_mut_ptr(), x) };
        out
    }
}

static PORTABLE_ONLY: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Run the portable kernels even where the processor has AVX (`true`), or
/// choose by processor again (`false`, the default). Both give the same
/// numbers; this exists to check that on any machine.
pub fn set_portable_kernels(on: bool) {
    PORTABLE_ONLY.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// Whether the AVX kernels may run on this processor.
fn use_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static AVX: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        !PORTABLE_ONLY.load(std::sync::atomic::Ordering::Relaxed)
            && *AVX.get_or_init(|| std::arch::is_x86_feature_detected!("avx"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Define `$name` running the generic kernel `$generic` with AVX when the
/// processor has it and with plain arrays otherwise.
macro_rules! dispatch {
    ($name:ident, $avx:ident, $generic:ident, ($($arg:ident: $ty:ty),*) -> $ret:ty) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx")]
        #[allow(clippy::too_many_arguments)]
        fn $avx($($arg: $ty),*) -> $ret {
            $generic::<Avx>($($arg),*)
        }
        #[allow(clippy::too_many_arguments)]
        fn $name($($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            if use_avx() {
                // SAFETY: the processor has AVX (checked at run time)
                return unsafe { $avx($($arg),*) };
            }
            $generic::<Portable>($($arg),*)
        }
    };
}

/// The modal external force sum `sum_k g_k L_k` of a chunk.
#[inline(always)]
fn load<S: Lanes>(k: &ModeChunk, l: [S::F; MAX_LOAD_PATTERNS]) -> S::F {
    S::add(S::mul(S::load(&k.g[0]), l[0]), S::mul(S::load(&k.g[1]), l[1]))
}

/// One trapezoidal step of a chunk: `(q, qd) -> T (q, qd) + h s`. Every
/// pass steps through this one expression, so the linear companion and
/// [`LinearModal`] give the same numbers.
#[inline(always)]
fn trapezoid<S: Lanes>(k: &ModeChunk, q: S::F, qd: S::F, s: S::F) -> (S::F, S::F) {
    let x = S::add(
        S::add(S::mul(S::load(&k.t11), q), S::mul(S::load(&k.t12), qd)),
        S::mul(S::load(&k.h1), s),
    );
    let v = S::add(
        S::add(S::mul(S::load(&k.t21), q), S::mul(S::load(&k.t22), qd)),
        S::mul(S::load(&k.h2), s),
    );
    (x, v)
}

/// A run of chunks `lo..hi` and the band of shape rows over it, if any.
#[derive(Debug, Clone, Copy)]
struct Segment {
    lo: usize,
    hi: usize,
    band: Option<usize>,
}

/// Segments covering all `n_chunks` chunks, in order.
fn segments(bands: &[Band], n_chunks: usize) -> Vec<Segment> {
    let mut out = Vec::new();
    let mut c = 0;
    for (i, b) in bands.iter().enumerate() {
        if b.lo > c {
            out.push(Segment {
                lo: c,
                hi: b.lo,
                band: None,
            });
        }
        out.push(Segment {
            lo: b.lo,
            hi: b.hi,
            band: Some(i),
        });
        c = b.hi;
    }
    if c < n_chunks {
        out.push(Segment {
            lo: c,
            hi: n_chunks,
            band: None,
        });
    }
    out
}

/// Expand `$mac!(M)` with `M` the band's row count `$m` when it is at most
/// 8 (the fused passes keep one accumulator per row), and `$wide`
/// otherwise (the rows are then summed in a separate pass, with the same
/// sums).
macro_rules! with_rows {
    ($m:expr, $mac:ident, $wide:expr) => {
        match $m {
            0 => $mac!(0),
            1 => $mac!(1),
            2 => $mac!(2),
            3 => $mac!(3),
            4 => $mac!(4),
            5 => $mac!(5),
            6 => $mac!(6),
            7 => $mac!(7),
            8 => $mac!(8),
            _ => $wide,
        }
    };
}

/// Prediction over one segment, with the `M` band rows reconstructed on
/// the predicted displacements: `phi_r . q*` over the segment. With `L`,
/// the linear companion `(ql, qdl)` steps in the same pass, through
/// [`trapezoid`] as in [`linear_rows`] (so its numbers are those of a
/// [`LinearModal`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn predict_rows<S: Lanes, const M: usize, const L: bool>(
    coef: &[ModeChunk],
    q: &[V],
    qd: &[V],
    pc: &[V],
    l: [S::F; MAX_LOAD_PATTERNS],
    qs: &mut [V],
    qds: &mut [V],
    phi: &[V],
    ql: &mut [V],
    qdl: &mut [V],
) -> [f64; M] {
    let mut acc = [S::splat(0.0); M];
    for (c, (((((k, q), qd), pc), qs), qds)) in coef.iter().zip(q).zip(qd).zip(pc).zip(qs).zip(qds).enumerate() {
        let e = load::<S>(k, l);
        let s = S::add(e, S::load(pc));
        let (x, v) = trapezoid::<S>(k, S::load(q), S::load(qd), s);
        S::store(qs, x);
        S::store(qds, v);
        let ph: &[V; M] = phi[c * M..(c + 1) * M].try_into().expect("band rows");
        for r in 0..M {
            acc[r] = S::add(acc[r], S::mul(S::load(&ph[r]), x));
        }
        if L {
            let (qn, qdn) = trapezoid::<S>(k, S::load(&ql[c]), S::load(&qdl[c]), e);
            S::store(&mut ql[c], qn);
            S::store(&mut qdl[c], qdn);
        }
    }
    let mut out = [0.0; M];
    for r in 0..M {
        out[r] = S::hsum(acc[r]);
    }
    out
}

/// Zero the rows of `out` that some band holds (the band sums add to them).
#[inline(always)]
fn zero_rows(bands: &[Band], out: &mut [f64]) {
    for b in bands {
        for &row in &b.rows {
            out[row] = 0.0;
        }
    }
}

/// Sum of `phi_r . x` over one band for each of its rows into `out`.
#[inline(always)]
fn band_rows<S: Lanes>(b: &Band, x: &[V], out: &mut [f64]) {
    let m = b.rows.len();
    let xs = &x[b.lo..b.hi];
    for (r, &row) in b.rows.iter().enumerate() {
        let mut acc = S::splat(0.0);
        for (c, x) in xs.iter().enumerate() {
            acc = S::add(acc, S::mul(S::load(&b.phi[c * m + r]), S::load(x)));
        }
        out[row] += S::hsum(acc);
    }
}

/// `y* = T y + h (sum_k g_k (L_k,n + L_k,n+1) + p_c,n)`, and the contact
/// DOFs of the bands at `y*`: `u[row] = phi_row . q*`; with `L`, the linear
/// companion `lin` steps too.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn predict_segments<S: Lanes, const L: bool>(
    coef: &[ModeChunk],
    segs: &[Segment],
    bands: &[Band],
    q: &[V],
    qd: &[V],
    pc: &[V],
    lsum: [f64; MAX_LOAD_PATTERNS],
    qs: &mut [V],
    qds: &mut [V],
    u: &mut [f64],
    ql: &mut [V],
    qdl: &mut [V],
) {
    let l = [S::splat(lsum[0]), S::splat(lsum[1])];
    zero_rows(bands, u);
    for sg in segs {
        let r = sg.lo..sg.hi;
        let (k, q, qd, pc) = (&coef[r.clone()], &q[r.clone()], &qd[r.clone()], &pc[r.clone()]);
        let (qs_seg, qds_seg) = (&mut qs[r.clone()], &mut qds[r.clone()]);
        let (ql_seg, qdl_seg): (&mut [V], &mut [V]) = if L {
            (&mut ql[r.clone()], &mut qdl[r])
        } else {
            (&mut [], &mut [])
        };
        match sg.band {
            None => {
                predict_rows::<S, 0, L>(k, q, qd, pc, l, qs_seg, qds_seg, &[], ql_seg, qdl_seg);
            }
            Some(bi) => {
                let b = &bands[bi];
                macro_rules! fused {
                    ($m:literal) => {{
                        let o = predict_rows::<S, $m, L>(k, q, qd, pc, l, qs_seg, qds_seg, &b.phi, ql_seg, qdl_seg);
                        for (row, v) in b.rows.iter().zip(o) {
                            u[*row] += v;
                        }
                    }};
                }
                with_rows!(b.rows.len(), fused, {
                    predict_rows::<S, 0, L>(k, q, qd, pc, l, qs_seg, qds_seg, &[], ql_seg, qdl_seg);
                    band_rows::<S>(b, qs, u);
                })
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn predict_generic<S: Lanes>(
    coef: &[ModeChunk],
    segs: &[Segment],
    bands: &[Band],
    q: &[V],
    qd: &[V],
    pc: &[V],
    lsum: [f64; MAX_LOAD_PATTERNS],
    qs: &mut [V],
    qds: &mut [V],
    u: &mut [f64],
    lin: Option<(&mut [V], &mut [V])>,
) {
    match lin {
        Some((ql, qdl)) => predict_segments::<S, true>(coef, segs, bands, q, qd, pc, lsum, qs, qds, u, ql, qdl),
        None => predict_segments::<S, false>(coef, segs, bands, q, qd, pc, lsum, qs, qds, u, &mut [], &mut []),
    }
}

dispatch!(predict_pass, predict_avx, predict_generic,
    (coef: &[ModeChunk], segs: &[Segment], bands: &[Band], q: &[V], qd: &[V], pc: &[V], lsum: [f64; MAX_LOAD_PATTERNS], qs: &mut [V], qds: &mut [V], u: &mut [f64], lin: Option<(&mut [V], &mut [V])>) -> ());

/// `out[row] = phi_row . x` for every row of the bands (rows in no band
/// are left alone).
#[inline(always)]
fn reconstruct_generic<S: Lanes>(bands: &[Band], x: &[V], out: &mut [f64]) {
    zero_rows(bands, out);
    for b in bands {
        band_rows::<S>(b, x, out);
    }
}

dispatch!(reconstruct, reconstruct_avx, reconstruct_generic, (bands: &[Band], x: &[V], out: &mut [f64]) -> ());

/// Modal contact force `p_c = phi_c^T f` on the chunks of the bands
/// (zero elsewhere, as initialised).
#[inline(always)]
fn project_generic<S: Lanes>(bands: &[Band], f: &[f64], pc: &mut [V]) {
    for b in bands {
        let m = b.rows.len();
        for (p, ph) in pc[b.lo..b.hi].iter_mut().zip(b.phi.chunks_exact(m)) {
            let mut acc = S::splat(0.0);
            for (phi, &row) in ph.iter().zip(&b.rows) {
                acc = S::add(acc, S::mul(S::load(phi), S::splat(f[row])));
            }
            S::store(p, acc);
        }
    }
}

dispatch!(project_bands, project_avx, project_generic, (bands: &[Band], f: &[f64], pc: &mut [V]) -> ());

/// Energy partial sums of a step, `[g_0 . dq, g_1 . dq, c (qd_n + qd_n+1) . dq]`.
#[inline(always)]
fn energy_terms<S: Lanes>(k: &ModeChunk, dq: S::F, qd_sum: S::F, acc: &mut [S::F; 3]) {
    acc[0] = S::add(acc[0], S::mul(S::load(&k.g[0]), dq));
    acc[1] = S::add(acc[1], S::mul(S::load(&k.g[1]), dq));
    acc[2] = S::add(acc[2], S::mul(S::mul(S::load(&k.damping), qd_sum), dq));
}

/// `y = y* + h p_c`; returns the energy partial sums (zeros unless `E`).
#[inline(always)]
fn finish_generic<S: Lanes, const E: bool>(
    coef: &[ModeChunk],
    qs: &[V],
    qds: &[V],
    pc: &[V],
    q: &mut [V],
    qd: &mut [V],
) -> [f64; 3] {
    let mut acc = [S::splat(0.0); 3];
    for (((((k, qs), qds), pc), q), qd) in coef.iter().zip(qs).zip(qds).zip(pc).zip(q).zip(qd) {
        let p = S::load(pc);
        let qn = S::add(S::load(qs), S::mul(S::load(&k.h1), p));
        let qdn = S::add(S::load(qds), S::mul(S::load(&k.h2), p));
        if E {
            let dq = S::sub(qn, S::load(q));
            energy_terms::<S>(k, dq, S::add(qdn, S::load(qd)), &mut acc);
        }
        S::store(q, qn);
        S::store(qd, qdn);
    }
    [S::hsum(acc[0]), S::hsum(acc[1]), S::hsum(acc[2])]
}

/// The energy partial sums of [`finish_generic`] from the states at both
/// ends of a step.
#[inline(always)]
fn energy_generic<S: Lanes>(coef: &[ModeChunk], q_new: &[V], q_old: &[V], qd_new: &[V], qd_old: &[V]) -> [f64; 3] {
    let mut acc = [S::splat(0.0); 3];
    for ((((k, qn), q), qdn), qd) in coef.iter().zip(q_new).zip(q_old).zip(qd_new).zip(qd_old) {
        let dq = S::sub(S::load(qn), S::load(q));
        energy_terms::<S>(k, dq, S::add(S::load(qdn), S::load(qd)), &mut acc);
    }
    [S::hsum(acc[0]), S::hsum(acc[1]), S::hsum(acc[2])]
}

dispatch!(energy_pass, energy_avx, energy_generic,
    (coef: &[ModeChunk], q_new: &[V], q_old: &[V], qd_new: &[V], qd_old: &[V]) -> [f64; 3]);

/// Projection of the converged contact force and the modal update.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn update_generic<S: Lanes>(
    coef: &[ModeChunk],
    bands: &[Band],
    f: &[f64],
    qs: &[V],
    qds: &[V],
    pc: &mut [V],
    q: &mut [V],
    qd: &mut [V],
    energy: bool,
) -> [f64; 3] {
    project_generic::<S>(bands, f, pc);
    if energy {
        finish_generic::<S, true>(coef, qs, qds, pc, q, qd)
    } else {
        finish_generic::<S, false>(coef, qs, qds, pc, q, qd)
    }
}

dispatch!(update_pass, update_avx, update_generic,
    (coef: &[ModeChunk], bands: &[Band], f: &[f64], qs: &[V], qds: &[V], pc: &mut [V], q: &mut [V], qd: &mut [V], energy: bool) -> [f64; 3]);

/// In-place linear step `y = T y + h sum_k g_k (L_k,n + L_k,n+1)` over one
/// segment, adding the energy partial sums of [`finish_generic`] to `acc`
/// when `E`; returns `phi_r . q` at the new time for the `M` band rows.
#[inline(always)]
fn linear_rows<S: Lanes, const E: bool, const M: usize>(
    coef: &[ModeChunk],
    l: [S::F; MAX_LOAD_PATTERNS],
    q: &mut [V],
    qd: &mut [V],
    phi: &[V],
    acc: &mut [S::F; 3],
) -> [f64; M] {
    let mut obs = [S::splat(0.0); M];
    for (c, ((k, qr), qdr)) in coef.iter().zip(q).zip(qd).enumerate() {
        let (q0, qd0) = (S::load(qr), S::load(qdr));
        let (qn, qdn) = trapezoid::<S>(k, q0, qd0, load::<S>(k, l));
        if E {
            energy_terms::<S>(k, S::sub(qn, q0), S::add(qdn, qd0), acc);
        }
        S::store(qr, qn);
        S::store(qdr, qdn);
        let ph: &[V; M] = phi[c * M..(c + 1) * M].try_into().expect("band rows");
        for r in 0..M {
            obs[r] = S::add(obs[r], S::mul(S::load(&ph[r]), qn));
        }
    }
    let mut out = [0.0; M];
    for r in 0..M {
        out[r] = S::hsum(obs[r]);
    }
    out
}

/// The linear step over all segments, observing the band rows into `obs`;
/// returns the energy partial sums (zeros unless `E`).
#[inline(always)]
fn linear_generic_e<S: Lanes, const E: bool>(
    coef: &[ModeChunk],
    segs: &[Segment],
    bands: &[Band],
    lsum: [f64; MAX_LOAD_PATTERNS],
    q: &mut [V],
    qd: &mut [V],
    obs: &mut [f64],
) -> [f64; 3] {
    let l = [S::splat(lsum[0]), S::splat(lsum[1])];
    let mut acc = [S::splat(0.0); 3];
    zero_rows(bands, obs);
    for sg in segs {
        let r = sg.lo..sg.hi;
        let (k, q_seg, qd_seg) = (&coef[r.clone()], &mut q[r.clone()], &mut qd[r]);
        match sg.band {
            None => {
                linear_rows::<S, E, 0>(k, l, q_seg, qd_seg, &[], &mut acc);
            }
            Some(bi) => {
                let b = &bands[bi];
                macro_rules! fused {
                    ($m:literal) => {{
                        let o = linear_rows::<S, E, $m>(k, l, q_seg, qd_seg, &b.phi, &mut acc);
                        for (row, v) in b.rows.iter().zip(o) {
                            obs[*row] += v;
                        }
                    }};
                }
                with_rows!(b.rows.len(), fused, {
                    linear_rows::<S, E, 0>(k, l, q_seg, qd_seg, &[], &mut acc);
                    band_rows::<S>(b, q, obs);
                })
            }
        }
    }
    [S::hsum(acc[0]), S::hsum(acc[1]), S::hsum(acc[2])]
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn linear_generic<S: Lanes>(
    coef: &[ModeChunk],
    segs: &[Segment],
    bands: &[Band],
    lsum: [f64; MAX_LOAD_PATTERNS],
    q: &mut [V],
    qd: &mut [V],
    obs: &mut [f64],
    energy: bool,
) -> [f64; 3] {
    if energy {
        linear_generic_e::<S, true>(coef, segs, bands, lsum, q, qd, obs)
    } else {
        linear_generic_e::<S, false>(coef, segs, bands, lsum, q, qd, obs)
    }
}

dispatch!(linear_pass, linear_avx, linear_generic,
    (coef: &[ModeChunk], segs: &[Segment], bands: &[Band], lsum: [f64; MAX_LOAD_PATTERNS], q: &mut [V], qd: &mut [V], obs: &mut [f64], energy: bool) -> [f64; 3]);

/// Load scalars padded to [`MAX_LOAD_PATTERNS`].
fn loads_of(l: &[f64]) -> [f64; MAX_LOAD_PATTERNS] {
    assert!(l.len() <= MAX_LOAD_PATTERNS, "at most {MAX_LOAD_PATTERNS} load scalars");
    let mut out = [0.0; MAX_LOAD_PATTERNS];
    out[..l.len()].copy_from_slice(l);
    out
}

/// `L_k,n + L_k,n+1`, the load sums of a trapezoidal step.
fn load_sums(now: [f64; MAX_LOAD_PATTERNS], next: [f64; MAX_LOAD_PATTERNS]) -> [f64; MAX_LOAD_PATTERNS] {
    let mut s = [0.0; MAX_LOAD_PATTERNS];
    for k in 0..MAX_LOAD_PATTERNS {
        s[k] = now[k] + next[k];
    }
    s
}

/// Work of the external force and of modal damping over a step from the
/// partial sums of the update.
fn step_energy(sums: [f64; 3], lsum: [f64; MAX_LOAD_PATTERNS], static_loads: [f64; MAX_LOAD_PATTERNS]) -> (f64, f64) {
    let f = |k: usize| lsum[k] - 2.0 * static_loads[k];
    (0.5 * (f(0) * sums[0] + f(1) * sums[1]), 0.5 * sums[2])
}

/// The static part of the modal force, `Q_s,i = sum_k g_k,i L_s,k`.
fn static_modal_force(patterns: &[Vec<f64>], loads: [f64; MAX_LOAD_PATTERNS], n_modes: usize) -> Vec<f64> {
    (0..n_modes)
        .map(|i| patterns.iter().zip(loads).map(|(g, l)| g[i] * l).sum())
        .collect()
}

/// `gf = G f` on the active DOFs, from the columns of G whose force is
/// non-zero (out of contact, nothing to do).
#[inline]
fn flex_times(cols: &[f64], ranges: &[(usize, usize)], active: &[usize], f: &[f64], gf: &mut [f64]) {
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
fn rank_deficient(shapes: &[f64], nm: usize, active: &[usize]) -> bool {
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
struct PseudoForce<'a> {
    active: &'a [usize],
    inactive: &'a [usize],
    cols: &'a [f64],
    ranges: &'a [(usize, usize)],
    offsets: &'a [usize],
    two_dt: f64,
    tol: f64,
    max_iter: u32,
    /// Converge on the motion `G f` instead of the force `f`
    /// ([`Integrator::indeterminate_forces`]).
    motion_test: bool,
    /// Contraction factor of the fixed-point iteration last measured (in
    /// an earlier step; 1 before any), the floor of this step's estimate.
    contraction: f64,
}

/// How a step's force solve went.
#[derive(Debug, Clone, Copy)]
struct Solve {
    /// Fixed-point iterations (evaluations of the contact forces).
    iters: u32,
    /// Newton iterations of the fallback (0 when not needed).
    newton: u32,
    /// The force converged to eps_F.
    converged: bool,
    /// Index of the support with the largest residual (when unconverged).
    worst_support: usize,
    /// Contact work over the step (J).
    work: f64,
    /// The contraction factor this step measured (its last two
    /// fixed-point iterations; NaN with fewer than two).
    contraction: f64,
}

/// Largest contraction factor of the fixed-point iteration for which its
/// a-posteriori error estimate is used (see [`fixed_point_converged`]).
const ESTIMATE_MAX_CONTRACTION: f64 = 0.2;

/// Whether the fixed-point iterate `F(f_k)` meets the force tolerance:
/// `dn = |F(f_k) - f_k|^2`, `fnrm = |F(f_k)|^2`, `d_prev` the `dn` of the
/// iteration before (infinite at the first), `floor` the contraction of an
/// earlier step. Either the change itself is within `eps_F` (Sect. 2.3), or
/// the error bound of a contraction with factor `rho`,
/// `|F(f_k) - f*| <= rho / (1 - rho) |F(f_k) - f_k|`, is: `rho` the larger
/// of the measured ratio `|F(f_k) - f_k| / |f_k - f_k-1|` and the earlier
/// step's, used only while below [`ESTIMATE_MAX_CONTRACTION`]. Same
/// accuracy, one evaluation fewer whenever the iteration contracts fast
/// (a stiff contact at the accuracy rule's step contracts by about 0.02 per
/// iteration).
#[inline]
fn fixed_point_converged(dn: f64, fnrm: f64, d_prev: f64, floor: f64, tol: f64) -> bool {
    let bound = tol * tol * fnrm;
    if dn <= bound {
        return true;
    }
    if !(d_prev.is_finite() && d_prev > 0.0) {
        // the first iteration: no contraction measured in this step
        return false;
    }
    let rho = (dn / d_prev).sqrt().max(floor);
    rho < ESTIMATE_MAX_CONTRACTION && dn * (rho / (1.0 - rho)).powi(2) <= bound
}

/// Fixed-point iterations after which a slowly contracting iteration
/// (worse than 0.9 per iteration over three iterations) hands over to the
/// Newton fallback.
const STALL_AFTER: u32 = 12;
/// Newton iteration cap of the fallback.
const NEWTON_MAX: u32 = 40;
/// Iteration cap of the Aitken-relaxed fallback.
const AITKEN_MAX: u32 = 100;

/// A step's contact-free prediction and the scratch of its force solve:
/// what every evaluation of the contact forces within the step needs.
struct Trial<'a> {
    u_star: &'a [f64],
    v_star: &'a [f64],
    u_try: &'a mut [f64],
    v_try: &'a mut [f64],
    gf: &'a mut [f64],
    /// Force residual (all contact DOFs) and `G` times it (active DOFs),
    /// for the motion test.
    res: &'a mut [f64],
    g_res: &'a mut [f64],
}

/// One evaluation of the contact forces for the iterate `f`: the contact
/// DOFs `u* + G f`, `v* + (2/dt) G f`, and the supports' forces there into
/// `f_out`. Returns the squared norms `|f_out - f|^2` and `|f_out|^2` over
/// the active DOFs; with the motion test, those of `G (f_out - f)` and
/// `G f_out`.
#[inline]
fn evaluate_at(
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
fn free_flight(p: &PseudoForce<'_>, u_star: &[f64], supports: &mut [SupportContact]) -> bool {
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
fn aitken(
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
fn newton(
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
fn pseudo_force(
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
            s.commit(&u_c[p.offsets[k]..p.offsets[k + 1]]);
        }
        return Solve {
            iters: 1,
            newton: 0,
            converged: true,
            worst_support: 0,
            work: 0.0,
            contraction: f64::NAN,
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
        if d_prev.is_finite() && d_prev > 0.0 {
            contraction = (dn / d_prev).sqrt();
        }
        converged = fixed_point_converged(dn, fnrm, d_prev, p.contraction, p.tol);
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
        s.commit(&u_c[p.offsets[k]..p.offsets[k + 1]]);
    }
    f_c.copy_from_slice(f_old);
    Solve {
        iters,
        newton: newton_iters,
        converged,
        worst_support,
        work,
        contraction,
    }
}

/// The modal Newmark pseudo-force integrator.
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
    /// Last measured contraction factor of the fixed-point iteration.
    contraction: f64,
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
            contraction: 1.0,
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
                    contraction: self.contraction,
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
            if out.contraction.is_finite() {
                self.contraction = out.contraction;
            }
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
            assert_eq!(fixed_point_converged(dn, fnrm, d_prev, 0.0, tol), accept, "{side}");
        }
        // rho exactly at the limit, by measurement or by the floor: the
        // plain test only
        let dn = 2.0 * bound;
        assert!(!fixed_point_converged(dn, fnrm, dn / 0.04, 0.0, tol));
        assert!(!fixed_point_converged(
            dn,
            fnrm,
            dn / 1e-6,
            ESTIMATE_MAX_CONTRACTION,
            tol
        ));
        assert!(fixed_point_converged(dn, fnrm, dn / 1e-6, 0.0, tol));
        // the first iteration of a step: the plain test only
        assert!(!fixed_point_converged(dn, fnrm, f64::INFINITY, 0.0, tol));
        assert!(fixed_point_converged(0.5 * bound, fnrm, f64::INFINITY, 0.0, tol));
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
                        fixed_point_converged(dn, g * g, d_prev, floor, tol)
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
