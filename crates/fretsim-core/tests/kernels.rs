//! The modal kernels run with AVX where the processor has it and on plain
//! arrays elsewhere; both must give the same numbers, so that a case and
//! seed give identical results on any machine. Whole runs of both models
//! are compared bit for bit.

use fretsim_core::canonical;
use fretsim_core::case::{Bar, ContactModel, EdgeContact, Friction, SupportGeometry};
use fretsim_core::integrator::set_portable_kernels;
use fretsim_core::simulation::{self, NoObserver, RunOptions};

#[test]
fn portable_and_avx_kernels_give_identical_runs() {
    let node = canonical::HWD05_CANTILEVER_SUPPORT_NODE;
    let lattice = SupportGeometry::Bars(
        [30.0f64, 150.0, 210.0, 330.0]
            .iter()
            .map(|a| Bar {
                normal_angle_rad: a.to_radians(),
                clearance_m: 2e-6,
            })
            .collect(),
    );
    let models = [
        ContactModel::Point,
        ContactModel::FiniteWidth {
            width_m: 0.015,
            gap_stiffness_n_per_m2: 2e8,
            edge_contact: EdgeContact::default(),
        },
    ];
    for model in models {
        let mut sup = canonical::support(node, lattice.clone(), model);
        sup.friction = Friction::ForceBalance {
            mu_static: 0.1,
            mu_dynamic: 0.1,
            v0_m_per_s: 1e-4,
        };
        let case = canonical::turbulence_case(canonical::hwd05_cantilever(), vec![sup], 12, 0.5, 3);
        let run = |portable: bool| {
            set_portable_kernels(portable);
            let r = simulation::run(&case, RunOptions::default(), &mut NoObserver).unwrap();
            set_portable_kernels(false);
            r
        };
        let (a, b) = (run(false), run(true));
        let s = &a.supports[0];
        eprintln!(
            "{model:?}: F_rms {:.6e} N, contact ratio {:.4}, d_rsi {:.4e} m",
            s.total.rms_impact_force_n, s.total.contact_ratio, s.d_rsi_m
        );
        assert!(s.total.contact_ratio > 0.0, "the case must impact");
        assert_eq!(a.supports[0].total, b.supports[0].total);
        assert_eq!(a.supports[0].by_type, b.supports[0].by_type);
        assert_eq!(a.supports[0].d_rsi_m, b.supports[0].d_rsi_m);
        assert_eq!(a.energy.input_power_w, b.energy.input_power_w);
        assert_eq!(a.energy.dissipated_power_w, b.energy.dissipated_power_w);
    }
}
