//! The time-step rules (`solver.dt_rule`): the accuracy rule's contact time
//! scale against the contact durations the simulation shows, and its step
//! on the HWD05 set-ups; and the run-time warnings of forcing that runs but
//! is not what was meant (no fluctuating part, a static deflection beyond
//! beam theory).

use std::f64::consts::PI;

use fretsim_core::canonical::{self, HWD05_CANTILEVER_SUPPORT_NODE as TIP};
use fretsim_core::case::{Case, ContactModel, EdgeContact, ForcingSource, Friction, SupportGeometry};
use fretsim_core::modal::{self, ModalBasis};
use fretsim_core::simulation::{self, NoObserver, Prepared, RunOptions};
use fretsim_core::timestep::{
    self, DtRule, PressedSupport, ScaleKind, PRESSED_MARGIN_SIGMA, STEPS_PER_CONTACT, STEPS_PER_HIGHEST_PERIOD,
    STEPS_PER_PRESSED_CONTACT,
};
use fretsim_core::tube::{dof_index, Dof};

/// The cantilever with a flat-bar pair (normals +-y) at the tip, point
/// contact of stiffness `k`, no friction, `per_plane` modes per plane.
fn impact_oscillator(per_plane: usize, k: f64, clearance_m: f64, seed: u64) -> Case {
    let mut s = canonical::support(TIP, canonical::flat_bar_pair(clearance_m), ContactModel::Point);
    s.contact_stiffness_n_per_m = k;
    s.friction = Friction::None;
    let mut c = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![s], per_plane, 3.0, seed);
    c.solver.dt_rule = DtRule::Accuracy;
    c
}

/// One mode per plane: the tip is a single-DOF impact oscillator in y of
/// mass m = 1 / phi^2 (phi the mass-normalised shape at the tip). Its
/// contact lasts half a period of the contact oscillator, pi sqrt(m / (K +
/// k1)) (k1 = omega1^2 m, 0.2 % of K here), whatever the impact velocity.
/// The accuracy rule takes that duration (with K alone) over
/// STEPS_PER_CONTACT steps, and the simulated mean contact duration agrees
/// with it.
#[test]
fn one_mode_impact_oscillator_gets_the_stated_steps_per_contact() {
    let k = 1.0e6; // N/m
    let case = impact_oscillator(1, k, 5.0e-6, 3);
    let prep = simulation::prepare(&case).unwrap();
    let b = &prep.basis;
    let iy = dof_index(TIP, Dof::Uy);
    let (i1, _) = b
        .shapes
        .row(iy)
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
        .unwrap();
    let phi = b.shapes[(iy, i1)];
    let m = 1.0 / (phi * phi); // kg
    assert!(m > 0.03 && m < 0.07, "tip modal mass of the first mode {m} kg");
    let t_c = PI * (m / k).sqrt();
    let ts = &prep.time_step;
    assert_eq!(ts.rule, "accuracy");
    let lim = ts.limit.as_ref().unwrap();
    assert_eq!(lim.kind, ScaleKind::Contact, "{lim:?}");
    assert!(
        (lim.time_scale_s - t_c).abs() < 1e-9 * t_c,
        "{} vs {t_c}",
        lim.time_scale_s
    );
    assert!((prep.dt_s - t_c / STEPS_PER_CONTACT).abs() < 1e-9 * prep.dt_s);
    // far coarser than the paper's rule with one mode per plane
    assert!(prep.dt_s < ts.dt_paper_s, "{} vs paper {}", prep.dt_s, ts.dt_paper_s);

    let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
    let s = &r.supports[0].total;
    assert!(s.impacts_per_s > 10.0, "too few impacts to measure: {s:?}");
    let k1 = (b.omega_rad_per_s[i1]).powi(2) * m;
    let expect = PI * (m / (k + k1)).sqrt();
    let got = s.mean_contact_duration_s;
    assert!(
        (got - expect).abs() < 0.15 * expect,
        "mean contact duration {got:e} s vs pi sqrt(m/(K+k1)) = {expect:e} s"
    );
}

/// With the retained modes of the paper (12 per plane), the modes above the
/// contact frequency stiffen nothing and add no mass: the rule's contact
/// duration is no longer than the simulated one (it is a lower bound, so the
/// step resolves every contact), and within a factor 3 of it.
#[test]
fn the_contact_scale_bounds_the_simulated_contact_duration_from_below() {
    let k = 1.0e6;
    let mut case = impact_oscillator(12, k, 4.0e-6, 5);
    // measured at the paper's step, where the contacts are well resolved
    case.solver.dt_rule = DtRule::Paper;
    let prep = simulation::prepare(&case).unwrap();
    let t_c = prep
        .time_step
        .scales
        .iter()
        .filter(|s| s.kind == ScaleKind::Contact)
        .map(|s| s.time_scale_s)
        .fold(f64::INFINITY, f64::min);
    let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
    let got = r.supports[0].total.mean_contact_duration_s;
    assert!(r.supports[0].total.impacts_per_s > 10.0);
    assert!(got >= t_c && got <= 3.0 * t_c, "simulated {got:e} s, rule {t_c:e} s");
}

