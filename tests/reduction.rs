//! The general effective chain ([`Reduction`]): for one small granule per gap it gives the
//! paper's forms (`lg-2`, `lg-3`, `lg-5`, `lg-6`, `ma`, `mb`, `mc`, `massren`,
//! `interiorrenmass`), and for runs of several small granules its positions and force are the
//! minimum of the run's potential energy, found here by Newton's method on the potential.

use decochain::chain::{Chain, Kind};
use decochain::effective::{self, Reduction, SmallGranule};
use decochain::identities::relative_deviation;
use decochain::prec::{REDUCTION_IDENTITY_RTOL, STATIC_BALANCE_TOL};

/// Exponents from 1.5 to 4.
const EXPONENTS: &[f64] = &[1.5, 1.75, 2.0, 2.25, 2.5, 3.0, 3.5, 4.0];
/// Small radii (large radius 1 for the simple chain).
const SMALL_RADII: &[f64] = &[0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9];

/// The worst relative deviation over pairs (builder, paper form), with the pair's name.
#[derive(Default)]
struct Worst {
    deviation: f64,
    what: String,
}

impl Worst {
    fn record(&mut self, what: &str, builder: f64, paper: f64) {
        let d = relative_deviation(builder, paper);
        if d > self.deviation || !d.is_finite() {
            self.deviation = d;
            self.what = format!("{what}: builder {builder}, paper {paper}");
        }
    }
    fn assert_within(&self, tol: f64) {
        assert!(
            self.deviation <= tol,
            "worst {:.3e} > {tol:e} at {}",
            self.deviation,
            self.what
        );
    }
}

/// The small granule at chain index `i` of a chain with one small granule per gap.
fn small(chain: &Chain, i: usize) -> SmallGranule {
    SmallGranule {
        mass: chain.masses()[i],
        left_stiffness: chain.stiffnesses()[i - 1],
        right_stiffness: chain.stiffnesses()[i],
    }
}

/// Compares every piece of the reduction of `chain` (L S L ... S L) with the paper's forms.
fn compare_with_paper(chain: &Chain, worst: &mut Worst) {
    let n = chain.exponent();
    let red = Reduction::of(chain).unwrap();
    let (m, s) = (chain.masses(), chain.stiffnesses());
    let count = red.large.len();
    for (k, link) in red.links.iter().enumerate() {
        let i = link.left + 1;
        assert_eq!(link.series.weights.len(), 1);
        let (wl, wr) = link.series.weights[0];
        // lg-2 with lg-3: x-bar = (x_left + alpha x_right)/(1 + alpha); at x_left = 0,
        // x_right = 1 it is lambda.
        let alpha = effective::xbar_alpha(s[i - 1], s[i], n).unwrap();
        let lambda = effective::mean_small_position(0.0, 1.0, alpha).unwrap();
        let one_minus = effective::mean_small_position(1.0, 0.0, alpha).unwrap();
        worst.record(&format!("lambda, link {k}"), wr, lambda);
        worst.record(&format!("1 - lambda, link {k}"), wl, one_minus);
        let (pl, pr) = effective::xbar_weights(s[i - 1], s[i], n).unwrap();
        worst.record(&format!("xbar_weights, link {k}"), wl, pl);
        worst.record(&format!("xbar_weights, link {k}"), wr, pr);
        // lg-6.
        let zeta = effective::effective_stiffness(s[i - 1], s[i], n).unwrap();
        worst.record(
            &format!("zeta (lg-6), link {k}"),
            link.series.stiffness,
            zeta,
        );
        // lg-5: the two contacts' energy at the mean position is V_eff = zeta/n D^n.
        let (xa, xb) = (0.7, 0.2);
        let xbar = link.series.mean_positions(xa, xb)[0];
        let energy = s[i - 1] / n * (xa - xbar).powf(n) + s[i] / n * (xbar - xb).powf(n);
        let v_eff = effective::effective_potential(zeta, n, xa, xb).unwrap();
        worst.record(&format!("energy (lg-5), link {k}"), energy, v_eff);
    }
    // mb, ma, mc: the renormalized masses, and the mass each large granule gains, mu_k - m_k,
    // against the share terms of ma, mb, mc typed here: a small granule with contacts
    // (c_left, c_right) gives m / (1 + (c_left/c_right)^{1/(n-1)}) to its right neighbour and
    // m / (1 + (c_right/c_left)^{1/(n-1)}) to its left one.
    let p = 1.0 / (n - 1.0);
    let to_right =
        |g: SmallGranule| g.mass / (1.0 + (g.left_stiffness / g.right_stiffness).powf(p));
    let to_left = |g: SmallGranule| g.mass / (1.0 + (g.right_stiffness / g.left_stiffness).powf(p));
    for k in 0..count {
        let i = red.large[k];
        let (paper, gained) = if k == 0 {
            let right = small(chain, i + 1);
            (
                effective::first_mass(m[i], right, n).unwrap(),
                to_left(right),
            )
        } else if k + 1 == count {
            let left = small(chain, i - 1);
            (effective::last_mass(m[i], left, n).unwrap(), to_right(left))
        } else {
            let (left, right) = (small(chain, i - 1), small(chain, i + 1));
            let mu = effective::interior_mass(m[i], left, right, n).unwrap();
            (mu, to_right(left) + to_left(right))
        };
        worst.record(&format!("mu_{k}"), red.masses[k], paper);
        worst.record(&format!("mu_{k} - m_{k}"), red.added[k], gained);
    }
}

