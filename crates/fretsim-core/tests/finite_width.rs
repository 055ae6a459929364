//! The finite-width (edge + segment) support model on the HWD05 tubes:
//! limits, the trends HWD05 reports, and friction work. Short records
//! (12 modes per plane, 1.5 s), so the tolerances are those of the trends,
//! not of converged statistics.

use fretsim_core::canonical;
use fretsim_core::case::{Case, ContactModel, EdgeContact, ForcingSource, Friction, SupportGeometry};
use fretsim_core::simulation::{self, NoObserver, RunOptions, SimulationResult};

const KG: f64 = 2e8;

fn cantilever(model: ContactModel, clearance_ratio: f64, duration_s: f64, seed: u64) -> Case {
    let node = canonical::HWD05_CANTILEVER_SUPPORT_NODE;
    let mut sup = canonical::support(node, canonical::flat_bar_pair(0.0), model);
    sup.friction = Friction::ForceBalance {
        mu_static: 0.1,
        mu_dynamic: 0.1,
        v0_m_per_s: 1e-4,
    };
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![sup], 12, duration_s, seed);
    case.solver.transient_s = 0.3;
    set_clearance_ratio(&mut case, clearance_ratio);
    case
}

/// Give every bar's clearance as `ratio` times d_rsi of the support; the
/// run resolves it to metres. These tests follow the trends HWD05 reports
/// against its dimensionless clearance, so they mean the paper's d_rsi: the
/// r.m.s. resultant support displacement of the linear support-inactive
/// run with the mean included. Without static drag (the flat-bar pair
/// normal to the lift) the mean is that of a zero-mean response over a
/// finite record, and d_rsi exceeds its fluctuating value by 3e-6 to
/// 3.4e-5 relative (seeds 11-14); in the paper's lattice the static drag
/// deflects the tube about 9 times its dynamic response, and d_rsi is 8.8
/// to 11.4 times the fluctuating value.
fn set_clearance_ratio(case: &mut Case, ratio: f64) {
    let n = case.supports[0].geometry.clearance_m().len();
    case.supports[0].clearance_over_d_rsi = vec![Some(ratio); n];
}

fn width(w: f64, kg: f64) -> ContactModel {
    ContactModel::FiniteWidth {
        width_m: w,
        gap_stiffness_n_per_m2: kg,
        edge_contact: EdgeContact::default(),
    }
}

fn run(case: &Case) -> SimulationResult {
    simulation::run(case, RunOptions::default(), &mut NoObserver).unwrap()
}

fn frms(r: &SimulationResult, t: &str) -> f64 {
    r.supports[0].by_type[t].rms_impact_force_n
}

#[test]
fn narrow_support_approaches_the_single_point_model() {
    let d = canonical::HWD05_OD_M;
    // the limit holds for the same total stiffness, K_g w = K; the two
    // models are nearly the same system, but the impacting response is
    // chaotic and scatters by about 10 % between short records, so the
    // comparison is of sums over two seeds of 3 s
    //
    // Each seed is also compared alone: the two runs see the same forcing
    // but, the response being chaotic, drift apart into two samples of the
    // same statistics, whose sampling spread on one record is 3-8 % (the
    // physics notes' ensembles): within 10 % per seed (measured -4.0 % and
    // +3.8 %), so that errors of opposite sign cannot cancel in the sum.
    let w = 0.05 * d;
    let (mut fp, mut fw) = (0.0, 0.0);
    for seed in [11, 12] {
        let point = run(&cantilever(ContactModel::Point, 0.1, 3.0, seed));
        let narrow = run(&cantilever(width(w, 1e6 / w), 0.1, 3.0, seed));
        let (p, n) = (
            point.supports[0].total.rms_impact_force_n,
            narrow.supports[0].total.rms_impact_force_n,
        );
        eprintln!("seed {seed}: w/D = 0.05: F_rms {n:.4e} N vs point {p:.4e} N");
        assert!(
            p > 0.0 && (n - p).abs() < 0.10 * p,
            "seed {seed}: finite width {n} vs point {p}"
        );
        fp += p;
        fw += n;
    }
    let rel = (fw - fp).abs() / fp;
    eprintln!("w/D = 0.05 over two seeds: {:.1} %", rel * 100.0);
    assert!(fp > 0.0 && rel < 0.10, "finite width {fw} vs point {fp}");
}