/// The paper's rule is a tenth of the highest retained period; the accuracy
/// rule on the HWD05 cantilever with its lattice (segment stiffness K_g w)
/// is set by the segment contact, at several times the paper's step; an
/// explicit step overrides both.
#[test]
fn rules_on_the_hwd05_cantilever() {
    let mut s = canonical::support(
        TIP,
        canonical::flat_bar_pair(2e-6),
        ContactModel::FiniteWidth {
            width_m: 0.015,
            gap_stiffness_n_per_m2: 2e8,
            edge_contact: EdgeContact::Distributed,
        },
    );
    s.friction = Friction::None;
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![s], 12, 1.0, 1);
    let f_max = simulation::prepare(&case)
        .unwrap()
        .basis
        .frequencies_hz
        .iter()
        .fold(0.0f64, |a, &f| a.max(f));
    let paper = simulation::prepare(&case).unwrap();
    assert_eq!(paper.time_step.rule, "paper");
    assert!((paper.dt_s - 1.0 / (STEPS_PER_HIGHEST_PERIOD * f_max)).abs() < 1e-15);
    case.solver.dt_rule = DtRule::Accuracy;
    let acc = simulation::prepare(&case).unwrap();
    let lim = acc.time_step.limit.clone().unwrap();
    assert_eq!(lim.kind, ScaleKind::Contact);
    assert!(lim.what.contains("segment K_g w = 3.0000e6"), "{}", lim.what);
    let ratio = acc.dt_s / paper.dt_s;
    assert!(ratio > 2.0 && ratio < 10.0, "accuracy / paper = {ratio}");
    case.solver.dt_s = Some(1e-5);
    let ex = simulation::prepare(&case).unwrap();
    assert_eq!((ex.dt_s, ex.time_step.rule), (1e-5, "explicit"));
    assert!(ex.time_step.limit.is_none());
}

/// A stiff contact on few modes: the paper's step (a tenth of the highest
/// of 2 modes' periods) is far longer than a contact; the run warns, and the
/// accuracy rule takes a step that resolves it and runs.
#[test]
fn a_stiff_contact_on_few_modes_sets_the_step_and_runs() {
    let mut case = impact_oscillator(1, 1.0e7, 5.0e-6, 2);
    case.solver.duration_s = 0.5;
    case.solver.transient_s = 0.05;
    case.solver.dt_rule = DtRule::Paper;
    let paper = simulation::prepare(&case).unwrap();
    assert!(
        paper
            .warnings
            .iter()
            .any(|w| w.contains("larger than the accuracy rule")),
        "{:?}",
        paper.warnings
    );
    case.solver.dt_rule = DtRule::Accuracy;
    let acc = simulation::prepare(&case).unwrap();
    assert!(acc.dt_s < 0.1 * paper.dt_s);
    assert!(acc.warnings.iter().all(|w| !w.contains("accuracy rule")));
    let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
    assert!(r.supports[0].total.rms_impact_force_n.is_finite() && r.supports[0].total.rms_impact_force_n > 0.0);
}

