//! Tube/support interaction statistics, accumulated while stepping
//! (definitions of the physics notes, Sect. 2).
//!
//! Over the analysed record of duration T (transient excluded), sampled at
//! every step with weight dt:
//! - r.m.s. impact force `sqrt(mean(Fn^2))` over the whole record (zeros
//!   included), and over contact time only (`..._in_contact`);
//! - contact ratio: fraction of the record with `Fn > 0`;
//! - impacts per second: number of contact onsets (0 -> > 0) over T; mean
//!   contact duration: contact time over the number of onsets;
//! - normal work rate `W_N = (1/T) int |Fn| |v_slide| dt` (W), the sliding
//!   speed of each contact taken at its load centroid; adherence (sticking)
//!   contributes nothing;
//! - friction power `(1/T) int -F_f . v_slide dt` (W) over sliding
//!   contacts: an adherence (sticking) contact's spring stores and returns
//!   energy, which is not dissipation, so it counts in neither;
//! - segment contact: mean contact length over segment-contact time, and the
//!   r.m.s. contact pressure of HWD05 Eq. (34),
//!   `P_imp = sqrt(mean((F/b)^2))` over the whole record (N/m);
//! - r.m.s. displacement at the support node: of the fluctuating part (mean
//!   removed; the mean, e.g. the static drag deflection, is reported apart),
//!   per direction and resultant `sqrt(var_y + var_z)`.
//!
//! Everything is split by contact type (point, segment, edge); the support
//! totals sum the types.

use crate::contact::{ContactType, SlotOutput};
use serde::Serialize;

/// Running sums of one contact type (or the support total).
#[derive(Debug, Clone, Copy, Default)]
pub struct ForceAccumulator {
    samples: u64,
    contact_samples: u64,
    onsets: u64,
    in_contact: bool,
    sum_f: f64,
    sum_f2: f64,
    max_f: f64,
    sum_work: f64,
    sum_friction: f64,
    sum_len: f64,
    sum_p2: f64,
}

impl ForceAccumulator {
    fn add(&mut self, fn_n: f64, work_w: f64, friction_w: f64, length_m: f64) {
        self.samples += 1;
        let on = fn_n > 0.0;
        if on {
            self.contact_samples += 1;
            if !self.in_contact {
                self.onsets += 1;
            }
            self.sum_f += fn_n;
            self.sum_f2 += fn_n * fn_n;
            self.max_f = self.max_f.max(fn_n);
            self.sum_work += work_w;
            self.sum_friction += friction_w;
            if length_m > 0.0 {
                self.sum_len += length_m;
                self.sum_p2 += (fn_n / length_m).powi(2);
            }
        }
        self.in_contact = on;
    }

    /// Statistics of this accumulator over `duration_s`.
    pub fn finish(&self, duration_s: f64, with_pressure: bool) -> TypeStats {
        let n = self.samples.max(1) as f64;
        let nc = self.contact_samples as f64;
        let dt = duration_s / n;
        TypeStats {
            rms_impact_force_n: (self.sum_f2 / n).sqrt(),
            rms_impact_force_in_contact_n: if nc > 0.0 { (self.sum_f2 / nc).sqrt() } else { 0.0 },
            mean_impact_force_n: self.sum_f / n,
            max_impact_force_n: self.max_f,
            contact_ratio: nc / n,
            impacts_per_s: self.onsets as f64 / duration_s,
            mean_contact_duration_s: if self.onsets > 0 {
                nc * dt / self.onsets as f64
            } else {
                0.0
            },
            normal_work_rate_w: self.sum_work / n,
            friction_power_w: self.sum_friction / n,
            rms_contact_pressure_n_per_m: with_pressure.then(|| (self.sum_p2 / n).sqrt()),
            mean_contact_length_m: with_pressure.then(|| if nc > 0.0 { self.sum_len / nc } else { 0.0 }),
        }
    }
}

