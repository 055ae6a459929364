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
//! - displacement at the support node, per direction and resultant: the
//!   r.m.s. with the mean included, `sqrt(mean(u_y^2 + u_z^2))` for the
//!   resultant (the literal r.m.s., HWD05's definition of `d_rsi`); the
//!   standard deviation (mean removed), `sqrt(var_y + var_z)`; and the mean
//!   (e.g. the static drag deflection). The three satisfy
//!   `rms^2 = mean^2 + std^2` per direction.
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
    displacement: DisplacementSums,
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
            displacement: DisplacementSums::default(),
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
        self.displacement.add(y, z);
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

    /// Statistics of the support-node displacement over the samples taken.
    pub fn displacement(&self) -> &DisplacementSums {
        &self.displacement
    }

    /// Number of samples taken.
    pub fn samples(&self) -> u64 {
        self.displacement.samples()
    }
}

/// A lateral displacement statistic at a point, per direction and
/// resultant (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rms3 {
    /// Lift direction (m).
    pub y: f64,
    /// Drag direction (m).
    pub z: f64,
    /// Resultant (m).
    pub resultant: f64,
}

/// A lateral vector, lift and drag components (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Yz {
    /// Lift direction (m).
    pub y: f64,
    /// Drag direction (m).
    pub z: f64,
}

/// Running sums of a lateral displacement `(u_y, u_z)`, one sample per
/// step, and the statistics of the record they describe.
///
/// The mean square is summed as it is; the variance from the deviations
/// from the first sample, so that a large mean (the static drag deflection,
/// about 9 times the dynamic response in the paper's set-up, or a tube at
/// rest under a static load) does not cancel the digits of the
/// fluctuation.
#[derive(Debug, Clone, Copy, Default)]
pub struct DisplacementSums {
    samples: u64,
    /// The first sample, from which the deviations are summed.
    shift: [f64; 2],
    sum_dev: [f64; 2],
    sum_dev_sq: [f64; 2],
    sum_sq: [f64; 2],
}

impl DisplacementSums {
    /// Add one sample.
    #[inline]
    pub fn add(&mut self, y: f64, z: f64) {
        if self.samples == 0 {
            self.shift = [y, z];
        }
        self.samples += 1;
        for (k, u) in [y, z].into_iter().enumerate() {
            let d = u - self.shift[k];
            self.sum_dev[k] += d;
            self.sum_dev_sq[k] += d * d;
            self.sum_sq[k] += u * u;
        }
    }

    /// Number of samples.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    fn n(&self) -> f64 {
        self.samples.max(1) as f64
    }

    /// Mean `(u_y, u_z)` (m).
    pub fn mean(&self) -> Yz {
        let n = self.n();
        Yz {
            y: self.shift[0] + self.sum_dev[0] / n,
            z: self.shift[1] + self.sum_dev[1] / n,
        }
    }

    /// r.m.s. with the mean included: `sqrt(mean(u_y^2))`,
    /// `sqrt(mean(u_z^2))` and the resultant `sqrt(mean(u_y^2 + u_z^2))`
    /// (m); at the support of the linear support-inactive run the resultant
    /// is HWD05's `d_rsi`.
    pub fn rms(&self) -> Rms3 {
        let n = self.n();
        let (y, z) = (self.sum_sq[0] / n, self.sum_sq[1] / n);
        Rms3 {
            y: y.sqrt(),
            z: z.sqrt(),
            resultant: (y + z).sqrt(),
        }
    }

    /// Standard deviation (mean removed) per direction and the resultant
    /// `sqrt(var_y + var_z)` (m): the r.m.s. of the fluctuating part.
    pub fn std(&self) -> Rms3 {
        let n = self.n();
        let var = |k: usize| ((self.sum_dev_sq[k] - self.sum_dev[k] * self.sum_dev[k] / n) / n).max(0.0);
        let (y, z) = (var(0), var(1));
        Rms3 {
            y: y.sqrt(),
            z: z.sqrt(),
            resultant: (y + z).sqrt(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn displacement_statistics_of_a_sine_on_a_large_mean() {
        // u_y = m + a sin, u_z = -m: rms^2 = m^2 + a^2/2 in y, std = a/sqrt(2)
        let (m, a, n) = (9.0e-5, 1.0e-5, 4000);
        let mut s = DisplacementSums::default();
        for i in 0..n {
            let ph = std::f64::consts::TAU * i as f64 / n as f64;
            s.add(m + a * ph.sin(), -m);
        }
        let (rms, std, mean) = (s.rms(), s.std(), s.mean());
        let rel = |x: f64, y: f64| (x - y).abs() / y;
        // round-off of sums of n = 4000 values: below n eps = 4.4e-13
        let e = [
            rel(rms.y, (m * m + a * a / 2.0).sqrt()),
            rel(rms.resultant, (2.0 * m * m + a * a / 2.0).sqrt()),
            rel(std.y, a / 2f64.sqrt()),
        ];
        assert!(e.iter().all(|e| *e < 4.4e-13), "{e:?}: {rms:?} {std:?}");
        assert_eq!(std.z, 0.0);
        assert!(rel(mean.y, m) < 1e-14 && mean.z == -m);
        assert_eq!(s.samples(), n as u64);
    }
}
