//! Friction laws at a tube/support contact (HWD05 Sect. 2.1, Eqs. 10-15).
//!
//! The sliding velocity `v` of a contact point is a 2-vector in the friction
//! plane: `[v_t, v_a]`, tangential (along t = e_x x n, n the support normal)
//! and axial (along x), in m/s. The friction force returned is the force ON
//! THE TUBE in the same components (N). `Fn >= 0` is the normal force.
//!
//! - **VLFM** (velocity-limited): `F = -mu Fn min(|v|/V0, 1) v/|v|`.
//!   It cannot hold a tube at rest: a small creep velocity always remains.
//! - **SDFM** (spring-damper, Antunes et al. 1992): while sticking, an
//!   adherence spring and damper hold the contact point to its anchor:
//!   `F = -Ka (x - x0) - Ca v`; slip starts when `|F| > mu_s Fn` and then
//!   `F = -mu_d Fn v/|v|`. Sticking starts when the sliding velocity reverses
//!   (negative dot product with the previous step's), the anchor `x0` being
//!   the position at that step, offset so that the spring carries the
//!   sliding force (continuity); a new contact starts in adherence.
//! - **FBFM** (force-balance, Tan & Rogers 1996): the friction force of a
//!   sticking contact balances the other forces at the contact (Eq. 14); in
//!   the modal Newmark step it is the force that makes the contact point's
//!   sliding velocity vanish at the end of the step. All FBFM contacts of a
//!   support are solved together as the step's Coulomb problem
//!   ([`crate::contact::coulomb`]): stick with `|F| <= r`, or slide with
//!   `|F| = r` against the end-of-step sliding velocity, `r` the capacity.
//!   Sticking is tested (capacity `mu_s Fn`, Eq. 15) for a contact that
//!   stuck at the last step, is new, or slid slower than `V0`; a contact
//!   sliding faster, or one that broke away earlier in the step, has the
//!   capacity `mu_d Fn`. The programme is convex and its solution dissipates
//!   at every contact, whatever the coupling between them.

use crate::case::Friction;

/// Velocities below this are treated as zero when a direction is needed (m/s).
const TINY_VELOCITY: f64 = 1e-12;

/// Friction memory of one contact slot, carried from step to step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionSlot {
    /// The contact is sticking (SDFM, FBFM).
    pub sticking: bool,
    /// SDFM anchor position `[t, a]` of the contact point (m).
    pub anchor: [f64; 2],
    /// Sliding velocity at the last committed step (m/s).
    pub prev_velocity: [f64; 2],
    /// The contact carried a normal force at the last committed step.
    pub in_contact: bool,
    /// Within the current step: the contact broke away (SDFM, FBFM) in an
    /// earlier pseudo-force iteration. Latching the decision for the rest of
    /// the step keeps the iteration from toggling between stick and slip;
    /// cleared at commit.
    pub latched: bool,
}

/// What a friction law says for a trial state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrictionTrial {
    /// The friction force is known: `force`, and whether it is a sticking
    /// (adherence) force.
    Force {
        /// Force on the tube `[f_t, f_a]` (N).
        force: [f64; 2],
        /// The contact is in adherence (no sliding).
        sticking: bool,
    },
    /// FBFM: the force follows from the step's Coulomb problem
    /// ([`crate::contact::coulomb`]) with this friction capacity.
    Implicit {
        /// Largest friction force the contact can carry, `mu Fn` (N).
        capacity_n: f64,
        /// The capacity is the static one (`mu_s Fn`, sticking tested):
        /// a contact that reaches it breaks away and slides with `mu_d Fn`.
        static_capacity: bool,
    },
}

