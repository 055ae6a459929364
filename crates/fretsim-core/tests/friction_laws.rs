//! The friction laws of one contact slot against their definitions
//! (HWD05 Eqs. 10-15, as stated in `friction.rs`): the trial force and the
//! memory carried from step to step, at the scale of a tube on a support
//! (normal force 10 N, sliding velocities 0.01-5 mm/s, adherence spring
//! 1e6 N/m, micrometre displacements). Every expected value follows from
//! the law's formula, worked out by hand below; the tolerance is relative,
//! a few rounding errors (1e-12).

use fretsim_core::case::Friction;
use fretsim_core::friction::{self, FrictionSlot, FrictionTrial};

const FN: f64 = 10.0; // normal force, N
const TOL: f64 = 1e-12; // relative

fn close(got: [f64; 2], want: [f64; 2], what: &str) {
    let scale = want[0].abs().max(want[1].abs());
    for i in 0..2 {
        assert!(
            (got[i] - want[i]).abs() <= TOL * scale,
            "{what}: component {i} is {got:?}, want {want:?}"
        );
    }
}

fn force(outcome: FrictionTrial, what: &str) -> ([f64; 2], bool) {
    match outcome {
        FrictionTrial::Force { force, sticking } => (force, sticking),
        other => panic!("{what}: an explicit force was expected, got {other:?}"),
    }
}

fn implicit(outcome: FrictionTrial, what: &str) -> (f64, bool) {
    match outcome {
        FrictionTrial::Implicit {
            capacity_n,
            static_capacity,
        } => (capacity_n, static_capacity),
        other => panic!("{what}: an implicit (Coulomb) force was expected, got {other:?}"),
    }
}

const VLFM: Friction = Friction::VelocityLimited {
    mu: 0.2,
    v0_m_per_s: 1e-4,
};

// SDFM: mu_s Fn = 3 N, mu_d Fn = 2 N
const KA: f64 = 1e6; // N/m
const CA: f64 = 100.0; // N s/m
const SDFM: Friction = Friction::SpringDamper {
    mu_static: 0.3,
    mu_dynamic: 0.2,
    stiffness_n_per_m: KA,
    damping_n_s_per_m: CA,
};

// FBFM: mu_s Fn = 3 N, mu_d Fn = 2 N
const V0: f64 = 1e-4;
const FBFM: Friction = Friction::ForceBalance {
    mu_static: 0.3,
    mu_dynamic: 0.2,
    v0_m_per_s: V0,
};

/// VLFM, Eq. (10): `F = -mu Fn min(|v| / V0, 1) v / |v|`, for an oblique
/// sliding velocity (both components), below and above V0.
#[test]
fn velocity_limited_force_opposes_an_oblique_sliding_velocity() {
    let slot = FrictionSlot::default();
    // |v| = 5e-5 = V0 / 2: F = -mu Fn v / V0 = -2 N * [0.3, -0.4]
    let (f, st) = force(friction::trial(&VLFM, &slot, FN, [3e-5, -4e-5], [0.0; 2]), "below V0");
    close(f, [-0.6, 0.8], "VLFM below V0");
    assert!(!st, "VLFM never sticks");
    // |v| = 5e-3 = 50 V0: saturated, |F| = mu Fn = 2 N against v
    let (f, _) = force(friction::trial(&VLFM, &slot, FN, [3e-3, -4e-3], [0.0; 2]), "above V0");
    close(f, [-1.2, 1.6], "VLFM above V0");
    // at rest there is no direction and no force
    let (f, _) = force(friction::trial(&VLFM, &slot, FN, [0.0, 0.0], [0.0; 2]), "at rest");
    assert_eq!(f, [0.0, 0.0], "VLFM at rest");
}

