//! The Coulomb friction problem of one step (`contact::coulomb`) against
//! independent expectations: the closed form of one isotropic contact
//! (stick below the capacity, slip at it against the velocity), decoupled
//! contacts solved one by one, the Coulomb conditions (the force in its
//! disc; stick with zero end velocity, or slip at the capacity opposite to
//! it) on random couplings of 1 to 10 contacts, uniqueness of the end
//! velocities whatever the warm start, and the 2 x 2 block against its
//! closed forms.
//!
//! Scale: a contact point of an effective mass of 0.05-0.5 kg over a
//! Newmark step of 1e-5 s moves by `v = b + A x` with `A ~ dt / (2 m)`, about
//! 1e-4 m/s per N; free velocities of 1e-4 to 1e-2 m/s; capacities `mu Fn`
//! of 0.01 to 0.3 N.

use fretsim_core::contact::coulomb::{disc_block, disc_block_from, solve};

/// Deterministic uniform numbers in [-0.5, 0.5) (xorshift64).
fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// End velocities `v = b + A x`.
fn velocities(a: &[f64], b: &[f64], x: &[f64]) -> Vec<f64> {
    let n = b.len();
    (0..n)
        .map(|i| b[i] + (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>())
        .collect()
}

fn norm(x: &[f64], i: usize) -> f64 {
    (x[2 * i] * x[2 * i] + x[2 * i + 1] * x[2 * i + 1]).sqrt()
}

/// The largest violation of Coulomb's law with maximal dissipation, in
/// newtons: for each contact `|x_i - P_i(x_i - t v_i)|`, `P_i` the
/// projection on the disc of radius `r_i` and `t = r_max / v_max` (any
/// `t > 0` gives zero exactly at the solution: `v_i = 0` inside the disc,
/// `v_i = -l x_i`, `l >= 0`, on its circle). Also checks that every force
/// is in its disc.
fn coulomb_violation(a: &[f64], b: &[f64], r: &[f64], x: &[f64]) -> f64 {
    let v = velocities(a, b, x);
    let vmax = b.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let rmax = r.iter().fold(0.0f64, |m, &w| m.max(w));
    let t = rmax / vmax;
    let mut worst = 0.0f64;
    for i in 0..r.len() {
        let s = norm(x, i);
        assert!(
            s <= r[i] * (1.0 + 1e-12),
            "contact {i}: |x| = {s:e} N > r = {:e} N",
            r[i]
        );
        let y = [x[2 * i] - t * v[2 * i], x[2 * i + 1] - t * v[2 * i + 1]];
        let ny = (y[0] * y[0] + y[1] * y[1]).sqrt();
        let k = if ny > r[i] { r[i] / ny } else { 1.0 };
        worst = worst
            .max((x[2 * i] - k * y[0]).abs())
            .max((x[2 * i + 1] - k * y[1]).abs());
    }
    worst
}

/// `A = s R R^T` for a random `n x (n + 1)` `R`: symmetric positive
/// definite, like `(2/dt) P G P^T`.
fn random_coupling(rnd: &mut impl FnMut() -> f64, n: usize, s: f64) -> Vec<f64> {
    let rows: Vec<f64> = (0..n * (n + 1)).map(|_| rnd()).collect();
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = s
                * (0..n + 1)
                    .map(|k| rows[i * (n + 1) + k] * rows[j * (n + 1) + k])
                    .sum::<f64>();
        }
    }
    a
}

