//! Choice of the time step: HWD05's rule, or a step from the time scales
//! that set the statistics.
//!
//! # The paper's rule (`dt_rule = "paper"`)
//! `dt = 0.1 / f_max`, a tenth of the period of the highest retained mode
//! (HWD05 Sect. 2.3). It guards the pseudo-force iteration's convergence and
//! the accuracy of the highest modes' own motion. With 24 modes per plane
//! on the HWD05 cantilever that is 2.3 us, about twenty times finer than
//! the r.m.s. force, contact ratio and work rate need: average-acceleration
//! Newmark is unconditionally stable and the highest modes respond
//! quasi-statically.
//!
//! # The accuracy rule (`dt_rule = "accuracy"`)
//! The smallest of these steps, each a time scale divided by a stated
//! number of steps:
//!
//! 1. **Contact** ([`STEPS_PER_CONTACT`] steps per contact duration), at
//!    every support and for every stiffness it has: the point contact
//!    stiffness K, the segment stiffness K_g w, the concentrated edge spring
//!    of the HWD05 edge law, and the SDFM adherence stiffness K_a. The
//!    contact duration is half the period of the contact oscillator,
//!    `T_c = pi sqrt(m_eff / K_eff)`, found self-consistently from the mass
//!    normalised shapes phi_i at the support node, in y and in z:
//!    - the modes below the contact frequency omega_c move with the contact
//!      and give its mass, `1 / m_eff = sum_{omega_i <= omega_c} phi_i^2`;
//!    - the modes above it respond quasi-statically and add flexibility in
//!      series with the contact, `1 / K_eff = 1 / K + sum_{omega_i >
//!      omega_c} phi_i^2 / omega_i^2`;
//!    - `omega_c = sqrt(K_eff / m_eff)`, iterated from `omega_c = infinity`
//!      (every mode in the mass) downwards to the first fixed point, which
//!      is the highest, so the shortest contact.
//! 2. **Response** ([`STEPS_PER_PERIOD`] steps per period) of the highest
//!    mode that the support response needs: the lowest frequency f_r such
//!    that the modes up to f_r carry [`RESPONSE_SHARE`] of the static
//!    flexibility `sum phi_i^2 / omega_i^2` at every support node (y and z),
//!    and of the support-inactive turbulence response variance there
//!    (single-mode estimate `phi_i^2 g_i^2 S_F(f_i) pi f_i / (4 zeta_i
//!    omega_i^4)` with g_i the modal participation of the forced span).
//!
//!    At a support that the static load keeps **pressed** the contact never
//!    opens, so it has no duration to resolve: it is a mode of the pressed
//!    tube, of period `2 T_c`, and takes the response rule's
//!    [`STEPS_PER_PERIOD`] steps per period, [`STEPS_PER_PRESSED_CONTACT`]
//!    per `T_c`. A support counts as pressed when, under the support-inactive
//!    response at its node (the static deflection `u_s` and the standard
//!    deviations `sigma_y`, `sigma_z` of the turbulence response, from the
//!    modes: [`support_inactive_estimate`]), every surface is either pressed,
//!    `n . u_s - C >= m sigma_n`, or clear, `C - n . u_s >= m sigma_n`,
//!    and one at least is pressed, with `sigma_n^2 = n_y^2 sigma_y^2 +
//!    n_z^2 sigma_z^2` (lift and drag are uncorrelated, the planes
//!    uncoupled) and the margin `m` = [`PRESSED_MARGIN_SIGMA`]. A clearance
//!    in units of `d_rsi` is taken against the estimate
//!    `d_rsi^2 = |u_s|^2 + sigma_y^2 + sigma_z^2`, so that the step does not
//!    depend on the record. A run whose pressed contact opens after all (or
//!    whose clear surface is touched) is repeated at the impact step
//!    ([`crate::simulation::run`]). This holds for force-balance friction
//!    with the distributed or point contact; other supports keep
//!    [`STEPS_PER_CONTACT`] (spring-damper friction is measurably biased at
//!    the coarser step, and the velocity-limited law's force solve then
//!    needs more evaluations than the steps it saves; no friction and
//!    HWD05's edge switch were not checked).
//! 3. **Forcing**: an explicit `excitation.max_frequency_hz` is kept below
//!    the Nyquist frequency, [`STEPS_PER_FORCING_PERIOD`] steps per period
//!    of that frequency; a measured history is stepped no coarser than its
//!    smallest sample interval.
//!
//! Modes above the Nyquist frequency of the chosen step are still
//! integrated (the rule is unconditionally stable); turbulence is
//! synthesised up to that Nyquist frequency at most. An explicit
//! `solver.dt_s` overrides both rules.

use std::f64::consts::PI;

use serde::Serialize;

use crate::case::{Case, ContactModel, EdgeContact, ForcingSource, Friction, Spectrum, SupportGeometry};
use crate::modal::{ModalBasis, Plane};
use crate::tube::{dof_index, Dof};

