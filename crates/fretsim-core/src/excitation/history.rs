//! Measured force histories: linear interpolation of a sampled time
//! history, 0 outside its time range (module docs of [`super`]).

/// Linear interpolation between `i` and `i + 1`.
#[inline]
fn lerp_at(time_s: &[f64], values: &[f64], i: usize, t: f64) -> f64 {
    let (t0, t1) = (time_s[i], time_s[i + 1]);
    let (v0, v1) = (values[i], values[i + 1]);
    v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
}

/// Value at `t` (s) of the history `(time_s, values)`, linearly interpolated
/// and 0 outside `[time_s[0], time_s[last]]` (and for NaN `t`). `time_s`
/// must be strictly increasing; the common length of the two slices is
/// used. O(log n) by bisection.
pub fn interpolate_history(time_s: &[f64], values: &[f64], t: f64) -> f64 {
    let n = time_s.len().min(values.len());
    if n == 0 || !(t >= time_s[0] && t <= time_s[n - 1]) {
        return 0.0;
    }
    // First index with time > t; >= 1 since time[0] <= t.
    let i = time_s[..n].partition_point(|&x| x <= t);
    if i == n {
        return values[n - 1];
    }
    lerp_at(time_s, values, i - 1, t)
}

/// A cursor for interpolating a history at increasing times in O(1)
/// amortised per call; gives the same values as [`interpolate_history`]
/// (bitwise). Decreasing times are allowed (the cursor then bisects).
#[derive(Debug, Clone, Default)]
pub struct HistoryCursor {
    /// Index i of the last interval [time[i], time[i+1]] used.
    index: usize,
}

impl HistoryCursor {
    /// A cursor at the start of any history.
    pub fn new() -> Self {
        Self { index: 0 }
    }

    /// Value at `t` (s) of `(time_s, values)`, as [`interpolate_history`].
    /// The cursor must be used with one history at a time (it is reset
    /// safely if it lands outside, but gains nothing).
    pub fn value(&mut self, time_s: &[f64], values: &[f64], t: f64) -> f64 {
        let n = time_s.len().min(values.len());
        if n == 0 || !(t >= time_s[0] && t <= time_s[n - 1]) {
            return 0.0;
        }
        if n == 1 {
            return values[0];
        }
        let mut i = self.index.min(n - 2);
        if time_s[i] > t {
            // Backwards: bisect.
            i = time_s[..n].partition_point(|&x| x <= t) - 1;
        } else {
            let mut steps = 0;
            while i + 2 < n && time_s[i + 1] <= t {
                i += 1;
                steps += 1;
                if steps == 16 {
                    // Long jump: bisect over the rest.
                    i += time_s[i..n].partition_point(|&x| x <= t) - 1;
                    break;
                }
            }
        }
        i = i.min(n - 2);
        self.index = i;
        if t >= time_s[i + 1] {
            // Only at the very last point (t == time[n-1]).
            return values[i + 1];
        }
        lerp_at(time_s, values, i, t)
    }
}
