//! Tube/support contact: the single-point model (SPCM) and the finite-width
//! edge + segment model of HWD05 Sect. 2.1-2.2, with friction.
//!
//! A [`SupportContact`] owns the contact nodes of one support: the principal
//! contact node (PCN) alone for the point model, the PCN and its neighbours
//! for the finite-width model. It maps the displacements and velocities of
//! those nodes' DOFs (6 per node, layout of [`crate::tube`]) to generalized
//! contact forces on the same DOFs, which the integrator projects on the
//! modes.
//!
//! Bars. Each bar has an outward normal n in the y-z plane and a clearance C;
//! the tube touches it when its displacement along n exceeds C. The
//! tangential direction is t = e_x x n. A drilled hole is a single surface
//! whose normal follows the tube's lateral displacement.
//!
//! Contact point kinematics. Friction acts at the tube surface, at radius R
//! along n: the sliding velocity is `v_t = d_t' + R rx'` (tangential) and
//! `v_a = ux' - R s_n'` (axial), where s_n is the bending slope along n; the
//! friction force `[f_t, f_a]` then loads the lateral DOF along t, the torsion
//! DOF with `R f_t` and the slope along n with the moment `-R f_a`. These maps
//! are power-consistent: the friction power is exactly `f . v_slide`.
//!
//! Point model: penetration `delta = d_n - C` at the PCN, normal force
//! `F = K delta (1 + 1.5 alpha delta')`, clipped at `F >= 0` (Hunt & Crossley).
//!
//! Finite-width model: the support covers `[x_A - w/2, x_A + w/2]`. On each
//! side of the PCN (the elements left and right of it) and for each bar:
//! edge contact ([`edge`]) when the PCN touches no surface of the support
//! (HWD05 condition (i), read at support level), the tube heads into the
//! bar beyond the support edge and the edge point B penetrates; otherwise
//! segment contact ([`segment`]) over the part of the support extent where
//! the interpolated penetration is positive (it need not contain the PCN). Both sides act at
//! once and are summed.
//!
//! Edge law. With [`EdgeContact::Distributed`] (the default) there is no
//! concentrated spring: the distributed gap stiffness acts over the
//! penetrating part of the support extent whether or not the PCN touches,
//! so the support force derives from one potential
//! `U = K_g/2 int_support max(pen, 0)^2 dx` and is conservative;
//! [`EdgeContact::Hwd05`] is the paper's literal switch between the edge
//! spring and the segment stiffness, which is not.
//!
//! Contact type for the statistics (HWD05's rule, for either law): edge
//! contact while the PCN touches no surface of the support, segment contact
//! otherwise.
//!
//! Friction acts per contact surface (a bar, or the hole): one friction
//! force per surface, distributed like the surface's normal load over all
//! its parts (both sides of the PCN, edge and segment), with the sliding
//! velocity of that load's centroid. This is the single sliding direction
//! of HWD05's segment friction (Eqs. 23-28) over the whole contact, and it
//! keeps the two sides of one bar from being two friction contacts that no
//! mode can tell apart. It uses the laws of [`crate::friction`];
//! force-balance forces of all contacts of one support are solved together
//! as the step's Coulomb problem ([`coulomb`]) from the step flexibility
//! `G` (contact DOF displacement per unit contact force within one Newmark
//! step).

pub mod coulomb;
pub mod edge;
mod free_flight;
mod programme;
pub mod segment;

use crate::case::{ContactModel, EdgeContact, Friction, Support, SupportGeometry};
use crate::friction::{self, FrictionSlot, FrictionTrial};
use crate::tube::{Dof, Tube, DOF_PER_NODE};
use programme::{padded_dofs, CoulombTerms};
use segment::{LoadWeights, LocalElement};

/// Largest number of contact DOFs of one support (three nodes).
pub const MAX_SUPPORT_DOFS: usize = 3 * DOF_PER_NODE;

/// Kind of a tube/support contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactType {
    /// Single-point contact at the support node (SPCM).
    #[default]
    Point,
    /// Segment (line) contact over part of the support width.
    Segment,
    /// Edge (inter-nodal point) contact at a support edge.
    Edge,
}

impl ContactType {
    /// All kinds, in output order.
    pub const ALL: [ContactType; 3] = [ContactType::Point, ContactType::Segment, ContactType::Edge];
    /// Name used in outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            ContactType::Point => "point",
            ContactType::Segment => "segment",
            ContactType::Edge => "edge",
        }
    }
    /// Index into [`ContactType::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// What one contact slot did in the last evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlotOutput {
    /// Kind of contact.
    pub kind: ContactType,
    /// Normal force (N), >= 0.
    pub normal_n: f64,
    /// Friction force on the tube `[f_t, f_a]` (N).
    pub friction_n: [f64; 2],
    /// Sliding velocity of the contact point `[v_t, v_a]` (m/s).
    pub slide_velocity: [f64; 2],
    /// Contact point position `[t, a]` (m), for the spring-damper anchor
    /// (0 with the other friction laws).
    pub position: [f64; 2],
    /// The contact is in adherence.
    pub sticking: bool,
    /// Segment contact length b (m); 0 for point and edge.
    pub length_m: f64,
    /// Elastic energy stored in the contact spring (J).
    pub energy_j: f64,
}

/// A snapshot of a support's friction memory and outputs.
#[derive(Debug, Clone)]
pub struct ContactMemory {
    slots: Vec<FrictionSlot>,
    outputs: Vec<SlotOutput>,
    slid: Vec<bool>,
}

/// Sliding-velocity map of one contact: rows `t` and `a` over the
/// support's contact DOFs.
type KinematicRows = [[f64; MAX_SUPPORT_DOFS]; 2];

