//! The second reduction, beyond the paper's: the effective chain with the full mass matrix the
//! constraint on the small granules implies.
//!
//! # Derivation
//! [`Reduction`] puts every small granule $i$ of the run between large granules `a` and `b` at
//! its mean position $\bar x_i = (1-\lambda_i)x_a + \lambda_i x_b$ (`lg-2`, `lg-3` for one
//! small granule). The $\lambda_i$ are constants, so $\dot{\bar x}_i = (1-\lambda_i)\dot x_a +
//! \lambda_i\dot x_b$ and the kinetic energy of the run's granules is a quadratic form in the
//! large granules' velocities alone:
//! $$ K = \tfrac12 m_a\dot x_a^2 + \tfrac12 m_b\dot x_b^2 + \tfrac12\sum_i m_i
//!    \bigl((1-\lambda_i)\dot x_a + \lambda_i\dot x_b\bigr)^2 = \tfrac12\,\dot x^{\mathsf T}
//!    \mathsf M\,\dot x , $$
//! with the run's contribution
//! $$ \mathsf M_{aa} \mathrel{+}= \sum_i m_i(1-\lambda_i)^2,\quad
//!    \mathsf M_{bb} \mathrel{+}= \sum_i m_i\lambda_i^2,\quad
//!    \mathsf M_{ab} = \mathsf M_{ba} = \sum_i m_i\lambda_i(1-\lambda_i) . $$
//! Runs join consecutive large granules only, so $\mathsf M$ is tridiagonal over the large
//! granules (for L S L with $\lambda = 1/2$: $[[1+m/4,\ m/4],[m/4,\ 1+m/4]]$). The potential
//! energy at the mean positions is that of the effective contacts, $\sum_k \zeta_k
//! (x_k-x_{k+1})_+^n/n$ (`lg-5`, `lg-6` and their generalization in [`Reduction`]). Lagrange's
//! equations of $L = K - V$ are
//! $$ \mathsf M\,\ddot x = F(x),\qquad F_k = \zeta_{k-1}(x_{k-1}-x_k)_+^{n-1} -
//!    \zeta_k(x_k-x_{k+1})_+^{n-1} , $$
//! and they conserve $\tfrac12\dot x^{\mathsf T}\mathsf M\dot x + V$: this reduction is
//! energy-consistent with the constraint. The row sums of $\mathsf M$ are
//! $m_a + \sum_i(1-\lambda_i)m_i$ and $m_b + \sum_i\lambda_i m_i$: the paper's renormalized
//! masses (`massren`, `ma`, `mb`, `mc`), which keep only those row sums (the net-force argument
//! of `eq-1aaaa`). Both reductions have the same total momentum
//! $\sum_k(\mathsf M\dot x)_k = \sum_k \mu_k\dot x_k$; the paper's kinetic energy exceeds the
//! constraint's by $\tfrac12\sum_{\text{runs}}\mathsf M_{ab}(\dot x_a-\dot x_b)^2$.
//!
//! # Numerics
//! $\mathsf M$ is symmetric positive definite (a positive diagonal of large masses plus a sum
//! of positive semi-definite rank-one terms), so its $LDL^{\mathsf T}$ factorization without
//! pivoting exists and is stable: it is computed once ([`FullMassChain::of`]) and each
//! right-hand side costs one forward and one backward sweep (the Thomas algorithm,
//! [`FullMassChain::solve`]). The entries are summed from the same compliance weights as the
//! paper's masses; the row sums agree with [`Reduction`]'s masses to rounding.
//!
//! The integrator of this project (`integrate`) assumes a diagonal mass; how this chain's
//! dynamics are run (and why) is said where they are run, in [`crate::beyond`].

use super::{EffectiveChain, EffectiveError, EffectiveStart, Reduction};
use crate::chain::Chain;

/// The effective chain with the full (tridiagonal) mass matrix of the constraint (module
/// documentation): the paper's stiffnesses and start, the constraint's mass matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct FullMassChain {
    /// The paper's effective chain of the same decorated chain (row-sum masses, stiffnesses,
    /// radii, exponent, initial velocity).
    paper: EffectiveChain,
    /// $\mathsf M_{kk}$.
    diagonal: Vec<f64>,
    /// $\mathsf M_{k,k+1} = \mathsf M_{k+1,k}$.
    off_diagonal: Vec<f64>,
    /// Pivots $D_k$ of $\mathsf M = L D L^{\mathsf T}$.
    pivots: Vec<f64>,
    /// Sub-diagonal $L_{k+1,k}$ of the unit lower factor.
    multipliers: Vec<f64>,
}

impl FullMassChain {
    /// The full-matrix reduction of `chain` with the initial condition `start` (the same
    /// velocity on the first large granule as the paper's effective chain, [`EffectiveChain`]).
    ///
    /// # Errors
    /// As [`Reduction::of`]; [`EffectiveError::NotPositive`] naming `mass_matrix_pivots` if the
    /// factorization meets a pivot that is not positive (it cannot for positive masses).
    pub fn of(chain: &Chain, start: EffectiveStart) -> Result<Self, EffectiveError> {
        let paper = EffectiveChain::of(chain, start)?;
        let reduction = Reduction::of(chain)?;
        let m = chain.masses();
        let mut diagonal: Vec<f64> = reduction.large.iter().map(|&i| m[i]).collect();
        let mut off_diagonal = Vec::with_capacity(reduction.links.len());
        for (k, link) in reduction.links.iter().enumerate() {
            let inner = &m[link.left + 1..link.right];
            let mut coupling = 0.0;
            for (&(wl, wr), &mi) in link.series.weights.iter().zip(inner) {
                diagonal[k] += mi * wl * wl;
                diagonal[k + 1] += mi * wr * wr;
                coupling += mi * wl * wr;
            }
            off_diagonal.push(coupling);
        }
        let (pivots, multipliers) = factor(&diagonal, &off_diagonal)?;
        Ok(FullMassChain {
            paper,
            diagonal,
            off_diagonal,
            pivots,
            multipliers,
        })
    }