/// The warning of a step longer than the accuracy rule's: given only when
/// the step is longer (an explicit step equal to the rule's, or within its
/// 1e-9 of round-off, is not; the paper's step when it is the finer one is
/// not), and naming the step's origin; a step that is not positive is an
/// error naming `solver.dt_s`.
#[test]
fn a_step_longer_than_the_accuracy_rule_warns_and_names_itself() {
    let mut case = impact_oscillator(1, 1.0e7, 5.0e-6, 2);
    let longer = |w: &Vec<String>| w.iter().filter(|w| w.contains("larger than the accuracy rule")).count();
    case.solver.dt_rule = DtRule::Paper;
    let paper = simulation::prepare(&case).unwrap();
    assert_eq!(longer(&paper.warnings), 1, "{:?}", paper.warnings);
    let w = paper.warnings.iter().find(|w| w.contains("accuracy rule")).unwrap();
    assert!(w.starts_with("the paper's time step"), "{w}");
    let dt_acc = paper.time_step.dt_accuracy_s;
    assert!(paper.dt_s > 10.0 * dt_acc);
    for (dt, warns) in [
        (dt_acc, 0),
        (dt_acc * (1.0 + 1e-9), 0),
        (dt_acc * (1.0 + 1e-6), 1),
        (1.5 * dt_acc, 1),
        (0.5 * dt_acc, 0),
    ] {
        case.solver.dt_s = Some(dt);
        let p = simulation::prepare(&case).unwrap();
        assert_eq!(longer(&p.warnings), warns, "dt {dt:e}: {:?}", p.warnings);
        if warns == 1 {
            let w = p.warnings.iter().find(|w| w.contains("accuracy rule")).unwrap();
            assert!(w.starts_with(&format!("solver.dt_s = {dt:e} s")), "{w}");
        }
    }
    // the paper's step finer than the accuracy rule's: no warning
    case.solver.dt_s = None;
    let mut soft = impact_oscillator(6, 1.0e5, 5.0e-6, 2);
    soft.solver.dt_rule = DtRule::Paper;
    let p = simulation::prepare(&soft).unwrap();
    assert!(
        p.dt_s < p.time_step.dt_accuracy_s,
        "{} {}",
        p.dt_s,
        p.time_step.dt_accuracy_s
    );
    assert_eq!(longer(&p.warnings), 0, "{:?}", p.warnings);
    for dt in [0.0, -1e-5] {
        case.solver.dt_s = Some(dt);
        assert_eq!(refused_setting(&case).0, "solver.dt_s", "dt {dt}");
    }
}

/// The field and message of the setting error `prepare` refuses `case`
/// with (panics on success or on another error).
fn refused_setting(case: &Case) -> (String, String) {
    match simulation::prepare(case) {
        Err(simulation::SimulationError::Setting { field, message }) => (field, message),
        Err(e) => panic!("not a setting error: {e}"),
        Ok(_) => panic!("accepted"),
    }
}

/// The turbulence synthesis cut-off: by default 1.5 times the highest
/// retained flexural mode (docs/case-format.md), capped at the Nyquist
/// frequency of the step, with a warning only when the user gave a cut-off
/// above it.
#[test]
fn the_synthesis_cut_off_is_one_and_a_half_times_the_highest_flexural_mode_below_nyquist() {
    use fretsim_core::modal::Plane;
    let mut case = impact_oscillator(6, 1.0e7, 5.0e-6, 2);
    case.solver.dt_rule = DtRule::Paper;
    let p = simulation::prepare(&case).unwrap();
    let f_top = p
        .basis
        .frequencies_hz
        .iter()
        .zip(&p.basis.planes)
        .filter(|(_, pl)| matches!(pl, Plane::Y | Plane::Z))
        .map(|(f, _)| *f)
        .fold(0.0, f64::max);
    // the paper's step: Nyquist = 5 f_top, above the default cut-off
    assert!((0.5 / p.dt_s - 5.0 * f_top).abs() < 1e-9 * f_top);
    assert!(
        (p.max_frequency_hz - 1.5 * f_top).abs() < 1e-12 * f_top,
        "{} {f_top}",
        p.max_frequency_hz
    );
    // a step whose Nyquist frequency is f_top: capped there, silently
    case.solver.dt_s = Some(0.5 / f_top);
    let p = simulation::prepare(&case).unwrap();
    let nyquist = 0.5 / p.dt_s;
    assert_eq!(p.max_frequency_hz, nyquist);
    let capped = |w: &Vec<String>| w.iter().filter(|w| w.contains("above the Nyquist frequency")).count();
    assert_eq!(capped(&p.warnings), 0, "{:?}", p.warnings);
    // the user's cut-off: kept at the Nyquist frequency, capped above it
    for (given, warns) in [(0.5 * nyquist, 0), (nyquist, 0), (2.0 * nyquist, 1)] {
        if let ForcingSource::Turbulence { max_frequency_hz, .. } = &mut case.excitation.source {
            *max_frequency_hz = Some(given);
        }
        let p = simulation::prepare(&case).unwrap();
        assert_eq!(p.max_frequency_hz, given.min(nyquist), "{given}");
        assert_eq!(capped(&p.warnings), warns, "{given}: {:?}", p.warnings);
    }
}