#[inline]
fn norm2(v: [f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

#[inline]
fn opposing(v: [f64; 2], magnitude: f64) -> [f64; 2] {
    let s = norm2(v);
    if s <= TINY_VELOCITY {
        [0.0, 0.0]
    } else {
        [-magnitude * v[0] / s, -magnitude * v[1] / s]
    }
}

/// Trial friction force for normal force `fn_n`, sliding velocity `v` and
/// contact-point position `pos` (`[t, a]`, m; used by SDFM).
pub fn trial(law: &Friction, slot: &FrictionSlot, fn_n: f64, v: [f64; 2], pos: [f64; 2]) -> FrictionTrial {
    if fn_n <= 0.0 {
        return FrictionTrial::Force {
            force: [0.0, 0.0],
            sticking: false,
        };
    }
    match *law {
        Friction::None => FrictionTrial::Force {
            force: [0.0, 0.0],
            sticking: false,
        },
        Friction::VelocityLimited { mu, v0_m_per_s } => {
            let s = norm2(v);
            let m = mu * fn_n * (s / v0_m_per_s).min(1.0);
            FrictionTrial::Force {
                force: opposing(v, m),
                sticking: false,
            }
        }
        Friction::SpringDamper {
            mu_static,
            mu_dynamic,
            stiffness_n_per_m,
            damping_n_s_per_m,
        } => {
            if slot.sticking && slot.in_contact && !slot.latched {
                let f = [
                    -stiffness_n_per_m * (pos[0] - slot.anchor[0]) - damping_n_s_per_m * v[0],
                    -stiffness_n_per_m * (pos[1] - slot.anchor[1]) - damping_n_s_per_m * v[1],
                ];
                if norm2(f) <= mu_static * fn_n {
                    return FrictionTrial::Force {
                        force: f,
                        sticking: true,
                    };
                }
            }
            // sliding, or broken away: Coulomb friction at mu_d Fn against
            // the end-of-step sliding velocity, solved implicitly (an
            // explicit force against the trial velocity chatters when the
            // sliding velocity is near zero); a contact that stops within
            // the step enters adherence at the commit
            FrictionTrial::Implicit {
                capacity_n: mu_dynamic * fn_n,
                static_capacity: false,
            }
        }
        Friction::ForceBalance {
            mu_static,
            mu_dynamic,
            v0_m_per_s,
        } => {
            // decided from the committed memory only, so that the decision
            // cannot toggle between the iterations of a step
            let tested = !slot.latched && (!slot.in_contact || slot.sticking || norm2(slot.prev_velocity) < v0_m_per_s);
            let mu = if tested { mu_static } else { mu_dynamic };
            FrictionTrial::Implicit {
                capacity_n: mu * fn_n,
                static_capacity: tested && mu_static > mu_dynamic,
            }
        }
    }
}

/// Update the slot's memory at the end of a converged step.
///
/// `force` is the friction force of the step: when an SDFM contact enters
/// adherence on a velocity reversal, the anchor is placed so that the
/// adherence spring starts out carrying that force (the friction force is
/// continuous across the slip-stick transition; an unloaded spring would
/// overshoot and break away again at once).
pub fn commit(
    law: &Friction,
    slot: &mut FrictionSlot,
    fn_n: f64,
    v: [f64; 2],
    pos: [f64; 2],
    force: [f64; 2],
    sticking: bool,
) {
    if fn_n <= 0.0 {
        *slot = FrictionSlot::default();
        return;
    }
    match *law {
        Friction::SpringDamper {
            stiffness_n_per_m: k, ..
        } => {
            let reversed = v[0] * slot.prev_velocity[0] + v[1] * slot.prev_velocity[1] < 0.0;
            if !slot.in_contact {
                // a new contact starts in adherence; it breaks away at once
                // when the adherence force exceeds mu_s Fn
                slot.sticking = true;
                slot.anchor = pos;
            } else if slot.sticking && !slot.latched {
                // adherence held
            } else if sticking || reversed {
                // the sliding contact stopped within the step (the Coulomb
                // solve found it at rest) or its velocity reversed: adherence,
                // the spring starting out with the friction force
                slot.sticking = true;
                slot.anchor = [pos[0] + force[0] / k, pos[1] + force[1] / k];
            } else {
                slot.sticking = false;
            }
        }
        Friction::ForceBalance { .. } => slot.sticking = sticking,
        _ => slot.sticking = false,
    }
    slot.prev_velocity = v;
    slot.in_contact = true;
    slot.latched = false;
}

/// Record, within a step, the decision that must hold for the rest of the
/// step's iterations (see [`FrictionSlot::latched`]).
pub fn latch(law: &Friction, slot: &mut FrictionSlot, outcome: &FrictionTrial) {
    match (law, outcome) {
        (Friction::SpringDamper { .. }, FrictionTrial::Implicit { .. }) if slot.sticking && slot.in_contact => {
            slot.latched = true;
        }
        _ => {}
    }
}

/// FBFM: a contact solved with its static capacity reached it, so it
/// breaks away: it keeps the dynamic capacity for the rest of the step.
pub fn break_away(slot: &mut FrictionSlot) {
    slot.latched = true;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vlfm_is_linear_below_v0_and_saturates_above() {
        let law = Friction::VelocityLimited {
            mu: 0.1,
            v0_m_per_s: 1e-3,
        };
        let s = FrictionSlot::default();
        let FrictionTrial::Force { force, .. } = trial(&law, &s, 10.0, [5e-4, 0.0], [0.0; 2]) else {
            panic!("VLFM gives a force")
        };
        assert!((force[0] + 0.5).abs() < 1e-12);
        let FrictionTrial::Force { force, .. } = trial(&law, &s, 10.0, [0.0, -0.3], [0.0; 2]) else {
            panic!("VLFM gives a force")
        };
        assert!((force[1] - 1.0).abs() < 1e-12 && force[0] == 0.0);
    }

    #[test]
    fn fbfm_tests_sticking_from_the_committed_memory_only() {
        let law = Friction::ForceBalance {
            mu_static: 0.2,
            mu_dynamic: 0.1,
            v0_m_per_s: 1e-4,
        };
        let cap = |slot: &FrictionSlot, v: [f64; 2]| match trial(&law, slot, 10.0, v, [0.0; 2]) {
            FrictionTrial::Implicit {
                capacity_n,
                static_capacity,
            } => (capacity_n, static_capacity),
            other => panic!("FBFM is implicit, got {other:?}"),
        };
        // a new contact is tested for sticking, whatever its velocity
        let new = FrictionSlot::default();
        assert_eq!(cap(&new, [1.0, 0.0]), (2.0, true));
        // a fast-sliding contact has the dynamic capacity; the trial
        // velocity does not change that within the step
        let sliding = FrictionSlot {
            in_contact: true,
            prev_velocity: [1e-2, 0.0],
            ..FrictionSlot::default()
        };
        assert!((cap(&sliding, [0.0, 0.0]).0 - 1.0).abs() < 1e-15);
        // once broken away within a step, dynamic until the commit
        let mut stuck = FrictionSlot {
            in_contact: true,
            sticking: true,
            ..FrictionSlot::default()
        };
        assert_eq!(cap(&stuck, [0.0, 0.0]), (2.0, true));
        break_away(&mut stuck);
        assert!((cap(&stuck, [0.0, 0.0]).0 - 1.0).abs() < 1e-15);
        commit(&law, &mut stuck, 10.0, [0.0; 2], [0.0; 2], [0.0; 2], true);
        assert_eq!(cap(&stuck, [0.0, 0.0]), (2.0, true));
    }
}
