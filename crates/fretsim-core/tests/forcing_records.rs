//! What the forcing records report about their synthesis: the Parseval
//! error is the worst relative error `|var(record) - var(target)| /
//! var(target)` of the lift and drag syntheses (a relative one, whatever
//! the force scale), and a record with nothing to synthesise reports none.

use fretsim_core::canonical;
use fretsim_core::case::{Case, ForcingSource, Spectrum};
use fretsim_core::excitation::{self, BlockLayout};
use fretsim_core::simulation;

const DT: f64 = 1e-4;

/// The HWD05 cantilever, 4 modes per plane, `duration_s` at `DT`, lift and
/// drag of the smooth spectrum.
fn short_case(duration_s: f64) -> Case {
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![], 4, duration_s, 11);
    case.solver.dt_s = Some(DT);
    case
}

fn relative_error(r: &excitation::SynthesisedRecord) -> f64 {
    (r.record_variance - r.target_variance).abs() / r.target_variance
}

#[test]
fn parseval_error_is_the_worst_relative_error_of_lift_and_drag() {
    let case = short_case(2.0);
    let prep = simulation::prepare(&case).unwrap();
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    assert_eq!(forcing.blocks(), 1);
    let layout = BlockLayout::new(prep.n_steps + 1);
    let sp = canonical::smooth_spectrum();
    let flow = case.excitation.flow;
    // lift is stream 1, drag stream 2, each synthesised whole
    let [lift, drag] = [1, 2].map(|stream| {
        excitation::synthesise(
            &sp,
            &flow,
            layout.block_len,
            DT,
            prep.max_frequency_hz,
            case.seed,
            stream,
        )
        .unwrap()
    });
    let want = relative_error(&lift).max(relative_error(&drag));
    // a rounding error, but not zero, and the variance far from 1 (N/m)^2,
    // so that an absolute error or a product would not pass for it
    assert!(want > 0.0 && want < 1e-9, "{want}");
    assert!((lift.target_variance - 1.0).abs() > 0.5, "{}", lift.target_variance);
    assert_eq!(forcing.parseval_relative_error(), want);
    // the same bound for a force a million times stronger (every PSD
    // value 1e12 times larger): the error is relative (an absolute one
    // would be a rounding error of a variance of order 1e9 (N/m)^2)
    let mut strong = case.clone();
    let strong_sp = Spectrum::Smooth {
        phi0: 1.5e-3 * 1.0e12,
        reduced_cutoff: 0.1,
        beta: 2.7,
    };
    assert_eq!(
        sp,
        Spectrum::Smooth {
            phi0: 1.5e-3,
            reduced_cutoff: 0.1,
            beta: 2.7
        }
    );
    strong.excitation.source = ForcingSource::Turbulence {
        lift: Some(strong_sp.clone()),
        drag: Some(strong_sp),
        static_drag_n_per_m: 0.0,
        max_frequency_hz: None,
    };
    let forcing_s = simulation::forcing_records(&strong, &prep).unwrap();
    let ratio = forcing_s.f_tur_n_per_m / forcing.f_tur_n_per_m;
    assert!((ratio - 1.0e6).abs() < 1e-9 * 1.0e6, "{ratio}");
    let e = forcing_s.parseval_relative_error();
    assert!((0.0..1e-9).contains(&e), "{e}");
}

/// A band wholly above the synthesis cut-off: no variance to synthesise,
/// and the relative error of nothing is reported as 0, not 0/0.
#[test]
fn a_record_of_no_variance_reports_no_parseval_error() {
    let mut case = short_case(1.0);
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
    let prep = simulation::prepare(&case).unwrap();
    assert!(prep.max_frequency_hz < 2.0e5);
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    assert_eq!(forcing.f_tur_n_per_m, 0.0);
    assert_eq!(forcing.parseval_relative_error(), 0.0);
}