    /// The paper's effective chain of the same decorated chain (stiffnesses $\zeta_k$, the
    /// row-sum masses $\mu_k$, the initial velocity).
    pub fn paper(&self) -> &EffectiveChain {
        &self.paper
    }
    /// The diagonal $\mathsf M_{kk}$, one per large granule.
    pub fn diagonal(&self) -> &[f64] {
        &self.diagonal
    }
    /// The couplings $\mathsf M_{k,k+1}$, one per effective contact.
    pub fn off_diagonal(&self) -> &[f64] {
        &self.off_diagonal
    }
    /// Number of large granules.
    pub fn len(&self) -> usize {
        self.diagonal.len()
    }
    /// Never true for a constructed chain.
    pub fn is_empty(&self) -> bool {
        self.diagonal.is_empty()
    }

    /// The row sums of $\mathsf M$: the paper's renormalized masses (`massren`, `ma`, `mb`,
    /// `mc` for one small granule per gap) up to rounding.
    pub fn row_sums(&self) -> Vec<f64> {
        (0..self.len())
            .map(|k| {
                let left = if k > 0 { self.off_diagonal[k - 1] } else { 0.0 };
                let right = self.off_diagonal.get(k).copied().unwrap_or(0.0);
                left + self.diagonal[k] + right
            })
            .collect()
    }

    /// The kinetic energy $\tfrac12\dot x^{\mathsf T}\mathsf M\dot x$ of the large granules'
    /// velocities `v` (entries beyond the chain ignored).
    pub fn kinetic_energy(&self, v: &[f64]) -> f64 {
        let diagonal: f64 = self.diagonal.iter().zip(v).map(|(m, v)| m * v * v).sum();
        let coupling: f64 = self
            .off_diagonal
            .iter()
            .zip(v.windows(2))
            .map(|(c, w)| c * w[0] * w[1])
            .sum();
        0.5 * diagonal + coupling
    }

    /// Solves $\mathsf M a = f$ in place (`rhs` holds $f$ on entry, $a$ on exit): one forward
    /// and one backward sweep over the stored factorization.
    pub fn solve(&self, rhs: &mut [f64]) {
        let n = self.len().min(rhs.len());
        for k in 1..n {
            rhs[k] -= self.multipliers[k - 1] * rhs[k - 1];
        }
        for (value, pivot) in rhs.iter_mut().zip(&self.pivots) {
            *value /= pivot;
        }
        for k in (0..n.saturating_sub(1)).rev() {
            rhs[k] -= self.multipliers[k] * rhs[k + 1];
        }
    }
}

/// $\mathsf M = L D L^{\mathsf T}$ of the symmetric tridiagonal matrix with `diagonal` and
/// `off` (sub- and super-diagonal): the pivots $D_k$ and the multipliers $L_{k+1,k}$.
fn factor(diagonal: &[f64], off: &[f64]) -> Result<(Vec<f64>, Vec<f64>), EffectiveError> {
    let mut pivots = Vec::with_capacity(diagonal.len());
    let mut multipliers = Vec::with_capacity(off.len());
    for (k, &d) in diagonal.iter().enumerate() {
        let pivot = match k {
            0 => d,
            _ => {
                let l = off[k - 1] / pivots[k - 1];
                multipliers.push(l);
                d - l * off[k - 1]
            }
        };
        if !(pivot.is_finite() && pivot > 0.0) {
            return Err(EffectiveError::NotPositive {
                name: "mass_matrix_pivots",
                value: pivot,
            });
        }
        pivots.push(pivot);
    }
    Ok((pivots, multipliers))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// L S L with equal contacts: lambda = 1/2, M = [[1 + m/4, m/4], [m/4, 1 + m/4]], row sums
    /// 1 + m/2 (`massren`).
    #[test]
    fn three_grain_matrix_is_the_constraints() {
        let r: f64 = 0.3;
        let chain = Chain::three_grain(r, 2.5).unwrap();
        let full = FullMassChain::of(&chain, EffectiveStart::Paper).unwrap();
        let m = r * r * r;
        assert!((full.diagonal()[0] - (1.0 + m / 4.0)).abs() < 1e-15);
        assert!((full.diagonal()[1] - (1.0 + m / 4.0)).abs() < 1e-15);
        assert!((full.off_diagonal()[0] - m / 4.0).abs() < 1e-15);
        for s in full.row_sums() {
            assert!((s - (1.0 + m / 2.0)).abs() < 1e-15);
        }
    }

    /// Solving M a = M x gives x back: M x for x = (1, -2, 3, ...) by hand, then the solve.
    #[test]
    fn solve_inverts_the_matrix() {
        let chain = Chain::decorated(6, 0.4, 2.5).unwrap();
        let full = FullMassChain::of(&chain, EffectiveStart::Paper).unwrap();
        let n = full.len();
        let x: Vec<f64> = (0..n)
            .map(|k| (k as f64 + 1.0) * if k % 2 == 0 { 1.0 } else { -2.0 })
            .collect();
        let mut f: Vec<f64> = (0..n)
            .map(|k| {
                let mut s = full.diagonal()[k] * x[k];
                if k > 0 {
                    s += full.off_diagonal()[k - 1] * x[k - 1];
                }
                if k + 1 < n {
                    s += full.off_diagonal()[k] * x[k + 1];
                }
                s
            })
            .collect();
        full.solve(&mut f);
        for (a, b) in f.iter().zip(&x) {
            assert!((a - b).abs() < 1e-13 * b.abs());
        }
    }
}