/// One side of a finite-width support: the element next to the PCN.
#[derive(Debug, Clone, Copy)]
struct Side {
    /// Support-local node index of the element's first node (xi = 0).
    node0: usize,
    /// Element length (m).
    le: f64,
    /// Support extent on the element, in xi.
    xi_lo: f64,
    xi_hi: f64,
    /// Support edge on this element, in xi, and the outward direction.
    xi_edge: f64,
    outward: f64,
    /// Bezier control points of the lateral displacement over the support
    /// extent `[xi_lo, xi_hi]` from the nodal values `[w0, s0, w1, s1]`
    /// ([`Side::extent_hull`]).
    hull: [[f64; 4]; 4],
}

/// Runtime state of one support's contact.
#[derive(Debug, Clone)]
pub struct SupportContact {
    /// Support name.
    pub name: String,
    /// Principal contact node (tube node index).
    pub node: usize,
    /// Contact nodes (tube node indices), in increasing order.
    pub nodes: Vec<usize>,
    /// Axial position of the PCN (m).
    pub x_m: f64,
    geometry: SupportGeometry,
    /// Outward normal `(n_y, n_z)` and clearance of each bar.
    bar_frames: Vec<([f64; 2], f64)>,
    /// Smallest clearance of the support's surfaces (m): the radius of the
    /// circle inscribed in its free region.
    min_clearance_m: f64,
    model: ContactModel,
    stiffness: f64,
    alpha: f64,
    friction: Friction,
    radius: f64,
    /// Support-local index of the PCN in `nodes`.
    pcn: usize,
    sides: Vec<Side>,
    /// Step flexibility block of this support (n x n, row major).
    flex: Vec<f64>,
    slots: Vec<FrictionSlot>,
    outputs: Vec<SlotOutput>,
    rows: Vec<KinematicRows>,
    /// The rows at the last commit: a spring-damper contact in adherence
    /// measures and loads through them within a step (a fixed linear map,
    /// so its spring is exactly conservative under the trapezoidal rule).
    committed_rows: Vec<KinematicRows>,
    candidates: Vec<Candidate>,
    scratch: Vec<f64>,
    /// Contact DOFs that some retained mode moves (support-local), and the
    /// step flexibility on them (row major, padded with zeros to
    /// `act_pad x act_pad`, one of [`programme::PADDED_DOFS`]).
    act: Vec<usize>,
    act_pad: usize,
    flex_act: Vec<f64>,
    /// The moving DOFs split into the two bending planes, `(u_y, s_y)` then
    /// `(u_z, s_z)`, `h` of each, with no coupling between the planes in
    /// `G`: `flex_act` then holds the two `h x h` blocks one after the
    /// other, and the Coulomb programme's products are formed per plane,
    /// at half the cost.
    plane_half: Option<usize>,
    /// `flex_act` is singular: the retained modes cannot tell this
    /// support's moving DOFs apart (e.g. one mode per plane and a bending
    /// slope). The Coulomb programme's `A` is then singular too and its
    /// sticking forces are not unique; a Tikhonov term makes them so.
    singular_flex: bool,
    /// Sliding-velocity rows of the Coulomb problem's contacts on `act`
    /// (each padded with zeros to `act_pad`).
    rows_act: Vec<f64>,
    /// Coulomb problem of the force-balance contacts: A, b, r, x.
    qp_a: Vec<f64>,
    qp_b: Vec<f64>,
    qp_r: Vec<f64>,
    qp_x: Vec<f64>,
    /// Largest block Gauss-Seidel sweep count of one Coulomb solve.
    pub max_coulomb_sweeps: usize,
    /// Per slot: the last Coulomb solution had it sliding (warm start).
    slid: Vec<bool>,
    /// Per slot: the last evaluation took the committed rows (a
    /// spring-damper contact in adherence).
    adherent: Vec<bool>,
    /// Per slot: the kind of contact at the last committed step.
    committed_kind: Vec<ContactType>,
    /// [`SupportContact::configuration_key`] of the committed state.
    config_key: u64,
    /// The last commit found no contact on any slot, and nothing has
    /// touched the memory, the outputs or the rows since: a commit of a
    /// free step would write what they hold ([`SupportContact::commit_free`]).
    settled: bool,
}

/// A force-balance contact in the step's Coulomb problem.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    slot: usize,
    capacity_n: f64,
    static_capacity: bool,
}

fn n_surfaces(geometry: &SupportGeometry) -> usize {
    match geometry {
        SupportGeometry::DrilledHole { .. } => 1,
        SupportGeometry::Bars(b) => b.len(),
    }
}