/// Steps per contact duration `pi sqrt(m_eff / K_eff)` (accuracy rule).
pub const STEPS_PER_CONTACT: f64 = 10.0;
/// Steps per period of the highest mode the support response needs.
pub const STEPS_PER_PERIOD: f64 = 10.0;
/// Steps per contact time scale `T_c` at a support the static load keeps
/// pressed: [`STEPS_PER_PERIOD`] per period `2 T_c` of the contact mode.
pub const STEPS_PER_PRESSED_CONTACT: f64 = 5.0;
/// Margin, in standard deviations of the support-inactive response along a
/// surface's normal, by which the static deflection must pass the surface's
/// clearance for it to count as pressed (or stay short of it, clear).
///
/// The support-inactive response overstates the pressed tube's: the
/// contact stiffens the tube at the support. On the HWD05 cantilever the
/// tube stays in full contact at 1.9 sigma (C/d_rsi = 0.36, every width
/// and the single-point model, 4 seeds of 5 s) and lifts off at 0.51,
/// where the static deflection no longer reaches the bars. A run whose
/// contact opens after all is repeated at the impact step, so the margin
/// sets the cost of a wrong guess, not the accuracy.
pub const PRESSED_MARGIN_SIGMA: f64 = 1.5;
/// Share of the support response (static flexibility and turbulence
/// variance) that the modes up to the response frequency must carry.
pub const RESPONSE_SHARE: f64 = 0.99;
/// Steps per period of an explicit forcing cut-off (the step's Nyquist
/// frequency is then 1.25 times the cut-off).
pub const STEPS_PER_FORCING_PERIOD: f64 = 2.5;
/// Steps per period of the highest retained mode (HWD05's rule).
pub const STEPS_PER_HIGHEST_PERIOD: f64 = 10.0;

/// Which rule sets the default time step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DtRule {
    /// HWD05: a tenth of the period of the highest retained mode.
    Paper,
    /// The time scales that set the statistics (module docs).
    #[default]
    Accuracy,
}

impl DtRule {
    /// The case-file name: `"paper"` or `"accuracy"`.
    pub fn as_str(self) -> &'static str {
        match self {
            DtRule::Paper => "paper",
            DtRule::Accuracy => "accuracy",
        }
    }
}

/// The kind of a time scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ScaleKind {
    /// The period of the highest retained mode (the paper's rule).
    HighestMode,
    /// A contact duration at a support.
    Contact,
    /// The period of the highest mode the support response needs.
    Response,
    /// The forcing's band or sampling.
    Forcing,
}

impl ScaleKind {
    /// Name used in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            ScaleKind::HighestMode => "highest_mode",
            ScaleKind::Contact => "contact",
            ScaleKind::Response => "response",
            ScaleKind::Forcing => "forcing",
        }
    }
}

/// One time scale and the step it allows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeScale {
    /// What kind of scale.
    pub kind: ScaleKind,
    /// What it is, for the user (e.g. `support "tip", segment K_g w =
    /// 3e6 N/m, m_eff = 0.021 kg, z`).
    pub what: String,
    /// The time scale (s).
    pub time_scale_s: f64,
    /// Steps per time scale.
    pub steps: f64,
    /// The support of a contact scale (index in the case); `None` for the
    /// others.
    #[serde(skip)]
    pub support: Option<usize>,
}

impl std::fmt::Display for TimeScale {
    /// `contact time scale 2.4720e-4 s over 10 steps: support "tip", ...`
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} time scale {:.4e} s over {} steps: {}",
            self.kind.as_str(),
            self.time_scale_s,
            self.steps,
            self.what
        )
    }
}

impl TimeScale {
    /// The step this scale allows (s): `time_scale_s / steps`.
    pub fn dt_s(&self) -> f64 {
        self.time_scale_s / self.steps
    }
}

/// A support that the static load keeps pressed on some of its surfaces
/// and clear of the others (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PressedSupport {
    /// Index of the support in the case.
    pub support: usize,
    /// Per surface (bars in order, or the hole): pressed (`true`) or clear.
    pub pressed: Vec<bool>,
    /// The smallest margin of the surfaces, in standard deviations.
    pub margin_sigma: f64,
}

/// The support-inactive response at a node, estimated from the modes: the
/// static deflection under the static drag, `u_s = F_s sum_i phi_i g_i /
/// omega_i^2` over the drag plane's modes (`g_i` the participation of a
/// unit line load over the forced span), and the variance of the
/// turbulence response, `sum_i phi_i^2 g_i^2 S_F(f_i) pi f_i / (4 zeta_i
/// omega_i^4)` per plane (each mode's white-noise response). Returns
/// `([u_y, u_z], [var_y, var_z])` (m, m^2); `None` for a measured history,
/// whose statistics are its own, for a tube with a rigid-body bending
/// mode, and for an undamped mode under turbulence.
pub fn support_inactive_estimate(
    case: &Case,
    basis: &ModalBasis,
    g_lift: &[f64],
    g_drag: &[f64],
    zeta: &[f64],
    node: usize,
) -> Option<([f64; 2], [f64; 2])> {
    let ForcingSource::Turbulence {
        static_drag_n_per_m, ..
    } = &case.excitation.source
    else {
        return None;
    };
    let (omega, py, pz) = node_entries(basis, node);
    let mut mean = [0.0; 2];
    let mut var = [0.0; 2];
    for i in 0..basis.n_modes() {
        let w = omega[i];
        let (k, phi, g) = match basis.planes[i] {
            Plane::Y => (0, py[i], g_lift[i]),
            Plane::Z => (1, pz[i], g_drag[i]),
            _ => continue,
        };
        if w.is_nan() || w <= 0.0 {
            // a rigid-body bending mode: no static deflection, an unbounded
            // response (case validation refuses such a tube)
            return None;
        }
        if k == 1 {
            mean[1] += static_drag_n_per_m * phi * g / (w * w);
        }
        let plane = if k == 0 { Plane::Y } else { Plane::Z };
        if let Some(sp) = spectrum_of(case, plane) {
            if zeta[i].is_nan() || zeta[i] <= 0.0 {
                // an undamped forced mode: an unbounded response
                return None;
            }
            var[k] += single_mode_variance(case, sp, basis.frequencies_hz[i], w, phi, g, zeta[i]);
        }
    }
    Some((mean, var))
}

