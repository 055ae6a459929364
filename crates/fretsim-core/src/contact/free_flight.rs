//! The free-flight test of a support: a proof, cheaper than an
//! evaluation of the contact forces, that no surface touches the tube at
//! given contact DOFs, so that the integrator's free-flight step can skip
//! the force solve ([`SupportContact::free_flight`]).
//!
//! A finite-width support's lateral displacement over each side's
//! element is a cubic; over the support extent `[xi_lo, xi_hi]` of the
//! element it is a cubic Bezier curve in the `(y, z)` plane, inside the
//! convex hull of its four control points `Q_k` ([`Side::extent_hull`]).
//! The support is surely free when, on both sides, every `Q_k` lies within
//! the circle of the smallest clearance (a drilled hole's own free region,
//! and inscribed in a lattice's free polygon) or, for bars, `n . Q_k <= c`
//! for every bar of normal `n` and clearance `c`.

use super::{Side, SupportContact, SupportGeometry};
use crate::case::ContactModel;
use crate::tube::{Dof, DOF_PER_NODE};

/// Relative margin of the free-flight test ([`SupportContact::surely_free`]):
/// a displacement within `(1 - margin)` of touching, measured by the
/// hull's control points, counts as free (1e-9 of a 10 um displacement is
/// 1e-14 m).
const FREE_FLIGHT_MARGIN: f64 = 1e-9;

impl Side {
    pub(super) fn new(node0: usize, le: f64, xi_lo: f64, xi_hi: f64, xi_edge: f64, outward: f64) -> Side {
        Side {
            node0,
            le,
            xi_lo,
            xi_hi,
            xi_edge,
            outward,
            hull: Side::extent_hull(le, xi_lo, xi_hi),
        }
    }

    /// The map from an element's nodal values `d = [w0, s0, w1, s1]` (`s`
    /// the slopes dw/dx) to the Bezier control points of the cubic `w(xi)`
    /// restricted to `[a, b]`: `Q0 = w(a)`, `Q1 = w(a) + h w'(a)`,
    /// `Q2 = w(b) - h w'(b)`, `Q3 = w(b)`, with `h = (b - a) le / 3` and
    /// `w'` = dw/dx, each row a combination of the Hermite functions and
    /// their derivatives. The curve over `[a, b]` lies in the convex hull
    /// of the `Q_k`.
    fn extent_hull(le: f64, a: f64, b: f64) -> [[f64; 4]; 4] {
        let (ha, hb) = (crate::shape::hermite(a, le), crate::shape::hermite(b, le));
        let (da, db) = (crate::shape::hermite_dx(a, le), crate::shape::hermite_dx(b, le));
        let h = (b - a) * le / 3.0;
        let mut q = [ha, ha, hb, hb];
        for j in 0..4 {
            q[1][j] += h * da[j];
            q[2][j] -= h * db[j];
        }
        q
    }
}

impl SupportContact {
    /// Clear this support's contact outputs and report whether the contact
    /// DOFs `u` are surely in free flight: for the finite width, every
    /// Bezier control point of each side's lateral displacement over the
    /// support extent within the circle of the smallest clearance or, for
    /// bars, on the free side of every bar, with a relative margin of 1e-9
    /// (for the point model, the PCN's displacement; docs/theory.md §5.2).
    /// Then the forces of [`SupportContact::evaluate`] are zero, and this
    /// is all it does. The integrator's free-flight step calls it alone
    /// (the evaluation itself makes no such test).
    pub fn free_flight(&mut self, u: &[f64]) -> bool {
        self.clear_outputs();
        self.surely_free(u)
    }

    /// Reset the contact outputs before an evaluation: a slot counts only
    /// with a positive normal force, and clearing that (and the stored
    /// energy, summed over all slots) resets it.
    pub(super) fn clear_outputs(&mut self) {
        for o in &mut self.outputs {
            o.normal_n = 0.0;
            o.energy_j = 0.0;
        }
        self.candidates.clear();
    }