impl SupportContact {
    /// Build the runtime contact of `support` on `tube`.
    ///
    /// The case must have been validated: the node exists and, for the
    /// finite-width model, half the width fits in each adjacent element.
    pub fn new(tube: &Tube, support: &Support) -> SupportContact {
        let a = support.node;
        let xa = tube.node_x_m[a];
        let (nodes, pcn, sides) = match support.model {
            ContactModel::Point => (vec![a], 0, Vec::new()),
            ContactModel::FiniteWidth { width_m, .. } => {
                let mut nodes = Vec::new();
                let mut sides = Vec::new();
                let half = 0.5 * width_m;
                if a > 0 {
                    nodes.push(a - 1);
                }
                let pcn = nodes.len();
                nodes.push(a);
                if a + 1 < tube.n_nodes() {
                    nodes.push(a + 1);
                }
                if a > 0 {
                    let le = xa - tube.node_x_m[a - 1];
                    let xi = (1.0 - half / le).max(0.0);
                    sides.push(Side::new(pcn - 1, le, xi, 1.0, xi, -1.0));
                }
                if a + 1 < tube.n_nodes() {
                    let le = tube.node_x_m[a + 1] - xa;
                    let xi = (half / le).min(1.0);
                    sides.push(Side::new(pcn, le, 0.0, xi, xi, 1.0));
                }
                (nodes, pcn, sides)
            }
        };
        let nd = nodes.len() * DOF_PER_NODE;
        let n_slots = n_surfaces(&support.geometry);
        SupportContact {
            name: support.name.clone(),
            node: a,
            x_m: xa,
            nodes,
            geometry: support.geometry.clone(),
            bar_frames: match &support.geometry {
                SupportGeometry::Bars(bars) => bars
                    .iter()
                    .map(|b| ([b.normal_angle_rad.cos(), b.normal_angle_rad.sin()], b.clearance_m))
                    .collect(),
                SupportGeometry::DrilledHole { .. } => Vec::new(),
            },
            min_clearance_m: match &support.geometry {
                SupportGeometry::Bars(bars) => bars.iter().map(|b| b.clearance_m).fold(f64::INFINITY, f64::min),
                SupportGeometry::DrilledHole { clearance_m } => *clearance_m,
            },
            model: support.model,
            stiffness: support.contact_stiffness_n_per_m,
            alpha: support.damping_alpha_s_per_m,
            friction: support.friction,
            radius: tube.outer_radius_m(),
            pcn,
            sides,
            flex: vec![0.0; nd * nd],
            slots: vec![FrictionSlot::default(); n_slots],
            outputs: vec![SlotOutput::default(); n_slots],
            rows: vec![[[0.0; MAX_SUPPORT_DOFS]; 2]; n_slots],
            committed_rows: vec![[[0.0; MAX_SUPPORT_DOFS]; 2]; n_slots],
            candidates: Vec::with_capacity(n_slots),
            scratch: vec![0.0; 2 * MAX_SUPPORT_DOFS],
            act: (0..nd).collect(),
            act_pad: padded_dofs(nd),
            flex_act: vec![0.0; padded_dofs(nd).pow(2)],
            plane_half: None,
            singular_flex: false,
            rows_act: vec![0.0; 2 * n_slots * padded_dofs(nd)],
            qp_a: vec![0.0; 4 * n_slots * n_slots],
            qp_b: vec![0.0; 2 * n_slots],
            qp_r: vec![0.0; n_slots],
            qp_x: vec![0.0; 2 * n_slots],
            max_coulomb_sweeps: 0,
            slid: vec![false; n_slots],
            adherent: vec![false; n_slots],
            committed_kind: vec![ContactType::default(); n_slots],
            config_key: 0,
            settled: false,
        }
    }

    /// Number of contact DOFs (6 per contact node).
    pub fn n_dofs(&self) -> usize {
        self.nodes.len() * DOF_PER_NODE
    }

    /// Global tube DOF indices of the contact DOFs, in support order.
    pub fn global_dofs(&self) -> Vec<usize> {
        self.nodes
            .iter()
            .flat_map(|&n| Dof::ALL.iter().map(move |&d| crate::tube::dof_index(n, d)))
            .collect()
    }

    /// Support-local offset of the PCN's DOFs.
    pub fn pcn_offset(&self) -> usize {
        self.pcn * DOF_PER_NODE
    }

    /// Set the step flexibility block (n x n, row major), and whether it is
    /// singular on the moving DOFs (the retained modes cannot tell them
    /// apart; see `Integrator::indeterminate_forces`).
    pub fn set_flexibility(&mut self, flex: &[f64], singular: bool) {
        self.flex.copy_from_slice(flex);
        // the DOFs some retained mode moves, and G on them
        let nd = self.n_dofs();
        self.act = (0..nd).filter(|&i| flex[i * nd + i] != 0.0).collect();
        // the bending planes: (u_y, s_y) and (u_z, s_z) of each node
        let kind = |i: usize| i % DOF_PER_NODE;
        let (y, z): (Vec<usize>, Vec<usize>) = (
            self.act
                .iter()
                .copied()
                .filter(|&i| kind(i) == Dof::Uy as usize || kind(i) == Dof::Sy as usize)
                .collect(),
            self.act
                .iter()
                .copied()
                .filter(|&i| kind(i) == Dof::Uz as usize || kind(i) == Dof::Sz as usize)
                .collect(),
        );
        let h = y.len();
        let split = y.len() + z.len() == self.act.len()
            && z.len() == h
            && matches!(h, 2 | 4 | 6)
            && y.iter()
                .all(|&a| z.iter().all(|&b| flex[a * nd + b] == 0.0 && flex[b * nd + a] == 0.0));
        if split {
            self.act = y.iter().chain(&z).copied().collect();
            self.plane_half = Some(h);
            self.act_pad = 2 * h;
            self.flex_act = vec![0.0; 2 * h * h];
            for (blk, dofs) in [&y, &z].into_iter().enumerate() {
                for (i, &a) in dofs.iter().enumerate() {
                    for (j, &b) in dofs.iter().enumerate() {
                        self.flex_act[blk * h * h + i * h + j] = flex[a * nd + b];
                    }
                }
            }
        } else {
            let np = padded_dofs(self.act.len());
            self.plane_half = None;
            self.act_pad = np;
            self.flex_act = vec![0.0; np * np];
            for (i, &a) in self.act.iter().enumerate() {
                for (j, &b) in self.act.iter().enumerate() {
                    self.flex_act[i * np + j] = flex[a * nd + b];
                }
            }
        }
        let np = self.act_pad;
        self.singular_flex = singular;
        self.rows_act = vec![0.0; 2 * self.slots.len() * np];
        self.scratch.iter_mut().for_each(|x| *x = 0.0);
    }

    /// Outputs of the last evaluation, one per slot.
    pub fn outputs(&self) -> &[SlotOutput] {
        &self.outputs
    }

    /// The friction memory and the outputs of the last evaluation, to be
    /// put back with [`SupportContact::set_memory`] (trial evaluations of
    /// the Newton fallback must not latch decisions).
    pub fn memory(&self) -> ContactMemory {
        ContactMemory {
            slots: self.slots.clone(),
            outputs: self.outputs.clone(),
            slid: self.slid.clone(),
        }
    }

