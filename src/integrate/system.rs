//! The force law: masses, contact stiffnesses, exponent.

use thiserror::Error;

/// Invalid system parameters.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SystemError {
    #[error("masses: {count} grains given, allowed: at least 1")]
    Empty { count: usize },
    #[error("mass of grain {index}: {value}, allowed: finite and > 0")]
    Mass { index: usize, value: f64 },
    #[error("stiffness of contact {index}: {value}, allowed: finite and > 0")]
    Stiffness { index: usize, value: f64 },
    #[error("stiffnesses: {count} given for {grains} grains, allowed: exactly grains - 1")]
    StiffnessCount { count: usize, grains: usize },
    #[error("exponent: n = {value}, allowed: finite and > 1")]
    Exponent { value: f64 },
}

/// What the integrator integrates: `m_i x_i'' = F_{i-1} - F_i`, `F_i = c_i d_i^{n-1} θ(d_i)`,
/// `d_i = x_i - x_{i+1}` the overlap of contact `i` (between grains `i` and `i+1`).
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    masses: Vec<f64>,
    inv_masses: Vec<f64>,
    stiffnesses: Vec<f64>,
    exponent: f64,
    power: Power,
}

/// `d^{n-1}` evaluated the cheapest exact way for the exponent.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Power {
    /// n = 5/2: d sqrt(d).
    ThreeHalves,
    /// n = 2: d.
    One,
    /// n = 3: d^2.
    Two,
    /// Any other n: powf.
    General(f64),
}

impl System {
    /// Validates and builds a system.
    pub fn new(
        masses: Vec<f64>,
        stiffnesses: Vec<f64>,
        exponent: f64,
    ) -> Result<System, SystemError> {
        if masses.is_empty() {
            return Err(SystemError::Empty { count: 0 });
        }
        if let Some((index, &value)) = masses
            .iter()
            .enumerate()
            .find(|(_, m)| !(m.is_finite() && **m > 0.0))
        {
            return Err(SystemError::Mass { index, value });
        }
        if stiffnesses.len() + 1 != masses.len() {
            return Err(SystemError::StiffnessCount {
                count: stiffnesses.len(),
                grains: masses.len(),
            });
        }
        if let Some((index, &value)) = stiffnesses
            .iter()
            .enumerate()
            .find(|(_, c)| !(c.is_finite() && **c > 0.0))
        {
            return Err(SystemError::Stiffness { index, value });
        }
        if !(exponent.is_finite() && exponent > 1.0) {
            return Err(SystemError::Exponent { value: exponent });
        }
        let power = match exponent {
            2.5 => Power::ThreeHalves,
            2.0 => Power::One,
            3.0 => Power::Two,
            e => Power::General(e - 1.0),
        };
        let inv_masses = masses.iter().map(|m| 1.0 / m).collect();
        Ok(System {
            masses,
            inv_masses,
            stiffnesses,
            exponent,
            power,
        })
    }

    /// The system of a chain (`m_k = R_k^3`, `c_k = r_k`).
    /// Makes `into` the sub-chain of grains `lo..=hi` (valid, as a part of a valid system),
    /// reusing its buffers.
    pub(crate) fn sub_chain_into(&self, lo: usize, hi: usize, into: &mut System) {
        let copy = |to: &mut Vec<f64>, from: &[f64]| {
            to.clear();
            to.extend_from_slice(from);
        };
        copy(&mut into.masses, &self.masses[lo..=hi]);
        copy(&mut into.inv_masses, &self.inv_masses[lo..=hi]);
        copy(&mut into.stiffnesses, &self.stiffnesses[lo..hi]);
        into.exponent = self.exponent;
        into.power = self.power;
    }

    pub fn of_chain(chain: &crate::chain::Chain) -> Result<System, SystemError> {
        System::new(
            chain.masses().to_vec(),
            chain.stiffnesses().to_vec(),
            chain.exponent(),
        )
    }

    /// Number of grains.
    pub fn len(&self) -> usize {
        self.masses.len()
    }
    /// Always false: a system has at least one grain.
    pub fn is_empty(&self) -> bool {
        false
    }
    /// Masses.
    pub fn masses(&self) -> &[f64] {
        &self.masses
    }
    /// Inverse masses.
    pub(crate) fn inv_masses(&self) -> &[f64] {
        &self.inv_masses
    }
    /// Contact stiffnesses.
    pub fn stiffnesses(&self) -> &[f64] {
        &self.stiffnesses
    }
    /// The exponent `n`.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// `d^{n-1}` for an overlap `d > 0`.
    #[inline(always)]
    pub(crate) fn pow(&self, d: f64) -> f64 {
        match self.power {
            Power::ThreeHalves => d * d.sqrt(),
            Power::One => d,
            Power::Two => d * d,
            Power::General(p) => d.powf(p),
        }
    }