/// The paper's set-up of the cantilever: a rhomboid lattice (bar normals
/// at 30, 150, 210 and 330 degrees) with the static drag of Cd = 1
/// pressing the tube onto the two downstream bars, C/d_rsi = 0.2, 1.5 s.
/// At this clearance, above the segment-to-edge switch of HWD05 Fig. 8,
/// the finite-width support holds the tube at its edge all the time
/// (contact ratio 1, no segment contact).
fn paper_lattice(model: ContactModel, seed: u64) -> Case {
    let node = canonical::HWD05_CANTILEVER_SUPPORT_NODE;
    let mut sup = canonical::support(node, canonical::rhomboid_lattice(0.0), model);
    sup.friction = Friction::ForceBalance {
        mu_static: 0.1,
        mu_dynamic: 0.1,
        v0_m_per_s: 1e-4,
    };
    let mut case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![sup], 12, 1.5, seed);
    case.solver.transient_s = 0.3;
    if let ForcingSource::Turbulence {
        static_drag_n_per_m, ..
    } = &mut case.excitation.source
    {
        *static_drag_n_per_m = canonical::hwd05_static_drag_n_per_m();
    }
    set_clearance_ratio(&mut case, 0.2);
    case
}

#[test]
fn segment_plus_edge_force_is_close_to_the_single_point_force() {
    // flat-bar pair normal to the lift, no static drag, C/d_rsi = 0.2: the
    // tube impacts both bars and edge contact occurs. The impacting response
    // scatters by 10-20 % between seeds of short records, so the comparison
    // is of the mean over four seeds of 3 s (per seed the finite-width
    // force is -10 to +28 % of the point one, +7.2 % on average with the
    // paper's edge law, -3 to +23 %, +6.8 % with the distributed law; a
    // relative change of the clearances by 3e-5 moved these means from
    // +10 % and +15.4 %). In the paper's lattice with static drag (see
    // `paper_lattice`) the tube rests on the downstream bars at the support
    // edge, and the two models agree within 1 % (0.8 to 0.9 % over seeds
    // 11-14).
    //
    // With the paper's edge law (edge spring K = 1e6 N/m, as the point
    // model's) the mean is within 15 %. The default distributed law has no
    // edge spring: at the edge the gap stiffness over the penetrating part
    // of the extent acts instead, stiffer than the edge spring as soon as
    // the penetrating length exceeds K / K_g = 5 mm: within 20 %.
    for (law, bound) in [(EdgeContact::Hwd05, 0.15), (EdgeContact::Distributed, 0.20)] {
        segment_plus_edge_against_point(law, bound);
    }
}

fn segment_plus_edge_against_point(law: EdgeContact, bound: f64) {
    let (mut sp, mut sw, mut se) = (0.0, 0.0, 0.0);
    for seed in [11, 12, 13, 14] {
        let point = run(&cantilever(ContactModel::Point, 0.2, 3.0, seed));
        let model = ContactModel::FiniteWidth {
            width_m: 0.015,
            gap_stiffness_n_per_m2: KG,
            edge_contact: law,
        };
        let wide = run(&cantilever(model, 0.2, 3.0, seed));
        let fp = point.supports[0].total.rms_impact_force_n;
        let fw = wide.supports[0].total.rms_impact_force_n;
        eprintln!(
            "seed {seed}: w = 15 mm: segment {:.4e} N, edge {:.4e} N, total {fw:.4e} N; point {fp:.4e} N (ratio {:.3})",
            frms(&wide, "segment"),
            frms(&wide, "edge"),
            fw / fp
        );
        // the support force is the sum of the segment and edge forces at
        // every step, both >= 0: its mean square lies between the sum of
        // theirs and the square of the sum of their r.m.s. values
        let (fs, fe) = (frms(&wide, "segment"), frms(&wide, "edge"));
        assert!(
            fw * fw >= (fs * fs + fe * fe) * (1.0 - 1e-12) && fw <= (fs + fe) * (1.0 + 1e-12),
            "seed {seed}: total {fw} N is not the sum of segment {fs} N and edge {fe} N"
        );
        // at C/d_rsi = 0.2 edge contact is near its peak (HWD05 Figs. 7b,
        // 8b) and the two components are of the same order: the edge force
        // is a tenth to a half of the total r.m.s. (measured 0.25-0.30 with
        // the paper's law, 0.17-0.19 with the distributed one)
        assert!(
            (0.1..0.5).contains(&(fe / fw)),
            "seed {seed}: edge force {fe} N of a total {fw} N"
        );
        sp += fp;
        sw += fw;
        se += fe;
    }
    let rel = (sw - sp).abs() / sp;
    eprintln!("{law:?}: mean over seeds: finite width / point = {:.3}", sw / sp);
    assert!(se > 0.0, "edge contact expected at C/d_rsi = 0.2");
    assert!(
        rel < bound,
        "{law:?}: finite width {sw} vs point {sp} (sums over seeds)"
    );
}