    /// Put back a memory taken by [`SupportContact::memory`].
    pub fn set_memory(&mut self, m: &ContactMemory) {
        self.settled = false;
        self.slots.copy_from_slice(&m.slots);
        self.outputs.copy_from_slice(&m.outputs);
        self.slid.copy_from_slice(&m.slid);
        self.config_key = self.key_of_slots();
    }

    /// Reset the friction memory (start of a run).
    pub fn reset(&mut self) {
        self.settled = false;
        for s in &mut self.slots {
            *s = FrictionSlot::default();
        }
        for o in &mut self.outputs {
            *o = SlotOutput::default();
        }
        self.config_key = self.key_of_slots();
    }

    /// Evaluate the contact forces for trial displacements `u` and
    /// velocities `v` of the contact DOFs, writing the generalized forces on
    /// the tube into `f` (overwritten).
    ///
    /// `f_prev` is the force of the previous pseudo-force iteration (the one
    /// `u`, `v` were computed with) and `two_over_dt` the Newmark velocity
    /// factor; both serve the force-balance sticking solve.
    pub fn evaluate(&mut self, u: &[f64], v: &[f64], f_prev: &[f64], two_over_dt: f64, f: &mut [f64]) {
        if self.evaluate_normal(u, v, f) {
            self.add_friction(u, v, f_prev, two_over_dt, f);
        }
    }

    /// The normal forces alone of [`SupportContact::evaluate`] at `u`, `v`
    /// into `f` (no friction; the friction memory is neither read nor
    /// changed). Returns whether some surface carries a normal force (else
    /// `f` is zero). The static equilibrium of the supported tube
    /// ([`crate::statics`]) is found with it. (No free-flight test first:
    /// the integrator's free-flight step has made it before a step's
    /// force solve, and each surface's own bound below is as cheap.)
    pub fn evaluate_normal(&mut self, u: &[f64], v: &[f64], f: &mut [f64]) -> bool {
        let nd = self.n_dofs();
        f[..nd].iter_mut().for_each(|x| *x = 0.0);
        self.clear_outputs();
        self.settled = false;
        let n_surf = n_surfaces(&self.geometry);
        // HWD05 edge condition (i) is a support-level one: edge contact is
        // possible only while the PCN is within the clearance of every
        // surface of the support
        let pcn_free = match self.model {
            ContactModel::Point => true,
            ContactModel::FiniteWidth { .. } => {
                let o = self.pcn_offset();
                let (uy, uz) = (u[o + Dof::Uy as usize], u[o + Dof::Uz as usize]);
                (0..n_surf).all(|s| match self.surface(s, uy, uz) {
                    Some((n, c)) => n[0] * uy + n[1] * uz - c <= 0.0,
                    None => true,
                })
            }
        };
        match self.model {
            ContactModel::Point => {
                for s in 0..n_surf {
                    self.point_normal(s, u, v, f);
                }
            }
            ContactModel::FiniteWidth {
                gap_stiffness_n_per_m2,
                edge_contact,
                ..
            } => {
                // lateral DOFs of each side's element, once for all surfaces:
                // [uy, uz, sy, sz] at its first and second node
                let mut lat = [[0.0; 8]; 2];
                for (l, side) in lat.iter_mut().zip(&self.sides) {
                    let o0 = side.node0 * DOF_PER_NODE;
                    let nodal = &u[o0..o0 + 2 * DOF_PER_NODE];
                    for k in 0..2 {
                        let d = &nodal[k * DOF_PER_NODE..(k + 1) * DOF_PER_NODE];
                        l[4 * k..4 * k + 4].copy_from_slice(&[
                            d[Dof::Uy as usize],
                            d[Dof::Uz as usize],
                            d[Dof::Sy as usize],
                            d[Dof::Sz as usize],
                        ]);
                    }
                }
                for s in 0..n_surf {
                    self.width_normal(s, gap_stiffness_n_per_m2, edge_contact, pcn_free, &lat, u, v, f);
                }
            }
        }
        self.outputs.iter().any(|o| o.normal_n > 0.0)
    }

    /// The friction forces of [`SupportContact::evaluate`] added to the
    /// normal forces `f` of [`SupportContact::evaluate_normal`]: explicit
    /// forces first, then the joint Coulomb problem.
    fn add_friction(&mut self, u: &[f64], v: &[f64], f_prev: &[f64], two_over_dt: f64, f: &mut [f64]) {
        let nd = self.n_dofs();
        let sdfm = matches!(self.friction, Friction::SpringDamper { .. });
        for k in 0..self.outputs.len() {
            if self.outputs[k].normal_n <= 0.0 {
                continue;
            }
            let out = self.outputs[k];
            let slot = &self.slots[k];
            let adherent = sdfm && slot.sticking && slot.in_contact && !slot.latched;
            self.adherent[k] = adherent;
            let rows = if adherent {
                &self.committed_rows[k]
            } else {
                &self.rows[k]
            };
            let vs = along_rows(rows, &v[..nd]);
            // (the spring-damper anchor is the only reader of the position)
            let pos = if sdfm { along_rows(rows, &u[..nd]) } else { [0.0; 2] };
            self.outputs[k].slide_velocity = vs;
            self.outputs[k].position = pos;
            let outcome = friction::trial(&self.friction, &self.slots[k], out.normal_n, vs, pos);
            friction::latch(&self.friction, &mut self.slots[k], &outcome);
            match outcome {
                FrictionTrial::Force { force, sticking } => {
                    self.outputs[k].friction_n = force;
                    self.outputs[k].sticking = sticking;
                    if let (true, Friction::SpringDamper { stiffness_n_per_m, .. }) = (sticking, self.friction) {
                        // the adherence spring stores energy
                        let a = self.slots[k].anchor;
                        let d = [pos[0] - a[0], pos[1] - a[1]];
                        self.outputs[k].energy_j += 0.5 * stiffness_n_per_m * (d[0] * d[0] + d[1] * d[1]);
                    }
                    add_rows(rows, force, &mut f[..nd]);
                }
                FrictionTrial::Implicit {
                    capacity_n,
                    static_capacity,
                } => self.candidates.push(Candidate {
                    slot: k,
                    capacity_n,
                    static_capacity,
                }),
            }
        }
        if !self.candidates.is_empty() {
            self.solve_coulomb(v, f_prev, two_over_dt, f);
        }
    }

