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
//! - its impact and sliding parts `W_N = W_impact + W_sliding`, by contact
//!   episode ([`EpisodeLimit`]): an episode of a contact surface runs from
//!   its onset to its separation; one shorter than the limit
//!   (`solver.impact_max_duration_s`, by default half the period of the
//!   tube's lowest flexural mode with supports inactive) is an impact, a
//!   longer one sustained rubbing, and all of its work counts as impact or
//!   as sliding work. The work of an episode is summed while it lasts and
//!   assigned when it ends; an episode still open at the end of the record
//!   is assigned by its duration so far
//!   ([`SupportAccumulator::close_episodes`]);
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
//!
//! Per bar ([`BarAccumulator`]): the same sums for each contact surface of
//! the support (each flat bar of a pair or lattice, the single surface of a
//! drilled hole), from that surface's normal force and the sliding speed of
//! its load centroid. The support's normal force, work rate and friction
//! power per sample are the sums over its bars, so the bars' mean forces,
//! work rates and friction powers add up to the support's (the r.m.s. force
//! and the contact ratio do not add). The episodes of the impact / sliding
//! split are those of each surface (a bar's onset to its separation,
//! whatever its contact type in between); the support's and each contact
//! type's impact and sliding work are the sums over the surfaces' episodes,
//! so they add up as the work rate does.

use crate::contact::{ContactType, SlotOutput};
use crate::excitation::WelchAccumulator;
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
    sum_impact_work: f64,
    sum_sliding_work: f64,
    sum_friction: f64,
    sum_len: f64,
    sum_p2: f64,
}

impl ForceAccumulator {
    /// A sample without contact: what [`ForceAccumulator::add`] does with
    /// a zero force (it adds nothing to the sums).
    #[inline]
    fn add_free(&mut self) {
        self.samples += 1;
        self.in_contact = false;
    }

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

    /// Assign the work of one ended contact episode (the sum of its
    /// samples' `F_n |v|`, W) to the impact or the sliding work.
    fn add_episode(&mut self, work_w: f64, impact: bool) {
        if impact {
            self.sum_impact_work += work_w;
        } else {
            self.sum_sliding_work += work_w;
        }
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
            impact_work_rate_w: self.sum_impact_work / n,
            sliding_work_rate_w: self.sum_sliding_work / n,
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
    /// The part of W_N done in contact episodes shorter than the impact
    /// limit (W).
    #[serde(rename = "impact_work_rate_W")]
    pub impact_work_rate_w: f64,
    /// The part of W_N done in longer (rubbing) contact episodes (W).
    #[serde(rename = "sliding_work_rate_W")]
    pub sliding_work_rate_w: f64,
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

/// The rule that tells an impact from sustained rubbing: a contact episode
/// of `steps` samples of `dt_s` is an impact when `steps dt_s <
/// max_duration_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeLimit {
    /// The sampling step (s).
    pub dt_s: f64,
    /// The longest duration (s, exclusive) of an impact.
    pub max_duration_s: f64,
}

impl Default for EpisodeLimit {
    /// No limit: every episode is an impact.
    fn default() -> Self {
        EpisodeLimit {
            dt_s: 0.0,
            max_duration_s: f64::INFINITY,
        }
    }
}

impl EpisodeLimit {
    /// Is an episode of `steps` samples an impact?
    #[inline]
    pub fn is_impact(&self, steps: u64) -> bool {
        (steps as f64) * self.dt_s < self.max_duration_s
    }
}

/// Running statistics of one contact surface (bar) of a support.
#[derive(Debug, Clone, Copy, Default)]
pub struct BarAccumulator {
    /// Bar total.
    pub total: ForceAccumulator,
    /// Per contact type, indexed by [`ContactType::index`].
    pub by_type: [ForceAccumulator; 3],
    /// Samples of the open contact episode (0: not in contact).
    episode_steps: u64,
    /// Work of the open episode per contact type (sums of `F_n |v|`, W).
    episode_work: [f64; 3],
}

/// Running statistics of one support.
#[derive(Debug, Clone)]
pub struct SupportAccumulator {
    /// Support total.
    pub total: ForceAccumulator,
    /// Per contact type, indexed by [`ContactType::index`].
    pub by_type: [ForceAccumulator; 3],
    /// Per contact surface, in slot order (one per bar; one for a drilled
    /// hole); sized by the first [`SupportAccumulator::add`].
    pub bars: Vec<BarAccumulator>,
    episode_limit: EpisodeLimit,
    displacement: DisplacementSums,
    /// Welch PSD of the decimated lift and drag displacement at the support
    /// node, accumulated online.
    psd: [WelchAccumulator; 2],
    decimation: usize,
    block: usize,
    acc_y: f64,
    acc_z: f64,
}

impl SupportAccumulator {
    /// New accumulator; displacements are block-averaged over `decimation`
    /// steps for the PSD record of `psd_len` samples at `psd_dt_s`, whose
    /// Welch estimate takes segments of `segment_len`
    /// ([`WelchAccumulator`]).
    pub fn new(decimation: usize, psd_len: usize, psd_dt_s: f64, segment_len: usize) -> Self {
        let welch = WelchAccumulator::new(psd_len, psd_dt_s, segment_len);
        SupportAccumulator {
            total: ForceAccumulator::default(),
            by_type: [ForceAccumulator::default(); 3],
            bars: Vec::new(),
            episode_limit: EpisodeLimit::default(),
            displacement: DisplacementSums::default(),
            psd: [welch.clone(), welch],
            decimation: decimation.max(1),
            block: 0,
            acc_y: 0.0,
            acc_z: 0.0,
        }
    }