/// Input that runs but means something else than the user thinks is
/// reported: turbulence whose whole band lies above the synthesis cut-off
/// (no fluctuating force at all), and a static drag that deflects the tube
/// by more than a tenth of its length.
#[test]
fn zero_turbulence_and_huge_static_deflection_are_reported() {
    use fretsim_core::case::{ForcingSource, Spectrum};
    let mut case = impact_oscillator(2, 1.0e6, 5.0e-6, 1);
    case.solver.duration_s = 0.2;
    case.solver.transient_s = 0.02;
    let band = Spectrum::FlatBand {
        f_min_hz: 2.0e5,
        f_max_hz: 3.0e5,
        psd_n2_per_m2_per_hz: 1.0,
    };
    case.excitation.source = ForcingSource::Turbulence {
        lift: Some(band.clone()),
        drag: Some(band),
        static_drag_n_per_m: 0.0,
        max_frequency_hz: None,
    };
    let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
    assert_eq!(r.forcing.f_tur_n_per_m, 0.0);
    assert!(
        r.warnings.iter().any(|w| w.contains("the fluctuating force is zero")),
        "{:?}",
        r.warnings
    );
    assert!(!r.warnings.iter().any(|w| w.contains("static deflection")));
    // 2e4 N/m on the 0.617 m cantilever: a tip deflection of metres
    case.excitation.source = ForcingSource::Turbulence {
        lift: Some(canonical::smooth_spectrum()),
        drag: Some(canonical::smooth_spectrum()),
        static_drag_n_per_m: 2.0e4,
        max_frequency_hz: None,
    };
    let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
    let d = r.supports[0].mean_displacement_m.z;
    assert!(d > 0.1 * 0.617, "{d}");
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("static deflection at support") && w.contains("small-deflection")),
        "{:?}",
        r.warnings
    );
}

/// The HWD05 cantilever in its rhomboid lattice (bar normals at 30, 150,
/// 210 and 330 deg), FBFM, pressed by the static drag of Cd = 1 (0.5 rho
/// U^2 D) along +z, every clearance `clearance_m`.
fn pressed_lattice(clearance_m: f64, seed: u64) -> Case {
    let mut s = canonical::support(
        TIP,
        canonical::rhomboid_lattice(clearance_m),
        ContactModel::FiniteWidth {
            width_m: 0.015,
            gap_stiffness_n_per_m2: 2e8,
            edge_contact: EdgeContact::Distributed,
        },
    );
    s.friction = Friction::ForceBalance {
        mu_static: 0.1,
        mu_dynamic: 0.1,
        v0_m_per_s: 1e-4,
    };
    let mut c = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![s], 12, 2.0, seed);
    if let ForcingSource::Turbulence {
        static_drag_n_per_m, ..
    } = &mut c.excitation.source
    {
        *static_drag_n_per_m = canonical::hwd05_static_drag_n_per_m();
    }
    c.solver.dt_rule = DtRule::Accuracy;
    c.solver.transient_s = 0.5;
    c
}

/// The modal participations of `case`'s forced span in lift and drag.
fn participations(case: &Case, basis: &ModalBasis) -> (Vec<f64>, Vec<f64>) {
    let span = case.excitation.span_m;
    let g = |d| {
        modal::modal_participation(
            basis,
            &fretsim_core::beam::line_load_vector(&case.tube, span.0, span.1, d),
        )
    };
    (g(Dof::Uy), g(Dof::Uz))
}

/// The accuracy rule's support-inactive estimate at the tip support of
/// `case` (`prep` its preparation): `(mean, var)` in y and z.
fn tip_estimate(case: &Case, prep: &Prepared) -> Option<([f64; 2], [f64; 2])> {
    let (g_lift, g_drag) = participations(case, &prep.basis);
    timestep::support_inactive_estimate(case, &prep.basis, &g_lift, &g_drag, &prep.zeta, TIP)
}

/// The closed-form static deflection at the tip support of the clamped
/// cantilever under `case`'s static drag.
fn tip_static_deflection(case: &Case) -> f64 {
    let ForcingSource::Turbulence {
        static_drag_n_per_m: q, ..
    } = case.excitation.source
    else {
        unreachable!()
    };
    let t = &case.tube;
    let ei = t.youngs_modulus_pa * t.section.second_moment_m4;
    canonical::cantilever_deflection(q, t.node_x_m[TIP], t.length_m(), ei)
}