/// Without a normal force there is no friction, whatever the law and the
/// slot's memory; `Friction::None` never gives one.
#[test]
fn no_normal_force_no_friction() {
    let stuck = FrictionSlot {
        sticking: true,
        in_contact: true,
        anchor: [1e-6, 0.0],
        ..FrictionSlot::default()
    };
    for law in [VLFM, SDFM, FBFM, Friction::None] {
        for fn_n in [0.0, -1.0] {
            let (f, st) = force(friction::trial(&law, &stuck, fn_n, [1e-3, 1e-3], [0.0; 2]), "Fn <= 0");
            assert!(f == [0.0, 0.0] && !st, "{law:?}, Fn = {fn_n}: {f:?}, sticking {st}");
        }
    }
    let (f, st) = force(
        friction::trial(&Friction::None, &FrictionSlot::default(), FN, [1e-3, 0.0], [0.0; 2]),
        "no friction",
    );
    assert!(f == [0.0, 0.0] && !st);
}

/// SDFM, Eq. (12): in adherence `F = -Ka (x - x0) - Ca v` in both
/// components; it breaks away (slip at mu_d Fn, solved implicitly) when
/// `|F| > mu_s Fn`, and a contact that is sliding, or broke away earlier in
/// the step, slides at mu_d Fn.
#[test]
fn spring_damper_holds_with_its_spring_and_damper_up_to_mu_s_fn() {
    let anchor = [1e-6, -2e-6];
    let stuck = FrictionSlot {
        sticking: true,
        in_contact: true,
        anchor,
        prev_velocity: [1e-4, 2e-4],
        latched: false,
    };
    let pos = [1.5e-6, -2.5e-6];
    let v = [1e-4, 2e-4];
    // F = [-1e6 * 0.5e-6 - 100 * 1e-4, 1e6 * 0.5e-6 - 100 * 2e-4] = [-0.51, 0.48] N,
    // |F| = 0.70 N < 3 N
    let (f, st) = force(friction::trial(&SDFM, &stuck, FN, v, pos), "adherence");
    close(f, [-0.51, 0.48], "SDFM adherence force");
    assert!(st, "SDFM holds below mu_s Fn");
    // 5 um from the anchor: |F| ~ 5 N > 3 N, breaks away
    let far = [anchor[0] + 5e-6, anchor[1]];
    let (cap, stat) = implicit(friction::trial(&SDFM, &stuck, FN, v, far), "break-away");
    assert!(
        (cap - 2.0).abs() < TOL * 2.0 && !stat,
        "break-away slides at mu_d Fn: {cap}, {stat}"
    );
    // the same small displacement, but the contact is sliding (committed),
    // or broke away earlier in this step: it slides at mu_d Fn
    let sliding = FrictionSlot {
        sticking: false,
        ..stuck
    };
    let broke = FrictionSlot { latched: true, ..stuck };
    for (slot, what) in [(sliding, "sliding"), (broke, "broke away in the step")] {
        let (cap, stat) = implicit(friction::trial(&SDFM, &slot, FN, v, pos), what);
        assert!((cap - 2.0).abs() < TOL * 2.0 && !stat, "{what}: {cap}, {stat}");
    }
}