    /// Force-balance friction: the Coulomb problem of all candidates of this
    /// support at once ([`coulomb`]).
    fn solve_coulomb(&mut self, v: &[f64], f_prev: &[f64], two_over_dt: f64, f: &mut [f64]) {
        let nd = self.n_dofs();
        let m = self.candidates.len();
        let nn = 2 * m;
        // everything on the DOFs some mode moves (G is zero elsewhere),
        // padded with zeros to `np` (which leaves every sum as it is)
        let np = self.act_pad;
        // velocity the contact DOFs would have with the forces known so far
        // (normal forces, explicit friction): v + (2/dt) G (f - f_prev)
        let (df, v_act) = self.scratch.split_at_mut(MAX_SUPPORT_DOFS);
        for ((d, va), &i) in df.iter_mut().zip(v_act.iter_mut()).zip(&self.act) {
            *d = f[i] - f_prev[i];
            *va = v[i];
        }
        for (c, kc) in self.candidates.iter().enumerate() {
            for r in 0..2 {
                let src = &self.rows[kc.slot][r];
                let dst = &mut self.rows_act[(2 * c + r) * np..(2 * c + r + 1) * np];
                for (d, &i) in dst.iter_mut().zip(&self.act) {
                    *d = src[i];
                }
            }
        }
        let terms = CoulombTerms {
            g: &self.flex_act,
            rows: &self.rows_act[..nn * np],
            df,
            v: v_act,
            two_over_dt,
        };
        let (a, b) = (&mut self.qp_a[..nn * nn], &mut self.qp_b[..nn]);
        match (self.plane_half, np) {
            (Some(2), _) => terms.form_planes::<2>(a, b),
            (Some(4), _) => terms.form_planes::<4>(a, b),
            (Some(_), _) => terms.form_planes::<6>(a, b),
            (None, 4) => terms.form::<4>(a, b),
            (None, 8) => terms.form::<8>(a, b),
            (None, 12) => terms.form::<12>(a, b),
            (None, 16) => terms.form::<16>(a, b),
            (None, _) => terms.form::<MAX_SUPPORT_DOFS>(a, b),
        }
        for (c, k) in self.candidates.iter().enumerate() {
            self.qp_r[c] = k.capacity_n;
            // warm start: the force of the previous iteration, a sliding
            // one at the new capacity (so that the solver's first guess of
            // the sliding set is the previous one even when the normal
            // force grew)
            let f0 = self.outputs[k.slot].friction_n;
            let n0 = norm2(f0);
            let s = if self.slid[k.slot] && n0 > 0.0 {
                k.capacity_n / n0
            } else {
                1.0
            };
            self.qp_x[2 * c] = s * f0[0];
            self.qp_x[2 * c + 1] = s * f0[1];
        }
        let mu_d = match self.friction {
            Friction::ForceBalance { mu_dynamic, .. } | Friction::SpringDamper { mu_dynamic, .. } => mu_dynamic,
            _ => 0.0,
        };
        if self.singular_flex {
            // one split of the indeterminate sticking forces, the one of
            // least norm in the limit: A + eps I, eps a 1e-6 of A's largest
            // diagonal term. A sticking contact's end velocity is then eps
            // |x| instead of 0: 1e-6 of what its whole friction capacity
            // changes the velocity by in a step, the relative accuracy of
            // the default force tolerance eps_F. (At 1e-9 the programme is
            // so ill-conditioned that the active-set Newton step fails and
            // the sweeps run to their cap: 500 times slower.)
            let top = (0..nn).map(|i| a[i * nn + i]).fold(0.0f64, f64::max);
            for i in 0..nn {
                a[i * nn + i] += 1e-6 * top;
            }
        }
        loop {
            let sweeps = coulomb::solve(a, &self.qp_b[..nn], &self.qp_r[..m], &mut self.qp_x[..nn]);
            self.max_coulomb_sweeps = self.max_coulomb_sweeps.max(sweeps);
            // statically tested contacts that reached mu_s Fn break away and
            // slide with mu_d Fn; solve again with the new capacities
            let mut again = false;
            for (c, k) in self.candidates.iter_mut().enumerate() {
                let x = [self.qp_x[2 * c], self.qp_x[2 * c + 1]];
                if k.static_capacity && norm2(x) >= k.capacity_n * (1.0 - 1e-9) {
                    friction::break_away(&mut self.slots[k.slot]);
                    k.static_capacity = false;
                    k.capacity_n = mu_d * self.outputs[k.slot].normal_n;
                    self.qp_r[c] = k.capacity_n;
                    again = true;
                }
            }
            if !again {
                break;
            }
        }
        for (c, k) in self.candidates.iter().enumerate() {
            let force = [self.qp_x[2 * c], self.qp_x[2 * c + 1]];
            let out = &mut self.outputs[k.slot];
            out.friction_n = force;
            out.sticking = norm2(force) < k.capacity_n * (1.0 - 1e-9);
            self.slid[k.slot] = !out.sticking;
            add_rows(&self.rows[k.slot], force, &mut f[..nd]);
        }
    }

