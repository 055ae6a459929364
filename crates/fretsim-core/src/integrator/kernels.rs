//! The modal kernels of the integrator: the per-mode coefficients of the
//! trapezoidal step, the shape rows per band, and the passes over the modes
//! (prediction, reconstruction, projection, update, energy, the linear
//! companion), written once over four-lane values and compiled for AVX and
//! for plain arrays (module docs of [`super`]).

use super::{LANES, MAX_LOAD_PATTERNS, V};

/// Per-chunk coefficients of the trapezoidal step
/// `y_{n+1} = T y_n + h s`, with the damping `2 zeta omega` and the load
/// patterns.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct ModeChunk {
    pub(super) t11: V,
    pub(super) t12: V,
    pub(super) t21: V,
    pub(super) t22: V,
    pub(super) h1: V,
    pub(super) h2: V,
    pub(super) damping: V,
    pub(super) g: [V; MAX_LOAD_PATTERNS],
}

/// Shape rows of some DOFs over a run of chunks `lo..hi` where exactly
/// these rows are non-zero.
#[derive(Debug, Clone)]
pub(super) struct Band {
    pub(super) lo: usize,
    pub(super) hi: usize,
    pub(super) rows: Vec<usize>,
    /// `phi[(chunk - lo) * rows.len() + r]`: the rows of a chunk side by side.
    pub(super) phi: Vec<V>,
}

pub(super) fn n_chunks(n_modes: usize) -> usize {
    n_modes.div_ceil(LANES)
}