/// FBFM, Eq. (15): sticking is tested (capacity mu_s Fn) for a contact that
/// is new, stuck at the last step, or slid slower than V0 ("slower":
/// strictly); otherwise, and once broken away in the step, mu_d Fn. The
/// static flag marks a capacity whose reaching means a break-away, so it
/// is set only when mu_s > mu_d.
#[test]
fn force_balance_capacity_follows_the_committed_memory() {
    let cap =
        |law: &Friction, slot: &FrictionSlot| implicit(friction::trial(law, slot, FN, [1e-3, 0.0], [0.0; 2]), "FBFM");
    let check = |got: (f64, bool), want: (f64, bool), what: &str| {
        assert!(
            (got.0 - want.0).abs() < TOL * want.0 && got.1 == want.1,
            "{what}: {got:?}, want {want:?}"
        );
    };
    let slow = FrictionSlot {
        in_contact: true,
        prev_velocity: [0.6 * V0, -0.6 * V0], // |v| = 0.85 V0
        ..FrictionSlot::default()
    };
    let fast = FrictionSlot {
        prev_velocity: [0.6 * V0, 0.9 * V0], // |v| = 1.08 V0 (each component < V0)
        ..slow
    };
    let at_v0 = FrictionSlot {
        prev_velocity: [V0, 0.0],
        ..slow
    };
    // stuck at the last step: tested whatever its velocity (a stuck
    // contact's end-of-step velocity is not exactly 0 when the step
    // flexibility is singular, see `SupportContact::solve_coulomb`)
    let stuck = FrictionSlot {
        sticking: true,
        prev_velocity: [2.0 * V0, 0.0],
        ..slow
    };
    check(cap(&FBFM, &FrictionSlot::default()), (3.0, true), "new contact");
    check(cap(&FBFM, &slow), (3.0, true), "slid slower than V0");
    check(cap(&FBFM, &stuck), (3.0, true), "stuck");
    check(cap(&FBFM, &fast), (2.0, false), "slid faster than V0");
    check(cap(&FBFM, &at_v0), (2.0, false), "slid at V0");
    for (slot, what) in [(slow, "slow"), (stuck, "stuck"), (FrictionSlot::default(), "new")] {
        check(
            cap(&FBFM, &FrictionSlot { latched: true, ..slot }),
            (2.0, false),
            &format!("{what}, broke away in the step"),
        );
    }
    // mu_s = mu_d: the tested capacity is no static one
    let equal = Friction::ForceBalance {
        mu_static: 0.2,
        mu_dynamic: 0.2,
        v0_m_per_s: V0,
    };
    check(cap(&equal, &stuck), (2.0, false), "mu_s = mu_d");
}

/// At the end of a step with no normal force the memory is cleared; with
/// one, the velocity is remembered, the contact is in contact, and the
/// in-step latch is released. FBFM keeps the step's stick/slip outcome;
/// VLFM never sticks.
#[test]
fn commit_remembers_the_step_and_clears_on_separation() {
    let used = FrictionSlot {
        sticking: true,
        anchor: [1e-6, 1e-6],
        prev_velocity: [1e-4, 0.0],
        in_contact: true,
        latched: true,
    };
    for law in [VLFM, SDFM, FBFM] {
        let mut s = used;
        friction::commit(&law, &mut s, 0.0, [1e-3, 0.0], [2e-6, 0.0], [0.5, 0.0], true);
        assert_eq!(s, FrictionSlot::default(), "{law:?}: a separated contact forgets");
    }
    let v = [2e-4, -1e-4];
    for sticking in [true, false] {
        let mut s = used;
        friction::commit(&FBFM, &mut s, FN, v, [2e-6, 0.0], [0.5, 0.0], sticking);
        assert_eq!(s.sticking, sticking, "FBFM keeps the step's outcome");
        assert!(s.in_contact && !s.latched && s.prev_velocity == v);
    }
    let mut s = used;
    friction::commit(&VLFM, &mut s, FN, v, [2e-6, 0.0], [0.5, 0.0], true);
    assert!(!s.sticking && s.in_contact && !s.latched && s.prev_velocity == v);
}

