//! Stub (being replaced).
#![allow(missing_docs, unused_variables)]
use super::segment::{LoadWeights, LocalElement};
pub struct EdgeLoad {
    pub nodal: [f64; 12],
    pub force_n: f64,
    pub penetration_m: f64,
    pub xi_b: f64,
    pub energy_j: f64,
    pub weights: LoadWeights,
    pub penetration_rate_m_per_s: f64,
}
pub fn edge_load(
    el: &LocalElement,
    clearance_m: f64,
    stiffness_n_per_m: f64,
    alpha_s_per_m: f64,
    xi_edge: f64,
    outward: f64,
) -> Option<EdgeLoad> {
    todo!()
}