#[test]
fn one_isotropic_contact_sticks_below_its_capacity_and_slides_at_it_above() {
    // a point of effective mass m over a step dt: v = b + (dt / 2m) x.
    // Stick while the force that stops it, -b / a, is within mu Fn; above,
    // it slides at mu Fn against b, and the end velocity is b (1 - a r / |b|)
    let (dt, mass) = (1e-5, 0.05);
    let a1 = dt / (2.0 * mass); // 1e-4 m/s per N
    let a = [a1, 0.0, 0.0, a1];
    let r = [0.3 * 0.5]; // mu = 0.3, Fn = 0.5 N
    for (k, ratio) in [0.2, 0.7, 0.999, 1.001, 1.5, 3.0, 4.5, 50.0].into_iter().enumerate() {
        let th = 0.4 + 1.1 * k as f64; // a different direction each time
        let speed = ratio * a1 * r[0];
        let b = [speed * th.cos(), speed * th.sin()];
        let starts: [[f64; 2]; 5] = [
            [0.0, 0.0],
            [0.1, -0.05],
            [-r[0] * th.cos(), -r[0] * th.sin()],
            [r[0] * th.cos(), r[0] * th.sin()],
            [f64::NAN, 0.0],
        ];
        for x0 in starts {
            let mut x = x0;
            solve(&a, &b, &r, &mut x);
            let (want, vend) = if ratio < 1.0 {
                ([-b[0] / a1, -b[1] / a1], [0.0, 0.0])
            } else {
                let f = [-r[0] * th.cos(), -r[0] * th.sin()];
                (f, [b[0] * (1.0 - 1.0 / ratio), b[1] * (1.0 - 1.0 / ratio)])
            };
            let v = velocities(&a, &b, &x);
            for c in 0..2 {
                assert!(
                    (x[c] - want[c]).abs() <= 1e-10 * r[0],
                    "|b| = {ratio} a r, start {x0:?}: x = {x:?}, want {want:?}"
                );
                assert!(
                    (v[c] - vend[c]).abs() <= 1e-10 * speed,
                    "|b| = {ratio} a r, start {x0:?}: v = {v:?}, want {vend:?}"
                );
            }
        }
    }
}

#[test]
fn a_contact_without_capacity_or_without_load_carries_no_friction() {
    // no normal force: no friction, whatever the warm start; no free
    // velocity on an unloaded problem: nothing moves, no force
    let a1 = 1e-4;
    let a = [a1, 2e-5, 2e-5, 5e-5];
    for x0 in [[0.0, 0.0], [0.1, 0.2], [f64::INFINITY, 0.0]] {
        let mut x = x0;
        solve(&a, &[1e-3, -2e-3], &[0.0], &mut x);
        assert_eq!(x, [0.0, 0.0], "r = 0, start {x0:?}");
        let mut x = x0;
        solve(&a, &[0.0, 0.0], &[0.2], &mut x);
        assert!(x[0].abs() <= 1e-15 && x[1].abs() <= 1e-15, "b = 0, start {x0:?}: {x:?}");
    }
    // two contacts, the second unloaded: the first alone as in closed form
    let a = [
        1e-4, 0.0, 3e-5, 1e-5, //
        0.0, 1e-4, -1e-5, 2e-5, //
        3e-5, -1e-5, 1e-4, 0.0, //
        1e-5, 2e-5, 0.0, 1e-4,
    ];
    let r = [0.1, 0.0];
    for speed in [5e-6, 5e-5] {
        let b = [speed * 0.6, -speed * 0.8, 1e-4, 1e-4];
        let mut x = [0.05, 0.05, 0.05, 0.05];
        solve(&a, &b, &r, &mut x);
        assert_eq!([x[2], x[3]], [0.0, 0.0]);
        let want = if speed / 1e-4 < r[0] {
            [-b[0] / 1e-4, -b[1] / 1e-4]
        } else {
            [-r[0] * 0.6, r[0] * 0.8]
        };
        assert!(
            (x[0] - want[0]).abs() <= 1e-10 * r[0] && (x[1] - want[1]).abs() <= 1e-10 * r[0],
            "speed {speed}: {x:?} vs {want:?}"
        );
    }
}