/// The support-inactive estimate of the accuracy rule at the tip support:
/// the static deflection under the static drag q is the cantilever's closed
/// form `q x^2 (6 L^2 - 4 L x + x^2) / (24 EI)` (within 0.5 %: 12 modes
/// per plane truncate a static deflection that converges as n^-4), and the
/// standard deviations of the turbulence response (each mode's white-noise
/// response, no cross terms) agree with the linear support-inactive runs
/// within 15 %: the r.m.s. over four 20-s records, whose variance scatters
/// by about 1 / sqrt(B T) = 15 % (B = 2 zeta f_1 = 0.6 Hz the first mode's
/// bandwidth, T the 78 s analysed in all), so their sigma by 7 %; the
/// estimate itself ignores the spectrum's slope over each resonance and the
/// modes' correlation, a few per cent at 1 % damping.
#[test]
fn the_support_inactive_estimate_matches_the_closed_form_and_the_records() {
    let mut case = pressed_lattice(1e-5, 3);
    case.solver.duration_s = 20.0;
    let prep = simulation::prepare(&case).unwrap();
    let (mean, var) = tip_estimate(&case, &prep).unwrap();
    let closed = tip_static_deflection(&case);
    assert!(mean[0] == 0.0, "no static lift: {mean:?}");
    assert!(
        (mean[1] - closed).abs() < 5e-3 * closed,
        "static deflection {} vs closed form {closed}",
        mean[1]
    );
    let mut sums = [0.0; 2];
    let seeds = [3, 4, 5, 6];
    for seed in seeds {
        case.seed = seed;
        let forcing = simulation::forcing_records(&case, &prep).unwrap();
        let lin = simulation::linear_run(&case, &prep, &forcing);
        let std = &lin.std_displacement_m[0];
        sums[0] += std.y * std.y;
        sums[1] += std.z * std.z;
    }
    for (k, dir) in [(0, "y"), (1, "z")] {
        let (est, got) = (var[k].sqrt(), (sums[k] / seeds.len() as f64).sqrt());
        assert!(
            (est - got).abs() < 0.15 * got,
            "sigma_{dir}: estimate {est:e} m, records {got:e} m"
        );
    }
}

/// Pressed into the V of the lattice by its static drag (force-balance
/// friction, the paper's law): the two bars the
/// drag points at (normals 30 and 150 deg, +z components) are pressed with
/// a margin of the static reach `n . u_s - C` over the turbulence sigma
/// along the normal, the other two clear; the contact scales take
/// STEPS_PER_PRESSED_CONTACT steps, so the step is twice the impacting
/// rule's, and the run bears the classification out (pressed bars in
/// contact at every analysed step, clear bars never: no warning). With
/// every clearance just past the static reach, the support is not pressed
/// and the contact scales keep STEPS_PER_CONTACT.
#[test]
fn a_tube_pressed_into_the_lattice_by_its_static_drag_takes_half_the_contact_steps() {
    let case = pressed_lattice(2e-6, 1);
    let prep = simulation::prepare(&case).unwrap();
    let ts = &prep.time_step;
    assert_eq!(ts.pressed.len(), 1, "{:?}", ts.pressed);
    let p = &ts.pressed[0];
    assert_eq!(p.pressed, vec![true, true, false, false]);
    assert!(p.margin_sigma >= PRESSED_MARGIN_SIGMA, "{p:?}");
    let lim = ts.limit.as_ref().unwrap();
    assert_eq!(lim.kind, ScaleKind::Contact);
    assert_eq!(lim.steps, STEPS_PER_PRESSED_CONTACT);
    assert!(lim.what.contains("pressed by the static load"), "{}", lim.what);
    assert!((prep.dt_s - lim.time_scale_s / STEPS_PER_PRESSED_CONTACT).abs() < 1e-12 * prep.dt_s);
    let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
    let ratios: Vec<f64> = r.supports[0].bars.iter().map(|b| b.total.contact_ratio).collect();
    assert_eq!(ratios, vec![1.0, 1.0, 0.0, 0.0]);
    assert!(r.warnings.iter().all(|w| !w.contains("pressed")), "{:?}", r.warnings);
    assert_eq!(r.solver.capped_steps, 0);

    // the other friction laws keep the impacting rule's steps (the
    // spring-damper law's r.m.s. force moved at the coarser step, the
    // velocity-limited law's force solve costs more there)
    for friction in [
        Friction::SpringDamper {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            stiffness_n_per_m: 1e5,
            damping_n_s_per_m: 0.0,
        },
        Friction::VelocityLimited {
            mu: 0.1,
            v0_m_per_s: 1e-4,
        },
        Friction::None,
    ] {
        let mut other = case.clone();
        other.supports[0].friction = friction;
        let prep = simulation::prepare(&other).unwrap();
        assert!(prep.time_step.pressed.is_empty(), "{friction:?}");
        assert_eq!(prep.time_step.limit.as_ref().unwrap().steps, STEPS_PER_CONTACT);
    }

    // the static reach along a 30-deg normal is u_s,z / 2: a clearance
    // beyond it leaves no bar pressed
    let static_z = r.linear_support_inactive.mean_displacement_m[0].z;
    let open = pressed_lattice(0.6 * static_z, 1);
    let prep = simulation::prepare(&open).unwrap();
    assert!(prep.time_step.pressed.is_empty(), "{:?}", prep.time_step.pressed);
    let lim = prep.time_step.limit.as_ref().unwrap();
    assert_eq!((lim.kind, lim.steps), (ScaleKind::Contact, STEPS_PER_CONTACT));
    // pressed, but by less than the margin: not pressed enough; by a little
    // more, pressed
    let (mean, var) = tip_estimate(&open, &prep).unwrap();
    let n = [30f64.to_radians().cos(), 30f64.to_radians().sin()];
    let sigma = (n[0] * n[0] * var[0] + n[1] * n[1] * var[1]).sqrt();
    let shallow = pressed_lattice(n[1] * mean[1] - 0.95 * PRESSED_MARGIN_SIGMA * sigma, 1);
    assert!(simulation::prepare(&shallow).unwrap().time_step.pressed.is_empty());
    let enough = pressed_lattice(n[1] * mean[1] - 1.05 * PRESSED_MARGIN_SIGMA * sigma, 1);
    assert_eq!(simulation::prepare(&enough).unwrap().time_step.pressed.len(), 1);
    // every bar clear (by far): nothing pressed, nothing to relax
    let wide = pressed_lattice(10.0 * static_z, 1);
    assert!(simulation::prepare(&wide).unwrap().time_step.pressed.is_empty());
}

