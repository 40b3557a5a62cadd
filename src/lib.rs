//! # decochain
//!
//! A verification harness for *Pulse propagation in decorated granular chains: An analytical
//! approach* (U. Harbola, A. Rosas, A. H. Romero, M. Esposito, K. Lindenberg). The paper maps a
//! chain of large granules decorated with small ones onto an effective undecorated chain
//! (renormalized masses, weakened interaction) and applies a binary collision approximation
//! (BCA). decochain checks each of its claims against an exact integrator of the Hertzian
//! equations of motion.
//!
//! ## Where to start
//!
//! Three entry points cover most uses: run a scene and read its observables ([`scene`]),
//! evaluate a formula of the paper by its label (each function of [`bca`], [`effective`] and
//! [`chain`] names its label in its doc comment), and run one claim ([`claims`]). The
//! command-line tool (`decochain run`, `verify`, `report`, `bench`, `lammps`) is built on these.
//!
//! Run the canonical scene (decorated, N = 50, r = 0.3, n = 5/2, to t = 100) and read the
//! pulse's peak velocity on large granule 10:
//! ```
//! use decochain::scene::Scene;
//! let outcome = Scene::named("canonical")?.run()?;
//! assert!(outcome.completed());
//! let k10 = outcome.granules.iter().find(|g| g.large_index == Some(10)).unwrap();
//! let peak = k10.peak_velocity.unwrap();
//! assert!(peak > 0.0 && peak < 1.0);
//! println!("v_10 = {peak:.6} at t = {:.3}", k10.peak_time.unwrap());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Evaluate `compress-time` (the residence time $T_k$ of Sec. IV) on an interior pair of the
//! effective chain of a decorated chain with r = 0.3: stiffness `r-prime`, effective contact
//! `lg-6`, effective mass `ma` (`interiorrenmass`), reduced mass `reducedmass`:
//! ```
//! use decochain::{bca, chain, effective};
//! let (n, r) = (2.5, 0.3_f64);
//! let stiffness = chain::contact_stiffness(1.0, r);
//! let zeta = effective::effective_stiffness(stiffness, stiffness, n)?;
//! let mu = effective::interior_mass_simple(r.powi(3), stiffness, n)?;
//! let t_k = bca::residence_time(zeta, bca::reduced_mass(mu, mu)?, n, 1.0)?;
//! assert!(t_k.is_finite() && t_k > 0.0);
//! // Outside its domain a formula returns an error naming the argument; it never panics.
//! assert!(bca::residence_time(zeta, mu / 2.0, 0.5, 1.0).is_err());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Run one claim and read its verdict and the numbers behind it:
//! ```
//! use decochain::claims::{self, Mode};
//! let claim = claims::find("bca-velocity").expect("a claim of the registry");
//! let outcome = (claim.check)(&Mode::Quick)?;
//! println!("{}: {} ({})", claim.id, outcome.verdict.name(), outcome.details.text);
//! assert_eq!(outcome.verdict.name(), "holds");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! ## Where each part lives
//! - [`chain`]: the chains of Sec. II and V (radii, kinds, masses `R^3`, stiffnesses `r-prime`).
//! - [`effective`]: the effective undecorated chain of Sec. III (renormalized masses, `zeta_k`).
//! - [`bca`]: the binary collision approximation of Sec. IV (velocities, `T_k`, forces, `f`).
//! - [`quadrature`]: independent numerical evaluation of the `TK-eq` integral.
//! - [`identities`]: checks where one formula of the paper checks another.
//! - [`integrate`]: the exact integrator (adaptive DOP853 with contact events and an exact
//!   active window, and velocity Verlet); it knows nothing of the paper.
//! - [`observe`]: observables located on the integrator's dense output.
//! - [`scene`]: scenes (chain + integrator + what to observe), TOML in, results out; the
//!   embedded `verification/scenes/*.toml`.
//! - [`units`]: physical units <-> rescaled units (Sec. II).
//! - [`prec`]: every tolerance and verdict rule (DESIGN.md section 5), named.
//! - [`claims`]: every claim of the paper as data plus a check; the registry behind `verify`.
//! - [`report`]: `decochain report`: REPORT.md and the SVG figures (plotters), from the claims'
//!   outcomes and the scenes.
//! - [`numerics`]: the numerical tools shared by all of these, each written once (ulp and the
//!   time resolution, median, least-squares line, Brent's root finder).
//! - [`output`]: the run JSON, the granules and trajectory CSV, atomic writes.
//! - `cli`, `bench`, `alloc_count`: the command-line tool, `decochain bench` (performance.md)
//!   and a counting allocator for the tests; public for the binary, the tests and the
//!   benchmarks, hidden from these docs, not a library interface.
//! - [`work_precision`]: the canonical scene's ladder and its reference.
//! - [`hard_cases`]: the integrator's hard cases (`verification/scenes/hard/`) and their
//!   no-missed-event check, which the tests assert and `decochain bench` times.
//! - [`budget`]: a run's budgets, checked before it starts, and the watchdog of a wall-time
//!   and memory limit that a driver checks during it.
//! - [`lammps`]: `decochain lammps`: a Hertz scene exported to LAMMPS, its dumps read and
//!   compared with the exact dynamics (reports/lammps.md).
//!
//! Physics (`chain`, `effective`, `bca`) knows nothing of integration; the integrator knows
//! nothing of the paper.

#[doc(hidden)]
pub mod alloc_count;
pub mod bca;
#[doc(hidden)]
pub mod bench;
pub mod beyond;
pub mod budget;
pub mod chain;
pub mod claims;
#[doc(hidden)]
pub mod cli;
pub mod effective;
pub mod hard_cases;
pub mod identities;
pub mod integrate;
pub mod lammps;
pub mod numerics;
pub mod observe;
pub mod output;
pub mod prec;
pub mod quadrature;
pub mod report;
pub mod scene;
pub mod units;
pub mod work_precision;
