//! What `summarise` reports, against the definitions of docs/outputs.md and
//! closed forms: the dimensionless presentation of HWD05 Sect. 3 with a
//! normalising force `F_tur L` worked out from a scripted force history,
//! `w / D` from the case, the contact pressure of Eq. (34) given for the
//! segment type only; no warning on a well-posed run; and the warning of a
//! record that is not stationary yet, with the decay time `1 / (zeta
//! omega_1)` of the cantilever's first mode from the Euler-Bernoulli beam.

use fretsim_core::canonical;
use fretsim_core::case::{Case, ContactModel, Damping, EdgeContact, ForceHistory, ForcingSource, Friction};
use fretsim_core::simulation::{self, NoObserver, RunOptions, SimulationResult};
use fretsim_core::tube::Section;
use std::f64::consts::PI;

const NODE: usize = canonical::HWD05_CANTILEVER_SUPPORT_NODE;

fn run(case: &Case) -> SimulationResult {
    simulation::run(case, RunOptions::default(), &mut NoObserver).unwrap_or_else(|e| panic!("{e}"))
}

fn ei() -> f64 {
    canonical::HWD05_E_PA * Section::circular_tube(canonical::HWD05_OD_M, canonical::HWD05_WALL_M).second_moment_m4
}

/// The cantilever (`per_plane` modes per plane) under the history `fy(t)`,
/// `fz(t)` (N/m) sampled at the time step `dt`, with `supports`.
#[allow(clippy::too_many_arguments)]
fn history_case(
    supports: Vec<fretsim_core::case::Support>,
    per_plane: usize,
    dt: f64,
    fy: impl Fn(f64) -> f64,
    fz: impl Fn(f64) -> f64,
    duration_s: f64,
    transient_s: f64,
) -> Case {
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), supports, per_plane, duration_s, 1);
    let n = (duration_s / dt).round() as usize + 1;
    let time_s: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
    case.excitation.source = ForcingSource::History(ForceHistory {
        fy_n_per_m: time_s.iter().map(|&t| fy(t)).collect(),
        fz_n_per_m: time_s.iter().map(|&t| fz(t)).collect(),
        time_s,
    });
    case.solver.dt_s = Some(dt);
    case.solver.transient_s = transient_s;
    case
}

/// A support that the tube cannot reach (1 m clearance).
fn far_support() -> fretsim_core::case::Support {
    canonical::support(NODE, canonical::flat_bar_pair(1.0), ContactModel::Point)
}