/// The run-time check of the classification: a pressed surface out of
/// contact for part of the record, or a clear one touched, is reported with
/// the step that resolves impacts (the step of the repeat); a run that
/// bears it out is not.
#[test]
fn a_pressed_support_whose_contact_opens_is_reported() {
    let p = PressedSupport {
        support: 0,
        pressed: vec![true, true, false, false],
        margin_sigma: 4.3,
    };
    assert!(simulation::pressed_contact_opened(&p, "tip", &[1.0, 1.0, 0.0, 0.0], 2e-5).is_none());
    let w = simulation::pressed_contact_opened(&p, "tip", &[1.0, 0.97, 0.0, 0.0], 2e-5).unwrap();
    assert!(w.contains("surface 1 pressed but in contact 97.0000 %"), "{w}");
    assert!(w.contains("dt = 2.0000e-5 s"), "{w}");
    let w = simulation::pressed_contact_opened(&p, "tip", &[1.0, 1.0, 0.0, 1e-4], 2e-5).unwrap();
    assert!(w.contains("surface 3 clear but touched"), "{w}");
}

/// The check at work on a run: the pressed lattice started at rest
/// undeflected, with no transient, falls into the V during the analysed
/// record, so its pressed bars are out of contact at first. The run is
/// repeated at the impact step and says why; its figures are those of the
/// case run at that step from the start (an explicit `solver.dt_s`).
#[test]
fn a_pressed_tube_started_off_the_bars_is_repeated_at_the_impact_step() {
    let mut case = pressed_lattice(2e-6, 2);
    case.solver.initial_state = fretsim_core::case::InitialState::Rest;
    case.solver.transient_s = 0.0;
    case.solver.duration_s = 0.3;
    let prep = simulation::prepare(&case).unwrap();
    assert_eq!(prep.time_step.pressed.len(), 1);
    let fine = prep.time_step.limit.as_ref().unwrap().time_scale_s / STEPS_PER_CONTACT;
    let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
    let why = r
        .solver
        .pressed_step_rejected
        .as_deref()
        .expect("the pressed step rejected");
    assert!(why.contains("surface 0 pressed but in contact"), "{why}");
    assert!(why.contains(&format!("dt = {fine:.4e} s")), "{why}");
    assert!(
        (r.solver.dt_s - fine).abs() <= 1e-12 * fine,
        "{} s, not {fine} s",
        r.solver.dt_s
    );
    assert!(
        !r.warnings.iter().any(|w| w.contains("was taken as pressed")),
        "{:?}",
        r.warnings
    );
    let mut explicit = case.clone();
    explicit.solver.dt_s = Some(r.solver.dt_s);
    let e = simulation::run(&explicit, RunOptions::default(), &mut NoObserver).unwrap();
    assert!(e.solver.pressed_step_rejected.is_none());
    assert_eq!(e.solver.steps, r.solver.steps);
    for (a, b) in r.supports[0].bars.iter().zip(&e.supports[0].bars) {
        assert_eq!(a.total.contact_ratio, b.total.contact_ratio);
        assert_eq!(a.total.rms_impact_force_n, b.total.rms_impact_force_n);
        assert_eq!(a.total.normal_work_rate_w, b.total.normal_work_rate_w);
    }
}