    /// No surface can touch the tube at the displacements `u`.
    ///
    /// Point model: at the PCN, `n . u <= c` for every bar, as the force
    /// evaluation tests it (so that it would return zero forces to the
    /// bit), or the lateral displacement within a drilled hole's clearance.
    ///
    /// Finite width: over the support extent of each side's element, where
    /// the lateral displacement is a cubic Bezier curve in the `(y, z)`
    /// plane lying in the convex hull of its control points `Q_k`
    /// ([`Side::extent_hull`]): free when every `Q_k` lies within the
    /// circle of the smallest clearance (the hole itself, and inscribed in
    /// a lattice's free polygon), else, for bars, when `n . Q_k <= c` for
    /// every bar (`n . w(xi) <= max_k n . Q_k`). The bar by bar test
    /// matters in a lattice, whose free polygon reaches beyond the circle:
    /// with bars at +-30 deg from y, to twice the clearance along z. Each
    /// test keeps a relative margin of [`FREE_FLIGHT_MARGIN`] of the
    /// displacement, far above the round-off of the hull's products and of
    /// the evaluation's own penetrations, so that the evaluation would find
    /// no contact either. (The extent is a third of each element for the
    /// HWD05 tube and a 15 mm support.) A NaN never passes, so that it
    /// reaches the checks.
    pub(super) fn surely_free(&self, u: &[f64]) -> bool {
        let (uy, uz, sy, sz) = (Dof::Uy as usize, Dof::Uz as usize, Dof::Sy as usize, Dof::Sz as usize);
        let hole = matches!(self.geometry, SupportGeometry::DrilledHole { .. });
        // the circle of the smallest clearance first: it lies in every
        // bar's free side (and is the hole)
        let c = self.min_clearance_m;
        let r2 = if c >= 0.0 {
            c * c * (1.0 - FREE_FLIGHT_MARGIN)
        } else if hole {
            return false;
        } else {
            f64::NEG_INFINITY
        };
        if let ContactModel::Point = self.model {
            let o = self.pcn_offset();
            let (y, z) = (u[o + uy], u[o + uz]);
            return if hole {
                y * y + z * z <= r2
            } else {
                // (exactly the evaluation's test)
                self.bar_frames.iter().all(|&(n, c)| n[0] * y + n[1] * z <= c)
            };
        }
        for side in &self.sides {
            let o = side.node0 * DOF_PER_NODE;
            let Some(d) = u.get(o..o + 2 * DOF_PER_NODE) else {
                return false;
            };
            let e = DOF_PER_NODE;
            let ly = [d[uy], d[sy], d[e + uy], d[e + sy]];
            let lz = [d[uz], d[sz], d[e + uz], d[e + sz]];
            let (mut qy, mut qz) = ([0.0; 4], [0.0; 4]);
            for (k, r) in side.hull.iter().enumerate() {
                qy[k] = r[0] * ly[0] + r[1] * ly[1] + r[2] * ly[2] + r[3] * ly[3];
                qz[k] = r[0] * lz[0] + r[1] * lz[1] + r[2] * lz[2] + r[3] * lz[3];
            }
            if (0..4).all(|k| qy[k] * qy[k] + qz[k] * qz[k] <= r2) {
                continue;
            }
            if hole {
                return false;
            }
            let mut room = [0.0; 4];
            for k in 0..4 {
                room[k] = FREE_FLIGHT_MARGIN * (qy[k].abs() + qz[k].abs());
            }
            for &(n, c) in &self.bar_frames {
                if !(0..4).all(|k| n[0] * qy[k] + n[1] * qz[k] <= c - room[k]) {
                    return false;
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::canonical;
    use crate::case::{EdgeContact, Friction, SupportGeometry};

    /// HWD05 cantilever clearance scale (m) and support width (m).
    const C: f64 = 2.0e-6;
    const W: f64 = 0.015;

    fn bars(angles_deg: &[f64]) -> SupportGeometry {
        canonical::bars_at_deg(angles_deg, C)
    }

    /// The rhomboid lattice of the HWD05 set-up: normals at 30, 150, 210
    /// and 330 deg from +y toward +z.
    const RHOMBOID: [f64; 4] = [30.0, 150.0, 210.0, 330.0];

    fn support(geometry: SupportGeometry, width: bool) -> SupportContact {
        let tube = canonical::hwd05_cantilever();
        let model = if width {
            ContactModel::FiniteWidth {
                width_m: W,
                gap_stiffness_n_per_m2: 2e8,
                edge_contact: EdgeContact::Distributed,
            }
        } else {
            ContactModel::Point
        };
        let mut s = canonical::support(canonical::HWD05_CANTILEVER_SUPPORT_NODE, geometry, model);
        s.friction = Friction::None;
        SupportContact::new(&tube, &s)
    }

    /// The support's normal forces at `u` (at rest), all of them.
    fn forces(sup: &mut SupportContact, u: &[f64]) -> Vec<f64> {
        let nd = sup.n_dofs();
        let mut f = vec![0.0; nd];
        sup.evaluate_normal(u, &vec![0.0; nd], &mut f);
        f
    }

    /// Every node of the support at `(y, z)`, no slope: a straight tube.
    fn straight(sup: &SupportContact, y: f64, z: f64) -> Vec<f64> {
        let mut u = vec![0.0; sup.n_dofs()];
        for k in 0..sup.nodes.len() {
            u[k * DOF_PER_NODE + Dof::Uy as usize] = y;
            u[k * DOF_PER_NODE + Dof::Uz as usize] = z;
        }
        u
    }

    /// The control points of the restricted cubic are those of the curve:
    /// the Bezier polynomial `sum_k C(3,k) (1-t)^(3-k) t^k Q_k` equals the
    /// Hermite interpolation `w(a + t (b - a))` of the nodal values at
    /// every `t` (to round-off, 1e-12 of the values), on the two extents
    /// of the HWD05 support's sides and on the whole element, for random
    /// nodal values and slopes.
    #[test]
    fn the_extent_hull_is_the_bezier_form_of_the_element_cubic_over_the_extent() {
        let le = 0.617 / 30.0;
        let xe = 0.5 * W / le;
        let mut rnd = super::super::test_uniform(7);
        for (a, b) in [(0.0, xe), (1.0 - xe, 1.0), (0.0, 1.0), (0.2, 0.3)] {
            let q = Side::extent_hull(le, a, b);
            for _ in 0..20 {
                let d = [rnd() * C, rnd() * C / le, rnd() * C, rnd() * C / le];
                let ctrl: Vec<f64> = q.iter().map(|r| (0..4).map(|j| r[j] * d[j]).sum()).collect();
                for i in 0..=10 {
                    let t = i as f64 / 10.0;
                    let h = crate::shape::hermite(a + t * (b - a), le);
                    let w: f64 = (0..4).map(|j| h[j] * d[j]).sum();
                    let s = 1.0 - t;
                    let bez = s * s * s * ctrl[0]
                        + 3.0 * s * s * t * ctrl[1]
                        + 3.0 * s * t * t * ctrl[2]
                        + t * t * t * ctrl[3];
                    assert!(
                        (bez - w).abs() <= 1e-12 * C,
                        "[{a}, {b}] t = {t}: Bezier {bez:e}, Hermite {w:e}"
                    );
                }
            }
        }
    }

    /// In the rhomboid lattice, a straight tube is free up to `c / sin 30`
    /// = 2 c along z and `c / cos 30` = 1.155 c along y: well outside the
    /// circle of radius c that a lattice's free region contains. The test
    /// proves it free at 1.9 c along z and 1.1 c along y (the evaluation
    /// finds no contact), and not at 2.1 c and 1.2 c, where the evaluation
    /// loads two bars. (A circle test would prove neither free.)
    #[test]
    fn a_straight_tube_in_the_corner_of_a_rhomboid_lattice_is_proven_free() {
        for width in [true, false] {
            let mut sup = support(bars(&RHOMBOID), width);
            for (y, z, free) in [
                (0.0, 1.9 * C, true),
                (0.0, -1.9 * C, true),
                (1.1 * C, 0.0, true),
                (-1.1 * C, 0.0, true),
                (0.0, 2.1 * C, false),
                (0.0, -2.1 * C, false),
                (1.2 * C, 0.0, false),
                (-1.2 * C, 0.0, false),
            ] {
                let u = straight(&sup, y, z);
                let what = format!("width {width}, at ({y:e}, {z:e}) m");
                assert_eq!(sup.surely_free(&u), free, "{what}");
                let f = forces(&mut sup, &u);
                let touching = sup.outputs().iter().filter(|o| o.normal_n > 0.0).count();
                assert_eq!(touching, if free { 0 } else { 2 }, "{what}: bars in contact");
                assert_eq!(f.iter().all(|&x| x == 0.0), free, "{what}: forces {f:?}");
            }
        }
    }

    /// A tube past the clearance beyond the support's half width, but not
    /// within it, is free: on a bar of normal +z, every node at 0.9 c but
    /// the tip-side one at `w1`, no slopes, the tip-side element's
    /// displacement rises monotonically, `0.9 c + (w1 - 0.9 c)(3 xi^2 -
    /// 2 xi^3)`, to 0.990 c at the support edge (`xi_e` = 0.365) with `w1`
    /// = 1.2 c (free: the whole element's hull, up to 1.2 c, would not
    /// prove it) and to 1.020 c with `w1` = 1.3 c (a segment contact).
    #[test]
    fn a_curve_past_the_clearance_outside_the_support_only_is_proven_free() {
        let mut sup = support(bars(&[90.0]), true);
        for (w1, free) in [(1.2 * C, true), (1.3 * C, false)] {
            let mut u = straight(&sup, 0.0, 0.9 * C);
            u[2 * DOF_PER_NODE + Dof::Uz as usize] = w1;
            assert_eq!(sup.surely_free(&u), free, "w1 = {w1:e}");
            let f = forces(&mut sup, &u);
            assert_eq!(f.iter().all(|&x| x == 0.0), free, "w1 = {w1:e}: forces {f:?}");
        }
    }

    /// The set-ups of the random-state tests: the rhomboid lattice, a
    /// flat-bar pair at an oblique angle, one bar and a drilled hole.
    fn random_setups() -> [(&'static str, SupportGeometry); 4] {
        [
            ("rhomboid lattice", bars(&RHOMBOID)),
            ("flat-bar pair at 20 deg", bars(&[20.0, 200.0])),
            ("one bar at 250 deg", bars(&[250.0])),
            ("drilled hole", SupportGeometry::DrilledHole { clearance_m: C }),
        ]
    }

    /// A random state of the support's nodes: displacements within 2.5 c,
    /// slopes within 2.5 c over a third of an element (HWD05 cantilever,
    /// 30 elements).
    fn random_state(sup: &SupportContact, rnd: &mut impl FnMut() -> f64) -> Vec<f64> {
        let le = 0.617 / 30.0;
        let mut u = vec![0.0; sup.n_dofs()];
        for k in 0..sup.nodes.len() {
            let o = k * DOF_PER_NODE;
            u[o + Dof::Uy as usize] = 5.0 * C * rnd();
            u[o + Dof::Uz as usize] = 5.0 * C * rnd();
            u[o + Dof::Sy as usize] = 5.0 * C / le * rnd();
            u[o + Dof::Sz as usize] = 5.0 * C / le * rnd();
        }
        u
    }

    /// Whatever the test proves free, the evaluation finds free: random
    /// states of the three support nodes (displacements within 2.5 c,
    /// slopes within 2.5 c over a third of an element, many states near a
    /// surface) for the rhomboid lattice, a flat-bar pair at an oblique
    /// angle, one bar and a drilled hole, point and finite width. And the
    /// test is tight: of the states the evaluation finds free, it proves
    /// at least 60 % free in each set-up (measured: 72 % in the hole, 88 %
    /// in the lattice, 94-99 % on the bars with the finite width; all with
    /// the point model, whose test is the evaluation's own).
    #[test]
    fn what_the_free_flight_test_proves_free_the_evaluation_finds_free() {
        for (name, geometry) in random_setups() {
            for width in [true, false] {
                let mut sup = support(geometry.clone(), width);
                let mut rnd = super::super::test_uniform(11);
                let (mut free, mut proven) = (0usize, 0usize);
                for _ in 0..8000 {
                    let u = random_state(&sup, &mut rnd);
                    let sure = sup.surely_free(&u);
                    let f = forces(&mut sup, &u);
                    let zero = f.iter().all(|&x| x == 0.0);
                    assert!(
                        !sure || zero,
                        "{name}, width {width}: proven free at {u:?}, forces {f:?}"
                    );
                    free += zero as usize;
                    proven += sure as usize;
                }
                let share = proven as f64 / free as f64;
                assert!(free > 400, "{name}, width {width}: {free} free states");
                assert!(
                    share >= 0.6,
                    "{name}, width {width}: {proven} of {free} free states proven free"
                );
            }
        }
    }

    /// How far the tube reaches toward the support's surfaces at `u`, by
    /// the geometry alone: the largest `n . w / c` over the bars (`|w| / c`
    /// in the hole), `w` the lateral displacement at the PCN (point model)
    /// or at 101 points of each side's support extent, the element's
    /// Hermite cubic of the nodal values (finite width). Above 1, a point
    /// of the tube within the support is past the clearance.
    fn reach(sup: &SupportContact, u: &[f64]) -> f64 {
        let (uy, uz, sy, sz) = (Dof::Uy as usize, Dof::Uz as usize, Dof::Sy as usize, Dof::Sz as usize);
        let of = |w: [f64; 2]| match &sup.geometry {
            SupportGeometry::DrilledHole { clearance_m } => (w[0] * w[0] + w[1] * w[1]).sqrt() / clearance_m,
            SupportGeometry::Bars(_) => sup
                .bar_frames
                .iter()
                .map(|&(n, c)| (n[0] * w[0] + n[1] * w[1]) / c)
                .fold(f64::NEG_INFINITY, f64::max),
        };
        if let ContactModel::Point = sup.model {
            let o = sup.pcn_offset();
            return of([u[o + uy], u[o + uz]]);
        }
        let mut r = f64::NEG_INFINITY;
        for side in &sup.sides {
            let o = side.node0 * DOF_PER_NODE;
            let e = o + DOF_PER_NODE;
            for i in 0..=100 {
                let xi = side.xi_lo + (side.xi_hi - side.xi_lo) * i as f64 / 100.0;
                let h = crate::shape::hermite(xi, side.le);
                let w = |d: usize, s: usize| h[0] * u[o + d] + h[1] * u[o + s] + h[2] * u[e + d] + h[3] * u[e + s];
                r = r.max(of([w(uy, sy), w(uz, sz)]));
            }
        }
        r
    }

    /// What the test proves free is free by the geometry (besides the
    /// evaluation's forces, checked by
    /// `what_the_free_flight_test_proves_free_the_evaluation_finds_free`):
    /// the tube's own reach ([`reach`], sampled over the
    /// support extent) is the reference. For the four set-ups of
    /// `what_the_free_flight_test_proves_free_the_evaluation_finds_free`,
    /// point and finite width, 4000 random states each: a state proven
    /// free reaches at most 1 (every sampled point within the clearance),
    /// and the same state scaled to reach `1 + d` (a sampled point past
    /// the clearance by d = 2e-10, 0.2 of the margin, or 1e-7) is never
    /// proven free.
    #[test]
    fn what_the_free_flight_test_proves_free_is_within_the_clearance_all_over_the_support() {
        for (name, geometry) in random_setups() {
            for width in [true, false] {
                let sup = support(geometry.clone(), width);
                let mut rnd = super::super::test_uniform(23);
                let mut proven = 0usize;
                for _ in 0..4000 {
                    let u = random_state(&sup, &mut rnd);
                    let r = reach(&sup, &u);
                    if sup.surely_free(&u) {
                        proven += 1;
                        assert!(
                            r <= 1.0,
                            "{name}, width {width}: proven free reaching {r} of the clearance at {u:?}"
                        );
                    }
                    // (scaled by a positive factor, toward the surface it reaches)
                    for d in [2e-10, 1e-7].into_iter().filter(|_| r > 0.0) {
                        let s = (1.0 + d) / r;
                        let scaled: Vec<f64> = u.iter().map(|x| x * s).collect();
                        assert!(
                            !sup.surely_free(&scaled),
                            "{name}, width {width}: proven free reaching 1 + {d:e} of the clearance at {scaled:?}"
                        );
                    }
                }
                // (the test is not empty: more than 100 proven free in each set-up)
                assert!(proven > 100, "{name}, width {width}: {proven} states proven free");
            }
        }
    }

    /// `configuration_unchanged` (the force solve's guard of its estimate
    /// from the recent steps) against its contract, step by step, on a
    /// point contact on a bar of normal +y (K = 1e6 N/m, the tube 1 um past
    /// C: F_n = 1 N) with zero step flexibility:
    ///
    /// spring-damper friction (mu_s = 0.5, mu_d = 0.3, K_a = 1e6 N/m):
    /// free after a free commit: unchanged; pressed: a new contact,
    /// changed; the same after its commit: in adherence as committed,
    /// unchanged; pulled 1 um along the bar (the spring's 1 N beyond
    /// `mu_s F_n` = 0.5 N): it breaks away, latched for the rest of the
    /// step, changed (although the Coulomb solve, at rest and with zero
    /// flexibility, finds it sticking as committed); clear of the bar:
    /// changed (contact lost); after that commit, free again: unchanged
    /// (whatever the outputs of the lost contact still hold).
    ///
    /// Force-balance friction (mu_s = 0.5, mu_d = 0.3, v0 = 1e-5 m/s), the
    /// tube sliding at 5e-6 m/s along the bar: the committed contact slid
    /// slower than v0, so the next step tests it with the static capacity,
    /// which it reaches and breaks away (latched): changed, although it
    /// was sliding before and slides now.
    #[test]
    fn the_configuration_is_unchanged_only_as_the_last_commit_left_it() {
        let (dy, vt) = (1e-6, 5e-6);
        let run = |friction: Friction, steps: &[(f64, f64, f64, bool, bool)]| {
            let tube = canonical::hwd05_cantilever();
            let mut s = canonical::support(
                canonical::HWD05_CANTILEVER_SUPPORT_NODE,
                bars(&[0.0]),
                ContactModel::Point,
            );
            s.friction = friction;
            let mut sup = SupportContact::new(&tube, &s);
            let nd = sup.n_dofs();
            let o = sup.pcn_offset();
            for (i, &(y, z, v, unchanged, commit)) in steps.iter().enumerate() {
                let (mut u, mut vel) = (vec![0.0; nd], vec![0.0; nd]);
                u[o + Dof::Uy as usize] = y;
                u[o + Dof::Uz as usize] = z;
                vel[o + Dof::Uz as usize] = v;
                let mut f = vec![0.0; nd];
                sup.evaluate(&u, &vel, &vec![0.0; nd], 2e4, &mut f);
                assert_eq!(
                    sup.configuration_unchanged(),
                    unchanged,
                    "{friction:?}, step {i} at ({y:e}, {z:e}) m: {:?}",
                    sup.outputs()[0]
                );
                if commit {
                    sup.commit(&u);
                }
            }
        };
        let p = C + dy;
        // (y, z, v_z, unchanged, commit after)
        run(
            Friction::SpringDamper {
                mu_static: 0.5,
                mu_dynamic: 0.3,
                stiffness_n_per_m: 1e6,
                damping_n_s_per_m: 0.0,
            },
            &[
                (0.0, 0.0, 0.0, true, true),
                (p, 0.0, 0.0, false, true),
                (p, 0.0, 0.0, true, true),
                (p, 1e-6, 0.0, false, false),
                (0.0, 0.0, 0.0, false, true),
                (0.0, 0.0, 0.0, true, true),
            ],
        );
        run(
            Friction::ForceBalance {
                mu_static: 0.5,
                mu_dynamic: 0.3,
                v0_m_per_s: 1e-5,
            },
            &[(p, 0.0, vt, false, true), (p, 0.0, vt, false, true)],
        );
    }

    /// The free-flight step's commit writes what a full commit would: a
    /// point contact on a bar at 90 deg (velocity-limited friction, whose
    /// memory holds the contact flag and the last sliding velocity) pressed
    /// 0.5 C and sliding at 1 mm/s, committed, then free: `commit_free`
    /// must reset the memory as `commit` does (the contact just lost), and
    /// then, settled, change nothing; the same after the memory of the
    /// contact is put back by `set_memory` or after `reset`. (In a run a
    /// free step always follows a committed step without force, so
    /// skipping its commit is seen only here.)
    #[test]
    fn the_free_steps_commit_writes_what_a_full_commit_would() {
        let tube = canonical::hwd05_cantilever();
        let mut s = canonical::support(
            canonical::HWD05_CANTILEVER_SUPPORT_NODE,
            bars(&[90.0]),
            ContactModel::Point,
        );
        s.friction = Friction::VelocityLimited {
            mu: 0.1,
            v0_m_per_s: 1e-3,
        };
        let (mut fast, mut full) = (SupportContact::new(&tube, &s), SupportContact::new(&tube, &s));
        let nd = fast.n_dofs();
        let pressed = straight(&fast, 0.0, 1.5 * C);
        let mut v = vec![0.0; nd];
        v[Dof::Ux as usize] = 1e-3;
        let free = straight(&fast, 0.0, 0.0);
        let zero = vec![0.0; nd];
        let mut f = vec![0.0; nd];
        let memory = |s: &SupportContact| format!("{:?}", s.memory());
        for sup in [&mut fast, &mut full] {
            sup.evaluate(&pressed, &v, &zero, 1e5, &mut f);
            assert!(sup.outputs()[0].normal_n > 0.0, "pressed");
            sup.end_of_step(&pressed, &v);
            sup.commit(&pressed);
        }
        let in_contact = memory(&fast);
        for round in ["after the contact", "settled", "after set_memory", "after reset"] {
            match round {
                "after set_memory" => {
                    for sup in [&mut fast, &mut full] {
                        sup.evaluate(&pressed, &v, &zero, 1e5, &mut f);
                        sup.end_of_step(&pressed, &v);
                        sup.commit(&pressed);
                    }
                    let held = fast.memory();
                    fast.set_memory(&held);
                    full.set_memory(&held);
                    assert_eq!(memory(&fast), in_contact, "the contact's memory put back");
                }
                "after reset" => {
                    fast.reset();
                    full.reset();
                }
                _ => {}
            }
            assert!(fast.free_flight(&free) && full.free_flight(&free), "{round}: free");
            fast.commit_free(&free);
            full.commit(&free);
            assert_eq!(memory(&fast), memory(&full), "{round}");
            assert_ne!(memory(&fast), in_contact, "{round}: the contact's memory left");
        }
    }
}