/// SDFM memory (Sect. 2.1): a new contact starts in adherence anchored
/// where it touched; adherence that held keeps its anchor; a sliding
/// contact enters adherence when the step found it at rest or its sliding
/// velocity reversed (negative dot product with the last step's), with
/// the anchor placed so that the adherence spring at the contact point
/// carries the step's friction force (continuity: the next trial at rest
/// gives back that force); a sliding contact that only turns keeps
/// sliding.
#[test]
fn spring_damper_memory_enters_and_leaves_adherence() {
    let pos = [3e-6, -1e-6];
    // new contact
    let mut s = FrictionSlot::default();
    friction::commit(&SDFM, &mut s, FN, [1e-3, 0.0], pos, [0.0, 0.0], false);
    assert!(s.sticking && s.anchor == pos && s.in_contact && s.prev_velocity == [1e-3, 0.0]);

    // adherence held: the anchor stays where it was
    let a0 = [1e-6, -2e-6];
    let v = [1e-4, 2e-4];
    let held = FrictionSlot {
        sticking: true,
        in_contact: true,
        anchor: a0,
        prev_velocity: v,
        latched: false,
    };
    let (f, st) = force(friction::trial(&SDFM, &held, FN, v, pos), "held");
    assert!(st);
    let mut s = held;
    friction::commit(&SDFM, &mut s, FN, v, pos, f, true);
    assert!(s.sticking && s.anchor == a0, "held adherence keeps its anchor: {s:?}");

    // broke away in the step and slid on in the same direction: sliding
    let mut s = FrictionSlot { latched: true, ..held };
    friction::commit(&SDFM, &mut s, FN, v, pos, [-1.0, -1.0], false);
    assert!(!s.sticking && !s.latched, "broke away: {s:?}");

    // sliding at 1 mm/s along +t with 2 N against it
    let sliding = FrictionSlot {
        sticking: false,
        in_contact: true,
        anchor: [0.0, 0.0],
        prev_velocity: [1e-3, 0.0],
        latched: false,
    };
    let f = [1.8, -0.5];
    // reversed (dot product -1e-7 < 0), or found at rest by the step
    for (v, stopped, what) in [
        ([-1e-4, 1e-5], false, "reversal"),
        ([0.0, 0.0], true, "stopped in the step"),
    ] {
        let mut s = sliding;
        friction::commit(&SDFM, &mut s, FN, v, pos, f, stopped);
        assert!(s.sticking, "{what}: enters adherence");
        // the spring at the contact point carries the step's force
        let spring = [-KA * (pos[0] - s.anchor[0]), -KA * (pos[1] - s.anchor[1])];
        close(spring, f, &format!("{what}: spring force at the anchor"));
        let (g, st) = force(friction::trial(&SDFM, &s, FN, [0.0, 0.0], pos), what);
        assert!(st, "{what}: the next trial holds");
        close(g, f, &format!("{what}: force continuous across the transition"));
    }
    // turning without reversing: dot products 0 and +4e-7 m^2/s^2
    for (prev, v) in [([1e-3, 0.0], [0.0, 1e-3]), ([1e-3, 1e-3], [-2e-4, 6e-4])] {
        let mut s = FrictionSlot {
            prev_velocity: prev,
            ..sliding
        };
        friction::commit(&SDFM, &mut s, FN, v, pos, f, false);
        assert!(!s.sticking, "{prev:?} -> {v:?} is no reversal: keeps sliding");
    }
}

/// The in-step latch: an SDFM contact in adherence that the trial let
/// break away stays broken away for the rest of the step; a sliding one,
/// one that held, or an FBFM contact (latched by `break_away` instead) is
/// not latched.
#[test]
fn latch_marks_only_a_spring_damper_break_away() {
    let stuck = FrictionSlot {
        sticking: true,
        in_contact: true,
        ..FrictionSlot::default()
    };
    let sliding = FrictionSlot {
        sticking: false,
        ..stuck
    };
    let slide = FrictionTrial::Implicit {
        capacity_n: 2.0,
        static_capacity: false,
    };
    let hold = FrictionTrial::Force {
        force: [0.1, 0.0],
        sticking: true,
    };
    let latched = |law: &Friction, slot: FrictionSlot, outcome: &FrictionTrial| {
        let mut s = slot;
        friction::latch(law, &mut s, outcome);
        s.latched
    };
    assert!(latched(&SDFM, stuck, &slide), "SDFM break-away latches");
    assert!(
        !latched(&SDFM, sliding, &slide),
        "a sliding SDFM contact is not latched"
    );
    assert!(!latched(&SDFM, stuck, &hold), "adherence that held is not latched");
    assert!(!latched(&FBFM, stuck, &slide), "FBFM is not latched by latch()");
    let mut s = stuck;
    friction::break_away(&mut s);
    assert!(s.latched, "break_away latches");
}