/// The estimate takes each plane's own modes: with the lift-plane
/// displacement also held at mid-length (uy fixed at node 15), the drag
/// plane is still the cantilever's, and its static deflection the closed
/// form, while the lift-plane sigma drops; a tube free in bending (a
/// rigid-body mode) has no static deflection and gets no estimate.
#[test]
fn the_support_inactive_estimate_takes_each_planes_modes() {
    let closed_form = tip_static_deflection;
    let estimate = |case: &Case| tip_estimate(case, &simulation::prepare(case).unwrap());
    let case = pressed_lattice(1e-5, 1);
    let (_, var_free) = estimate(&case).unwrap();
    let mut held = case.clone();
    held.tube.constraints[15].fixed[Dof::Uy as usize] = true;
    let (mean, var) = estimate(&held).unwrap();
    let closed = closed_form(&held);
    assert!((mean[1] - closed).abs() < 5e-3 * closed, "{} vs {closed}", mean[1]);
    assert!(var[0] < 0.5 * var_free[0], "{var:?} vs {var_free:?}");
    assert!((var[1] - var_free[1]).abs() < 1e-9 * var_free[1]);

    let mut free = case.clone();
    for c in &mut free.tube.constraints {
        *c = fretsim_core::tube::NodeConstraint::FREE;
    }
    assert!(estimate(&free).is_none());
    // an undamped mode under turbulence responds without bound
    let mut undamped = case.clone();
    undamped.damping = fretsim_core::case::Damping::Uniform(0.0);
    assert!(estimate(&undamped).is_none());
    // each plane its own spectrum: no drag fluctuation, no z variance
    let mut lift_only = case.clone();
    if let ForcingSource::Turbulence { drag, .. } = &mut lift_only.excitation.source {
        *drag = None;
    }
    let (mean_l, var_l) = estimate(&lift_only).unwrap();
    assert_eq!(var_l[1], 0.0);
    assert!((var_l[0] - var_free[0]).abs() < 1e-12 * var_free[0]);
    assert!((mean_l[1] - closed_form(&case)).abs() < 5e-3 * closed_form(&case));
}

/// The single-mode variance estimate against the exact spectral integral
/// of the support-inactive response, `var = int_0^f_max S_F(f) |sum_i phi_i
/// g_i H_i(f)|^2 df` with `H_i = 1 / (omega_i^2 - omega^2 + 2 i zeta_i
/// omega_i omega)`, by quadrature (log-spaced, 400 points per half-power
/// bandwidth of the first mode): within 1 % in each plane at 1 % damping
/// (the estimate drops the spectrum's slope across each resonance and the
/// modes' cross terms, both of order zeta).
#[test]
fn the_variance_estimate_is_the_spectral_integral_of_the_response() {
    let case = pressed_lattice(1e-5, 1);
    let prep = simulation::prepare(&case).unwrap();
    let b = &prep.basis;
    let (g_lift, g_drag) = participations(&case, b);
    let (_, var) = tip_estimate(&case, &prep).unwrap();
    let ForcingSource::Turbulence {
        lift: Some(spectrum), ..
    } = &case.excitation.source
    else {
        unreachable!()
    };
    for (k, dof, gp, plane) in [
        (0, Dof::Uy, &g_lift, modal::Plane::Y),
        (1, Dof::Uz, &g_drag, modal::Plane::Z),
    ] {
        let row = dof_index(TIP, dof);
        let modes: Vec<(f64, f64, f64)> = (0..b.n_modes())
            .filter(|&i| b.planes[i] == plane)
            .map(|i| (b.omega_rad_per_s[i], b.shapes[(row, i)] * gp[i], prep.zeta[i]))
            .collect();
        let (f_lo, f_hi): (f64, f64) = (0.01, prep.max_frequency_hz);
        let n = 2_000_000;
        let r = (f_hi / f_lo).ln() / n as f64;
        let mut exact = 0.0;
        for j in 0..n {
            let f = f_lo * ((j as f64 + 0.5) * r).exp();
            let w = 2.0 * PI * f;
            let (mut re, mut im) = (0.0, 0.0);
            for &(wi, a, z) in &modes {
                let (dr, di) = (wi * wi - w * w, 2.0 * z * wi * w);
                let d2 = dr * dr + di * di;
                re += a * dr / d2;
                im -= a * di / d2;
            }
            exact += spectrum.psd(f, &case.excitation.flow) * (re * re + im * im) * f * r;
        }
        assert!(
            (var[k] - exact).abs() < 0.01 * exact,
            "plane {k}: estimate {:e}, spectral integral {exact:e}",
            var[k]
        );
    }
}