#[test]
fn zero_clearance_gives_segment_contact_only() {
    let r = run(&cantilever(width(0.015, KG), 0.0, 1.5, 11));
    let s = &r.supports[0];
    let (seg, edge) = (&s.by_type["segment"], &s.by_type["edge"]);
    eprintln!(
        "C = 0: segment ratio {:.4}, edge ratio {:.2e}, edge F_rms {:.3e} N, segment F_rms {:.3e} N",
        seg.contact_ratio, edge.contact_ratio, edge.rms_impact_force_n, seg.rms_impact_force_n
    );
    assert!(seg.contact_ratio > 0.99, "segment contact ratio {}", seg.contact_ratio);
    assert!(edge.contact_ratio < 1e-3, "edge contact ratio {}", edge.contact_ratio);
    assert!(edge.rms_impact_force_n < 0.01 * seg.rms_impact_force_n);
}

#[test]
fn gap_stiffness_has_a_weak_effect_on_the_impact_force() {
    // the paper's set-up with the edge spring at its default; HWD05 report
    // +3.7 % for K_g 1e8 -> 5e8 N/m^2 (measured here: +0.16 to +0.20 % over
    // seeds 11-14: the tube rests on the support edge, and the r.m.s. force
    // is the static reaction to the drag, its mean within 1e-4, which
    // depends on the stiffness only through the support's compliance in
    // series with the tube's). A flat-bar pair without static drag is an
    // impact-dominated regime where the r.m.s. force grows with stiffness
    // (+2 to +30 % between seeds there).
    //
    // The sign and a band: a stiffer support raises the force (a model
    // that ignored K_g gives exactly 0), by less than the "few per cent"
    // of HWD05, bounded here at 10 %.
    for seed in [11, 12] {
        let f = |kg: f64| {
            run(&paper_lattice(width(0.015, kg), seed)).supports[0]
                .total
                .rms_impact_force_n
        };
        let (a, b) = (f(1e8), f(5e8));
        let rel = (b - a) / a;
        eprintln!(
            "seed {seed}: K_g 1e8 -> 5e8 N/m^2: F_rms {a:.4e} -> {b:.4e} N ({:+.2} %)",
            rel * 100.0
        );
        assert!(a > 0.0 && rel > 0.0 && rel < 0.10, "seed {seed}: {a} -> {b}");
    }
}

#[test]
fn two_span_tube_shows_segment_contact_only() {
    let mut sup = canonical::support(15, canonical::flat_bar_pair(0.0), width(0.015, KG));
    sup.friction = Friction::ForceBalance {
        mu_static: 0.1,
        mu_dynamic: 0.1,
        v0_m_per_s: 1e-4,
    };
    let mut case = canonical::turbulence_case(canonical::hwd05_two_span(), vec![sup], 12, 1.5, 5);
    case.solver.transient_s = 0.3;
    set_clearance_ratio(&mut case, 0.2);
    let r = run(&case);
    let s = &r.supports[0];
    eprintln!(
        "two-span: segment ratio {:.4} F_rms {:.3e} N; edge ratio {:.2e} F_rms {:.3e} N",
        s.by_type["segment"].contact_ratio,
        s.by_type["segment"].rms_impact_force_n,
        s.by_type["edge"].contact_ratio,
        s.by_type["edge"].rms_impact_force_n
    );
    assert!(s.by_type["segment"].contact_ratio > 0.01);
    assert!(s.by_type["edge"].rms_impact_force_n < 0.01 * s.by_type["segment"].rms_impact_force_n);
}