#[test]
fn decoupled_contacts_are_solved_one_by_one() {
    // a block-diagonal coupling (contacts on separate supports of rigid
    // masses): each contact is the one-contact problem of its own block,
    // solved by disc_block; sizes on either side of every special case of
    // the solver (1, 4, 5, 8, 9, 12 contacts)
    let mut rnd = uniform(0x5851_f42d_4c95_7f2d);
    for m in [1usize, 2, 3, 4, 5, 6, 8, 9, 12] {
        for case in 0..6 {
            let n = 2 * m;
            let mut a = vec![0.0; n * n];
            let mut blocks = Vec::new();
            for i in 0..m {
                let h = random_coupling(&mut rnd, 2, 4e-4);
                let (p, q) = (2 * i, 2 * i + 1);
                a[p * n + p] = h[0];
                a[p * n + q] = h[1];
                a[q * n + p] = h[2];
                a[q * n + q] = h[3];
                blocks.push([h[0], h[1], h[3]]);
            }
            let scale = [3e-6, 3e-5, 3e-4][case % 3];
            let b: Vec<f64> = (0..n).map(|_| scale * rnd()).collect();
            let r: Vec<f64> = (0..m).map(|_| 0.05 + 0.2 * (rnd() + 0.5)).collect();
            let mut x: Vec<f64> = if case < 3 {
                vec![0.0; n]
            } else {
                (0..n).map(|_| 0.3 * rnd()).collect()
            };
            solve(&a, &b, &r, &mut x);
            for i in 0..m {
                let want = disc_block(blocks[i], [b[2 * i], b[2 * i + 1]], r[i]);
                for c in 0..2 {
                    assert!(
                        (x[2 * i + c] - want[c]).abs() <= 1e-7 * r[i],
                        "m = {m}, case {case}, contact {i}: {:?} vs {want:?}",
                        [x[2 * i], x[2 * i + 1]]
                    );
                }
            }
            assert!(coulomb_violation(&a, &b, &r, &x) <= 1e-8 * 0.25);
        }
    }
}

#[test]
fn coupled_contacts_satisfy_coulombs_law_and_their_velocities_are_unique() {
    // random couplings of 1 to 10 contacts, free velocities from well below
    // to well above what the capacities can stop (all stick, mixed, all
    // slide), each from three warm starts: none, random forces (some
    // outside their discs) and the solution itself turned by a small
    // angle. Every solution satisfies the Coulomb conditions and dissipates
    // at every contact, and the end velocities do not depend on the start
    let mut rnd = uniform(0x2545_f491_4f6c_dd1d);
    let (mut sticks, mut slides) = (0usize, 0usize);
    for case in 0..330 {
        let m = 1 + case % 10;
        let n = 2 * m;
        let a = random_coupling(&mut rnd, n, 2e-4);
        let scale = [1e-5, 1e-4, 1e-3, 1e-2][(case / 10) % 4];
        let b: Vec<f64> = (0..n).map(|_| scale * rnd()).collect();
        let r: Vec<f64> = (0..m).map(|_| 0.01 + 0.29 * (rnd() + 0.5)).collect();
        let rmax = r.iter().fold(0.0f64, |s, &v| s.max(v));
        // the active-set Newton solve of up to 8 contacts ends at round-off
        // (a violation of 1e-11 r seen); more contacts are left to the
        // sweeps, which stop at a force change of 1e-11 r (2e-10 r seen)
        let tol = if m <= 8 { 1e-10 } else { 2e-9 };
        let check = |x0: &[f64]| {
            let mut x = x0.to_vec();
            let sweeps = solve(&a, &b, &r, &mut x);
            let worst = coulomb_violation(&a, &b, &r, &x);
            assert!(worst <= tol * rmax, "case {case} (m = {m}): violation {worst:e} N");
            let v = velocities(&a, &b, &x);
            for i in 0..m {
                let power = -(x[2 * i] * v[2 * i] + x[2 * i + 1] * v[2 * i + 1]);
                assert!(
                    power >= -1e-9 * rmax * scale,
                    "case {case}: contact {i} puts {power:e} W in"
                );
            }
            (x, v, sweeps)
        };
        let (x1, v1, _) = check(&vec![0.0; n]);
        let start: Vec<f64> = (0..n).map(|_| 0.6 * rnd()).collect();
        let (_, v2, _) = check(&start);
        let (c, s) = (0.02f64.cos(), 0.02f64.sin());
        let mut turned = x1.clone();
        for i in 0..m {
            let (p, q) = (2 * i, 2 * i + 1);
            (turned[p], turned[q]) = (c * x1[p] - s * x1[q], s * x1[p] + c * x1[q]);
        }
        let (_, v3, sweeps) = check(&turned);
        // a warm start with the solution's sticking and sliding sets is
        // solved without sweeps by the Newton solves (up to 8 contacts)
        if m <= 8 {
            assert_eq!(sweeps, 0, "case {case} (m = {m}): sweeps from the solution's sets");
        }
        let vmax = b.iter().fold(0.0f64, |s, w| s.max(w.abs()));
        for k in 0..n {
            for w in [v2[k], v3[k]] {
                assert!(
                    (w - v1[k]).abs() <= 1e-7 * vmax,
                    "case {case} (m = {m}): v[{k}] {} vs {w}",
                    v1[k]
                );
            }
        }
        for (i, &ri) in r.iter().enumerate() {
            if norm(&x1, i) < ri * (1.0 - 1e-6) {
                sticks += 1;
            } else {
                slides += 1;
            }
        }
    }
    assert!(
        sticks > 300 && slides > 300,
        "{sticks} sticking and {slides} sliding contacts"
    );
}