    /// The force `F_j = c_j d^{n-1} θ(d)` of contact `j` at overlap `d`.
    #[inline(always)]
    pub fn contact_force(&self, j: usize, d: f64) -> f64 {
        if d > 0.0 {
            self.stiffnesses[j] * self.pow(d)
        } else {
            0.0
        }
    }

    /// `sigma^{2(n-1)}`: the force law written in `sigma = sqrt(d)`, smooth in sigma.
    #[inline(always)]
    pub(crate) fn pow_sigma(&self, sigma: f64) -> f64 {
        match self.power {
            Power::ThreeHalves => {
                let s2 = sigma * sigma;
                s2 * sigma
            }
            Power::One => sigma * sigma,
            Power::Two => {
                let s2 = sigma * sigma;
                s2 * s2
            }
            Power::General(p) => sigma.abs().powf(2.0 * p),
        }
    }

    /// The accelerations `a` of the contiguous run of grains `first..first + x.len()` at
    /// positions `x`, from the contacts inside the run only (the run's end contacts carry no
    /// force on it), with the force of contact `special.0` (inside the run) replaced by
    /// `special.1`: [`System::row_accelerations`] over the run's contacts.
    pub(crate) fn run_accelerations(
        &self,
        first: usize,
        x: &[f64],
        a: &mut [f64],
        special: Option<(usize, f64)>,
    ) {
        // Entries beyond the chain's end are left alone.
        let len = x.len().min(a.len()).min(self.len().saturating_sub(first));
        if len == 0 {
            return;
        }
        let contacts = first..first + len - 1;
        let special = special
            .filter(|(j, _)| contacts.contains(j))
            .map(|(j, f)| (j - first, f));
        self.row_accelerations(
            &self.stiffnesses[contacts],
            &self.inv_masses[first..first + len],
            &x[..len],
            &mut a[..len],
            special,
        );
    }

    /// The one force kernel of the integrators. Grains in a row at positions `x`, with inverse
    /// masses `inv`, each joined to the next by a contact of stiffness `c[i]` (zero: no contact
    /// there, whatever the positions); their accelerations into `a`, with the force of contact
    /// `special.0` replaced by `special.1`. The contacts' forces in one branch-free pass
    /// (`c_i max(d, 0)^{n-1}`, the law chosen once for the pass), written into `a`, then the
    /// accelerations from neighbouring forces in place. The values are those of
    /// [`System::contact_force`] and [`System::acceleration`], bit for bit.
    pub(crate) fn row_accelerations(
        &self,
        c: &[f64],
        inv: &[f64],
        x: &[f64],
        a: &mut [f64],
        special: Option<(usize, f64)>,
    ) {
        match self.power {
            Power::ThreeHalves => hertz_row(c, inv, x, a, special),
            Power::One => row(c, inv, x, a, special, |d| d),
            Power::Two => row(c, inv, x, a, special, |d| d * d),
            Power::General(p) => row(c, inv, x, a, special, |d| d.powf(p)),
        }
    }

    /// The accelerations of every grain (entries of `x` and `a` beyond the chain are ignored) by
    /// the integrators'
    /// force kernel: the contacts' forces in one branch-free pass, then the accelerations from
    /// neighbouring forces; bit for bit the values of [`System::acceleration`].
    pub fn accelerations(&self, x: &[f64], a: &mut [f64]) {
        self.run_accelerations(0, x, a, None);
    }

    /// Acceleration of grain `i` given all positions.
    pub fn acceleration(&self, x: &[f64], i: usize) -> f64 {
        self.net_acceleration(i, |j| self.contact_force(j, x[j] - x[j + 1]))
    }

    /// Acceleration of grain `i` from the forces `force(j)` of its contacts `i - 1` and `i`,
    /// `m_i x_i'' = F_{i-1} - F_i`, for whichever positions the caller has.
    #[inline]
    pub(crate) fn net_acceleration(&self, i: usize, force: impl Fn(usize) -> f64) -> f64 {
        let left = if i > 0 { force(i - 1) } else { 0.0 };
        let right = if i + 1 < self.len() { force(i) } else { 0.0 };
        (left - right) * self.inv_masses[i]
    }