    /// Put the outputs' sliding velocities (and the positions the
    /// spring-damper law reads) at the contact DOFs `u`, `v` the step ends
    /// with, before [`SupportContact::commit`]: the rows of the last
    /// evaluation times the end-of-step state.
    ///
    /// The last evaluation saw the trial state of the iterate before the
    /// accepted force, which differs from the step's end by `G` (and
    /// `(2/dt) G`) times the last change of the force: a sliding velocity
    /// off by what that change does in a step. At the end state it is the
    /// velocity of the motion integrated, the one a force-balance contact's
    /// friction opposes (the Coulomb programme solves for the end velocity
    /// with the evaluated force, which is the accepted one), so that the
    /// work rate `F_n |v|` and the friction power `-f . v` are those of the
    /// step's motion, whatever the force tolerance.
    pub fn end_of_step(&mut self, u: &[f64], v: &[f64]) {
        let nd = self.n_dofs();
        let sdfm = matches!(self.friction, Friction::SpringDamper { .. });
        for k in 0..self.outputs.len() {
            if self.outputs[k].normal_n <= 0.0 {
                continue;
            }
            let rows = if self.adherent[k] {
                &self.committed_rows[k]
            } else {
                &self.rows[k]
            };
            self.outputs[k].slide_velocity = along_rows(rows, &v[..nd]);
            if sdfm {
                self.outputs[k].position = along_rows(rows, &u[..nd]);
            }
        }
    }

    /// Whether the last evaluation found every slot as the last committed
    /// step left it: in contact or not, of the same kind (point, edge,
    /// segment), sticking or sliding, and no break-away latched within the
    /// step. The force solve's estimate from the recent steps' contraction
    /// holds only for an unchanged configuration (the map of the contact
    /// forces is not smooth across a change).
    pub(crate) fn configuration_unchanged(&self) -> bool {
        self.slots
            .iter()
            .zip(&self.outputs)
            .zip(&self.committed_kind)
            .all(|((slot, out), &kind)| {
                let touching = out.normal_n > 0.0;
                touching == slot.in_contact
                    && (!touching || (out.kind == kind && out.sticking == slot.sticking && !slot.latched))
            })
    }

    /// A key of the contact configuration the last committed step left:
    /// per slot, out of contact, or in contact with its kind and whether it
    /// sticks ([`SupportContact::configuration_unchanged`] compares an
    /// evaluation with the same). The force solve keeps the contraction
    /// factors it measures apart by this key: a factor measured with one
    /// bar touching does not vouch for the step once a second one touches.
    pub(crate) fn configuration_key(&self) -> u64 {
        self.config_key
    }

    /// [`SupportContact::configuration_key`] from the slots.
    fn key_of_slots(&self) -> u64 {
        self.slots
            .iter()
            .zip(&self.committed_kind)
            .fold(0u64, |key, (slot, &kind)| add_to_key(key, slot, kind))
    }

    /// Commit the friction memory after a converged step.
    ///
    /// `u` are the contact DOFs at the end of the step. A spring-damper
    /// contact that stays in adherence keeps its spring's stretch when its
    /// load centroid moves (the rows change with the load distribution):
    /// the anchor follows the change of the rows, so that re-weighting the
    /// contact neither stores nor releases energy.
    pub fn commit(&mut self, u: &[f64]) {
        let nd = self.n_dofs();
        let sdfm = matches!(self.friction, Friction::SpringDamper { .. });
        let mut key = 0;
        for k in 0..self.slots.len() {
            let slot = &mut self.slots[k];
            let out = &self.outputs[k];
            let held = slot.sticking && slot.in_contact && !slot.latched;
            friction::commit(
                &self.friction,
                slot,
                out.normal_n,
                out.slide_velocity,
                out.position,
                out.friction_n,
                out.sticking,
            );
            if sdfm && held && slot.sticking && out.normal_n > 0.0 {
                for c in 0..2 {
                    let moved: f64 = (0..nd)
                        .map(|i| (self.rows[k][c][i] - self.committed_rows[k][c][i]) * u[i])
                        .sum();
                    slot.anchor[c] += moved;
                }
            }
            if sdfm {
                // (only the spring-damper adherence reads them)
                self.committed_rows[k] = self.rows[k];
            }
            self.committed_kind[k] = out.kind;
            key = add_to_key(key, &self.slots[k], out.kind);
        }
        self.settled = !self.outputs.iter().any(|o| o.normal_n > 0.0);
        self.config_key = key;
    }

    /// [`SupportContact::commit`] at the end of a free-flight step (no
    /// evaluation within it): nothing to write when the support was
    /// already settled free (the slots at their defaults, the kinds and
    /// rows committed), else the full commit.
    pub(crate) fn commit_free(&mut self, u: &[f64]) {
        if !self.settled {
            self.commit(u);
        }
    }

    /// Surface `s`: outward normal `(n_y, n_z)` and clearance for a trial
    /// lateral displacement `(dy, dz)` (used by the drilled hole).
    fn surface(&self, s: usize, dy: f64, dz: f64) -> Option<([f64; 2], f64)> {
        match &self.geometry {
            SupportGeometry::DrilledHole { clearance_m } => {
                let r = (dy * dy + dz * dz).sqrt();
                if r <= 0.0 {
                    None
                } else {
                    Some(([dy / r, dz / r], *clearance_m))
                }
            }
            SupportGeometry::Bars(_) => Some(self.bar_frames[s]),
        }
    }

    /// Point model normal force on surface `s`.
    fn point_normal(&mut self, s: usize, u: &[f64], v: &[f64], f: &mut [f64]) {
        let o = self.pcn_offset();
        let uy = u[o + Dof::Uy as usize];
        let uz = u[o + Dof::Uz as usize];
        let Some((n, c)) = self.surface(s, uy, uz) else {
            return;
        };
        let delta = n[0] * uy + n[1] * uz - c;
        if delta <= 0.0 {
            return;
        }
        let rate = n[0] * v[o + Dof::Uy as usize] + n[1] * v[o + Dof::Uz as usize];
        let k = self.stiffness;
        let fn_n = (k * delta * (1.0 + 1.5 * self.alpha * rate)).max(0.0);
        f[o + Dof::Uy as usize] -= fn_n * n[0];
        f[o + Dof::Uz as usize] -= fn_n * n[1];
        let out = &mut self.outputs[s];
        out.kind = ContactType::Point;
        out.normal_n = fn_n;
        out.energy_j = 0.5 * k * delta * delta;
        out.length_m = 0.0;
        out.sticking = false;
        let w = LoadWeights {
            bending: [1.0, 0.0, 0.0, 0.0],
            slope: [0.0, 1.0, 0.0, 0.0],
            linear: [1.0, 0.0],
        };
        kinematic_rows(
            &w,
            o,
            n,
            self.radius,
            self.nodes.len() * DOF_PER_NODE,
            &mut self.rows[s],
        );
    }

