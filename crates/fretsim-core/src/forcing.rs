//! The forcing records of a run, read step by step without holding them
//! whole.
//!
//! A synthesised record that fits in one synthesis block
//! ([`excitation::SYNTHESIS_BLOCK_SAMPLES`]) is synthesised whole, once, as
//! it always was. A longer one is assembled from blocks
//! ([`excitation::BlockLayout`]), each synthesised when a reader first needs
//! it and kept only while it is needed: every block depends only on the
//! seed, the stream and its index, so a block dropped and synthesised again
//! is the same to the bit, and two readers (the linear and the nonlinear
//! run, on two threads) read the same forcing whatever their pace. A
//! measured history is interpolated at each step as it is read.

use std::sync::{Arc, Mutex, Weak};

use crate::case::{FlowConditions, ForceHistory, Spectrum};
use crate::excitation::{self, BlockLayout, BlockSample, ExcitationError, HistoryCursor, SynthesisPlan};

/// The parameters of one synthesised record.
#[derive(Clone)]
pub(crate) struct Synthesis {
    pub spectrum: Spectrum,
    pub flow: FlowConditions,
    pub dt_s: f64,
    pub max_frequency_hz: f64,
    pub seed: u64,
    pub stream: u64,
    pub layout: BlockLayout,
    /// The inverse FFT of a block, shared by the lift and drag records.
    pub plan: SynthesisPlan,
}

impl Synthesis {
    /// Block `j` of the record: its samples, target variance and relative
    /// Parseval error.
    pub fn block(&self, j: usize) -> Result<(Vec<f64>, f64, f64), ExcitationError> {
        let r = excitation::synthesise_planned(
            &*self.plan,
            &self.spectrum,
            &self.flow,
            self.dt_s,
            self.max_frequency_hz,
            self.seed,
            self.stream,
            j as u64,
        )?;
        let perr = if r.target_variance > 0.0 {
            (r.record_variance - r.target_variance).abs() / r.target_variance
        } else {
            0.0
        };
        Ok((r.samples, r.target_variance, perr))
    }
}

struct StoreState {
    /// The block synthesised last, for the next reader.
    newest: Option<(usize, Arc<Vec<f64>>)>,
    /// Earlier blocks, while some reader still holds them.
    held: Vec<(usize, Weak<Vec<f64>>)>,
    worst_parseval: f64,
    error: Option<ExcitationError>,
}

/// The blocks of one long synthesised record, synthesised on demand and
/// shared between readers.
pub(crate) struct BlockStore {
    synthesis: Synthesis,
    state: Mutex<StoreState>,
}

impl BlockStore {
    /// A store holding block 0 already synthesised.
    pub fn new(synthesis: Synthesis, first: Vec<f64>, parseval: f64) -> Self {
        BlockStore {
            synthesis,
            state: Mutex::new(StoreState {
                newest: Some((0, Arc::new(first))),
                held: Vec::new(),
                worst_parseval: parseval,
                error: None,
            }),
        }
    }

    /// Block `j`: the newest, one a reader still holds, or synthesised now
    /// (an error is kept and the block reads as zeros). The store itself
    /// holds only the newest block, so that a reader ahead of the other
    /// leaves it the block it made, and memory stays at the blocks the
    /// readers hold; a reader that falls further behind synthesises its
    /// blocks again (to the same bits).
    fn get(&self, j: usize) -> Arc<Vec<f64>> {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, b)) = st.newest.as_ref().filter(|(k, _)| *k == j) {
            return b.clone();
        }
        st.held.retain(|(_, w)| w.strong_count() > 0);
        if let Some(b) = st.held.iter().find(|(k, _)| *k == j).and_then(|(_, w)| w.upgrade()) {
            return b;
        }
        // the newest block goes to the held ones before the new one comes,
        // so that nobody's block outlives its readers
        if let Some((k, b)) = st.newest.take() {
            st.held.push((k, Arc::downgrade(&b)));
        }
        let block = match self.synthesis.block(j) {
            Ok((samples, _, perr)) => {
                st.worst_parseval = st.worst_parseval.max(perr);
                Arc::new(samples)
            }
            Err(e) => {
                st.error.get_or_insert(e);
                Arc::new(vec![0.0; self.synthesis.layout.block_len])
            }
        };
        st.newest = Some((j, block.clone()));
        block
    }
}