#[test]
fn a_pressed_finite_width_support_reports_the_papers_ratios() {
    // A static drag s (the history's mean) presses the cantilever onto a
    // finite-width bar along +z (w = 15 mm, K_g = 2e8 N/m^2, C = 10 um,
    // frictionless), s chosen to deflect the free tube 5 C there; on top,
    // a lift a sin(2 pi 12 t) and a drag b sin(2 pi 16 t). Both are whole
    // periods over the record, so the history's F_tur, the resultant
    // r.m.s. with the mean removed, is sqrt((a^2 + b^2) / 2); a sample
    // more or less in the variance changes it by at most 1e-4 relative
    // (25,000 samples, peak square over mean square 2): tolerance 2e-4.
    // docs/outputs.md: rms_impact_force = F_rms / (F_tur L), normal_work_rate
    // = W_N / W_tur, contact_pressure = P_imp / P_tur with P_tur = F_tur
    // (finite width; the segment type only), width_over_diameter = w / D,
    // for the support, each contact type and each bar alike.
    let c = 10e-6;
    let (w, d) = (0.015, canonical::HWD05_OD_M);
    let l = canonical::hwd05_cantilever().length_m();
    let x = canonical::hwd05_cantilever().node_x_m[NODE];
    let s = 5.0 * c / canonical::cantilever_deflection(1.0, x, l, ei());
    let (a, b) = (0.1 * s, 0.1 * s);
    let mut sup = canonical::support(
        NODE,
        canonical::bars_at_deg(&[90.0], c),
        ContactModel::FiniteWidth {
            width_m: w,
            gap_stiffness_n_per_m2: 2e8,
            edge_contact: EdgeContact::Distributed,
        },
    );
    sup.friction = Friction::None;
    let mut case = history_case(
        vec![sup],
        12,
        2e-5,
        |t| a * (2.0 * PI * 12.0 * t).sin(),
        |t| s + b * (2.0 * PI * 16.0 * t).sin(),
        0.5,
        0.25,
    );
    case.damping = Damping::Uniform(0.03);
    let r = run(&case);
    let f_tur = ((a * a + b * b) / 2.0).sqrt();
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    assert!(
        rel(r.forcing.f_tur_n_per_m, f_tur) < 2e-4,
        "F_tur {} vs {f_tur}",
        r.forcing.f_tur_n_per_m
    );
    assert_eq!(r.forcing.w_tur_source, "linear_run");
    let w_tur = r.forcing.w_tur_w;
    assert!(w_tur > 0.0);
    let sp = &r.supports[0];
    eprintln!("{:?}\n{:?}\n{:?}", sp.total, sp.by_type, sp.dimensionless);
    assert!(sp.total.contact_ratio > 0.99, "pressed: {}", sp.total.contact_ratio);
    assert!(sp.total.rms_impact_force_n > 0.0);
    assert_eq!(sp.model, "finite_width");
    // the case's clearance and bar angle as given (90 deg, not
    // 90.00000000000001 from the radians)
    assert_eq!(sp.clearance_m, c);
    assert_eq!(sp.bars[0].clearance_m, c);
    assert_eq!(sp.bars[0].normal_angle_deg, Some(90.0));
    let keys: Vec<&str> = sp.by_type.keys().map(|k| k.as_str()).collect();
    assert_eq!(keys, ["edge", "segment"]);
    let dims = [(&sp.total, &sp.by_type, &sp.dimensionless, "support")];
    let bars = sp
        .bars
        .iter()
        .map(|bar| (&bar.total, &bar.by_type, &bar.dimensionless, "bar"));
    assert_eq!(sp.bars.len(), 1);
    for (total, by_type, dim, what) in dims.into_iter().chain(bars) {
        assert!(
            rel(dim.rms_impact_force, total.rms_impact_force_n / (f_tur * l)) < 2e-4,
            "{what}"
        );
        assert!(
            rel(dim.normal_work_rate, total.normal_work_rate_w / w_tur) < 1e-12,
            "{what}"
        );
        assert_eq!(dim.width_over_diameter, Some(w / d), "{what}");
        // Eq. (34)'s pressure is the segment contact's
        let p = by_type["segment"]
            .rms_contact_pressure_n_per_m
            .expect("segment pressure");
        assert_eq!(by_type["edge"].rms_contact_pressure_n_per_m, None, "{what}");
        assert!(rel(dim.contact_pressure.unwrap(), p / f_tur) < 2e-4, "{what}");
        let keys: Vec<&str> = dim.by_type.keys().map(|k| k.as_str()).collect();
        assert_eq!(keys, ["edge", "segment"], "{what}");
        for (ty, ts) in by_type {
            let dt = &dim.by_type[ty];
            if ts.rms_impact_force_n > 0.0 {
                assert!(
                    rel(dt.rms_impact_force, ts.rms_impact_force_n / (f_tur * l)) < 2e-4,
                    "{what} {ty}"
                );
            } else {
                assert_eq!(dt.rms_impact_force, 0.0);
            }
            assert!((dt.normal_work_rate - ts.normal_work_rate_w / w_tur).abs() <= 1e-12 * dt.normal_work_rate.abs());
        }
        let seg = dim.by_type["segment"].contact_pressure.expect("segment pressure ratio");
        assert!((seg - p / f_tur).abs() <= 2e-4 * seg.abs(), "{what}");
        assert_eq!(dim.by_type["edge"].contact_pressure, None, "{what}");
    }
    // a pressed, frictionless, damped run that starts in its static
    // equilibrium warns of nothing
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!(r.solver.pressed_step_rejected, None);
}

#[test]
fn a_well_posed_turbulence_run_warns_of_nothing() {
    // The cantilever in the paper's turbulence, its support out of reach,
    // 5 % damping: the first mode's transient decays in 1 / (zeta omega_1)
    // = 0.11 s, and 0.5 s of it is left out, so the record is stationary;
    // the forcing has a fluctuating part, the static statics trivially
    // converged, no contact does work, the PSD band holds the flexural
    // peak: no warning.
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![far_support()], 4, 2.0, 3);
    case.solver.transient_s = 0.5;
    case.solver.dt_s = Some(4e-5);
    case.damping = Damping::Uniform(0.05);
    let r = run(&case);
    assert!(r.forcing.f_tur_n_per_m > 0.0);
    assert!(r.supports[0].psd_peak_hz.is_some());
    // the Welch segment: a power of two of samples near one second, at
    // most a quarter of the 1.5 s analysed record, so more than an eighth
    // of it (the power of two below a quarter; 1 % for the samples the
    // decimation leaves off the end)
    let segment_s = 1.0 / r.psd.frequency_hz[1];
    let samples = 2 * (r.psd.frequency_hz.len() - 1); // bins 0 to Nyquist
    assert!(samples.is_power_of_two(), "{samples} samples");
    assert!(segment_s <= 1.5 / 4.0 && segment_s > 0.99 * 1.5 / 8.0, "{segment_s} s");
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!(r.solver.pressed_step_rejected, None);
}

