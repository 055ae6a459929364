//! Linear random response of the HWD05 cantilever under synthesised
//! turbulence: time-domain integration against the modal random-vibration
//! result, and the energy balance against the turbulence input power of
//! HWD05 Eq. (30).

mod common;

use fretsim_core::canonical;
use fretsim_core::case::{ContactModel, ForcingSource};
use fretsim_core::simulation::{self, NoObserver, RunOptions};

#[test]
fn linear_rms_response_matches_modal_random_vibration() {
    let node = canonical::HWD05_CANTILEVER_SUPPORT_NODE;
    let spectrum = canonical::smooth_spectrum();
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![], 6, 20.0, 7);
    if let fretsim_core::case::ForcingSource::Turbulence { drag, .. } = &mut case.excitation.source {
        *drag = None;
    }
    case.solver.transient_s = 2.0;
    case.supports.push(canonical::support(
        node,
        canonical::flat_bar_pair(1.0),
        ContactModel::Point,
    ));
    let prep = simulation::prepare(&case).unwrap();
    let forcing = simulation::forcing_records(&case, &prep).unwrap();
    let lin = simulation::linear_run(&case, &prep, &forcing);
    let expected = common::modal_rms(&prep, node, &spectrum, &case, 0.005);
    // the modal result is the variance of the zero-mean response: compare
    // the standard deviation (mean removed) of the record
    let got = lin.std_displacement_m[0].y;
    let rel = (got - expected).abs() / expected;
    eprintln!(
        "rms lift at the support: {got:.4e} m, modal result {expected:.4e} m ({:.2} %)",
        rel * 100.0
    );
    assert!(rel < 0.05, "time domain {got:e} vs modal {expected:e}");
    assert!(
        lin.rms_displacement_m[0].z == 0.0 && lin.std_displacement_m[0].z == 0.0,
        "no drag forcing, no drag response"
    );
}

#[test]
fn energy_balance_and_turbulence_input_power() {
    energy_balance(0.0);
}

#[test]
fn static_drag_is_a_potential_in_the_energy_balance() {
    // Cd = 1 in the paper's air flow: a static deflection seven times the
    // dynamic one. Its work on the vibration, static load times the change
    // of displacement over the record, is an exchange with its potential;
    // counted as input it swamped the balance (stored change 176 % of the
    // input work on the shipped cantilever)
    let flow = canonical::hwd05_flow();
    energy_balance(0.5 * flow.density_kg_per_m3 * flow.velocity_m_per_s.powi(2) * flow.diameter_m);
}

/// The free tube (no support) under turbulence plus `static_drag` (N/m),
/// 18 s analysed: input power = dissipated power and the turbulence input
/// power of Eq. 30.
fn energy_balance(static_drag: f64) {
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![], 6, 20.0, 3);
    case.solver.transient_s = 2.0;
    if let ForcingSource::Turbulence {
        static_drag_n_per_m, ..
    } = &mut case.excitation.source
    {
        *static_drag_n_per_m = static_drag;
    }
    let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
    let e = &r.energy;
    let bal = (e.input_power_w - e.dissipated_power_w).abs() / e.input_power_w;
    let tur = (e.input_power_w - r.forcing.w_tur_w).abs() / r.forcing.w_tur_w;
    eprintln!(
        "static drag {static_drag:.3} N/m: input {:.4e} W, dissipated {:.4e} W ({:.2} %), W_tur (Eq. 30, 1/4 convention) {:.4e} W ({:.2} %), residual {:.1e}",
        e.input_power_w,
        e.dissipated_power_w,
        bal * 100.0,
        r.forcing.w_tur_w,
        tur * 100.0,
        e.relative_residual
    );
    // (relative errors of positive powers: a negative one would pass them)
    assert!(e.input_power_w > 0.0 && r.forcing.w_tur_w > 0.0);
    assert!(bal < 0.02, "input and dissipated power differ by {:.2} %", bal * 100.0);
    assert!(tur < 0.05, "input power differs from W_tur by {:.2} %", tur * 100.0);
    assert!(
        e.relative_residual < 1e-9,
        "energy bookkeeping residual {:e}",
        e.relative_residual
    );
    // the linear support-inactive run is the same computation here
    let l = &r.linear_support_inactive;
    assert_eq!(l.rms_displacement_m.len(), 0, "no supports, no support displacement");
    assert!(l.input_power_w.is_none(), "tracked for a measured history only");
}