#[test]
fn the_block_solve_matches_its_closed_forms() {
    // isotropic H = h I: stick at -g / h within the disc, else -r g / |g|;
    // a load along an eigenvector of an anisotropic H stays on that axis,
    // clipped to the disc; H = 0 (no flexibility): slide at the capacity
    let r = 0.1;
    for (h, g) in [
        (1e-4, [3e-6, -4e-6]),
        (1e-4, [3e-5, -4e-5]),
        (2e-4, [0.0, 1e-5]),
        (2e-4, [-1e-6, 0.0]),
    ] {
        let x = disc_block([h, 0.0, h], g, r);
        let gn = (g[0] * g[0] + g[1] * g[1]).sqrt();
        let want = if gn / h <= r {
            [-g[0] / h, -g[1] / h]
        } else {
            [-r * g[0] / gn, -r * g[1] / gn]
        };
        assert!(
            (x[0] - want[0]).abs() <= 1e-12 * r && (x[1] - want[1]).abs() <= 1e-12 * r,
            "{h} {g:?}: {x:?}"
        );
    }
    // eigenvectors of [[3, 1], [1, 3]] e-4: (1, 1) (4e-4), (1, -1) (2e-4)
    let hm = [3e-4, 1e-4, 3e-4];
    let e = std::f64::consts::FRAC_1_SQRT_2;
    for (dir, lam) in [([e, e], 4e-4), ([e, -e], 2e-4), ([-e, e], 2e-4), ([-e, -e], 4e-4)] {
        for gs in [1e-6, 1e-5, 3e-5, 1e-4] {
            let x = disc_block(hm, [gs * dir[0], gs * dir[1]], r);
            let along = -(gs / lam).min(r);
            for c in 0..2 {
                assert!((x[c] - along * dir[c]).abs() <= 1e-12 * r, "{dir:?} {gs}: {x:?}");
            }
        }
    }
    // eigenvectors of [[1, -2], [-2, 4]] e-4 (singular): (1, -2)/sqrt5 at
    // 5e-4, (2, 1)/sqrt5 at 0
    let hs = [1e-4, -2e-4, 4e-4];
    let s5 = 5f64.sqrt();
    for gs in [1e-6, 2e-5, 1e-4] {
        // along the stiff direction: 1D, clipped
        let x = disc_block(hs, [gs / s5, -2.0 * gs / s5], r);
        let along = -(gs / 5e-4).min(r);
        assert!(
            (x[0] - along / s5).abs() <= 1e-12 * r && (x[1] + 2.0 * along / s5).abs() <= 1e-12 * r,
            "{gs}: {x:?}"
        );
        // along the free direction: slides at the capacity
        let x = disc_block(hs, [2.0 * gs / s5, gs / s5], r);
        assert!(
            (x[0] + 2.0 * r / s5).abs() <= 1e-12 * r && (x[1] + r / s5).abs() <= 1e-12 * r,
            "{gs}: {x:?}"
        );
    }
    for g in [[1e-5, 0.0], [-2e-5, 3e-5], [0.0, -1e-6]] {
        let x = disc_block([0.0, 0.0, 0.0], g, r);
        let gn = (g[0] * g[0] + g[1] * g[1]).sqrt();
        assert!(
            (x[0] + r * g[0] / gn).abs() <= 1e-12 * r && (x[1] + r * g[1] / gn).abs() <= 1e-12 * r,
            "{g:?}: {x:?}"
        );
    }
    // no capacity: no force
    assert_eq!(disc_block(hm, [1e-5, 1e-5], 0.0), [0.0, 0.0]);
}