/// The figure after `key` in `text`, up to the next space.
fn number_after(text: &str, key: &str) -> f64 {
    let rest = &text[text.find(key).unwrap_or_else(|| panic!("no {key:?} in {text:?}")) + key.len()..];
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn a_record_still_building_up_is_reported_not_stationary() {
    // A lift a sin(omega_1 t) at the first mode of the cantilever, from
    // rest, analysed from 0.01 to 0.06 s: far shorter than the decay time
    // 1 / (zeta omega_1) = 0.19 s at 3 %, so most of the input work stays
    // in the tube (the response grows as 1 - exp(-zeta omega_1 t); about
    // 80 % kept by 0.06 s); undamped, all of it. The warning must name the
    // slowest decay, 1 / (zeta omega_1), omega_1 = 1.87510^2 sqrt(E I / (m
    // L^4)), printed to 1e-3 s; and say that no mode is damped when none is.
    let l = canonical::hwd05_cantilever().length_m();
    let omega1 = 1.875_104_068_711_961_f64.powi(2) * (ei() / (canonical::HWD05_MASS_KG_PER_M * l.powi(4))).sqrt();
    let a = 0.05;
    for zeta in [0.03, 0.0] {
        let mut case = history_case(
            vec![far_support()],
            4,
            4e-5,
            |t| a * (omega1 * t).sin(),
            |_| 0.0,
            0.06,
            0.01,
        );
        case.damping = Damping::Uniform(zeta);
        let r = run(&case);
        eprintln!(
            "zeta {zeta}: input {:.4e} W, stored change {:.4e} J; {:?}",
            r.energy.input_power_w, r.energy.stored_energy_change_j, r.warnings
        );
        let w: Vec<&String> = r.warnings.iter().filter(|w| w.contains("not stationary")).collect();
        assert_eq!(w.len(), 1, "{:?}", r.warnings);
        assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
        if zeta > 0.0 {
            let decay = number_after(w[0], "the slowest mode decays in ");
            let want = 1.0 / (zeta * omega1);
            assert!(
                (decay - want).abs() <= 5e-4 + 1e-4 * want,
                "decay {decay} s vs {want} s"
            );
        } else {
            assert!(w[0].contains("no mode is damped"), "{}", w[0]);
            // undamped and clear of the support: the input work is stored
            let share = number_after(w[0], "over the analysed record, ");
            assert_eq!(share, 100.0, "{}", w[0]);
        }
    }
}

#[test]
fn a_static_drag_alone_gives_zero_ratios_not_infinite_ones() {
    // The cantilever pressed by a static drag s alone (no fluctuating
    // force, so F_tur = 0 and W_tur = 0) onto a point bar along +z (K =
    // 1e6 N/m, C = 10 um), s deflecting the free tube 5 C there. The run
    // starts in the static equilibrium and stays in it: the force is the
    // closed form of a spring in series with the cantilever's flexibility
    // at the support, F = K (5 C - C) / (1 + K x^3 / (3 E I)) (12 modes per
    // plane: the modal truncation of the point-load flexibility, below
    // 1e-3; tolerance 2e-3, measured 5e-6). The ratios over F_tur L and W_tur have a zero
    // normaliser: summarise gives 0 for them (summary.json takes no
    // infinity or NaN), for the support, its type and its bar.
    let c = 10e-6;
    let l = canonical::hwd05_cantilever().length_m();
    let x = canonical::hwd05_cantilever().node_x_m[NODE];
    let s = 5.0 * c / canonical::cantilever_deflection(1.0, x, l, ei());
    let mut sup = canonical::support(NODE, canonical::bars_at_deg(&[90.0], c), ContactModel::Point);
    sup.friction = Friction::None;
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![sup], 12, 0.05, 1);
    case.excitation.source = ForcingSource::Turbulence {
        lift: None,
        drag: None,
        static_drag_n_per_m: s,
        max_frequency_hz: None,
    };
    case.solver.dt_s = Some(2e-5);
    let r = run(&case);
    let k = 1e6;
    let want = k * 4.0 * c / (1.0 + k * x.powi(3) / (3.0 * ei()));
    let sp = &r.supports[0];
    eprintln!(
        "F_rms {} N, closed form {want} N; {:?}; stored energy change {:e} J, input {:e} W; {:?}",
        sp.total.rms_impact_force_n,
        sp.dimensionless,
        r.energy.stored_energy_change_j,
        r.energy.input_power_w,
        r.warnings
    );
    assert_eq!(r.forcing.f_tur_n_per_m, 0.0);
    assert_eq!(r.forcing.w_tur_w, 0.0);
    assert_eq!(sp.total.contact_ratio, 1.0);
    assert!((sp.total.rms_impact_force_n - want).abs() < 2e-3 * want);
    // held in its equilibrium, with no input, the record is stationary
    // (the stored energy changes by round-off only, 1e-22 J measured)
    assert!(
        r.warnings.iter().all(|w| !w.contains("not stationary")),
        "{:?}",
        r.warnings
    );
    for dim in [&sp.dimensionless, &sp.bars[0].dimensionless] {
        assert_eq!(dim.rms_impact_force, 0.0);
        assert_eq!(dim.normal_work_rate, 0.0);
        assert_eq!(dim.by_type["point"].rms_impact_force, 0.0);
        assert_eq!(dim.by_type["point"].normal_work_rate, 0.0);
        assert_eq!(dim.contact_pressure, None);
        assert_eq!(dim.width_over_diameter, None);
        // the static deflection is d_rsi here: the clearance ratio is finite
        assert!(dim.clearance > 0.0 && dim.clearance < 1.0, "{}", dim.clearance);
    }
}