/// One forcing record (per unit length, N/m).
pub(crate) enum Record {
    /// No forcing in this direction.
    Zero,
    /// The whole record, one sample per step.
    Whole(Vec<f64>),
    /// A record in synthesis blocks.
    Blocks(Box<BlockStore>),
}

/// A reader of one [`Record`] at increasing steps.
#[derive(Default)]
struct RecordCursor {
    prev: Option<(usize, Arc<Vec<f64>>)>,
    cur: Option<(usize, Arc<Vec<f64>>)>,
}

impl RecordCursor {
    /// Make block `j` the current one, keeping the one before it when it
    /// was current (for the crossfade).
    fn enter(&mut self, store: &BlockStore, j: usize) {
        if self.cur.as_ref().is_some_and(|(k, _)| *k == j) {
            return;
        }
        let keep = self.cur.take().filter(|(k, _)| *k + 1 == j);
        self.prev = None;
        self.prev = keep;
        self.cur = Some((j, store.get(j)));
    }

    #[inline]
    fn value(&mut self, record: &Record, k: usize) -> f64 {
        match record {
            Record::Zero => 0.0,
            Record::Whole(v) => v[k],
            Record::Blocks(store) => match store.synthesis.layout.locate(k) {
                BlockSample::Solo { block, offset } => {
                    self.enter(store, block);
                    // past the crossfade: the earlier block is done with
                    self.prev = None;
                    self.cur.as_ref().map_or(0.0, |(_, b)| b[offset])
                }
                BlockSample::Fade {
                    block,
                    offset,
                    w_prev,
                    w_next,
                } => {
                    self.enter(store, block);
                    if self.prev.as_ref().is_none_or(|(p, _)| *p + 1 != block) {
                        self.prev = Some((block - 1, store.get(block - 1)));
                    }
                    let hop = store.synthesis.layout.hop;
                    let a = self.prev.as_ref().map_or(0.0, |(_, b)| b[offset + hop]);
                    let b = self.cur.as_ref().map_or(0.0, |(_, b)| b[offset]);
                    w_prev * a + w_next * b
                }
            },
        }
    }
}

/// Forcing records per unit length at every step (N/m), read through
/// [`ForcingRecords::cursor`], and facts about them.
pub struct ForcingRecords<'a> {
    pub(crate) lift: Record,
    pub(crate) drag: Record,
    /// Static drag added to the drag record (N/m).
    pub(crate) static_drag_n_per_m: f64,
    /// A measured history, interpolated at each step instead of the records.
    pub(crate) history: Option<&'a ForceHistory>,
    pub(crate) dt_s: f64,
    /// Largest relative Parseval error of the synthesis of the records
    /// made before the run.
    pub(crate) parseval_relative_error: f64,
    /// r.m.s. turbulence force per unit length F_tur (N/m): resultant of the
    /// fluctuating lift and drag.
    pub f_tur_n_per_m: f64,
    /// Turbulence input power W_tur (W), HWD05 Eq. (30) in the one-sided
    /// per-Hz convention: sum_i S_FF(f_i) J_i^2 L / (4 m). `None` for a
    /// measured history (the linear run's input power is used instead).
    pub w_tur_w: Option<f64>,
}