#[test]
fn mirrored_supports_on_the_symmetric_two_span_tube_see_the_same_response() {
    // three finite-width supports (18 contact shape rows per bending plane,
    // the integrator's wide-band path) with axial and torsion modes on the
    // clamped-clamped tube: under uniform forcing the response is symmetric
    // about mid span, so the supports at nodes 8 and 22 must agree; and one
    // or two threads give the same numbers
    let sup = |node: usize, name: &str| {
        let mut s = canonical::support(node, canonical::flat_bar_pair(6e-7), width(0.015, KG));
        s.name = name.into();
        s.friction = Friction::ForceBalance {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            v0_m_per_s: 1e-4,
        };
        s
    };
    let supports = vec![sup(8, "left"), sup(15, "mid"), sup(22, "right")];
    let mut case = canonical::turbulence_case(canonical::hwd05_two_span(), supports, 12, 1.0, 1);
    case.modes.axial = 2;
    case.modes.torsion = 2;
    case.solver.transient_s = 0.2;
    let one = run(&case);
    let two = simulation::run(
        &case,
        RunOptions {
            threads: 2,
            ..Default::default()
        },
        &mut NoObserver,
    )
    .unwrap();
    let (l, r) = (&one.supports[0].total, &one.supports[2].total);
    eprintln!(
        "left F_rms {:.6e} N ratio {:.4}; right F_rms {:.6e} N ratio {:.4}; mid ratio {:.4}; residual {:.1e}",
        l.rms_impact_force_n,
        l.contact_ratio,
        r.rms_impact_force_n,
        r.contact_ratio,
        one.supports[1].total.contact_ratio,
        one.energy.relative_residual
    );
    assert!(l.contact_ratio > 0.0 && one.supports[1].total.contact_ratio > 0.0);
    let rel = (l.rms_impact_force_n - r.rms_impact_force_n).abs() / l.rms_impact_force_n;
    assert!(rel < 1e-6, "left {l:?} vs right {r:?}");
    assert_eq!(l.contact_ratio, r.contact_ratio);
    assert!(one.energy.relative_residual < 1e-9);
    for (a, b) in one.supports.iter().zip(&two.supports) {
        assert_eq!(a.total, b.total, "{}: threads change the numbers", a.name);
        assert_eq!(a.d_rsi_m, b.d_rsi_m);
    }
}

#[test]
fn friction_power_equals_mu_times_normal_work_rate_while_sliding() {
    // velocity-limited friction with a tiny V0: the friction force is
    // mu Fn against the sliding velocity at every sliding instant
    let mut case = cantilever(width(0.015, KG), 0.2, 1.5, 11);
    case.supports[0].friction = Friction::VelocityLimited {
        mu: 0.1,
        v0_m_per_s: 1e-8,
    };
    let r = run(&case);
    for t in ["segment", "edge"] {
        let s = &r.supports[0].by_type[t];
        let rel = (s.friction_power_w - 0.1 * s.normal_work_rate_w).abs() / (0.1 * s.normal_work_rate_w);
        eprintln!(
            "{t}: friction power {:.6e} W, mu W_N {:.6e} W",
            s.friction_power_w,
            0.1 * s.normal_work_rate_w
        );
        assert!(s.normal_work_rate_w > 0.0);
        assert!(rel < 1e-3, "{t}: relative difference {rel:e}");
    }
    // both sides above come from the same contact outputs; an independent
    // book is the integrator's: the work of the contact forces on the modal
    // coordinates less the change of the contact springs' energy. With no
    // impact damping and the conservative distributed law, the contact
    // dissipates by friction only. The books differ by the trapezoidal
    // error of the segment force's work (nonlinear in the displacement as
    // the contact length changes) and by the steps an impact starts or ends
    // within (measured 0.16 %): within 1 %.
    let total = &r.supports[0].total;
    let diss = r.energy.contact_dissipated_power_w;
    let rel = (total.friction_power_w - diss).abs() / diss;
    eprintln!(
        "friction power {:.6e} W, contact dissipation of the energy balance {diss:.6e} W ({:.2} %)",
        total.friction_power_w,
        rel * 100.0
    );
    assert!(
        rel < 0.01,
        "friction power {} vs contact dissipation {diss}",
        total.friction_power_w
    );
}