/// A clearance in units of d_rsi is classified against the estimate's
/// `d_rsi = sqrt(|u_s|^2 + sigma_y^2 + sigma_z^2)`, not the random record:
/// the margin is `|n . u_s - x d_rsi| / sigma_n` of the closest surface,
/// to round-off, and the same case with every clearance in metres at `x
/// d_rsi` gets the same classification and margin.
#[test]
fn a_clearance_in_units_of_d_rsi_is_classified_against_the_estimate() {
    let x = 0.1;
    let mut case = pressed_lattice(1e-5, 1);
    case.supports[0].clearance_over_d_rsi = vec![Some(x); 4];
    let prep = simulation::prepare(&case).unwrap();
    let (mean, var) = tip_estimate(&case, &prep).unwrap();
    let d_rsi = (mean[0].powi(2) + mean[1].powi(2) + var[0] + var[1]).sqrt();
    let c = x * d_rsi;
    let margin = [30.0f64, 150.0, 210.0, 330.0]
        .iter()
        .map(|a| {
            let n = [a.to_radians().cos(), a.to_radians().sin()];
            (n[0] * mean[0] + n[1] * mean[1] - c).abs() / (n[0] * n[0] * var[0] + n[1] * n[1] * var[1]).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    let p = &prep.time_step.pressed;
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].pressed, vec![true, true, false, false]);
    assert!(
        (p[0].margin_sigma - margin).abs() < 1e-12 * margin,
        "{} vs {margin}",
        p[0].margin_sigma
    );
    let metres = pressed_lattice(c, 1);
    let q = simulation::prepare(&metres).unwrap().time_step.pressed;
    assert_eq!(q[0].pressed, p[0].pressed);
    assert!((q[0].margin_sigma - margin).abs() < 1e-12 * margin);
}

/// A drilled hole pressed by the static drag: its one surface's normal is
/// the static deflection's direction (+z), so it is pressed with the margin
/// `(|u_s| - C) / sigma_z`, and the run stays in contact; without the
/// static drag the hole is not pressed.
#[test]
fn a_drilled_hole_pressed_by_the_static_drag_takes_half_the_contact_steps() {
    let mut case = pressed_lattice(1e-5, 1);
    case.supports[0].geometry = SupportGeometry::DrilledHole { clearance_m: 1e-5 };
    case.supports[0].model = ContactModel::Point;
    let prep = simulation::prepare(&case).unwrap();
    let (mean, var) = tip_estimate(&case, &prep).unwrap();
    let p = &prep.time_step.pressed;
    assert_eq!(p.len(), 1);
    assert_eq!(p[0].pressed, vec![true]);
    let margin = (mean[1] - 1e-5) / var[1].sqrt();
    assert!(
        (p[0].margin_sigma - margin).abs() < 1e-12 * margin,
        "{} vs {margin}",
        p[0].margin_sigma
    );
    assert_eq!(prep.time_step.limit.as_ref().unwrap().steps, STEPS_PER_PRESSED_CONTACT);
    case.solver.duration_s = 1.0;
    let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
    assert_eq!(r.supports[0].bars[0].total.contact_ratio, 1.0);
    assert!(r.warnings.iter().all(|w| !w.contains("pressed")), "{:?}", r.warnings);

    if let ForcingSource::Turbulence {
        static_drag_n_per_m, ..
    } = &mut case.excitation.source
    {
        *static_drag_n_per_m = 0.0;
    }
    assert!(simulation::prepare(&case).unwrap().time_step.pressed.is_empty());
}

/// The case's impact limit of the work-rate split is taken as given when
/// it is a positive duration, and refused naming its field otherwise.
#[test]
fn the_impact_limit_of_the_case_is_taken_when_positive_and_refused_otherwise() {
    let mut case = impact_oscillator(2, 1.0e6, 5.0e-6, 1);
    case.solver.impact_max_duration_s = Some(0.004);
    assert_eq!(simulation::prepare(&case).unwrap().impact_max_duration_s, 0.004);
    for x in [0.0, -0.004, f64::INFINITY, f64::NAN] {
        case.solver.impact_max_duration_s = Some(x);
        assert_eq!(refused_setting(&case).0, "solver.impact_max_duration_s", "{x}");
    }
}

/// A case retains some mode: no flexural, axial or torsion mode at all is
/// an error on `modes`; an axial or torsion mode alone (or one of each) is
/// not refused for want of modes.
#[test]
fn a_case_without_any_mode_is_refused() {
    use fretsim_core::case::FlexuralCount;
    let mut case = impact_oscillator(1, 1.0e6, 5.0e-6, 1);
    case.modes.flexural = FlexuralCount::PerPlane(0);
    // (a step given, so that the missing modes are what is reported, not
    // the missing time scales)
    case.solver.dt_s = Some(1e-5);
    for (axial, torsion) in [(1, 0), (0, 1), (1, 1)] {
        case.modes.axial = axial;
        case.modes.torsion = torsion;
        let p = simulation::prepare(&case);
        assert!(
            !matches!(&p, Err(simulation::SimulationError::Setting { field, .. }) if field == "modes"),
            "{axial} axial, {torsion} torsion: {:?}",
            p.err().map(|e| e.to_string())
        );
    }
    case.modes.axial = 0;
    case.modes.torsion = 0;
    let (field, message) = refused_setting(&case);
    assert_eq!((field.as_str(), message.as_str()), ("modes", "no mode retained"));
}