    /// The same with the impact limit of the work-rate split (without it
    /// every episode is an impact).
    pub fn with_episode_limit(mut self, limit: EpisodeLimit) -> Self {
        self.episode_limit = limit;
        self
    }

    /// Assign the work of bar `k`'s open episode to the impact or the
    /// sliding work of the bar, the support and their contact types, and
    /// close it.
    fn end_episode(&mut self, k: usize) {
        let bar = &mut self.bars[k];
        let impact = self.episode_limit.is_impact(bar.episode_steps);
        let mut total = 0.0;
        for t in 0..3 {
            let w = bar.episode_work[t];
            bar.by_type[t].add_episode(w, impact);
            self.by_type[t].add_episode(w, impact);
            total += w;
        }
        bar.total.add_episode(total, impact);
        self.total.add_episode(total, impact);
        bar.episode_steps = 0;
        bar.episode_work = [0.0; 3];
    }

    /// Close the contact episodes still open at the end of the record,
    /// each classed by its duration so far. Call once, after the last
    /// [`SupportAccumulator::add`]: before it, the work of open episodes is
    /// in the work rate but in neither of its parts.
    pub fn close_episodes(&mut self) {
        for k in 0..self.bars.len() {
            if self.bars[k].episode_steps > 0 {
                self.end_episode(k);
            }
        }
    }

    /// Add one step: the support's slot outputs and the PCN displacement.
    pub fn add(&mut self, outputs: &[SlotOutput], y: f64, z: f64) {
        let mut f = [0.0; 3];
        let mut w = [0.0; 3];
        let mut pf = [0.0; 3];
        let mut len = [0.0; 3];
        if self.bars.len() < outputs.len() {
            self.bars.resize(outputs.len(), BarAccumulator::default());
        }
        if !outputs.iter().any(|o| o.normal_n > 0.0) {
            // no contact (most steps of an impacting tube): every force
            // accumulator takes a zero sample, and open episodes end
            for j in 0..outputs.len() {
                let bar = &mut self.bars[j];
                bar.total.add_free();
                bar.by_type.iter_mut().for_each(ForceAccumulator::add_free);
                if bar.episode_steps > 0 {
                    self.end_episode(j);
                }
            }
            self.by_type.iter_mut().for_each(ForceAccumulator::add_free);
            self.total.add_free();
            self.add_displacement(y, z);
            return;
        }
        for (j, o) in outputs.iter().enumerate() {
            let bar = &mut self.bars[j];
            let k = o.kind.index();
            let (mut fb, mut wb, mut pb, mut lb) = (0.0, 0.0, 0.0, 0.0);
            if o.normal_n > 0.0 {
                fb = o.normal_n;
                let v = o.slide_velocity;
                let speed = (v[0] * v[0] + v[1] * v[1]).sqrt();
                if !o.sticking {
                    wb = o.normal_n * speed;
                    pb = -(o.friction_n[0] * v[0] + o.friction_n[1] * v[1]);
                }
                lb = o.length_m;
                f[k] += fb;
                w[k] += wb;
                pf[k] += pb;
                len[k] += lb;
            }
            // every type of the bar gets a sample (zero when it is not the
            // bar's current type), as at support level
            for t in ContactType::ALL {
                let on = t.index() == k;
                let z = |x: f64| if on { x } else { 0.0 };
                bar.by_type[t.index()].add(z(fb), z(wb), z(pb), z(lb));
            }
            bar.total.add(fb, wb, pb, 0.0);
            if fb > 0.0 {
                bar.episode_steps += 1;
                bar.episode_work[k] += wb;
            } else if bar.episode_steps > 0 {
                self.end_episode(j);
            }
        }
        for t in ContactType::ALL {
            let k = t.index();
            self.by_type[k].add(f[k], w[k], pf[k], len[k]);
        }
        self.total.add(f.iter().sum(), w.iter().sum(), pf.iter().sum(), 0.0);
        self.add_displacement(y, z);
    }