/// First response peak with zero clearance and a stiff support: clamped-like
/// for a wide support, pinned-like for a narrow one.
#[test]
fn rigid_support_limits_clamped_and_pinned() {
    let peak = |w: f64| {
        let mut case = cantilever(width(w, 2e11), 0.0, 1.5, 11);
        case.supports[0].friction = Friction::None;
        case.supports[0].contact_stiffness_n_per_m = 1e9;
        case.solver.dt_s = Some(2e-6);
        let r = run(&case);
        r.supports[0].psd_peak_hz.unwrap()
    };
    let wide = peak(0.010);
    let narrow = peak(0.0003);
    // a wide support clamps the tube over its width: the free span ends at
    // the support edge, 5 mm short of the node, so the clamped-at-node
    // 189.4 Hz is approached from above, (L / (L - w/2))^2 = 1.017
    eprintln!(
        "zero clearance: first peak {wide:.1} Hz (w = 10 mm, clamped 189.4), {narrow:.1} Hz (w = 0.3 mm, pinned 130.5)"
    );
    assert!((wide - 189.4).abs() / 189.4 < 0.04, "wide support peak {wide} Hz");
    assert!((narrow - 130.5).abs() / 130.5 < 0.02, "narrow support peak {narrow} Hz");
}

/// Per-bar statistics: each bar's normal work rate, mean force and friction
/// power, by contact type and in total, add up to the support's; the bars
/// record their own normal angle and clearance.
#[test]
fn bar_work_rates_add_up_to_the_support() {
    let mut point_lattice = paper_lattice(ContactModel::Point, 12);
    point_lattice.solver.duration_s = 1.0;
    let mut pair = cantilever(width(0.015, KG), 0.2, 1.0, 11);
    pair.solver.duration_s = 1.0;
    for (label, case, n_bars) in [
        ("flat-bar pair, finite width", pair, 2),
        ("lattice, point", point_lattice, 4),
    ] {
        let r = run(&case);
        let s = &r.supports[0];
        assert_eq!(s.bars.len(), n_bars, "{label}");
        let sum = |get: &dyn Fn(&fretsim_core::stats::TypeStats) -> f64, ty: Option<&str>| -> (f64, f64) {
            let pick = |t: &fretsim_core::stats::TypeStats, by: &std::collections::BTreeMap<String, _>| match ty {
                None => get(t),
                Some(k) => get(&by[k]),
            };
            let bars: f64 = s.bars.iter().map(|b| pick(&b.total, &b.by_type)).sum();
            (bars, pick(&s.total, &s.by_type))
        };
        let mut types: Vec<Option<&str>> = vec![None];
        types.extend(s.by_type.keys().map(|k| Some(k.as_str())));
        let mut impacted = 0;
        for ty in types {
            for (name, get) in [
                (
                    "normal_work_rate_W",
                    &(|t: &fretsim_core::stats::TypeStats| t.normal_work_rate_w) as &dyn Fn(&_) -> f64,
                ),
                ("mean_impact_force_N", &|t: &fretsim_core::stats::TypeStats| {
                    t.mean_impact_force_n
                }),
                ("friction_power_W", &|t: &fretsim_core::stats::TypeStats| {
                    t.friction_power_w
                }),
            ] {
                let (bars, support) = sum(get, ty);
                eprintln!("{label} {ty:?} {name}: bars {bars:.6e}, support {support:.6e}");
                assert!(
                    (bars - support).abs() <= 1e-12 * support.abs().max(1e-300),
                    "{label} {ty:?} {name}: {bars} vs {support}"
                );
            }
        }
        for (k, b) in s.bars.iter().enumerate() {
            assert_eq!(b.bar, k);
            let SupportGeometry::Bars(bars) = &case.supports[0].geometry else {
                unreachable!()
            };
            let angle = b.normal_angle_deg.unwrap();
            assert!((angle - bars[k].normal_angle_rad.to_degrees()).abs() < 1e-9);
            // the degrees of the case as written (30, 150, 210, 330; 0, 180)
            assert_eq!(angle, angle.round(), "{angle}");
            // the resolved clearance: every bar at 0.2 d_rsi
            assert!((b.clearance_over_d_rsi - 0.2).abs() < 1e-12, "{b:?}");
            assert!(b.total.contact_ratio <= s.total.contact_ratio);
            assert!(b.total.max_impact_force_n <= s.total.max_impact_force_n);
            impacted += usize::from(b.total.normal_work_rate_w > 0.0);
        }
        assert!(impacted >= 2, "{label}: only {impacted} bars do work");
    }
}