    /// Finite-width model normal forces on surface `s`, both sides; `lat`
    /// holds each side's lateral DOFs (see [`SupportContact::evaluate`]).
    /// The surface's slot gets the summed normal force, energy and contact
    /// length, and the sliding-velocity rows of the load centroid.
    #[allow(clippy::too_many_arguments)]
    fn width_normal(
        &mut self,
        s: usize,
        kg: f64,
        law: EdgeContact,
        pcn_free: bool,
        lat: &[[f64; 8]; 2],
        u: &[f64],
        v: &[f64],
        f: &mut [f64],
    ) {
        let nd = self.nodes.len() * DOF_PER_NODE;
        let mut touched = false;
        let (mut force, mut energy, mut length) = (0.0, 0.0, 0.0);
        for si in 0..self.sides.len() {
            let side = self.sides[si];
            let o0 = side.node0 * DOF_PER_NODE;
            let o1 = o0 + DOF_PER_NODE;
            let (n, c) = match &self.geometry {
                SupportGeometry::Bars(_) => self.bar_frames[s],
                SupportGeometry::DrilledHole { .. } => {
                    // the normal follows the lateral displacement at the
                    // support edge of this side
                    let h = crate::shape::hermite(side.xi_edge, side.le);
                    let lat = |d: Dof, sl: Dof| {
                        h[0] * u[o0 + d as usize]
                            + h[1] * u[o0 + sl as usize]
                            + h[2] * u[o1 + d as usize]
                            + h[3] * u[o1 + sl as usize]
                    };
                    match self.surface(s, lat(Dof::Uy, Dof::Sy), lat(Dof::Uz, Dof::Sz)) {
                        Some(frame) => frame,
                        None => continue,
                    }
                }
            };
            // the displacement along n is a cubic on the element whose
            // Bezier control points bound it: below the clearance, neither
            // edge nor segment contact is possible on this side
            let l = &lat[si];
            let (w0, s0, w1, s1) = (
                n[0] * l[0] + n[1] * l[1],
                n[0] * l[2] + n[1] * l[3],
                n[0] * l[4] + n[1] * l[5],
                n[0] * l[6] + n[1] * l[7],
            );
            let third = side.le / 3.0;
            // (plain comparisons: a NaN never skips, so it reaches the checks)
            if w0 <= c && w1 <= c && w0 + third * s0 <= c && w1 - third * s1 <= c {
                continue;
            }
            let el = local_element(side.le, u, v, o0, n);
            // HWD05's edge spring while the PCN touches nothing (its law
            // only); the distributed stiffness otherwise
            let edge = if law == EdgeContact::Hwd05 && pcn_free {
                edge::edge_load(&el, c, self.stiffness, self.alpha, side.xi_edge, side.outward)
            } else {
                None
            };
            let (nodal, fk, weights) = if let Some(e) = edge {
                energy += e.energy_j;
                (e.nodal, e.force_n, e.weights)
            } else if let Some(sg) = segment::segment_load(&el, c, kg, self.alpha, side.xi_lo, side.xi_hi) {
                energy += sg.energy_j;
                length += sg.length_m;
                (sg.nodal, sg.force_n, sg.weights)
            } else {
                continue;
            };
            if !touched {
                for r in self.rows[s].iter_mut() {
                    r[..nd].iter_mut().for_each(|x| *x = 0.0);
                }
                touched = true;
            }
            add_local(&nodal, o0, n, f);
            force += fk;
            add_kinematic_rows(&weights, o0, n, self.radius, fk, &mut self.rows[s]);
        }
        if !touched {
            return;
        }
        if force > 0.0 {
            let inv = 1.0 / force;
            for r in self.rows[s].iter_mut() {
                r[..nd].iter_mut().for_each(|x| *x *= inv);
            }
        }
        let out = &mut self.outputs[s];
        out.kind = if pcn_free {
            ContactType::Edge
        } else {
            ContactType::Segment
        };
        out.normal_n = force;
        out.energy_j = energy;
        out.length_m = length;
        out.sticking = false;
    }
}

/// Test data of the contact kernels: uniform numbers in [-0.5, 0.5) from
/// a xorshift generator seeded with `seed` (reproducible, no dependency).
#[cfg(test)]
fn test_uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

#[inline]
fn norm2(x: [f64; 2]) -> f64 {
    (x[0] * x[0] + x[1] * x[1]).sqrt()
}

/// [`SupportContact::configuration_key`] with one more slot: three bits,
/// out of contact (0) or in contact with its kind and whether it sticks;
/// exact up to 21 slots (beyond, two configurations may share a key, which
/// only lets them share their contraction factors).
#[inline]
fn add_to_key(key: u64, slot: &FrictionSlot, kind: ContactType) -> u64 {
    let code = if slot.in_contact {
        1 + 2 * kind as u64 + u64::from(slot.sticking)
    } else {
        0
    };
    key.rotate_left(3) ^ code
}

/// The two components `[t, a]` of the rows times `x` (the support's
/// DOFs): a sliding velocity from velocities, a position from
/// displacements.
fn along_rows(rows: &KinematicRows, x: &[f64]) -> [f64; 2] {
    let n = x.len();
    [dot(&rows[0][..n], x), dot(&rows[1][..n], x)]
}

#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[inline]
fn add_rows(rows: &KinematicRows, force: [f64; 2], f: &mut [f64]) {
    for (i, fi) in f.iter_mut().enumerate() {
        *fi += rows[0][i] * force[0] + rows[1][i] * force[1];
    }
}