/// The support-inactive variance of one lightly damped mode (frequency
/// `f_hz`, circular frequency `omega`, damping ratio `zeta`) under
/// turbulence of PSD `sp`, at a DOF of shape entry `phi`, `g` its modal
/// participation: the white-noise response `phi^2 g^2 S_F(f) pi f / (4
/// zeta omega^4)`.
fn single_mode_variance(case: &Case, sp: &Spectrum, f_hz: f64, omega: f64, phi: f64, g: f64, zeta: f64) -> f64 {
    phi * phi * g * g * sp.psd(f_hz, &case.excitation.flow) * PI * f_hz / (4.0 * zeta * omega.powi(4))
}

/// The supports that the static load keeps pressed (module docs), from
/// [`support_inactive_estimate`].
pub fn pressed_supports(
    case: &Case,
    basis: &ModalBasis,
    g_lift: &[f64],
    g_drag: &[f64],
    zeta: &[f64],
) -> Vec<PressedSupport> {
    let mut out = Vec::new();
    for (i, s) in case.supports.iter().enumerate() {
        // force-balance friction only (measured, docs/results.md: with the
        // spring-damper law the r.m.s. force of the pressed tube moves by
        // 1.4 % at the coarser step, 1.8 standard errors; with either of
        // the explicit laws the force solve needs 2.5 to 3 times the
        // evaluations per step there, more than the steps saved; without
        // friction, and with HWD05's edge switch, it was not checked)
        let proven = matches!(s.friction, Friction::ForceBalance { .. })
            && !matches!(
                s.model,
                ContactModel::FiniteWidth {
                    edge_contact: EdgeContact::Hwd05,
                    ..
                }
            );
        if !proven {
            continue;
        }
        let Some((mean, var)) = support_inactive_estimate(case, basis, g_lift, g_drag, zeta, s.node) else {
            continue;
        };
        let d_rsi = (mean[0] * mean[0] + mean[1] * mean[1] + var[0] + var[1]).sqrt();
        let clearances = s.geometry.clearance_m();
        let clearance = |k: usize| match s.clearance_over_d_rsi.get(k).copied().flatten() {
            Some(x) => x * d_rsi,
            None => clearances[k],
        };
        // (normal, clearance) of each surface; a hole's normal along the
        // static deflection
        let surfaces: Vec<([f64; 2], f64)> = match &s.geometry {
            SupportGeometry::Bars(bars) => bars
                .iter()
                .enumerate()
                .map(|(k, b)| ([b.normal_angle_rad.cos(), b.normal_angle_rad.sin()], clearance(k)))
                .collect(),
            SupportGeometry::DrilledHole { .. } => {
                let r = mean[0].hypot(mean[1]);
                if r.is_nan() || r <= 0.0 {
                    continue;
                }
                vec![([mean[0] / r, mean[1] / r], clearance(0))]
            }
        };
        let mut pressed = Vec::with_capacity(surfaces.len());
        let mut margin = f64::INFINITY;
        for (n, c) in surfaces {
            let reach = n[0] * mean[0] + n[1] * mean[1] - c;
            let sigma = (n[0] * n[0] * var[0] + n[1] * n[1] * var[1]).sqrt();
            let m = reach.abs() / sigma;
            // (a NaN fails both)
            if !(m >= PRESSED_MARGIN_SIGMA && reach.is_finite()) {
                margin = f64::NAN;
                break;
            }
            margin = margin.min(m);
            pressed.push(reach > 0.0);
        }
        if !margin.is_nan() && pressed.iter().any(|&p| p) {
            out.push(PressedSupport {
                support: i,
                pressed,
                margin_sigma: margin,
            });
        }
    }
    out
}

/// The chosen step and why.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeStepChoice {
    /// The step (s).
    pub dt_s: f64,
    /// `"paper"`, `"accuracy"` or `"explicit"` (`solver.dt_s` given).
    pub rule: &'static str,
    /// The scale that set the step; `None` for an explicit step.
    pub limit: Option<TimeScale>,
    /// The paper's step (s), a tenth of the highest retained period.
    pub dt_paper_s: f64,
    /// The accuracy rule's step (s), whichever rule is used.
    pub dt_accuracy_s: f64,
    /// The scale that sets the accuracy rule's step, whichever rule is used.
    pub accuracy_limit: Option<TimeScale>,
    /// Every scale of the accuracy rule, with the paper's first.
    pub scales: Vec<TimeScale>,
    /// The supports the static load keeps pressed, whose contact scales
    /// take [`STEPS_PER_PRESSED_CONTACT`] steps.
    pub pressed: Vec<PressedSupport>,
}

/// Contact duration `pi sqrt(m_eff / K_eff)` (s) of a contact of stiffness
/// `k` (N/m) on a DOF whose modes have circular frequencies `omega` (rad/s)
/// and shape entries `phi` (m/sqrt(kg)), with the mass `m_eff` (kg) it
/// sees; `None` when no mode moves the DOF. See the module docs.
pub fn contact_duration(omega: &[f64], phi: &[f64], k: f64) -> Option<(f64, f64)> {
    if !(k > 0.0 && k.is_finite()) {
        return None;
    }
    let mut omega_c = f64::INFINITY;
    let mut last = None;
    for _ in 0..=omega.len() + 1 {
        let (mut mobility, mut flexibility) = (0.0, 0.0);
        for (&w, &p) in omega.iter().zip(phi) {
            if w <= omega_c {
                mobility += p * p;
            } else {
                flexibility += p * p / (w * w);
            }
        }
        if mobility <= 0.0 {
            // every mode above the contact frequency: the DOF responds
            // quasi-statically; keep the last contact with mass
            return last;
        }
        let m_eff = 1.0 / mobility;
        let k_eff = 1.0 / (1.0 / k + flexibility);
        let next = (k_eff / m_eff).sqrt();
        last = Some((PI / next, m_eff));
        // the set of modes in the mass only shrinks: stop at the first
        // omega_c that keeps it
        let same = omega.iter().all(|&w| (w <= omega_c) == (w <= next));
        omega_c = next;
        if same {
            break;
        }
    }
    last
}

