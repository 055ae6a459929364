//! Stub (being replaced).
#![allow(missing_docs, unused_variables)]
use crate::case::{FlowConditions, Spectrum};
impl Spectrum {
    pub fn psd(&self, f_hz: f64, flow: &FlowConditions) -> f64 {
        todo!()
    }
    pub fn variance(&self, flow: &FlowConditions, f_max_hz: f64) -> f64 {
        todo!()
    }
}
pub struct SynthesisedRecord {
    pub samples: Vec<f64>,
    pub dt_s: f64,
    pub target_variance: f64,
    pub record_variance: f64,
}
#[derive(Debug, thiserror::Error)]
pub enum ExcitationError {
    #[error("x")]
    X,
}
pub fn synthesise(
    spectrum: &Spectrum,
    flow: &FlowConditions,
    n_samples: usize,
    dt_s: f64,
    max_frequency_hz: f64,
    seed: u64,
    stream: u64,
) -> Result<SynthesisedRecord, ExcitationError> {
    todo!()
}
pub fn welch_psd(x: &[f64], dt_s: f64, segment_len: usize) -> (Vec<f64>, Vec<f64>) {
    todo!()
}
pub fn psd_peak_frequency(freqs: &[f64], psd: &[f64], f_min_hz: f64) -> Option<f64> {
    todo!()
}
pub struct HistoryCursor {
    i: usize,
}
impl HistoryCursor {
    pub fn new() -> Self {
        HistoryCursor { i: 0 }
    }
    pub fn value(&mut self, time_s: &[f64], values: &[f64], t: f64) -> f64 {
        todo!()
    }
}