/// Statistics of one contact type, or of a support's total force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TypeStats {
    /// r.m.s. normal force over the whole analysed record (N).
    #[serde(rename = "rms_impact_force_N")]
    pub rms_impact_force_n: f64,
    /// r.m.s. normal force over contact time only (N).
    #[serde(rename = "rms_impact_force_in_contact_N")]
    pub rms_impact_force_in_contact_n: f64,
    /// Mean normal force over the record (N).
    #[serde(rename = "mean_impact_force_N")]
    pub mean_impact_force_n: f64,
    /// Largest normal force (N).
    #[serde(rename = "max_impact_force_N")]
    pub max_impact_force_n: f64,
    /// Fraction of the record in contact.
    pub contact_ratio: f64,
    /// Contact onsets per second (1/s).
    pub impacts_per_s: f64,
    /// Mean duration of one contact (s).
    pub mean_contact_duration_s: f64,
    /// Normal work rate W_N (W).
    #[serde(rename = "normal_work_rate_W")]
    pub normal_work_rate_w: f64,
    /// Power dissipated by friction (W).
    #[serde(rename = "friction_power_W")]
    pub friction_power_w: f64,
    /// r.m.s. segment contact pressure, Eq. (34) (N/m); segment only.
    #[serde(rename = "rms_contact_pressure_N_per_m", skip_serializing_if = "Option::is_none")]
    pub rms_contact_pressure_n_per_m: Option<f64>,
    /// Mean segment contact length over segment-contact time (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_contact_length_m: Option<f64>,
}

/// Running statistics of one support.
#[derive(Debug, Clone)]
pub struct SupportAccumulator {
    /// Support total.
    pub total: ForceAccumulator,
    /// Per contact type, indexed by [`ContactType::index`].
    pub by_type: [ForceAccumulator; 3],
    samples: u64,
    sum_y: f64,
    sum_z: f64,
    sum_y2: f64,
    sum_z2: f64,
    /// Decimated lift and drag displacement at the support node, for the PSD.
    pub psd_y: Vec<f64>,
    /// See `psd_y`.
    pub psd_z: Vec<f64>,
    decimation: usize,
    block: usize,
    acc_y: f64,
    acc_z: f64,
}

impl SupportAccumulator {
    /// New accumulator; displacements are block-averaged over `decimation`
    /// steps for the PSD record (`capacity` samples reserved).
    pub fn new(decimation: usize, capacity: usize) -> Self {
        SupportAccumulator {
            total: ForceAccumulator::default(),
            by_type: [ForceAccumulator::default(); 3],
            samples: 0,
            sum_y: 0.0,
            sum_z: 0.0,
            sum_y2: 0.0,
            sum_z2: 0.0,
            psd_y: Vec::with_capacity(capacity),
            psd_z: Vec::with_capacity(capacity),
            decimation: decimation.max(1),
            block: 0,
            acc_y: 0.0,
            acc_z: 0.0,
        }
    }

    /// Add one step: the support's slot outputs and the PCN displacement.
    pub fn add(&mut self, outputs: &[SlotOutput], y: f64, z: f64) {
        let mut f = [0.0; 3];
        let mut w = [0.0; 3];
        let mut pf = [0.0; 3];
        let mut len = [0.0; 3];
        for o in outputs {
            if o.normal_n <= 0.0 {
                continue;
            }
            let k = o.kind.index();
            f[k] += o.normal_n;
            let v = o.slide_velocity;
            let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
            if !o.sticking {
                w[k] += o.normal_n * speed;
                pf[k] -= o.friction_n[0] * v[0] + o.friction_n[1] * v[1];
            }
            len[k] += o.length_m;
        }
        for t in ContactType::ALL {
            let k = t.index();
            self.by_type[k].add(f[k], w[k], pf[k], len[k]);
        }
        self.total.add(f.iter().sum(), w.iter().sum(), pf.iter().sum(), 0.0);
        self.samples += 1;
        self.sum_y += y;
        self.sum_z += z;
        self.sum_y2 += y * y;
        self.sum_z2 += z * z;
        self.acc_y += y;
        self.acc_z += z;
        self.block += 1;
        if self.block == self.decimation {
            let d = self.decimation as f64;
            self.psd_y.push(self.acc_y / d);
            self.psd_z.push(self.acc_z / d);
            self.block = 0;
            self.acc_y = 0.0;
            self.acc_z = 0.0;
        }
    }

    /// r.m.s. of the fluctuating displacement (mean removed) `[y, z,
    /// resultant]` (m).
    pub fn rms_displacement(&self) -> [f64; 3] {
        let n = self.samples.max(1) as f64;
        let y = (self.sum_y2 / n - (self.sum_y / n).powi(2)).max(0.0);
        let z = (self.sum_z2 / n - (self.sum_z / n).powi(2)).max(0.0);
        [y.sqrt(), z.sqrt(), (y + z).sqrt()]
    }

    /// Mean displacement `[y, z]` (m).
    pub fn mean_displacement(&self) -> [f64; 2] {
        let n = self.samples.max(1) as f64;
        [self.sum_y / n, self.sum_z / n]
    }

    /// Number of samples taken.
    pub fn samples(&self) -> u64 {
        self.samples
    }
}