/// The flexural shape entries (y and z) at `node`, with the modes' circular
/// frequencies: `(omega, phi_y, phi_z, plane)` of each mode.
fn node_entries(basis: &ModalBasis, node: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let iy = dof_index(node, Dof::Uy);
    let iz = dof_index(node, Dof::Uz);
    let py = (0..basis.n_modes()).map(|i| basis.shapes[(iy, i)]).collect();
    let pz = (0..basis.n_modes()).map(|i| basis.shapes[(iz, i)]).collect();
    (basis.omega_rad_per_s.clone(), py, pz)
}

/// The support's contact stiffnesses (N/m) with their names.
fn contact_stiffnesses(s: &crate::case::Support) -> Vec<(String, f64)> {
    let mut k = Vec::new();
    match s.model {
        ContactModel::Point => k.push(("point contact K".to_string(), s.contact_stiffness_n_per_m)),
        ContactModel::FiniteWidth {
            width_m,
            gap_stiffness_n_per_m2,
            edge_contact,
        } => {
            k.push(("segment K_g w".to_string(), gap_stiffness_n_per_m2 * width_m));
            if edge_contact == EdgeContact::Hwd05 {
                k.push(("edge K_spr".to_string(), s.contact_stiffness_n_per_m));
            }
        }
    }
    if let Friction::SpringDamper { stiffness_n_per_m, .. } = s.friction {
        k.push(("adherence K_a".to_string(), stiffness_n_per_m));
    }
    k
}

/// The lowest frequency (Hz) up to which the modes carry `share` of the
/// non-negative `weights` (one per mode, with `freq`); `None` when all
/// weights are zero.
fn share_frequency(freq: &[f64], weights: &[f64], share: f64) -> Option<f64> {
    let total: f64 = weights.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return None;
    }
    let mut order: Vec<usize> = (0..freq.len()).collect();
    order.sort_by(|&a, &b| freq[a].total_cmp(&freq[b]));
    let mut acc = 0.0;
    for &i in &order {
        acc += weights[i];
        if acc >= share * total {
            return Some(freq[i]);
        }
    }
    order.last().map(|&i| freq[i])
}

fn spectrum_of(case: &Case, plane: Plane) -> Option<&Spectrum> {
    match &case.excitation.source {
        ForcingSource::Turbulence { lift, drag, .. } => match plane {
            Plane::Y => lift.as_ref(),
            Plane::Z => drag.as_ref(),
            _ => None,
        },
        ForcingSource::History(_) => None,
    }
}

/// The time scales of the accuracy rule, the paper's first.
pub fn time_scales(case: &Case, basis: &ModalBasis, g_lift: &[f64], g_drag: &[f64], zeta: &[f64]) -> Vec<TimeScale> {
    let pressed = pressed_supports(case, basis, g_lift, g_drag, zeta);
    scales_of(case, basis, g_lift, g_drag, zeta, &pressed)
}

/// [`time_scales`] with the pressed supports known.
fn scales_of(
    case: &Case,
    basis: &ModalBasis,
    g_lift: &[f64],
    g_drag: &[f64],
    zeta: &[f64],
    pressed: &[PressedSupport],
) -> Vec<TimeScale> {
    let f_max = basis.frequencies_hz.iter().fold(0.0f64, |a, &f| a.max(f));
    let mut scales = Vec::new();
    if f_max > 0.0 {
        scales.push(TimeScale {
            kind: ScaleKind::HighestMode,
            what: format!("highest retained mode, {f_max:.1} Hz"),
            time_scale_s: 1.0 / f_max,
            steps: STEPS_PER_HIGHEST_PERIOD,
            support: None,
        });
    }
    let flexural: Vec<bool> = basis
        .planes
        .iter()
        .zip(&basis.omega_rad_per_s)
        .map(|(p, &w)| matches!(p, Plane::Y | Plane::Z) && w > 0.0)
        .collect();
    let mut f_response: Option<(f64, String)> = None;
    let mut raise = |f: Option<f64>, what: String| {
        if let Some(f) = f {
            if f_response.as_ref().is_none_or(|(g, _)| f > *g) {
                f_response = Some((f, what));
            }
        }
    };
    for (si, s) in case.supports.iter().enumerate() {
        let (omega, py, pz) = node_entries(basis, s.node);
        let press = pressed.iter().find(|p| p.support == si);
        let (steps, note) = match press {
            Some(p) => (
                STEPS_PER_PRESSED_CONTACT,
                format!(", pressed by the static load (margin {:.1} sigma)", p.margin_sigma),
            ),
            None => (STEPS_PER_CONTACT, String::new()),
        };
        for (dir, phi) in [("y", &py), ("z", &pz)] {
            for (name, k) in contact_stiffnesses(s) {
                if let Some((t, m_eff)) = contact_duration(&omega, phi, k) {
                    scales.push(TimeScale {
                        kind: ScaleKind::Contact,
                        what: format!(
                            "support {:?}, {name} = {k:.4e} N/m, m_eff = {m_eff:.4e} kg in {dir}{note}",
                            s.name
                        ),
                        time_scale_s: t,
                        steps,
                        support: Some(si),
                    });
                }
            }
            let freq = &basis.frequencies_hz;
            let flex: Vec<f64> = (0..basis.n_modes())
                .map(|i| {
                    if flexural[i] {
                        phi[i] * phi[i] / (omega[i] * omega[i])
                    } else {
                        0.0
                    }
                })
                .collect();
            raise(
                share_frequency(freq, &flex, RESPONSE_SHARE),
                format!("support {:?}, static flexibility in {dir}", s.name),
            );
            if zeta.iter().all(|&z| z > 0.0) {
                let var: Vec<f64> = (0..basis.n_modes())
                    .map(|i| {
                        let plane = basis.planes[i];
                        let g = if plane == Plane::Y { g_lift[i] } else { g_drag[i] };
                        match (flexural[i], spectrum_of(case, plane)) {
                            (true, Some(sp)) => single_mode_variance(case, sp, freq[i], omega[i], phi[i], g, zeta[i]),
                            _ => 0.0,
                        }
                    })
                    .collect();
                raise(
                    share_frequency(freq, &var, RESPONSE_SHARE),
                    format!("support {:?}, turbulence response in {dir}", s.name),
                );
            }
        }
    }
    if let Some((f, what)) = f_response {
        if f > 0.0 {
            scales.push(TimeScale {
                kind: ScaleKind::Response,
                what: format!("{what}: modes up to {f:.1} Hz carry {} %", RESPONSE_SHARE * 100.0),
                time_scale_s: 1.0 / f,
                steps: STEPS_PER_PERIOD,
                support: None,
            });
        }
    }
    match &case.excitation.source {
        ForcingSource::Turbulence {
            max_frequency_hz: Some(f),
            ..
        } if *f > 0.0 => scales.push(TimeScale {
            kind: ScaleKind::Forcing,
            what: format!("excitation.max_frequency_hz = {f} Hz"),
            time_scale_s: 1.0 / f,
            steps: STEPS_PER_FORCING_PERIOD,
            support: None,
        }),
        ForcingSource::History(h) => {
            let dt_min = h
                .time_s
                .windows(2)
                .map(|w| w[1] - w[0])
                .filter(|d| *d > 0.0)
                .fold(f64::INFINITY, f64::min);
            if dt_min.is_finite() {
                scales.push(TimeScale {
                    kind: ScaleKind::Forcing,
                    what: "smallest sample interval of the force history".into(),
                    time_scale_s: dt_min,
                    steps: 1.0,
                    support: None,
                });
            }
        }
        _ => {}
    }
    scales
}

