//! The tube: a straight beam along the global x axis.
//!
//! Degree-of-freedom layout, six per node, in this order ([`Dof`]):
//! `ux` axial displacement, `uy` and `uz` lateral displacements (m), `rx`
//! torsion rotation (rad), `sy = d uy/dx` and `sz = d uz/dx` bending slopes
//! (rad, small). Using the slopes rather than right-hand rotations lets the
//! same Hermite shape functions serve both bending planes without sign
//! changes; a bending moment conjugate to `sy` is `dU/dsy`.
//!
//! Global DOF index of node `n`, component `d`: `6 n + d as usize`.

/// Number of degrees of freedom per node.
pub const DOF_PER_NODE: usize = 6;

/// One nodal degree of freedom (see the module docs for the layout).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dof {
    /// Axial displacement along x (m).
    Ux = 0,
    /// Lateral displacement along y, the lift direction (m).
    Uy = 1,
    /// Lateral displacement along z, the drag direction (m).
    Uz = 2,
    /// Torsion rotation about x (rad).
    Rx = 3,
    /// Bending slope duy/dx (rad).
    Sy = 4,
    /// Bending slope duz/dx (rad).
    Sz = 5,
}

impl Dof {
    /// All six, in layout order.
    pub const ALL: [Dof; 6] = [Dof::Ux, Dof::Uy, Dof::Uz, Dof::Rx, Dof::Sy, Dof::Sz];
}

/// Global index of a nodal DOF.
#[inline]
pub fn dof_index(node: usize, dof: Dof) -> usize {
    DOF_PER_NODE * node + dof as usize
}

/// Cross-section properties.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Outer diameter D (m): contact geometry and flow normalisation.
    pub outer_diameter_m: f64,
    /// Metal area A (m^2), for the axial stiffness E A.
    pub area_m2: f64,
    /// Second moment of area I (m^4), same in both bending planes.
    pub second_moment_m4: f64,
    /// Torsion constant J (m^4); 2 I for a circular tube.
    pub torsion_constant_m4: f64,
}

impl Section {
    /// Circular tube from outer diameter and wall thickness.
    pub fn circular_tube(outer_diameter_m: f64, wall_m: f64) -> Self {
        let ro = 0.5 * outer_diameter_m;
        let ri = ro - wall_m;
        let area = std::f64::consts::PI * (ro * ro - ri * ri);
        let i = std::f64::consts::PI / 4.0 * (ro.powi(4) - ri.powi(4));
        Section {
            outer_diameter_m,
            area_m2: area,
            second_moment_m4: i,
            torsion_constant_m4: 2.0 * i,
        }
    }
}

/// Boundary condition of one node: which of its six DOFs are fixed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NodeConstraint {
    /// `fixed[d]` is true when DOF `d` (layout order) is held at zero.
    pub fixed: [bool; DOF_PER_NODE],
}

impl NodeConstraint {
    /// All six DOFs fixed.
    pub const CLAMPED: NodeConstraint = NodeConstraint { fixed: [true; 6] };
    /// Translations and torsion fixed, bending slopes free.
    pub const PINNED: NodeConstraint = NodeConstraint {
        fixed: [true, true, true, true, false, false],
    };
    /// Nothing fixed.
    pub const FREE: NodeConstraint = NodeConstraint { fixed: [false; 6] };
    /// Union of two constraints.
    pub fn union(self, other: NodeConstraint) -> NodeConstraint {
        let mut fixed = self.fixed;
        for (f, o) in fixed.iter_mut().zip(other.fixed) {
            *f |= o;
        }
        NodeConstraint { fixed }
    }
}

/// The tube model: nodes along x, one section and material, constraints.
#[derive(Debug, Clone, PartialEq)]
pub struct Tube {
    /// Node positions along the axis (m), strictly increasing, first at 0 or
    /// any origin.
    pub node_x_m: Vec<f64>,
    /// Section properties.
    pub section: Section,
    /// Young's modulus E (Pa).
    pub youngs_modulus_pa: f64,
    /// Poisson ratio (for the shear modulus G = E / (2 (1 + nu)) in torsion).
    pub poisson_ratio: f64,
    /// Equivalent mass per unit length m (kg/m): tube + internal fluid +
    /// hydrodynamic added mass. Used for translation in all three directions.
    pub mass_per_length_kg_per_m: f64,
    /// Mass polar moment of inertia per unit length (kg m), for torsion.
    pub torsional_inertia_kg_m: f64,
    /// One constraint per node (same length as `node_x_m`).
    pub constraints: Vec<NodeConstraint>,
}

impl Tube {
    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.node_x_m.len()
    }
    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.node_x_m.len().saturating_sub(1)
    }
    /// Total number of DOFs (constrained ones included).
    pub fn n_dofs(&self) -> usize {
        DOF_PER_NODE * self.n_nodes()
    }
    /// Tube length (m).
    pub fn length_m(&self) -> f64 {
        self.node_x_m.last().copied().unwrap_or(0.0) - self.node_x_m.first().copied().unwrap_or(0.0)
    }
    /// Outer radius (m).
    pub fn outer_radius_m(&self) -> f64 {
        0.5 * self.section.outer_diameter_m
    }
    /// Uniformly meshed tube of `n_elements` equal elements, no constraints.
    pub fn uniform(
        length_m: f64,
        n_elements: usize,
        section: Section,
        youngs_modulus_pa: f64,
        mass_per_length_kg_per_m: f64,
    ) -> Tube {
        let node_x_m: Vec<f64> = (0..=n_elements)
            .map(|i| length_m * i as f64 / n_elements as f64)
            .collect();
        let ro = 0.5 * section.outer_diameter_m;
        let ri2 = (ro * ro - section.area_m2 / std::f64::consts::PI).max(0.0);
        let torsional_inertia_kg_m = mass_per_length_kg_per_m * 0.5 * (ro * ro + ri2);
        Tube {
            constraints: vec![NodeConstraint::FREE; node_x_m.len()],
            node_x_m,
            section,
            youngs_modulus_pa,
            poisson_ratio: 0.3,
            mass_per_length_kg_per_m,
            torsional_inertia_kg_m,
        }
    }
    /// Index of the element containing axial position `x` (the last element
    /// for the far end), or `None` when `x` is off the tube.
    pub fn element_at(&self, x: f64) -> Option<usize> {
        let n = self.node_x_m.len();
        if n < 2 || x < self.node_x_m[0] || x > self.node_x_m[n - 1] {
            return None;
        }
        let idx = self.node_x_m.partition_point(|&xn| xn <= x);
        Some(idx.saturating_sub(1).min(n - 2))
    }
}