#[test]
fn the_block_multiplier_is_the_slip_rate_per_newton() {
    // on the circle the end velocity is v = g + H x = -mu x: mu (m/s per
    // N) is |v| / r, whatever the starting guess; inside the disc it is NaN
    let r = 0.1;
    let mut rnd = uniform(0x9e37_79b9_7f4a_7c15);
    for case in 0..200 {
        let hm = random_coupling(&mut rnd, 2, 4e-4);
        let h = [hm[0], hm[1], hm[3]];
        let gs = [1e-6, 1e-5, 1e-4, 1e-3][case % 4];
        let g = [gs * rnd(), gs * rnd()];
        for guess in [f64::NAN, 0.0, 1e-6, 1e-4, 1e-2, 1.0, -1.0] {
            let mut mu = guess;
            let x = disc_block_from(h, g, r, &mut mu);
            let v = [g[0] + h[0] * x[0] + h[1] * x[1], g[1] + h[1] * x[0] + h[2] * x[1]];
            let nx = (x[0] * x[0] + x[1] * x[1]).sqrt();
            let vn = (v[0] * v[0] + v[1] * v[1]).sqrt();
            let gn = (g[0] * g[0] + g[1] * g[1]).sqrt();
            if mu.is_nan() {
                assert!(nx <= r * (1.0 + 1e-12), "case {case}: {nx} > r");
                assert!(vn <= 1e-12 * gn, "case {case}, guess {guess}: interior with v = {v:?}");
            } else {
                assert!((nx - r).abs() <= 1e-12 * r, "case {case}: |x| = {nx}");
                assert!(mu >= 0.0, "case {case}: mu = {mu}");
                for c in 0..2 {
                    assert!(
                        (v[c] + mu * x[c]).abs() <= 1e-9 * gn,
                        "case {case}, guess {guess}: v = {v:?}, -mu x = {:?}",
                        [-mu * x[0], -mu * x[1]]
                    );
                }
            }
        }
    }
}

#[test]
fn a_block_stiff_in_one_direction_sticks_with_the_exact_force() {
    // flexibilities 1e-4 and 1e-12 m/s per N along the axes (a direction
    // of the contact nearly rigid, 1e-8 of the other), loads that the
    // capacity can stop: x = -H^-1 g inside the disc, and the contact
    // stops (v = 0), in any units (H and g scaled together). (The small
    // eigenvalue, the difference of two numbers 1e8 times larger, carries
    // a relative round-off of 1e-8: 1e-11 N on the 1e-3 N component.)
    for scale in [1.0, 1e-3, 1e3] {
        let h = [1e-4 * scale, 0.0, 1e-12 * scale];
        let g = [1e-6 * scale, 1e-15 * scale];
        let x = disc_block(h, g, 0.1);
        let want = [-1e-2, -1e-3];
        for c in 0..2 {
            assert!((x[c] - want[c]).abs() <= 5e-11, "scale {scale}: {x:?} vs {want:?}");
        }
    }
}

#[test]
fn a_round_off_load_along_a_rigid_direction_does_not_make_the_contact_slide() {
    // H = [[1, -2], [-2, 4]] e-4 has no flexibility along (2, 1)/sqrt5; a
    // load along the other eigenvector (1, -2)/sqrt5 that the capacity can
    // stop, with 1e-16 of it along the rigid direction (round-off of a
    // zero), sticks as without it: x = -g / 5e-4 along (1, -2)/sqrt5, inside
    // the disc. (The force along a rigid direction is indeterminate; the
    // velocities are the same either way, but stick is the continuous
    // continuation of the load-free case.)
    let h = [1e-4, -2e-4, 4e-4];
    let s5 = 5f64.sqrt();
    let (e1, e2) = ([1.0 / s5, -2.0 / s5], [2.0 / s5, 1.0 / s5]);
    for gs in [1e-6, 2e-5] {
        for eps in [1e-16, -1e-16, 3e-15] {
            let g = [gs * (e1[0] + eps * e2[0]), gs * (e1[1] + eps * e2[1])];
            let x = disc_block(h, g, 0.1);
            let along = -gs / 5e-4;
            for c in 0..2 {
                assert!((x[c] - along * e1[c]).abs() <= 1e-10 * 0.1, "{gs} {eps}: {x:?}");
            }
        }
    }
}