/// The time step of `case` (s): an explicit `solver.dt_s`, or the step of
/// its `solver.dt_rule` (module docs).
///
/// With `pressed_step` false no support counts as pressed (every contact
/// gets [`STEPS_PER_CONTACT`]): the step of a run whose pressed contact
/// opened after all.
pub fn choose(
    case: &Case,
    basis: &ModalBasis,
    g_lift: &[f64],
    g_drag: &[f64],
    zeta: &[f64],
    pressed_step: bool,
) -> TimeStepChoice {
    let pressed = if pressed_step {
        pressed_supports(case, basis, g_lift, g_drag, zeta)
    } else {
        Vec::new()
    };
    let scales = scales_of(case, basis, g_lift, g_drag, zeta, &pressed);
    let paper = scales.iter().find(|s| s.kind == ScaleKind::HighestMode).cloned();
    let dt_paper_s = paper.as_ref().map_or(f64::INFINITY, TimeScale::dt_s);
    let accuracy = scales
        .iter()
        .filter(|s| s.kind != ScaleKind::HighestMode)
        .min_by(|a, b| a.dt_s().total_cmp(&b.dt_s()))
        .cloned()
        // nothing but the modes: the paper's rule
        .or_else(|| paper.clone());
    let dt_accuracy_s = accuracy.as_ref().map_or(f64::INFINITY, TimeScale::dt_s);
    let (dt_s, rule, limit) = match (case.solver.dt_s, case.solver.dt_rule) {
        (Some(dt), _) => (dt, "explicit", None),
        (None, DtRule::Paper) => (dt_paper_s, "paper", paper),
        (None, DtRule::Accuracy) => (dt_accuracy_s, "accuracy", accuracy.clone()),
    };
    TimeStepChoice {
        dt_s,
        rule,
        limit,
        dt_paper_s,
        dt_accuracy_s,
        accuracy_limit: accuracy,
        scales,
        pressed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A single-DOF impact oscillator (one mode, mass m): the contact
    /// duration is the half period pi sqrt(m / K) when K is far stiffer than
    /// the mode, and the mode's own mass is what the contact sees.
    #[test]
    fn single_mode_contact_is_the_half_period_of_the_contact_oscillator() {
        let m: f64 = 0.05; // kg
        let k = 1.0e6; // N/m
        let omega = [2.0 * PI * 30.0];
        let phi = [1.0 / m.sqrt()];
        let (t, m_eff) = contact_duration(&omega, &phi, k).unwrap();
        assert!((m_eff - m).abs() < 1e-15 * m);
        let expect = PI * (m / k).sqrt();
        assert!((t - expect).abs() < 1e-12 * expect, "{t} vs {expect}");
    }

    /// A mode far above the contact frequency acts as a spring in series:
    /// K_eff = 1 / (1/K + phi^2 / omega^2), and adds no mass.
    #[test]
    fn a_stiff_mode_adds_flexibility_not_mass() {
        let (m1, m2): (f64, f64) = (0.05, 0.01);
        let k = 1.0e6;
        let w2 = 2.0 * PI * 50_000.0;
        let omega = [2.0 * PI * 30.0, w2];
        let phi = [1.0 / m1.sqrt(), 1.0 / m2.sqrt()];
        let (t, m_eff) = contact_duration(&omega, &phi, k).unwrap();
        assert!((m_eff - m1).abs() < 1e-15);
        let k_eff = 1.0 / (1.0 / k + 1.0 / (m2 * w2 * w2));
        let expect = PI * (m1 / k_eff).sqrt();
        assert!((t - expect).abs() < 1e-12 * expect);
        // with the mode softer than the contact, both modes are mass
        let omega = [2.0 * PI * 30.0, 2.0 * PI * 100.0];
        let (_, m_eff) = contact_duration(&omega, &phi, k).unwrap();
        let expect = 1.0 / (1.0 / m1 + 1.0 / m2);
        assert!((m_eff - expect).abs() < 1e-12 * expect);
    }

    #[test]
    fn no_stiffness_or_no_motion_gives_no_contact_scale() {
        assert!(contact_duration(&[100.0], &[1.0], 0.0).is_none());
        assert!(contact_duration(&[100.0], &[0.0], 1e6).is_none());
    }

    #[test]
    fn share_frequency_takes_modes_in_frequency_order() {
        let f = [300.0, 30.0, 100.0];
        let w = [0.001, 0.97, 0.029];
        assert_eq!(share_frequency(&f, &w, 0.99), Some(100.0));
        assert_eq!(share_frequency(&f, &w, 0.5), Some(30.0));
        assert_eq!(share_frequency(&f, &w, 0.9995), Some(300.0));
        assert_eq!(share_frequency(&f, &[0.0; 3], 0.99), None);
        // the shares, not the weights: flexibilities of order 1e-6 m/N
        // give the same frequencies
        let w = w.map(|x| 3.0e-6 * x);
        assert_eq!(share_frequency(&f, &w, 0.99), Some(100.0));
        assert_eq!(share_frequency(&f, &w, 0.5), Some(30.0));
        assert_eq!(share_frequency(&f, &w, 0.9995), Some(300.0));
    }

    /// The names of the case file (`solver.dt_rule`) and of the outputs,
    /// and the one-line description of a scale.
    #[test]
    fn rules_and_scales_are_named_as_in_the_case_file_and_the_outputs() {
        assert_eq!(DtRule::Paper.as_str(), "paper");
        assert_eq!(DtRule::Accuracy.as_str(), "accuracy");
        let kinds = [
            (ScaleKind::HighestMode, "highest_mode"),
            (ScaleKind::Contact, "contact"),
            (ScaleKind::Response, "response"),
            (ScaleKind::Forcing, "forcing"),
        ];
        for (kind, name) in kinds {
            assert_eq!(kind.as_str(), name);
        }
        let s = TimeScale {
            kind: ScaleKind::Contact,
            what: "support \"tip\", point contact K".into(),
            time_scale_s: 2.472e-4,
            steps: 10.0,
            support: Some(0),
        };
        assert_eq!(
            s.to_string(),
            "contact time scale 2.4720e-4 s over 10 steps: support \"tip\", point contact K"
        );
        assert!((s.dt_s() - 2.472e-5).abs() <= 1e-20);
    }

    /// No mode at all: nothing moves the DOF.
    #[test]
    fn no_mode_gives_no_contact_scale() {
        assert_eq!(contact_duration(&[], &[], 1.0e6), None);
    }

    // A single free node carrying a hand-made modal basis: bending modes
    // in y at 10, 100 and 1000 Hz and in z at 15, 150 and 1500 Hz (mode
    // 2j is the y mode j, 2j + 1 the z one), each moving only its own
    // direction at the node. The response scale of the accuracy rule is
    // then known by construction from the shares the modes are given.

    const FY: [f64; 3] = [10.0, 100.0, 1000.0];
    const FZ: [f64; 3] = [15.0, 150.0, 1500.0];
    /// Modal damping ratios, different for every mode.
    const ZETA: [f64; 6] = [0.01, 0.02, 0.005, 0.03, 0.015, 0.008];
    /// Flat lift or drag PSD ((N/m)^2/Hz) over all the modes.
    const S0: f64 = 2.0;

    #[allow(clippy::needless_range_loop)]
    fn two_plane_basis(phi_y: [f64; 3], phi_z: [f64; 3]) -> ModalBasis {
        let (iy, iz) = (dof_index(0, Dof::Uy), dof_index(0, Dof::Uz));
        let mut shapes = nalgebra::DMatrix::zeros(crate::tube::DOF_PER_NODE, 6);
        let (mut freq, mut planes) = (Vec::new(), Vec::new());
        for j in 0..3 {
            shapes[(iy, 2 * j)] = phi_y[j];
            shapes[(iz, 2 * j + 1)] = phi_z[j];
            freq.extend([FY[j], FZ[j]]);
            planes.extend([Plane::Y, Plane::Z]);
        }
        ModalBasis {
            omega_rad_per_s: freq.iter().map(|f| 2.0 * PI * f).collect(),
            frequencies_hz: freq,
            planes,
            shapes,
            max_residual: 0.0,
            max_orthonormality_error: 0.0,
        }
    }

    /// Shapes whose static flexibilities phi^2 / omega^2 are `shares` of
    /// 1e-4 m/N (the mass-normalised shape of a mode of modal mass m is
    /// 1/sqrt(m), so phi^2/omega^2 = 1/(m omega^2), its modal flexibility).
    fn phi_for_flexibility(f: [f64; 3], shares: [f64; 3]) -> [f64; 3] {
        [0usize, 1, 2].map(|j| (1.0e-4 * shares[j]).sqrt() * 2.0 * PI * f[j])
    }

    /// Participations g_i that make the single-mode variance estimates
    /// `phi^2 g^2 S(f) pi f / (4 zeta omega^4)` of the modes `shares` of
    /// 1e-8 m^2, with S the smooth spectrum in the paper's flow (falling by
    /// three decades from 10 to 1500 Hz).
    fn g_for_variance(f: [f64; 3], phi: [f64; 3], zeta: [f64; 3], shares: [f64; 3]) -> [f64; 3] {
        let flow = crate::canonical::hwd05_flow();
        [0usize, 1, 2].map(|j| {
            let w = 2.0 * PI * f[j];
            let s = crate::canonical::smooth_spectrum().psd(f[j], &flow);
            (1.0e-8 * shares[j] * 4.0 * zeta[j] * w.powi(4) / (phi[j] * phi[j] * s * PI * f[j])).sqrt()
        })
    }

    fn smooth() -> Option<Spectrum> {
        Some(crate::canonical::smooth_spectrum())
    }

    fn flat() -> Option<Spectrum> {
        Some(Spectrum::FlatBand {
            f_min_hz: 1.0,
            f_max_hz: 1.0e4,
            psd_n2_per_m2_per_hz: S0,
        })
    }

    /// The node with a flat-bar pair, point contact, no friction.
    fn node_case(lift: Option<Spectrum>, drag: Option<Spectrum>) -> Case {
        let mut s = crate::canonical::support(0, crate::canonical::flat_bar_pair(1.0e-4), ContactModel::Point);
        s.friction = Friction::None;
        let mut c = crate::canonical::turbulence_case(crate::canonical::single_node(), vec![s], 1, 1.0, 1);
        c.excitation.source = ForcingSource::Turbulence {
            lift,
            drag,
            static_drag_n_per_m: 0.0,
            max_frequency_hz: None,
        };
        c
    }

    /// The one response scale: its frequency (Hz) and description.
    fn response(scales: &[TimeScale]) -> (f64, String) {
        let r: Vec<_> = scales.iter().filter(|s| s.kind == ScaleKind::Response).collect();
        assert_eq!(r.len(), 1, "{scales:?}");
        assert_eq!(r[0].steps, STEPS_PER_PERIOD);
        (1.0 / r[0].time_scale_s, r[0].what.clone())
    }

    fn close(f: f64, want: f64) -> bool {
        (f - want).abs() <= 1e-9 * want
    }

    /// Static flexibility alone (no spectrum): the response frequency is
    /// the lowest one whose modes carry 99 % of `sum phi^2 / omega^2`, in
    /// the direction that needs the highest. Shares 0.6, 0.385, 0.015 need
    /// the third mode; 0.6, 0.3925, 0.0075 do not. A rigid-body mode (0
    /// Hz, no flexibility to share) changes nothing.
    #[test]
    fn response_scale_carries_99_percent_of_the_static_flexibility() {
        let low = [0.995, 0.004, 0.001];
        let zeta = ZETA.to_vec();
        let none = vec![0.0; 6];
        let case = node_case(None, None);
        for (shares, want) in [([0.6, 0.385, 0.015], FY[2]), ([0.6, 0.3925, 0.0075], FY[1])] {
            let b = two_plane_basis(phi_for_flexibility(FY, shares), phi_for_flexibility(FZ, low));
            let (f, what) = response(&time_scales(&case, &b, &none, &none, &zeta));
            assert!(
                close(f, want) && what.contains("static flexibility in y"),
                "{f} Hz: {what}"
            );
        }
        // the same in z
        let b = two_plane_basis(
            phi_for_flexibility(FY, low),
            phi_for_flexibility(FZ, [0.6, 0.385, 0.015]),
        );
        let (f, what) = response(&time_scales(&case, &b, &none, &none, &zeta));
        assert!(
            close(f, FZ[2]) && what.contains("static flexibility in z"),
            "{f} Hz: {what}"
        );
        // with a rigid-body mode in y (0 Hz, phi = 1) first
        let mut b = two_plane_basis(
            phi_for_flexibility(FY, [0.6, 0.385, 0.015]),
            phi_for_flexibility(FZ, low),
        );
        b.frequencies_hz.insert(0, 0.0);
        b.omega_rad_per_s.insert(0, 0.0);
        b.planes.insert(0, Plane::Y);
        b.shapes = b.shapes.clone().insert_column(0, 0.0);
        b.shapes[(dof_index(0, Dof::Uy), 0)] = 1.0;
        let mut zeta7 = vec![0.01];
        zeta7.extend(ZETA);
        let (f, what) = response(&time_scales(&case, &b, &[0.0; 7], &[0.0; 7], &zeta7));
        assert!(
            close(f, FY[2]) && what.contains("static flexibility in y"),
            "{f} Hz: {what}"
        );
    }

    /// The support-inactive turbulence response: the modes up to the
    /// response frequency carry 99 % of the sum of the single-mode variance
    /// estimates `phi^2 g^2 S(f) pi f / (4 zeta omega^4)`, each mode with its
    /// own damping ratio and the participation of its own plane's forcing
    /// (lift for y, drag for z). The flexibilities are given to the lowest
    /// mode of each direction, so that the variance sets the scale.
    #[test]
    fn response_scale_carries_99_percent_of_the_turbulence_response() {
        let low = [0.995, 0.004, 0.001];
        let (phi_y, phi_z) = (phi_for_flexibility(FY, low), phi_for_flexibility(FZ, low));
        let b = two_plane_basis(phi_y, phi_z);
        let zy = [ZETA[0], ZETA[2], ZETA[4]];
        let zz = [ZETA[1], ZETA[3], ZETA[5]];
        // lift only: y sets the scale
        for (shares, want) in [([0.5, 0.485, 0.015], FY[2]), ([0.5, 0.4925, 0.0075], FY[1])] {
            let gy = g_for_variance(FY, phi_y, zy, shares);
            let g_lift = [gy[0], 0.0, gy[1], 0.0, gy[2], 0.0];
            let g_drag = [0.0, 0.7, 0.0, 0.7, 0.0, 0.7];
            let (f, what) = response(&time_scales(&node_case(smooth(), None), &b, &g_lift, &g_drag, &ZETA));
            assert!(
                close(f, want) && what.contains("turbulence response in y"),
                "{f} Hz: {what}"
            );
        }
        // drag only: z sets the scale
        for (shares, want) in [([0.5, 0.485, 0.015], FZ[2]), ([0.5, 0.4925, 0.0075], FZ[1])] {
            let gz = g_for_variance(FZ, phi_z, zz, shares);
            let g_drag = [0.0, gz[0], 0.0, gz[1], 0.0, gz[2]];
            let g_lift = [0.7, 0.0, 0.7, 0.0, 0.7, 0.0];
            let (f, what) = response(&time_scales(&node_case(None, smooth()), &b, &g_lift, &g_drag, &ZETA));
            assert!(
                close(f, want) && what.contains("turbulence response in z"),
                "{f} Hz: {what}"
            );
        }
        // with an undamped mode (here a z one) the single-mode estimates
        // are not all finite and the rule uses the static flexibility
        // alone: the z modes' 15 Hz
        let gy = g_for_variance(FY, phi_y, zy, [0.5, 0.485, 0.015]);
        let g_lift = [gy[0], 0.0, gy[1], 0.0, gy[2], 0.0];
        let mut zeta = ZETA;
        zeta[3] = 0.0;
        let (f, what) = response(&time_scales(&node_case(smooth(), None), &b, &g_lift, &[0.0; 6], &zeta));
        assert!(
            close(f, FZ[0]) && what.contains("static flexibility in z"),
            "{f} Hz: {what}"
        );
    }

    /// HWD05's rule needs a highest mode with a period: a basis of rigid
    /// modes alone (0 Hz) has none, and its paper step is unbounded.
    #[test]
    fn rigid_modes_alone_have_no_highest_mode_scale() {
        let mut b = two_plane_basis([1.0; 3], [1.0; 3]);
        b.frequencies_hz = vec![0.0; 6];
        b.omega_rad_per_s = vec![0.0; 6];
        let case = node_case(flat(), flat());
        let z = [0.01; 6];
        let scales = time_scales(&case, &b, &[0.5; 6], &[0.5; 6], &z);
        assert!(scales.iter().all(|s| s.kind != ScaleKind::HighestMode), "{scales:?}");
        let c = choose(&case, &b, &[0.5; 6], &[0.5; 6], &z, true);
        assert_eq!(c.dt_paper_s, f64::INFINITY);
        // the contact still has a duration: three rigid modes of phi = 1
        // in y move a mass 1 / (3 phi^2) = 1/3 kg on the point contact
        // K = 1e6 N/m, pi sqrt(m / K)
        let want = PI * (1.0 / 3.0 / 1.0e6f64).sqrt();
        let lim = c.accuracy_limit.expect("a contact scale");
        assert_eq!(lim.kind, ScaleKind::Contact);
        assert!((lim.time_scale_s - want).abs() <= 1e-12 * want, "{lim:?}");
    }

    /// The contact stiffnesses of a finite-width support: the segment
    /// stiffness K_g w always, the concentrated edge spring K only with
    /// HWD05's edge law, the SDFM adherence stiffness K_a with that law.
    #[test]
    fn finite_width_contact_scales_follow_the_edge_law_and_the_friction() {
        let width = 0.02;
        let kg = 2.0e8;
        let mut s = crate::canonical::support(
            0,
            crate::canonical::flat_bar_pair(1.0e-4),
            ContactModel::FiniteWidth {
                width_m: width,
                gap_stiffness_n_per_m2: kg,
                edge_contact: EdgeContact::Distributed,
            },
        );
        assert_eq!(contact_stiffnesses(&s), vec![("segment K_g w".to_string(), kg * width)]);
        s.model = ContactModel::FiniteWidth {
            width_m: width,
            gap_stiffness_n_per_m2: kg,
            edge_contact: EdgeContact::Hwd05,
        };
        s.friction = Friction::SpringDamper {
            mu_static: 0.2,
            mu_dynamic: 0.1,
            stiffness_n_per_m: 5.0e5,
            damping_n_s_per_m: 1.0,
        };
        assert_eq!(
            contact_stiffnesses(&s),
            vec![
                ("segment K_g w".to_string(), kg * width),
                ("edge K_spr".to_string(), 1.0e6),
                ("adherence K_a".to_string(), 5.0e5),
            ]
        );
    }

    /// The forcing scales: an explicit cut-off f over 2.5 steps per period,
    /// and a measured history no coarser than its smallest sample interval.
    #[test]
    fn forcing_scales_of_a_cut_off_and_of_a_history() {
        let b = two_plane_basis([1.0; 3], [1.0; 3]);
        let z = ZETA;
        let mut case = node_case(flat(), None);
        let forcing = |case: &Case| -> Vec<TimeScale> {
            time_scales(case, &b, &[0.5; 6], &[0.0; 6], &z)
                .into_iter()
                .filter(|s| s.kind == ScaleKind::Forcing)
                .collect()
        };
        assert!(forcing(&case).is_empty());
        if let ForcingSource::Turbulence { max_frequency_hz, .. } = &mut case.excitation.source {
            *max_frequency_hz = Some(400.0);
        }
        let f = forcing(&case);
        assert_eq!(f.len(), 1);
        assert!((f[0].dt_s() - 1.0e-3).abs() <= 1e-15, "{f:?}");
        case.excitation.source = ForcingSource::History(crate::case::ForceHistory {
            time_s: vec![0.0, 0.01, 0.015, 0.03],
            fy_n_per_m: vec![0.0; 4],
            fz_n_per_m: vec![0.0; 4],
        });
        let f = forcing(&case);
        assert_eq!(f.len(), 1);
        assert!((f[0].dt_s() - 0.005).abs() <= 1e-15, "{f:?}");
    }
}
