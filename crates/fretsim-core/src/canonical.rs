//! Canonical problems with known answers, shared by tests, examples and
//! benchmarks: the tubes of HWD05 and simple cases built on them.

use crate::case::{
    Bar, Case, ContactModel, Damping, Excitation, FlexuralCount, FlowConditions, ForcingSource, Friction,
    ModeSelection, SolverSettings, Spectrum, Support, SupportGeometry,
};
use crate::tube::{NodeConstraint, Section, Tube};

/// Outer diameter of the HWD05 tube (m).
pub const HWD05_OD_M: f64 = 0.01588;
/// Wall thickness of the HWD05 tube (m).
pub const HWD05_WALL_M: f64 = 0.0008;
/// Young's modulus of the HWD05 tube (Pa).
pub const HWD05_E_PA: f64 = 106e9;
/// Equivalent mass per unit length of the HWD05 tube (kg/m).
pub const HWD05_MASS_KG_PER_M: f64 = 0.32;

/// A uniform tube of the HWD05 section and material, 30 elements, no
/// constraints.
fn hwd05_tube(length_m: f64) -> Tube {
    Tube::uniform(
        length_m,
        30,
        Section::circular_tube(HWD05_OD_M, HWD05_WALL_M),
        HWD05_E_PA,
        HWD05_MASS_KG_PER_M,
    )
}

/// The HWD05 cantilever (Sect. 3.1): 0.617 m, 30 elements, clamped at x = 0.
pub fn hwd05_cantilever() -> Tube {
    let mut t = hwd05_tube(0.617);
    t.constraints[0] = NodeConstraint::CLAMPED;
    t
}

/// Support node of the HWD05 cantilever: the 30th node counted from 1,
/// 0.0206 m from the tip (index 29).
pub const HWD05_CANTILEVER_SUPPORT_NODE: usize = 29;

/// The HWD05 two-span tube (Sect. 3.2): 1.19 m, 30 elements, clamped at both
/// ends; mid span is node 15.
pub fn hwd05_two_span() -> Tube {
    let mut t = hwd05_tube(1.19);
    t.constraints[0] = NodeConstraint::CLAMPED;
    t.constraints[30] = NodeConstraint::CLAMPED;
    t
}

/// A single free node with unit properties and no diameter: the carrier of
/// point-contact tests on hand-built modal systems (a rubbing mass, a
/// bouncing oscillator), where only the node and its contact matter.
pub fn single_node() -> Tube {
    Tube {
        node_x_m: vec![0.0],
        section: Section {
            outer_diameter_m: 0.0,
            area_m2: 1.0,
            second_moment_m4: 1.0,
            torsion_constant_m4: 1.0,
        },
        youngs_modulus_pa: 1.0,
        poisson_ratio: 0.3,
        mass_per_length_kg_per_m: 1.0,
        torsional_inertia_kg_m: 1.0,
        constraints: vec![NodeConstraint::FREE],
    }
}

/// The paper's air flow: 1.18 kg/m^3 at 8 m/s on the tube diameter.
pub fn hwd05_flow() -> FlowConditions {
    FlowConditions {
        density_kg_per_m3: 1.18,
        velocity_m_per_s: 8.0,
        diameter_m: HWD05_OD_M,
    }
}

/// The default smooth turbulence spectrum of the physics notes.
pub fn smooth_spectrum() -> Spectrum {
    Spectrum::Smooth {
        phi0: 1.5e-3,
        reduced_cutoff: 0.1,
        beta: 2.7,
    }
}

/// HWD05's static drag with `Cd = 1` in its air flow, `0.5 rho U^2 D`
/// (N/m).
pub fn hwd05_static_drag_n_per_m() -> f64 {
    let f = hwd05_flow();
    0.5 * f.density_kg_per_m3 * f.velocity_m_per_s.powi(2) * f.diameter_m
}

/// Deflection of a cantilever of length `l` clamped at x = 0 under a
/// uniform line load `q` (N/m), at `x`: `q x^2 (6 l^2 - 4 l x + x^2) / (24
/// E I)`; at the tip `q l^4 / (8 E I)`.
pub fn cantilever_deflection(q: f64, x: f64, l: f64, ei: f64) -> f64 {
    q * x * x * (6.0 * l * l - 4.0 * l * x + x * x) / (24.0 * ei)
}

/// Bars with outward normals at `angles_deg` (deg from +y toward +z), each
/// with the given clearance.
pub fn bars_at_deg(angles_deg: &[f64], clearance_m: f64) -> SupportGeometry {
    SupportGeometry::Bars(
        angles_deg
            .iter()
            .map(|a| Bar {
                normal_angle_rad: a.to_radians(),
                clearance_m,
            })
            .collect(),
    )
}