    /// The displacement sums and the PSD's block average of one step.
    #[inline]
    fn add_displacement(&mut self, y: f64, z: f64) {
        self.displacement.add(y, z);
        self.acc_y += y;
        self.acc_z += z;
        self.block += 1;
        if self.block == self.decimation {
            let d = self.decimation as f64;
            self.psd[0].push(self.acc_y / d);
            self.psd[1].push(self.acc_z / d);
            self.block = 0;
            self.acc_y = 0.0;
            self.acc_z = 0.0;
        }
    }

    /// Welch PSD of the lift and drag displacement (m^2/Hz): `[(frequencies,
    /// psd_y), (frequencies, psd_z)]`.
    pub fn psd(&self) -> [(Vec<f64>, Vec<f64>); 2] {
        [self.psd[0].finish(), self.psd[1].finish()]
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

#[cfg(test)]
mod scripted_histories {
    //! Scripted contact histories whose statistics follow by hand: every
    //! expected number below is worked out in the comments from the script,
    //! not from the accumulator.
    use super::*;

    /// Relative closeness; the sums are of a few hundred terms of exact or
    /// nearly exact binary values, so 1e-12 is round-off with margin.
    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
    }

    fn slot(kind: ContactType, fn_n: f64, v: [f64; 2], friction: [f64; 2], sticking: bool, b: f64) -> SlotOutput {
        SlotOutput {
            kind,
            normal_n: fn_n,
            friction_n: friction,
            slide_velocity: v,
            sticking,
            length_m: b,
            ..SlotOutput::default()
        }
    }

    /// Two bars of a point support, 1000 steps of 1 ms (T = 1 s):
    /// - bar 0, steps 100..110: Fn = 2 N, sliding at v = (3, 4) mm/s
    ///   (|v| = 5 mm/s) against friction -mu Fn v/|v| = (-0.12, -0.16) N;
    /// - bar 0, steps 300..330: Fn = 4 N, sticking at rest, friction
    ///   (0.3, 0) N;
    /// - bar 1, steps 320..340: Fn = 1 N, sliding at v = (-10, 0) mm/s,
    ///   friction (0.1, 0) N (it overlaps bar 0: one impact of the support);
    /// - bar 1, step 900: Fn = 10 N, sliding at v = (0, 2) mm/s, friction
    ///   (0, -1) N.
    fn point_history() -> SupportAccumulator {
        let mut acc = SupportAccumulator::new(1, 1000, 1e-4, 16);
        let off = SlotOutput::default();
        for k in 0..1000 {
            let b0 = match k {
                100..110 => slot(ContactType::Point, 2.0, [3e-3, 4e-3], [-0.12, -0.16], false, 0.0),
                300..330 => slot(ContactType::Point, 4.0, [0.0, 0.0], [0.3, 0.0], true, 0.0),
                _ => off,
            };
            let b1 = match k {
                320..340 => slot(ContactType::Point, 1.0, [-1e-2, 0.0], [0.1, 0.0], false, 0.0),
                900 => slot(ContactType::Point, 10.0, [0.0, 2e-3], [0.0, -1.0], false, 0.0),
                _ => off,
            };
            acc.add(&[b0, b1], 0.0, 0.0);
        }
        acc
    }

    #[test]
    fn point_history_impacts_durations_and_forces() {
        let acc = point_history();
        // support force: 2 N x 10 steps, 4 N x 20, 5 N x 10 (both bars),
        // 1 N x 10, 10 N x 1: 51 contact steps in three impacts (starting
        // at steps 100, 300 and 900)
        for s in [
            acc.total.finish(1.0, false),
            acc.by_type[ContactType::Point.index()].finish(1.0, false),
        ] {
            assert_eq!(s.impacts_per_s, 3.0, "{s:?}");
            assert!(close(s.mean_contact_duration_s, 0.051 / 3.0), "{s:?}");
            assert!(close(s.contact_ratio, 0.051), "{s:?}");
            // sum F = 20 + 80 + 50 + 10 + 10 = 170 N over 1000 steps
            assert!(close(s.mean_impact_force_n, 0.17), "{s:?}");
            // sum F^2 = 40 + 320 + 250 + 10 + 100 = 720 N^2
            assert!(close(s.rms_impact_force_n, 0.72f64.sqrt()), "{s:?}");
            assert!(
                close(s.rms_impact_force_in_contact_n, (720.0f64 / 51.0).sqrt()),
                "{s:?}"
            );
            assert_eq!(s.max_impact_force_n, 10.0);
            // W_N: sliding samples only, Fn |v|: 10 x 2 x 5e-3 + 20 x 1 x
            // 1e-2 + 10 x 2e-3 = 0.32 W over 1000 steps (the sticking bar
            // adds nothing)
            assert!(close(s.normal_work_rate_w, 3.2e-4), "{s:?}");
            // friction power -F . v: 10 x 1e-3 + 20 x 1e-3 + 2e-3 = 0.032 W
            // over 1000 steps; every sliding sample is at mu = 0.1, so it is
            // mu W_N
            assert!(close(s.friction_power_w, 3.2e-5), "{s:?}");
            assert_eq!(s.rms_contact_pressure_n_per_m, None);
        }
        // no segment or edge contact in a point support: zeros, not the
        // NaN of 0/0 (summaries must stay finite)
        for t in [ContactType::Segment, ContactType::Edge] {
            let s = acc.by_type[t.index()].finish(1.0, true);
            assert_eq!(s.contact_ratio, 0.0);
            assert_eq!(s.impacts_per_s, 0.0);
            assert_eq!(s.mean_contact_duration_s, 0.0);
            assert_eq!(s.rms_impact_force_n, 0.0);
            assert_eq!(s.rms_impact_force_in_contact_n, 0.0);
            assert_eq!(s.max_impact_force_n, 0.0);
            assert_eq!(s.rms_contact_pressure_n_per_m, Some(0.0));
            assert_eq!(s.mean_contact_length_m, Some(0.0));
        }
    }

    #[test]
    fn bars_add_up_to_the_support() {
        // point history, per bar by hand: bar 0 has 10 x 2 N sliding at
        // 5 mm/s and 30 x 4 N sticking; bar 1 has 20 x 1 N at 10 mm/s and
        // 1 x 10 N at 2 mm/s (1000 samples of 1 ms)
        let acc = point_history();
        assert_eq!(acc.bars.len(), 2);
        let b: Vec<TypeStats> = acc.bars.iter().map(|b| b.total.finish(1.0, false)).collect();
        assert!(close(b[0].normal_work_rate_w, 1e-4), "{:?}", b[0]);
        assert!(close(b[1].normal_work_rate_w, 2.2e-4), "{:?}", b[1]);
        assert!(close(b[0].mean_impact_force_n, 0.14));
        assert!(close(b[1].mean_impact_force_n, 0.03));
        assert!(close(b[0].contact_ratio, 0.04) && close(b[1].contact_ratio, 0.021));
        // bar 0: sum F^2 = 40 + 480 = 520 N^2
        assert!(close(b[0].rms_impact_force_n, 0.52f64.sqrt()));
        assert_eq!((b[0].impacts_per_s, b[1].impacts_per_s), (2.0, 2.0));
        let s = acc.total.finish(1.0, false);
        type Getter = fn(&TypeStats) -> f64;
        let getters: [(Getter, &str); 3] = [
            (|t| t.normal_work_rate_w, "work rate"),
            (|t| t.mean_impact_force_n, "mean force"),
            (|t| t.friction_power_w, "friction power"),
        ];
        for (get, name) in getters {
            let sum: f64 = b.iter().map(get).sum();
            assert!(close(sum, get(&s)), "{name}: bars {sum}, support {}", get(&s));
        }
        // the bar's types: all point contact here, the others zero
        for bar in &acc.bars {
            let p = bar.by_type[ContactType::Point.index()].finish(1.0, false);
            assert_eq!(p, bar.total.finish(1.0, false));
            let e = bar.by_type[ContactType::Edge.index()].finish(1.0, false);
            assert_eq!((e.contact_ratio, e.normal_work_rate_w), (0.0, 0.0));
        }
    }

    #[test]
    fn bars_of_a_finite_width_support_split_by_type() {
        // width history: slot 0 has edge then segment contact, slot 1 edge
        // only, all sliding at 1 mm/s (2000 samples)
        let acc = width_history();
        let t = 1.0;
        let seg = |k: usize| acc.bars[k].by_type[ContactType::Segment.index()].finish(t, true);
        let edge = |k: usize| acc.bars[k].by_type[ContactType::Edge.index()].finish(t, true);
        // slot 0: edge 5 x 0.5 N, segment 80 N; slot 1: edge 4 x 0.8 N
        assert!(close(edge(0).normal_work_rate_w, 2.5 * 1e-3 / 2000.0));
        assert!(close(seg(0).normal_work_rate_w, 80.0 * 1e-3 / 2000.0));
        assert!(close(edge(1).normal_work_rate_w, 3.2 * 1e-3 / 2000.0));
        assert_eq!(seg(1).contact_ratio, 0.0);
        // the Eq. (34) pressure of a bar is the support's when one bar
        // carries all the segment contact
        let support_seg = acc.by_type[ContactType::Segment.index()].finish(t, true);
        assert_eq!(
            seg(0).rms_contact_pressure_n_per_m,
            support_seg.rms_contact_pressure_n_per_m
        );
        for ty in ContactType::ALL {
            let sum: f64 = (0..2)
                .map(|k| acc.bars[k].by_type[ty.index()].finish(t, false).normal_work_rate_w)
                .sum();
            assert!(close(sum, acc.by_type[ty.index()].finish(t, false).normal_work_rate_w) || sum == 0.0);
        }
    }

    #[test]
    fn an_impact_that_fills_the_record_counts_once() {
        // in contact from the first to the last sample: one onset, and the
        // contact lasts the whole record
        let mut acc = SupportAccumulator::new(1, 10, 1e-4, 16);
        for _ in 0..10 {
            acc.add(
                &[slot(ContactType::Point, 3.0, [0.0; 2], [0.0; 2], true, 0.0)],
                0.0,
                0.0,
            );
        }
        let s = acc.total.finish(0.01, false);
        assert_eq!(s.impacts_per_s, 100.0);
        assert!(close(s.mean_contact_duration_s, 0.01));
        assert_eq!(s.contact_ratio, 1.0);
        assert_eq!(s.normal_work_rate_w, 0.0, "sticking all along");
    }

    /// One bar of a finite-width support, 2000 steps of 0.5 ms (T = 1 s):
    /// - steps 500..505: edge contact, 0.5 N; then without a break segment
    ///   contact, F = 3 N on b = 5 mm (F/b = 600 N/m) over steps 505..515
    ///   and F = 1 N on b = 2.5 mm (400 N/m) over steps 515..525;
    /// - steps 1000..1004 (a second slot): edge contact, 0.8 N;
    /// - steps 1500..1520: segment contact, F = 2 N on b = 4 mm (500 N/m).
    fn width_history() -> SupportAccumulator {
        let mut acc = SupportAccumulator::new(1, 2000, 1e-4, 16);
        let off = SlotOutput::default();
        let sliding = |kind, f: f64, b| slot(kind, f, [0.0, 1e-3], [0.0, -0.1 * f], false, b);
        for k in 0..2000 {
            let s0 = match k {
                500..505 => sliding(ContactType::Edge, 0.5, 0.0),
                505..515 => sliding(ContactType::Segment, 3.0, 5e-3),
                515..525 => sliding(ContactType::Segment, 1.0, 2.5e-3),
                1500..1520 => sliding(ContactType::Segment, 2.0, 4e-3),
                _ => off,
            };
            let s1 = match k {
                1000..1004 => sliding(ContactType::Edge, 0.8, 0.0),
                _ => off,
            };
            acc.add(&[s0, s1], 0.0, 0.0);
        }
        acc
    }

    #[test]
    fn width_history_splits_edge_and_segment_and_gives_eq34_pressure() {
        let acc = width_history();
        let t = 1.0;
        // the support: impacts at steps 500 (edge then segment without a
        // break), 1000 and 1500; 25 + 4 + 20 = 49 contact steps of 0.5 ms
        let total = acc.total.finish(t, false);
        assert_eq!(total.impacts_per_s, 3.0);
        assert!(close(total.mean_contact_duration_s, 49.0 * 5e-4 / 3.0), "{total:?}");
        assert!(close(total.contact_ratio, 49.0 / 2000.0));
        assert_eq!(total.max_impact_force_n, 3.0);
        // edge: onsets at 500 and 1000, 5 + 4 steps
        let edge = acc.by_type[ContactType::Edge.index()].finish(t, false);
        assert_eq!(edge.impacts_per_s, 2.0);
        assert!(close(edge.mean_contact_duration_s, 9.0 * 5e-4 / 2.0), "{edge:?}");
        assert_eq!(edge.max_impact_force_n, 0.8);
        // an edge contact has no contact length: it adds nothing to the
        // pressure of Eq. (34), which divides by the length
        let edge_p = acc.by_type[ContactType::Edge.index()].finish(t, true);
        assert_eq!(edge_p.rms_contact_pressure_n_per_m, Some(0.0));
        assert_eq!(edge_p.mean_contact_length_m, Some(0.0));
        // sum F^2 = 5 x 0.25 + 4 x 0.64 = 3.81 N^2 over 2000 samples
        assert!(close(edge.rms_impact_force_n, (3.81f64 / 2000.0).sqrt()), "{edge:?}");
        // segment: onsets at 505 (the switch from edge) and 1500, 40 steps
        let seg = acc.by_type[ContactType::Segment.index()].finish(t, true);
        assert_eq!(seg.impacts_per_s, 2.0);
        assert!(close(seg.mean_contact_duration_s, 40.0 * 5e-4 / 2.0), "{seg:?}");
        // Eq. (34) over the whole record: sum (F/b)^2 = 10 x 600^2 + 10 x
        // 400^2 + 20 x 500^2 = 1.02e7 (N/m)^2 over 2000 samples
        let p = seg.rms_contact_pressure_n_per_m.unwrap();
        assert!(close(p, (1.02e7f64 / 2000.0).sqrt()), "P_imp {p} N/m");
        // contact length: mean over segment-contact time, (10 x 5 + 10 x
        // 2.5 + 20 x 4) mm / 40 = 3.875 mm
        let b = seg.mean_contact_length_m.unwrap();
        assert!(close(b, 3.875e-3), "b {b} m");
        // sliding at 1 mm/s throughout: W_N = sum Fn x 1e-3 / 2000, the
        // friction power mu W_N
        // segment sum Fn = 30 + 10 + 40 = 80 N
        assert!(close(seg.normal_work_rate_w, 80.0 * 1e-3 / 2000.0), "{seg:?}");
        assert!(close(seg.friction_power_w, 0.1 * seg.normal_work_rate_w), "{seg:?}");
        // the total sums the types
        assert!(close(
            total.normal_work_rate_w,
            seg.normal_work_rate_w + edge.normal_work_rate_w
        ));
        assert!(close(
            total.mean_impact_force_n,
            seg.mean_impact_force_n + edge.mean_impact_force_n
        ));
    }

    /// A finite-width support of two bars, 1024 steps of dt = 1/1024 s
    /// (T = 1 s; dt and the limit 5 dt are exact binary numbers, so an
    /// episode of exactly 5 steps sits on the limit), impact limit 5 dt.
    /// Every contact sample below does 0.01 W of work (F_n |v|) unless it
    /// sticks:
    /// - bar 0, steps 100..104: segment, 2 N at |v| = 5 mm/s: 4 steps,
    ///   an impact, 0.04;
    /// - bar 0, steps 200..210: segment, 1 N at 10 mm/s: 10 steps, sliding,
    ///   0.10;
    /// - bar 0, steps 300..305: segment, 4 N at 2.5 mm/s: 5 steps, on the
    ///   limit, so not below it: sliding, 0.05;
    /// - bar 0, steps 600..602 edge (0.5 N at 20 mm/s) then without a break
    ///   602..610 segment (2 N at 5 mm/s): one episode of 10 steps, sliding:
    ///   0.02 edge and 0.08 segment work (the edge part alone would be a
    ///   2-step impact: the episode is the surface's, not the type's);
    /// - bar 0, steps 700..706: segment, 3 N sticking: sliding, no work;
    /// - bar 0, steps 1016..1024: segment, 1 N at 10 mm/s, open at the end:
    ///   8 steps so far, sliding, 0.08;
    /// - bar 1, steps 205..207: edge, 1 N at 10 mm/s: 2 steps, an impact
    ///   (while bar 0 rubs: the support's own contact is one long one),
    ///   0.02;
    /// - bar 1, steps 1022..1024: edge, 1 N at 10 mm/s, open at the end:
    ///   2 steps so far, an impact, 0.02.
    fn episode_history() -> SupportAccumulator {
        let dt = 1.0 / 1024.0;
        let limit = EpisodeLimit {
            dt_s: dt,
            max_duration_s: 5.0 * dt,
        };
        let mut acc = SupportAccumulator::new(1, 1024, dt, 16).with_episode_limit(limit);
        let off = SlotOutput::default();
        let seg = |f: f64, v: [f64; 2]| slot(ContactType::Segment, f, v, [0.0; 2], false, 2e-3);
        let edge = |f: f64, v: [f64; 2]| slot(ContactType::Edge, f, v, [0.0; 2], false, 0.0);
        for k in 0..1024 {
            let b0 = match k {
                100..104 => seg(2.0, [3e-3, 4e-3]),
                200..210 => seg(1.0, [1e-2, 0.0]),
                300..305 => seg(4.0, [0.0, 2.5e-3]),
                600..602 => edge(0.5, [0.0, 2e-2]),
                602..610 => seg(2.0, [0.0, -5e-3]),
                700..706 => slot(ContactType::Segment, 3.0, [0.0; 2], [0.1, 0.0], true, 2e-3),
                1016..1024 => seg(1.0, [-1e-2, 0.0]),
                _ => off,
            };
            let b1 = match k {
                205..207 | 1022..1024 => edge(1.0, [1e-2, 0.0]),
                _ => off,
            };
            acc.add(&[b0, b1], 0.0, 0.0);
        }
        acc
    }

    #[test]
    fn episodes_split_the_work_rate_into_impact_and_sliding() {
        let mut acc = episode_history();
        let n = 1024.0;
        let (seg, edge) = (ContactType::Segment.index(), ContactType::Edge.index());
        // before the open episodes are closed their work (0.08 on bar 0,
        // 0.02 on bar 1) is in W_N but in neither part
        let s = acc.total.finish(1.0, false);
        assert!(close(s.normal_work_rate_w, 0.41 / n), "{s:?}");
        assert!(close(s.impact_work_rate_w + s.sliding_work_rate_w, 0.31 / n), "{s:?}");
        acc.close_episodes();
        // (impact, sliding) work by hand from the script, over 1024 samples
        let want: [(&str, TypeStats, f64, f64); 7] = [
            ("support", acc.total.finish(1.0, false), 0.08, 0.33),
            ("support segment", acc.by_type[seg].finish(1.0, true), 0.04, 0.31),
            ("support edge", acc.by_type[edge].finish(1.0, false), 0.04, 0.02),
            ("bar 0", acc.bars[0].total.finish(1.0, false), 0.04, 0.33),
            ("bar 0 segment", acc.bars[0].by_type[seg].finish(1.0, true), 0.04, 0.31),
            ("bar 0 edge", acc.bars[0].by_type[edge].finish(1.0, false), 0.0, 0.02),
            ("bar 1", acc.bars[1].total.finish(1.0, false), 0.04, 0.0),
        ];
        for (name, s, impact, sliding) in want {
            assert!(close(s.impact_work_rate_w, impact / n), "{name}: {s:?}");
            assert!(close(s.sliding_work_rate_w, sliding / n), "{name}: {s:?}");
            // the two parts sum to the work rate (round-off of a few sums)
            assert!(
                close(s.impact_work_rate_w + s.sliding_work_rate_w, s.normal_work_rate_w),
                "{name}: {s:?}"
            );
        }
        // closing twice assigns nothing more
        acc.close_episodes();
        assert!(close(acc.total.finish(1.0, false).sliding_work_rate_w, 0.33 / n));
        // no point contact: zero parts
        let p = acc.by_type[ContactType::Point.index()].finish(1.0, false);
        assert_eq!((p.impact_work_rate_w, p.sliding_work_rate_w), (0.0, 0.0));
    }

    #[test]
    fn without_a_limit_every_episode_is_an_impact() {
        // the point history of two bars: no limit set, so all of W_N is
        // impact work
        let mut acc = point_history();
        acc.close_episodes();
        let s = acc.total.finish(1.0, false);
        assert!(close(s.impact_work_rate_w, 3.2e-4), "{s:?}");
        assert_eq!(s.sliding_work_rate_w, 0.0);
    }

    fn excitation_peak(f: &[f64], p: &[f64]) -> f64 {
        crate::excitation::psd_peak_frequency(f, p, 0.0, f64::INFINITY).unwrap()
    }

    #[test]
    fn displacement_statistics_remove_the_mean_and_decimate() {
        // y = 2e-6 + 1e-6 sin(2 pi k / 100) over 10 whole periods, z = -3e-6
        // constant: mean (2e-6, -3e-6) m, fluctuating r.m.s. 1e-6/sqrt(2) m
        // in y and 0 in z
        let mut acc = SupportAccumulator::new(4, 250, 4e-3, 64);
        let y = |k: usize| 2e-6 + 1e-6 * (std::f64::consts::TAU * k as f64 / 100.0).sin();
        for k in 0..1000 {
            acc.add(&[], y(k), -3e-6);
        }
        assert_eq!(acc.samples(), 1000);
        let m = acc.displacement().mean();
        assert!((m.y - 2e-6).abs() < 1e-18 && (m.z + 3e-6).abs() < 1e-18, "{m:?}");
        let r = acc.displacement().std();
        // the variance is a difference of two sums of squares ~1e-11: the
        // round-off is ~1e-27 against the variance 5e-13
        let want = 1e-6 / 2f64.sqrt();
        assert!((r.y - want).abs() < 1e-8 * want, "{r:?}");
        assert!(r.z < 1e-12, "{r:?}");
        assert!((r.resultant - want).abs() < 1e-8 * want);
        // PSD record: block means of 4 samples, a sine of period 25 blocks
        // (0.1 s at 4 ms, 10 Hz) in y, its mean square 5e-13 m^2 carried
        // by the Welch estimate (the Hann window's leakage stays within the
        // frequencies of the 64-sample segments, 3.9 Hz apart); z constant
        let [(f, py), (_, pz)] = acc.psd();
        assert_eq!(f.len(), 33);
        let df = f[1];
        let power: f64 = py.iter().sum::<f64>() * df;
        let block_mean_amp =
            1e-6 * (std::f64::consts::PI * 4.0 / 100.0).sin() / (4.0 * (std::f64::consts::PI / 100.0).sin());
        let want = 0.5 * block_mean_amp * block_mean_amp;
        assert!((power - want).abs() < 0.05 * want, "{power} vs {want}");
        let peak = excitation_peak(&f, &py);
        assert!((peak - 10.0).abs() <= df, "peak {peak}");
        assert!(pz.iter().all(|&p| p < 1e-30), "{pz:?}");
    }
}
