//! Positions and velocities of every granule on a uniform time grid (`run --trajectory`).
//!
//! # Definition
//! Rows at `t_k = k dt`, `k = 0, 1, ...`, for every `t_k` inside an observed step
//! (`t0 <= t_k <= t1`; a time on a step boundary is sampled once, in the earlier step), each
//! holding `x_i(t_k)` and `v_i(t_k)` of every grain from the step's dense output at
//! `theta = theta_at(t_k)`. `t_k` is computed as `k * dt` (no accumulated round-off). The run's
//! end time is sampled only if it is on the grid.

use super::ObserveError;
use crate::integrate::{Flow, Observer, Segment};
use std::io::{self, Write};

/// One sample of the whole chain.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryRow {
    /// Time.
    pub t: f64,
    /// Displacements of every grain, in chain order.
    pub x: Vec<f64>,
    /// Velocities of every grain, in chain order.
    pub v: Vec<f64>,
}

/// Samples `t`, `x` and `v` of every granule every `dt` (module doc). Never stops a run.
#[derive(Debug, Clone)]
pub struct TrajectorySampler {
    grains: usize,
    dt: f64,
    next: u64,
    rows: Vec<TrajectoryRow>,
}

impl TrajectorySampler {
    /// A sampler for a chain of `grains` granules with interval `dt`.
    ///
    /// # Errors
    /// [`ObserveError::SampleDt`] unless `dt` is finite and > 0.
    pub fn new(grains: usize, dt: f64) -> Result<Self, ObserveError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ObserveError::SampleDt { value: dt });
        }
        Ok(TrajectorySampler {
            grains,
            dt,
            next: 0,
            rows: Vec::new(),
        })
    }

    /// The rows sampled so far, in time order.
    pub fn rows(&self) -> &[TrajectoryRow] {
        &self.rows
    }

    /// The rows sampled, in time order, without a copy.
    pub fn into_rows(self) -> Vec<TrajectoryRow> {
        self.rows
    }

    /// The CSV header: `t,x_1,...,x_N,v_1,...,v_N` (granules numbered from 1).
    pub fn header(&self) -> String {
        let xs = (1..=self.grains).map(|i| format!(",x_{i}"));
        let vs = (1..=self.grains).map(|i| format!(",v_{i}"));
        std::iter::once("t".to_string())
            .chain(xs)
            .chain(vs)
            .collect()
    }

    /// Writes the header and one line per row; numbers in the shortest form that reads back
    /// exactly.
    ///
    /// # Errors
    /// Any error of `out`.
    pub fn write_csv(&self, out: &mut dyn Write) -> io::Result<()> {
        writeln!(out, "{}", self.header())?;
        for row in &self.rows {
            write!(out, "{}", number(row.t))?;
            for value in row.x.iter().chain(&row.v) {
                write!(out, ",{}", number(*value))?;
            }
            writeln!(out)?;
        }
        Ok(())
    }
}

/// `x` in the shortest round-trip form, with an exponent outside [1e-5, 1e16).
fn number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl TrajectorySampler {
    /// Moves the next sample to the first grid time at or after the step start `t0`.
    fn catch_up(&mut self, t0: f64) {
        if (self.next as f64) * self.dt < t0 {
            self.next = (t0 / self.dt).ceil() as u64;
        }
    }
}

impl Observer for TrajectorySampler {
    /// Only a sample strictly inside the step reads its interior.
    fn reads_interior(&mut self, segment: &Segment<'_>, _: f64) -> bool {
        self.catch_up(segment.t0());
        let t = self.next as f64 * self.dt;
        t > segment.t0() && t < segment.t1()
    }

    fn observe(&mut self, segment: &Segment<'_>) -> Flow {
        let t1 = segment.t1();
        self.catch_up(segment.t0());
        loop {
            let t = self.next as f64 * self.dt;
            if t > t1 {
                break;
            }
            let theta = segment.theta_at(t);
            let n = self.grains;
            let pick = |f: &dyn Fn(usize) -> f64| {
                (0..n)
                    .map(|i| if i < segment.len() { f(i) } else { f64::NAN })
                    .collect()
            };
            self.rows.push(TrajectoryRow {
                t,
                x: pick(&|i| segment.position(i, theta)),
                v: pick(&|i| segment.velocity(i, theta)),
            });
            self.next += 1;
        }
        Flow::Continue
    }
}

#[cfg(test)]
mod tests {
    use super::super::testkit::{grid, linear_system, linear_three, Analytic};
    use super::*;

    #[test]
    fn rows_sit_on_the_grid_and_match_the_motion() {
        let motion = Analytic::new(linear_system(3), &linear_three);
        let Ok(mut sampler) = TrajectorySampler::new(3, 0.1) else {
            panic!("valid dt rejected")
        };
        // Steps of about 0.037 with boundaries off the sampling grid, to t = 1.
        motion.feed(&mut sampler, &grid(0.0, 1.0, 0.037, &[]), &[]);
        let rows = sampler.rows();
        assert_eq!(rows.len(), 11);
        for (k, row) in rows.iter().enumerate() {
            assert_eq!(row.t, k as f64 * 0.1);
            for i in 0..3 {
                let [x, v, _] = linear_three(i, row.t);
                // Cubic Hermite error h^4 max|y''''| / 384 with h <= 1.3 * 0.037 = 0.048 and
                // |x''''| <= 2.2, |v''''| <= 3.5: below 5e-8.
                assert!((row.x[i] - x).abs() < 1e-7 && (row.v[i] - v).abs() < 1e-7);
            }
        }
    }

    #[test]
    fn csv_has_the_documented_header_and_one_line_per_row() {
        let motion = Analytic::new(linear_system(3), &linear_three);
        let Ok(mut sampler) = TrajectorySampler::new(3, 0.25) else {
            panic!("valid dt rejected")
        };
        motion.feed(&mut sampler, &grid(0.0, 1.0, 0.1, &[]), &[]);
        let mut out = Vec::new();
        assert!(sampler.write_csv(&mut out).is_ok());
        let text = String::from_utf8(out).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "t,x_1,x_2,x_3,v_1,v_2,v_3");
        assert_eq!(lines.len(), 1 + 5);
        assert!(lines[1].starts_with("0,0,0,0,") && lines[1].split(',').count() == 7);
        assert!(lines[2].starts_with("0.25,"));
        assert_eq!(number(1e-7), "1e-7");
        assert_eq!(number(0.25), "0.25");
    }

    #[test]
    fn invalid_dt_is_an_error() {
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                TrajectorySampler::new(3, dt),
                Err(ObserveError::SampleDt { .. })
            ));
        }
    }
}