/// HWD05's rhomboid lattice of four bars, normals at 30, 150, 210 and 330
/// deg from +y toward +z, each with the given clearance.
pub fn rhomboid_lattice(clearance_m: f64) -> SupportGeometry {
    bars_at_deg(&[30.0, 150.0, 210.0, 330.0], clearance_m)
}

/// A flat-bar pair (normals +y and -y) with the given clearance.
pub fn flat_bar_pair(clearance_m: f64) -> SupportGeometry {
    SupportGeometry::Bars(vec![
        Bar {
            normal_angle_rad: 0.0,
            clearance_m,
        },
        Bar {
            normal_angle_rad: std::f64::consts::PI,
            clearance_m,
        },
    ])
}

/// A single-point stop on the [`single_node`] carrier: one bar with outward
/// normal +y at `clearance_m`, contact stiffness `stiffness_n_per_m`,
/// Hunt-Crossley coefficient `alpha_s_per_m` and `friction`; its six contact
/// DOFs are ux, uy, uz, rx, sy, sz of the node.
pub fn single_node_stop(
    clearance_m: f64,
    stiffness_n_per_m: f64,
    alpha_s_per_m: f64,
    friction: Friction,
) -> crate::contact::SupportContact {
    let geometry = SupportGeometry::Bars(vec![Bar {
        normal_angle_rad: 0.0,
        clearance_m,
    }]);
    let stop = Support {
        name: "stop".into(),
        contact_stiffness_n_per_m: stiffness_n_per_m,
        damping_alpha_s_per_m: alpha_s_per_m,
        friction,
        ..support(0, geometry, ContactModel::Point)
    };
    crate::contact::SupportContact::new(&single_node(), &stop)
}

/// The modal system of a unit mass free in y and z, for
/// [`single_node_stop`]: two rigid-body modes (no stiffness, no damping),
/// mode 0 moving `uy` (the stop's normal), mode 1 `uz` (along the stop),
/// and the two load scalars the modal forces. The rubbing-mass problems
/// (Antunes et al.; HWD05 Sect. 2.1) run on it.
pub fn rigid_mass_on_a_stop() -> crate::integrator::ModalSystem {
    // contact DOFs ux, uy, uz, rx, sy, sz; two modes per DOF row
    let mut shapes = vec![0.0; 12];
    shapes[2] = 1.0; // uy, mode 0
    shapes[2 * 2 + 1] = 1.0; // uz, mode 1
    crate::integrator::ModalSystem {
        omega: vec![0.0, 0.0],
        zeta: vec![0.0, 0.0],
        contact_shapes: shapes,
        n_contact_dofs: 6,
        load_patterns: vec![vec![1.0, 0.0], vec![0.0, 1.0]],
    }
}

/// A support at `node` with the given geometry and model, K = 1e6 N/m, no
/// impact damping, velocity-limited friction mu = 0.1, V0 = 1 mm/s.
pub fn support(node: usize, geometry: SupportGeometry, model: ContactModel) -> Support {
    Support {
        name: "support".into(),
        node,
        geometry,
        clearance_over_d_rsi: Vec::new(),
        model,
        contact_stiffness_n_per_m: 1e6,
        damping_alpha_s_per_m: 0.0,
        friction: Friction::VelocityLimited {
            mu: 0.1,
            v0_m_per_s: 1e-3,
        },
    }
}

/// A case on `tube` with smooth-spectrum lift and drag over the whole tube
/// in the paper's air flow, `per_plane` flexural modes per plane, 1 %
/// damping.
pub fn turbulence_case(tube: Tube, supports: Vec<Support>, per_plane: usize, duration_s: f64, seed: u64) -> Case {
    let l = tube.length_m();
    Case {
        name: "canonical".into(),
        modes: ModeSelection {
            flexural: FlexuralCount::PerPlane(per_plane),
            axial: 0,
            torsion: 0,
        },
        damping: Damping::Uniform(0.01),
        supports,
        excitation: Excitation {
            flow: hwd05_flow(),
            span_m: (tube.node_x_m[0], tube.node_x_m[0] + l),
            source: ForcingSource::Turbulence {
                lift: Some(smooth_spectrum()),
                drag: Some(smooth_spectrum()),
                static_drag_n_per_m: 0.0,
                max_frequency_hz: None,
            },
        },
        solver: SolverSettings {
            duration_s,
            transient_s: 0.1 * duration_s,
            dt_s: None,
            dt_rule: crate::timestep::DtRule::Paper,
            tolerance: 1e-6,
            max_iterations: 50,
            output_stride: 0,
            psd_peak_band_hz: None,
            impact_max_duration_s: None,
            initial_state: crate::case::InitialState::Static,
        },
        seed,
        tube,
    }
}