impl<'a> ForcingRecords<'a> {
    /// A reader of the lift and drag at increasing steps.
    pub fn cursor(&self) -> ForcingCursor<'_> {
        ForcingCursor {
            records: self,
            lift: RecordCursor::default(),
            drag: RecordCursor::default(),
            hy: HistoryCursor::new(),
            hz: HistoryCursor::new(),
        }
    }

    /// Largest relative Parseval error of every synthesis block made so far.
    pub fn parseval_relative_error(&self) -> f64 {
        let mut e = self.parseval_relative_error;
        for r in [&self.lift, &self.drag] {
            if let Record::Blocks(s) = r {
                e = e.max(s.state.lock().unwrap_or_else(|p| p.into_inner()).worst_parseval);
            }
        }
        e
    }

    /// The first error of a synthesis block made while the runs read the
    /// records (the block then read as zeros): a run with one fails.
    pub fn check(&self) -> Result<(), ExcitationError> {
        for r in [&self.lift, &self.drag] {
            if let Record::Blocks(s) = r {
                if let Some(e) = &s.state.lock().unwrap_or_else(|p| p.into_inner()).error {
                    return Err(e.clone());
                }
            }
        }
        Ok(())
    }

    /// Number of synthesis blocks per record (1: synthesised whole, or a
    /// history).
    pub fn blocks(&self) -> usize {
        match (&self.lift, &self.drag) {
            (Record::Blocks(s), _) | (_, Record::Blocks(s)) => s.synthesis.layout.n_blocks,
            _ => 1,
        }
    }
}

/// Reads the forcing of one run at increasing steps (a step may be read
/// again; going back costs a block synthesis at most).
pub struct ForcingCursor<'f> {
    records: &'f ForcingRecords<'f>,
    lift: RecordCursor,
    drag: RecordCursor,
    hy: HistoryCursor,
    hz: HistoryCursor,
}

impl ForcingCursor<'_> {
    /// Lift and drag per unit length at step `k` (N/m), the static drag
    /// included.
    #[inline]
    pub fn loads(&mut self, k: usize) -> [f64; 2] {
        let r = self.records;
        if let Some(h) = r.history {
            let t = k as f64 * r.dt_s;
            return [
                self.hy.value(&h.time_s, &h.fy_n_per_m, t),
                self.hz.value(&h.time_s, &h.fz_n_per_m, t),
            ];
        }
        let lift = self.lift.value(&r.lift, k);
        let drag = self.drag.value(&r.drag, k);
        [
            lift,
            if r.static_drag_n_per_m != 0.0 {
                drag + r.static_drag_n_per_m
            } else {
                drag
            },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::RealFftPlanner;

    /// A store whose later blocks cannot be synthesised (a negative PSD,
    /// behind a block 0 given by hand): such a block reads as zeros, the
    /// first error is kept, and `check` reports it, so that the run fails
    /// instead of running on a silent record.
    #[test]
    fn a_block_that_cannot_be_synthesised_reads_as_zeros_and_is_reported() {
        let layout = BlockLayout::with_block(1000, 256, 32);
        assert!(layout.n_blocks > 2, "{layout:?}");
        let synthesis = Synthesis {
            spectrum: Spectrum::FlatBand {
                f_min_hz: 1.0,
                f_max_hz: 1.0e4,
                psd_n2_per_m2_per_hz: -1.0,
            },
            flow: crate::canonical::hwd05_flow(),
            dt_s: 1e-3,
            max_frequency_hz: 100.0,
            seed: 1,
            stream: 1,
            layout,
            plan: RealFftPlanner::<f64>::new().plan_fft_inverse(layout.block_len),
        };
        let records = ForcingRecords {
            lift: Record::Blocks(Box::new(BlockStore::new(synthesis, vec![1.0; layout.block_len], 0.0))),
            drag: Record::Zero,
            static_drag_n_per_m: 0.0,
            history: None,
            dt_s: 1e-3,
            parseval_relative_error: 0.0,
            f_tur_n_per_m: 0.0,
            w_tur_w: None,
        };
        assert_eq!(records.blocks(), layout.n_blocks);
        let mut c = records.cursor();
        assert_eq!(c.loads(0), [1.0, 0.0]);
        assert!(records.check().is_ok());
        // in block 1, past its crossfade with block 0
        let k = layout.hop + layout.crossfade + 5;
        assert_eq!(c.loads(k), [0.0, 0.0]);
        let e = records.check();
        assert!(matches!(e, Err(ExcitationError::NegativePsd { .. })), "{e:?}");
    }
}