#[test]
fn one_small_granule_per_gap_gives_the_papers_forms() {
    let mut worst = Worst::default();
    for &n in EXPONENTS {
        for &r in SMALL_RADII {
            let m = r * r * r;
            let three = Chain::three_grain(r, n).unwrap();
            compare_with_paper(&three, &mut worst);
            // massren: mu = 1 + m/2; effective-potential: zeta = R / 2^{n-1}.
            let red = Reduction::of(&three).unwrap();
            let massren = effective::three_grain_mass(m).unwrap();
            // The gain m/2 read off massren, and massren itself.
            for k in 0..2 {
                worst.record("massren", red.masses[k], massren);
                worst.record("massren, mu - 1", red.added[k], m / 2.0);
            }
            let big_r = effective::three_grain_stiffness(r).unwrap();
            let zeta = big_r / 2f64.powf(n - 1.0);
            worst.record("effective-potential", red.links[0].series.stiffness, zeta);

            let simple = Chain::decorated(5, r, n).unwrap();
            compare_with_paper(&simple, &mut worst);
            // interiorrenmass: mu = 1 + m for every interior large granule.
            let red = Reduction::of(&simple).unwrap();
            let printed = effective::interior_mass_simple_printed(m).unwrap();
            for k in 1..4 {
                worst.record("interiorrenmass", red.masses[k], printed);
                worst.record("interiorrenmass, mu - 1", red.added[k], m);
            }
            // The tapered chain of Sec. V B: radii down to 1 - 0.1 * 4 = 0.6 > r only for
            // r < 0.6; the formulas hold for any radii.
            let tapered = Chain::tapered_decorated(5, r, 0.1, n).unwrap();
            compare_with_paper(&tapered, &mut worst);
        }
    }
    eprintln!("worst deviation {:.3e} at {}", worst.deviation, worst.what);
    worst.assert_within(REDUCTION_IDENTITY_RTOL);
}

// ------------------------------------------------------------ static balance of a run

/// The run's potential energy $\sum_j c_j d_j^n / n$ with $d_0 = x_a - x_1$,
/// $d_j = x_j - x_{j+1}$, $d_M = x_M - x_b$ (all overlaps positive near the minimum).
fn overlaps(xa: f64, inner: &[f64], xb: f64) -> Vec<f64> {
    let mut all = vec![xa];
    all.extend_from_slice(inner);
    all.push(xb);
    all.windows(2).map(|w| w[0] - w[1]).collect()
}

fn energy(c: &[f64], n: f64, xa: f64, inner: &[f64], xb: f64) -> f64 {
    let d = overlaps(xa, inner, xb);
    if d.iter().any(|&d| d <= 0.0) {
        return f64::INFINITY;
    }
    c.iter().zip(&d).map(|(c, d)| c / n * d.powf(n)).sum()
}

/// Newton's method on the potential energy of the small granules' positions (gradient and the
/// tridiagonal Hessian of the energy, solved by the Thomas algorithm), with backtracking so
/// that the energy decreases. It minimizes the energy; it never uses the equal-force solution.
fn minimize(c: &[f64], n: f64, xa: f64, xb: f64) -> Vec<f64> {
    let m = c.len() - 1;
    let mut x: Vec<f64> = (1..=m)
        .map(|i| xa + (xb - xa) * i as f64 / (m + 1) as f64)
        .collect();
    for _ in 0..200 {
        let d = overlaps(xa, &x, xb);
        // dV/dx_i = -c_{i-1} d_{i-1}^{n-1} + c_i d_i^{n-1} (granule i between contacts i-1, i).
        let grad: Vec<f64> = (0..m)
            .map(|i| -c[i] * d[i].powf(n - 1.0) + c[i + 1] * d[i + 1].powf(n - 1.0))
            .collect();
        let k: Vec<f64> = (0..=m)
            .map(|j| (n - 1.0) * c[j] * d[j].powf(n - 2.0))
            .collect();
        let diag: Vec<f64> = (0..m).map(|i| k[i] + k[i + 1]).collect();
        let off: Vec<f64> = (0..m.saturating_sub(1)).map(|i| -k[i + 1]).collect();
        let step = thomas(&diag, &off, &grad);
        let e0 = energy(c, n, xa, &x, xb);
        // The decrease Newton's model predicts, g . step / 2: while it is above the energy's
        // rounding, halve the step until the energy falls; below it the energy cannot tell
        // better from worse, and the full Newton step (converging quadratically there) is taken
        // as long as every overlap stays positive.
        let predicted: f64 = grad.iter().zip(&step).map(|(g, s)| g * s).sum::<f64>() / 2.0;
        let resolvable = predicted > 1e3 * f64::EPSILON * e0;
        let mut t = 1.0;
        loop {
            let trial: Vec<f64> = x.iter().zip(&step).map(|(x, s)| x - t * s).collect();
            let e = energy(c, n, xa, &trial, xb);
            if (e.is_finite() && (!resolvable || e <= e0)) || t < 1e-12 {
                x = trial;
                break;
            }
            t *= 0.5;
        }
        if step.iter().all(|s| s.abs() <= 1e-15 * (xa - xb)) {
            break;
        }
    }
    x
}