#[test]
fn the_block_solve_slides_against_its_velocity_for_every_anisotropy_and_guess() {
    // blocks of flexibilities 1e-5 to 1e-3 m/s per N, anisotropic up to
    // 1e6 or singular, turned at random; capacities of 1 mN to 1 kN (the
    // problem in any units); loads whose unconstrained stick force -H^-1 g
    // is 1 + 1e-12 to 1e5 times the capacity, or, for a singular block, a
    // load that would stick along its flexible direction with 1e-13 to
    // 1e-3 of it along the rigid one (so the contact slides, at a
    // multiplier down to 1e-13 of its bracket's upper end), each from
    // seven starting multipliers (none, the answer, too small, too large,
    // negative). Every solve lands on the circle with the end velocity
    // opposite to the force, v = -mu x, mu >= 0, and the same force
    // whatever the guess
    let mut rnd = uniform(0x1f83_d9ab_fb41_bd6b);
    for case in 0..1500 {
        let r = 0.1 * 10f64.powf(4.0 * rnd());
        let l1 = 1e-4 * 10f64.powf(2.0 * rnd());
        let singular = case >= 1200;
        let l2 = if singular {
            0.0
        } else {
            l1 * [1.0, 0.3, 1e-1, 1e-2, 1e-4, 1e-6][case % 6]
        };
        let th = 7.0 * rnd();
        let (c, s) = (th.cos(), th.sin());
        let h = [c * c * l1 + s * s * l2, c * s * (l1 - l2), s * s * l1 + c * c * l2];
        let (f, g) = if singular {
            // g = g1 e1 + g2 e2, e1 = (c, s) flexible, e2 = (-s, c) rigid
            let g1 = 0.5 * r * l1 * if rnd() > 0.0 { 1.0 } else { -1.0 };
            let g2 = g1 * [1e-13, 1e-11, 1e-9, 1e-6, 1e-3][case % 5] * if rnd() > 0.0 { 1.0 } else { -1.0 };
            (0.0, [c * g1 - s * g2, s * g1 + c * g2])
        } else {
            let f = [1.0 + 1e-12, 1.0 + 1e-9, 1.0 + 1e-6, 1.001, 1.1, 2.0, 10.0, 1e3, 1e5][(case / 6) % 9];
            let ph = 7.0 * rnd();
            let y0 = [f * r * ph.cos(), f * r * ph.sin()];
            (f, [-(h[0] * y0[0] + h[1] * y0[1]), -(h[1] * y0[0] + h[2] * y0[1])])
        };
        let mut mu0 = f64::NAN;
        let x0 = disc_block_from(h, g, r, &mut mu0);
        if mu0.is_nan() && !singular {
            // inside to round-off: H^-1 (H y0) carries a relative error of
            // 1e-16 times the anisotropy
            assert!(f - 1.0 <= 1e-14 * l1 / l2, "case {case}: f = {f}, sticks");
            continue;
        }
        assert!(mu0 >= 0.0, "case {case}: the contact slides, mu = {mu0}");
        for guess in [f64::NAN, mu0, 0.5 * mu0, 2.0 * mu0, 1e-3 * mu0, 1e3 * mu0, -mu0] {
            let mut mu = guess;
            let x = disc_block_from(h, g, r, &mut mu);
            let v = [g[0] + h[0] * x[0] + h[1] * x[1], g[1] + h[1] * x[0] + h[2] * x[1]];
            let gn = (g[0] * g[0] + g[1] * g[1]).sqrt();
            let nx = (x[0] * x[0] + x[1] * x[1]).sqrt();
            assert!((nx - r).abs() <= 1e-14 * r, "case {case}: |x| = {nx}");
            assert!(mu >= 0.0, "case {case}, guess {guess}: mu = {mu}");
            for k in 0..2 {
                let e = (v[k] + mu * x[k]).abs() / gn;
                assert!(
                    e <= 1e-12,
                    "case {case} (f = {f}, l2/l1 = {}), guess {guess}: v = {v:?}, -mu x = {:?}",
                    l2 / l1,
                    [-mu * x[0], -mu * x[1]]
                );
                assert!(
                    (x[k] - x0[k]).abs() <= 1e-12 * r,
                    "case {case}, guess {guess}: {x:?} vs {x0:?}"
                );
            }
        }
    }
}