/// Trapezoidal coefficients per mode, chunked; returns also `h1` per mode.
pub(super) fn mode_chunks(omega: &[f64], zeta: &[f64], patterns: &[Vec<f64>], dt: f64) -> (Vec<ModeChunk>, Vec<f64>) {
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
pub(super) fn bands(shapes: &[f64], n_rows: usize, n_modes: usize) -> Vec<Band> {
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

pub(super) fn pad(v: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n];
    out[..v.len()].copy_from_slice(v);
    out
}

pub(super) fn chunks(v: &[f64]) -> &[V] {
    v.as_chunks::<LANES>().0
}

pub(super) fn chunks_mut(v: &mut [f64]) -> &mut [V] {
    v.as_chunks_mut::<LANES>().0
}

/// Four-lane arithmetic of the modal kernels. Every implementation computes
/// each lane with the same IEEE operations (no fused multiply-add), so all
/// give identical numbers.
pub(super) trait Lanes {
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
pub(super) struct Portable;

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
pub(super) struct Avx;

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

pub(super) static PORTABLE_ONLY: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Run the portable kernels even where the processor has AVX (`true`), or
/// choose by processor again (`false`, the default). Both give the same
/// numbers; this exists to check that on any machine.
pub fn set_portable_kernels(on: bool) {
    PORTABLE_ONLY.store(on, std::sync::atomic::Ordering::Relaxed);
}

/// Whether the AVX kernels may run on this processor.
pub(super) fn use_avx() -> bool {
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
        pub(super) fn $name($($arg: $ty),*) -> $ret {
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
pub(super) fn load<S: Lanes>(k: &ModeChunk, l: [S::F; MAX_LOAD_PATTERNS]) -> S::F {
    S::add(S::mul(S::load(&k.g[0]), l[0]), S::mul(S::load(&k.g[1]), l[1]))
}

/// One trapezoidal step of a chunk: `(q, qd) -> T (q, qd) + h s`. Every
/// pass steps through this one expression, so the linear companion and
/// [`LinearModal`] give the same numbers.
#[inline(always)]
pub(super) fn trapezoid<S: Lanes>(k: &ModeChunk, q: S::F, qd: S::F, s: S::F) -> (S::F, S::F) {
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
pub(super) struct Segment {
    pub(super) lo: usize,
    pub(super) hi: usize,
    pub(super) band: Option<usize>,
}

/// Segments covering all `n_chunks` chunks, in order.
pub(super) fn segments(bands: &[Band], n_chunks: usize) -> Vec<Segment> {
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
pub(super) fn predict_rows<S: Lanes, const M: usize, const L: bool>(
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
pub(super) fn zero_rows(bands: &[Band], out: &mut [f64]) {
    for b in bands {
        for &row in &b.rows {
            out[row] = 0.0;
        }
    }
}

/// Sum of `phi_r . x` over one band for each of its rows into `out`.
#[inline(always)]
pub(super) fn band_rows<S: Lanes>(b: &Band, x: &[V], out: &mut [f64]) {
    let m = b.rows.len();
    let xs = &x[b.lo..b.hi];
    macro_rules! fixed {
        ($m:literal) => {
            band_rows_fixed::<S, $m>(b, xs, out)
        };
    }
    with_rows!(m, fixed, {
        for (r, &row) in b.rows.iter().enumerate() {
            let mut acc = S::splat(0.0);
            for (c, x) in xs.iter().enumerate() {
                acc = S::add(acc, S::mul(S::load(&b.phi[c * m + r]), S::load(x)));
            }
            out[row] += S::hsum(acc);
        }
    })
}

/// [`band_rows`] for a band of `M` rows: one pass over the chunks with an
/// accumulator per row (each row's sum in the same order as the general
/// loop's, so the same numbers).
#[inline(always)]
fn band_rows_fixed<S: Lanes, const M: usize>(b: &Band, xs: &[V], out: &mut [f64]) {
    let mut acc = [S::splat(0.0); M];
    for (ph, x) in b.phi.chunks_exact(M.max(1)).zip(xs) {
        let x = S::load(x);
        for r in 0..M {
            acc[r] = S::add(acc[r], S::mul(S::load(&ph[r]), x));
        }
    }
    for (r, &row) in b.rows.iter().enumerate().take(M) {
        out[row] += S::hsum(acc[r]);
    }
}

/// `y* = T y + h (sum_k g_k (L_k,n + L_k,n+1) + p_c,n)`, and the contact
/// DOFs of the bands at `y*`: `u[row] = phi_row . q*`; with `L`, the linear
/// companion `lin` steps too.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn predict_segments<S: Lanes, const L: bool>(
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
pub(super) fn predict_generic<S: Lanes>(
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
pub(super) fn reconstruct_generic<S: Lanes>(bands: &[Band], x: &[V], out: &mut [f64]) {
    zero_rows(bands, out);
    for b in bands {
        band_rows::<S>(b, x, out);
    }
}

dispatch!(reconstruct, reconstruct_avx, reconstruct_generic, (bands: &[Band], x: &[V], out: &mut [f64]) -> ());

/// Modal contact force `p_c = phi_c^T f` on the chunks of the bands
/// (zero elsewhere, as initialised).
#[inline(always)]
pub(super) fn project_generic<S: Lanes>(bands: &[Band], f: &[f64], pc: &mut [V]) {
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
pub(super) fn energy_terms<S: Lanes>(k: &ModeChunk, dq: S::F, qd_sum: S::F, acc: &mut [S::F; 3]) {
    acc[0] = S::add(acc[0], S::mul(S::load(&k.g[0]), dq));
    acc[1] = S::add(acc[1], S::mul(S::load(&k.g[1]), dq));
    acc[2] = S::add(acc[2], S::mul(S::mul(S::load(&k.damping), qd_sum), dq));
}

/// `y = y* + h p_c`; returns the energy partial sums (zeros unless `E`).
#[inline(always)]
pub(super) fn finish_generic<S: Lanes, const E: bool>(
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
pub(super) fn energy_generic<S: Lanes>(
    coef: &[ModeChunk],
    q_new: &[V],
    q_old: &[V],
    qd_new: &[V],
    qd_old: &[V],
) -> [f64; 3] {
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
pub(super) fn update_generic<S: Lanes>(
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
pub(super) fn linear_rows<S: Lanes, const E: bool, const M: usize>(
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
pub(super) fn linear_generic_e<S: Lanes, const E: bool>(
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
pub(super) fn linear_generic<S: Lanes>(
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
pub(super) fn loads_of(l: &[f64]) -> [f64; MAX_LOAD_PATTERNS] {
    assert!(l.len() <= MAX_LOAD_PATTERNS, "at most {MAX_LOAD_PATTERNS} load scalars");
    let mut out = [0.0; MAX_LOAD_PATTERNS];
    out[..l.len()].copy_from_slice(l);
    out
}

/// `L_k,n + L_k,n+1`, the load sums of a trapezoidal step.
pub(super) fn load_sums(now: [f64; MAX_LOAD_PATTERNS], next: [f64; MAX_LOAD_PATTERNS]) -> [f64; MAX_LOAD_PATTERNS] {
    let mut s = [0.0; MAX_LOAD_PATTERNS];
    for k in 0..MAX_LOAD_PATTERNS {
        s[k] = now[k] + next[k];
    }
    s
}

/// Work of the external force and of modal damping over a step from the
/// partial sums of the update.
pub(super) fn step_energy(
    sums: [f64; 3],
    lsum: [f64; MAX_LOAD_PATTERNS],
    static_loads: [f64; MAX_LOAD_PATTERNS],
) -> (f64, f64) {
    let f = |k: usize| lsum[k] - 2.0 * static_loads[k];
    (0.5 * (f(0) * sums[0] + f(1) * sums[1]), 0.5 * sums[2])
}

/// The static part of the modal force, `Q_s,i = sum_k g_k,i L_s,k`.
pub(super) fn static_modal_force(patterns: &[Vec<f64>], loads: [f64; MAX_LOAD_PATTERNS], n_modes: usize) -> Vec<f64> {
    (0..n_modes)
        .map(|i| patterns.iter().zip(loads).map(|(g, l)| g[i] * l).sum())
        .collect()
}