#[test]
fn a_static_deflection_beyond_a_tenth_of_the_length_is_warned() {
    // A static drag alone on the cantilever, its support out of reach: the
    // beam formula's deflection at the support node x, w = s x^2 (6 L^2 -
    // 4 L x + x^2) / (24 E I), set to 0.15 L (93 mm) and to 0.05 L. The
    // model's small-deflection theory is warned of beyond a tenth of the
    // tube's length: at 0.15 L, not at 0.05 L.
    let l = canonical::hwd05_cantilever().length_m();
    let x = canonical::hwd05_cantilever().node_x_m[NODE];
    for (share, warns) in [(0.15, true), (0.05, false)] {
        let s = share * l / canonical::cantilever_deflection(1.0, x, l, ei());
        let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![far_support()], 4, 0.05, 1);
        case.excitation.source = ForcingSource::Turbulence {
            lift: None,
            drag: None,
            static_drag_n_per_m: s,
            max_frequency_hz: None,
        };
        case.solver.dt_s = Some(4e-5);
        let r = run(&case);
        let m = &r.linear_support_inactive.mean_displacement_m[0];
        assert!((m.z - share * l).abs() < 1e-4 * share * l, "{} vs {}", m.z, share * l);
        let n = r
            .warnings
            .iter()
            .filter(|w| w.contains("static deflection at support"))
            .count();
        assert_eq!(n, usize::from(warns), "{share}: {:?}", r.warnings);
    }
}

#[test]
fn a_lift_spectrum_alone_with_no_power_below_the_cut_off_is_warned() {
    // Only a lift spectrum, all of it above the synthesis cut-off (a flat
    // band at 200-300 kHz), no drag: the run has no fluctuating force
    // (F_tur = 0), which the user asked for, and is warned of; the same
    // with both spectra given.
    let band = fretsim_core::case::Spectrum::FlatBand {
        f_min_hz: 2.0e5,
        f_max_hz: 3.0e5,
        psd_n2_per_m2_per_hz: 1.0,
    };
    for drag in [None, Some(band.clone())] {
        let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![far_support()], 4, 0.05, 1);
        case.excitation.source = ForcingSource::Turbulence {
            lift: Some(band.clone()),
            drag,
            static_drag_n_per_m: 0.0,
            max_frequency_hz: None,
        };
        case.solver.dt_s = Some(4e-5);
        let r = run(&case);
        assert_eq!(r.forcing.f_tur_n_per_m, 0.0);
        let n = r
            .warnings
            .iter()
            .filter(|w| w.contains("the fluctuating force is zero"))
            .count();
        assert_eq!(n, 1, "{:?}", r.warnings);
    }
}
