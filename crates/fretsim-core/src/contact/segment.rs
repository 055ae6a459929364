//! Stub (being replaced).
#![allow(missing_docs, unused_variables)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalElement {
    pub le_m: f64,
    pub q: [f64; 12],
    pub qdot: [f64; 12],
}
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadWeights {
    pub bending: [f64; 4],
    pub slope: [f64; 4],
    pub linear: [f64; 2],
}
pub struct SegmentLoad {
    pub nodal: [f64; 12],
    pub force_n: f64,
    pub length_m: f64,
    pub energy_j: f64,
    pub weights: LoadWeights,
    pub penetration_rate_weighted: f64,
}
pub fn segment_load(
    el: &LocalElement,
    clearance_m: f64,
    gap_stiffness_n_per_m2: f64,
    alpha_s_per_m: f64,
    xi_lo: f64,
    xi_hi: f64,
) -> Option<SegmentLoad> {
    todo!()
}
pub fn segment_load_closed_form(
    el: &LocalElement,
    clearance_m: f64,
    gap_stiffness_n_per_m2: f64,
    xi_lo: f64,
    xi_hi: f64,
) -> Option<SegmentLoad> {
    todo!()
}
