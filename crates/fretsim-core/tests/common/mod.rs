//! Shared helpers of the fretsim-core integration tests.
#![allow(dead_code)]
#![allow(clippy::needless_range_loop)] // the modal sum indexes several arrays by mode

pub mod beam;
pub mod poly;

use fretsim_core::canonical;
use fretsim_core::case::{Bar, Case, ContactModel, EdgeContact, Friction, Spectrum, SupportGeometry};
use fretsim_core::contact::SupportContact;
use fretsim_core::simulation::Prepared;
use fretsim_core::tube::{dof_index, Dof, Tube};

/// A frictionless finite-width support (distributed edge contact) at
/// `node` of `tube`: one flat bar of normal `angle_rad` and clearance
/// `clearance_m`, width `width_m`, gap stiffness `kg` (N/m^2).
pub fn one_bar_width_support(
    tube: &Tube,
    node: usize,
    angle_rad: f64,
    clearance_m: f64,
    width_m: f64,
    kg: f64,
) -> SupportContact {
    let mut s = canonical::support(
        node,
        SupportGeometry::Bars(vec![Bar {
            normal_angle_rad: angle_rad,
            clearance_m,
        }]),
        ContactModel::FiniteWidth {
            width_m,
            gap_stiffness_n_per_m2: kg,
            edge_contact: EdgeContact::Distributed,
        },
    );
    s.friction = Friction::None;
    SupportContact::new(tube, &s)
}

/// r.m.s. lift displacement at `node` from the modal frequency response,
/// by the rectangle rule in steps of `df_hz` up to the synthesis cut-off:
/// sigma^2 = int S_F(f) |sum_i phi_i(node) g_i / (w_i^2 - w^2 + 2 i z w_i w)|^2 df.
pub fn modal_rms(prep: &Prepared, node: usize, s: &Spectrum, case: &Case, df_hz: f64) -> f64 {
    let nm = prep.basis.n_modes();
    let phi: Vec<f64> = (0..nm)
        .map(|i| prep.basis.shapes[(dof_index(node, Dof::Uy), i)])
        .collect();
    let mut var = 0.0;
    let mut f = df_hz;
    while f < prep.max_frequency_hz {
        let w = 2.0 * std::f64::consts::PI * f;
        let (mut re, mut im) = (0.0, 0.0);
        for i in 0..nm {
            let wi = prep.basis.omega_rad_per_s[i];
            let (a, b) = (wi * wi - w * w, 2.0 * prep.zeta[i] * wi * w);
            let c = phi[i] * prep.g_lift[i] / (a * a + b * b);
            re += c * a;
            im -= c * b;
        }
        var += s.psd(f, &case.excitation.flow) * (re * re + im * im) * df_hz;
        f += df_hz;
    }
    var.sqrt()
}

/// Exact response of mode `(omega, zeta)` to the modal force `p sin(w t)`
/// from rest at 0: the steady state `p Im(H e^{i w t})`, `H = 1 / (omega^2
/// - w^2 + 2 i zeta omega w)`, plus the free decay that cancels it at t = 0.
/// Returns `t -> (q, q')`.
pub fn forced_from_rest(omega: f64, zeta: f64, p: f64, w: f64) -> impl Fn(f64) -> (f64, f64) {
    let (dr, di) = (omega * omega - w * w, 2.0 * zeta * omega * w);
    let d2 = dr * dr + di * di;
    let (hr, hi) = (dr / d2, -di / d2);
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let s = zeta * omega;
    // homogeneous part exp(-s t) (c1 cos wd t + c2 sin wd t)
    let c1 = -p * hi;
    let c2 = (-p * w * hr + s * c1) / wd;
    move |t: f64| {
        let (sw, cw) = (w * t).sin_cos();
        let (sd, cd) = (wd * t).sin_cos();
        let e = (-s * t).exp();
        let q = p * (hr * sw + hi * cw) + e * (c1 * cd + c2 * sd);
        let qd = p * w * (hr * cw - hi * sw) + e * (-s * (c1 * cd + c2 * sd) + wd * (-c1 * sd + c2 * cd));
        (q, qd)
    }
}
