//! # decochain
//!
//! A verification harness for *Pulse propagation in decorated granular chains: An analytical
//! approach* (U. Harbola, A. Rosas, A. H. Romero, M. Esposito, K. Lindenberg). The paper maps a
//! chain of large granules decorated with small ones onto an effective undecorated chain
//! (renormalized masses, weakened interaction) and applies a binary collision approximation
//! (BCA). decochain checks each of its claims against an exact integrator of the Hertzian
//! equations of motion.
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
//! - [`stats`]: the least-squares line shared by claims, report and tests.
//! - [`output`]: the run JSON, the granules and trajectory CSV, atomic writes.
//! - [`cli`]: the command-line tool `decochain`.
//! - [`alloc_count`]: a counting global allocator for the tests that pin "allocates nothing".
//! - [`bench`](mod@bench): `decochain bench`, speed against error, peers and scaling (performance.md).
//! - [`work_precision`]: the canonical scene's ladder and its reference.
//! - [`lammps`]: `decochain lammps`: a Hertz scene exported to LAMMPS, its dumps read and
//!   compared with the exact dynamics (reports/lammps.md).
//!
//! Physics (`chain`, `effective`, `bca`) knows nothing of integration; the integrator knows
//! nothing of the paper.

pub mod alloc_count;
pub mod bca;
pub mod bench;
pub mod budget;
pub mod chain;
pub mod claims;
pub mod cli;
pub mod effective;
pub mod identities;
pub mod integrate;
pub mod lammps;
pub mod observe;
pub mod output;
pub mod prec;
pub mod quadrature;
pub mod report;
pub mod scene;
pub mod stats;
pub mod units;
pub mod work_precision;