/// Solves the symmetric tridiagonal system (diagonal `diag`, off-diagonal `off`) for `rhs`.
fn thomas(diag: &[f64], off: &[f64], rhs: &[f64]) -> Vec<f64> {
    let m = diag.len();
    let (mut c, mut d) = (vec![0.0; m], vec![0.0; m]);
    for i in 0..m {
        let lower = if i > 0 { off[i - 1] } else { 0.0 };
        let denom = diag[i] - lower * if i > 0 { c[i - 1] } else { 0.0 };
        c[i] = if i + 1 < m { off[i] / denom } else { 0.0 };
        d[i] = (rhs[i] - lower * if i > 0 { d[i - 1] } else { 0.0 }) / denom;
    }
    let mut x = vec![0.0; m];
    for i in (0..m).rev() {
        x[i] = d[i] - if i + 1 < m { c[i] * x[i + 1] } else { 0.0 };
    }
    x
}

/// Large granules of radius 1 (left) and 0.8 (right) around a run of small granules.
fn run_chain(small_radii: &[f64], n: f64) -> Chain {
    let mut radii = vec![1.0];
    radii.extend_from_slice(small_radii);
    radii.push(0.8);
    let mut kinds = vec![Kind::Large];
    kinds.extend(small_radii.iter().map(|_| Kind::Small));
    kinds.push(Kind::Large);
    Chain::custom(radii, Some(kinds), n).unwrap()
}

#[test]
fn runs_of_two_and_three_small_granules_sit_at_the_energy_minimum() {
    let runs: &[&[f64]] = &[
        &[0.2, 0.35],
        &[0.3, 0.1],
        &[0.15, 0.4, 0.25],
        &[0.05, 0.3, 0.2],
    ];
    let mut worst = Worst::default();
    for &n in &[1.5, 2.0, 2.5, 3.0, 4.0] {
        for radii in runs {
            let chain = run_chain(radii, n);
            let c = chain.stiffnesses();
            let red = Reduction::of(&chain).unwrap();
            let link = &red.links[0];
            for &(xa, xb) in &[(0.05, 0.0), (1.3, 0.9), (0.002, -0.001)] {
                let x = minimize(c, n, xa, xb);
                let built = link.series.mean_positions(xa, xb);
                let scale = xa - xb;
                for (i, (b, x)) in built.iter().zip(&x).enumerate() {
                    // Positions relative to the total compression (the scale of their errors).
                    let dev = (b - x).abs() / scale;
                    if dev > worst.deviation {
                        worst.deviation = dev;
                        worst.what = format!("position {i}, radii {radii:?}, n = {n}, D = {scale}");
                    }
                }
                // The effective force against the force in the first contact at the minimum.
                let d0 = xa - x[0];
                let force = c[0] * d0.powf(n - 1.0);
                worst.record(
                    &format!("force, radii {radii:?}, n = {n}, D = {scale}"),
                    link.series.force(n, xa, xb),
                    force,
                );
            }
        }
    }
    eprintln!("worst deviation {:.3e} at {}", worst.deviation, worst.what);
    worst.assert_within(STATIC_BALANCE_TOL);
}

#[test]
fn direct_large_contacts_are_kept() {
    // Pattern L L S L: the first contact joins two large granules and keeps its stiffness.
    let kinds = vec![Kind::Large, Kind::Large, Kind::Small, Kind::Large];
    let chain = Chain::custom(vec![1.0, 1.0, 0.3, 1.0], Some(kinds), 2.5).unwrap();
    let red = Reduction::of(&chain).unwrap();
    assert_eq!(red.links[0].series.stiffness, chain.stiffnesses()[0]);
    assert!(red.links[0].series.weights.is_empty());
    assert_eq!(red.masses[0], 1.0);
    let total: f64 = chain.masses().iter().sum();
    assert!(relative_deviation(red.masses.iter().sum(), total) <= REDUCTION_IDENTITY_RTOL);
}