    /// Total energy: kinetic plus `sum_j c_j d_j^n / n`.
    pub fn energy(&self, x: &[f64], v: &[f64]) -> f64 {
        let kinetic: f64 = self
            .masses
            .iter()
            .zip(v)
            .map(|(m, v)| 0.5 * m * v * v)
            .sum();
        kinetic + self.potential(x)
    }

    /// Potential energy `sum_j c_j d_j^n / n`.
    pub fn potential(&self, x: &[f64]) -> f64 {
        (0..self.stiffnesses.len())
            .map(|j| self.contact_potential(j, x[j] - x[j + 1]))
            .sum()
    }

    /// Potential energy of contact `j` at overlap `d`.
    pub fn contact_potential(&self, j: usize, d: f64) -> f64 {
        if d > 0.0 {
            self.stiffnesses[j] * self.pow(d) * d / self.exponent
        } else {
            0.0
        }
    }

    /// Total momentum.
    pub fn momentum(&self, v: &[f64]) -> f64 {
        self.masses.iter().zip(v).map(|(m, v)| m * v).sum()
    }
}

/// [`row`] for the Hertz law `d^{3/2}`, the paper's, compiled also for wider vectors where the
/// processor has them (the same operations, so the same values).
#[multiversion::multiversion(targets("x86_64+avx512f+avx512vl+avx512dq+avx2", "x86_64+avx2"))]
fn hertz_row(c: &[f64], inv: &[f64], x: &[f64], a: &mut [f64], special: Option<(usize, f64)>) {
    row(c, inv, x, a, special, |d| d * d.sqrt())
}

/// [`System::row_accelerations`] for the force law `c law(d)`, `law(0) = 0`, so that an open
/// contact carries none, as in [`System::contact_force`].
#[inline(always)]
fn row(
    c: &[f64],
    inv: &[f64],
    x: &[f64],
    a: &mut [f64],
    special: Option<(usize, f64)>,
    law: impl Fn(f64) -> f64,
) {
    let len = a.len().min(x.len()).min(inv.len()).min(c.len() + 1);
    if len == 0 {
        return;
    }
    // The force of contact `i` goes into `a[i + 1]`, so that the pass from forces to
    // accelerations reads ahead of what it writes (`a[i]` from `a[i]` and `a[i + 1]`), which
    // lets it vectorize in place.
    let a = &mut a[..len];
    let inv = &inv[..len];
    a[0] = 0.0;
    for ((f, &cj), w) in a[1..].iter_mut().zip(c).zip(x.windows(2)) {
        let force = cj * law((w[0] - w[1]).max(0.0));
        // Where there is no contact, no force: also where the law of an arbitrary distance
        // would overflow.
        *f = if cj == 0.0 { 0.0 } else { force };
    }
    if let Some((j, f)) = special {
        if j + 1 < len {
            a[j + 1] = f;
        }
    }
    // `a[i] = (F_{i-1} - F_i) / m_i`, with no force beyond either end.
    for i in 0..len - 1 {
        a[i] = (a[i] - a[i + 1]) * inv[i];
    }
    a[len - 1] = (a[len - 1] - 0.0) * inv[len - 1];
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The force kernel gives bit for bit the grain-by-grain accelerations, for each form of the
    /// force law, with closed and open contacts mixed; a patched contact changes exactly the two
    /// accelerations beside it.
    #[test]
    fn force_kernel_matches_grain_by_grain_accelerations() {
        let x: Vec<f64> = (0..9).map(|i| 0.01 * ((i * 7 % 5) as f64 - 2.0)).collect();
        for n in [2.5, 2.0, 3.0, 1.7] {
            let masses = (0..9).map(|i| 1.0 + 0.1 * i as f64).collect();
            let system = match System::new(masses, vec![1.3; 8], n) {
                Ok(s) => s,
                Err(e) => panic!("test system: {e}"),
            };
            let mut a = vec![f64::NAN; 9];
            system.accelerations(&x, &mut a);
            for (i, &ai) in a.iter().enumerate() {
                assert_eq!(
                    ai.to_bits(),
                    system.acceleration(&x, i).to_bits(),
                    "n {n}, grain {i}"
                );
            }
            let mut patched = vec![0.0; 5];
            system.run_accelerations(2, &x[2..7], &mut patched, Some((4, 0.5)));
            let inv = system.inv_masses();
            assert_eq!(
                patched[2],
                (system.contact_force(3, x[3] - x[4]) - 0.5) * inv[4]
            );
            assert_eq!(
                patched[3],
                (0.5 - system.contact_force(5, x[5] - x[6])) * inv[5]
            );
        }
    }
}