/// Project two consecutive nodes' DOFs (support-local offset `o0`) on the
/// bar frame (n, t = e_x x n).
fn local_element(le: f64, u: &[f64], v: &[f64], o0: usize, n: [f64; 2]) -> LocalElement {
    let t = [-n[1], n[0]];
    let mut q = [0.0; 12];
    let mut qdot = [0.0; 12];
    for k in 0..2 {
        let o = o0 + k * DOF_PER_NODE;
        for (dst, src) in [(&mut q, u), (&mut qdot, v)] {
            let g = |d: Dof| src[o + d as usize];
            dst[6 * k] = g(Dof::Ux);
            dst[6 * k + 1] = n[0] * g(Dof::Uy) + n[1] * g(Dof::Uz);
            dst[6 * k + 2] = t[0] * g(Dof::Uy) + t[1] * g(Dof::Uz);
            dst[6 * k + 3] = g(Dof::Rx);
            dst[6 * k + 4] = n[0] * g(Dof::Sy) + n[1] * g(Dof::Sz);
            dst[6 * k + 5] = t[0] * g(Dof::Sy) + t[1] * g(Dof::Sz);
        }
    }
    LocalElement { le_m: le, q, qdot }
}

/// Add local element forces (bar frame) to the support's global DOFs.
fn add_local(nodal: &[f64; 12], o0: usize, n: [f64; 2], f: &mut [f64]) {
    let t = [-n[1], n[0]];
    for k in 0..2 {
        let o = o0 + k * DOF_PER_NODE;
        let l = &nodal[6 * k..6 * k + 6];
        f[o + Dof::Ux as usize] += l[0];
        f[o + Dof::Uy as usize] += l[1] * n[0] + l[2] * t[0];
        f[o + Dof::Uz as usize] += l[1] * n[1] + l[2] * t[1];
        f[o + Dof::Rx as usize] += l[3];
        f[o + Dof::Sy as usize] += l[4] * n[0] + l[5] * t[0];
        f[o + Dof::Sz as usize] += l[4] * n[1] + l[5] * t[1];
    }
}

/// Sliding-velocity rows `[v_t, v_a]` of a contact whose load distribution
/// weights over the element starting at support-local offset `o0` are `w`
/// (see the module docs for the surface-offset terms), written over the
/// support's `nd` DOFs of `rows`.
fn kinematic_rows(w: &LoadWeights, o0: usize, n: [f64; 2], radius: f64, nd: usize, rows: &mut KinematicRows) {
    for r in rows.iter_mut() {
        r[..nd].iter_mut().for_each(|x| *x = 0.0);
    }
    add_kinematic_rows(w, o0, n, radius, 1.0, rows);
}

/// Add `scale` times the sliding-velocity rows of [`kinematic_rows`].
fn add_kinematic_rows(w: &LoadWeights, o0: usize, n: [f64; 2], radius: f64, scale: f64, rows: &mut KinematicRows) {
    let t = [-n[1], n[0]];
    for k in 0..2 {
        let o = o0 + k * DOF_PER_NODE;
        if o + DOF_PER_NODE > MAX_SUPPORT_DOFS {
            // point model: a single node, the second node's weights are 0
            break;
        }
        let (bd, bs) = (scale * w.bending[2 * k], scale * w.bending[2 * k + 1]);
        let (sd, ss) = (scale * w.slope[2 * k], scale * w.slope[2 * k + 1]);
        let lin = scale * w.linear[k];
        // tangential
        rows[0][o + Dof::Uy as usize] += bd * t[0];
        rows[0][o + Dof::Uz as usize] += bd * t[1];
        rows[0][o + Dof::Sy as usize] += bs * t[0];
        rows[0][o + Dof::Sz as usize] += bs * t[1];
        rows[0][o + Dof::Rx as usize] += radius * lin;
        // axial
        rows[1][o + Dof::Ux as usize] += lin;
        rows[1][o + Dof::Uy as usize] -= radius * sd * n[0];
        rows[1][o + Dof::Uz as usize] -= radius * sd * n[1];
        rows[1][o + Dof::Sy as usize] -= radius * ss * n[0];
        rows[1][o + Dof::Sz as usize] -= radius * ss * n[1];
    }
}

#[cfg(test)]
mod key_tests {
    use super::*;

    /// Every configuration of one to three slots (each out of contact, or
    /// in point, segment or edge contact, sticking or sliding: 7 states
    /// a slot) has its own key, and the same configuration always the
    /// same one.
    #[test]
    fn configuration_keys_tell_every_configuration_apart() {
        let kinds = [ContactType::Point, ContactType::Segment, ContactType::Edge];
        // (in contact, kind, sticking) of a slot: 7 states
        let mut states = vec![(false, ContactType::Point, false)];
        for &kind in &kinds {
            for sticking in [false, true] {
                states.push((true, kind, sticking));
            }
        }
        let key = |config: &[usize]| {
            config.iter().fold(0u64, |k, &i| {
                let (in_contact, kind, sticking) = states[i];
                let slot = FrictionSlot {
                    in_contact,
                    sticking,
                    ..FrictionSlot::default()
                };
                add_to_key(k, &slot, kind)
            })
        };
        for n in 1..=3u32 {
            let count = 7usize.pow(n);
            let mut seen = std::collections::HashMap::new();
            for code in 0..count {
                let config: Vec<usize> = (0..n).map(|j| code / 7usize.pow(j) % 7).collect();
                let k = key(&config);
                assert_eq!(k, key(&config));
                if let Some(other) = seen.insert(k, config.clone()) {
                    panic!("{config:?} and {other:?} share the key {k}");
                }
            }
            assert_eq!(seen.len(), count);
        }
        // a slot out of contact adds nothing but a place: all out of
        // contact is key 0, whatever the slot count
        assert_eq!(key(&[0, 0, 0]), 0);
    }
}
