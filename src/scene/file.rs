//! The scene file: TOML tables that are also the `run` command's flags.
//!
//! Every field is optional in the file; a missing field takes the default its doc comment
//! states. The doc comments are the one source of truth for unit, default and allowed range:
//! clap turns them into `decochain run --help`, and [`super::parameters`] lists them for the
//! report's parameter tables.

use crate::integrate::Method;
use clap::{Args, ValueEnum};
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::Deserialize;
use std::fmt;
use std::str::FromStr;

/// The kind of chain (Sec. II and V of the paper).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ChainKind {
    /// N granules of radius 1.
    Monodisperse,
    /// Large (radius 1), small (radius r), large (Sec. III A).
    ThreeGrain,
    /// N large granules of radius 1, one small of radius r between each pair (Sec. V A).
    Decorated,
    /// Decorated, large radii R_k = 1 - S (k - 1) (Sec. V B).
    Tapered,
    /// Radii (and optionally kinds) given explicitly.
    Custom,
}

impl ChainKind {
    /// The name used in TOML, on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            ChainKind::Monodisperse => "monodisperse",
            ChainKind::ThreeGrain => "three-grain",
            ChainKind::Decorated => "decorated",
            ChainKind::Tapered => "tapered",
            ChainKind::Custom => "custom",
        }
    }
}

/// A granule's kind as written in `kinds` (`L`/`S`, or `large`/`small`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ValueEnum)]
pub enum KindName {
    /// Large.
    #[serde(rename = "L", alias = "large")]
    #[value(name = "L", alias = "large")]
    L,
    /// Small.
    #[serde(rename = "S", alias = "small")]
    #[value(name = "S", alias = "small")]
    S,
}

/// The initial velocity of an effective chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum StartName {
    /// v = 1 on the first effective granule, as in the paper's BCA.
    #[value(name = "paper")]
    Paper,
    /// v = 1/mu_1: the momentum of the decorated chain's first granule.
    #[value(name = "momentum_matched")]
    MomentumMatched,
}

/// The integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum MethodName {
    /// Adaptive Dormand-Prince 8(5,3) with dense output and contact events.
    Dop853,
    /// Velocity Verlet with the fixed step dt (the DEM baseline).
    Verlet,
}

impl MethodName {
    /// The name of `method`, without its parameters.
    pub fn of(method: Method) -> MethodName {
        match method {
            Method::Dop853 { .. } => MethodName::Dop853,
            Method::Verlet { .. } => MethodName::Verlet,
        }
    }
}

/// When a run ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum UntilName {
    /// At t_end.
    #[value(name = "time")]
    Time,
    /// When the contact between the last two granules opens.
    #[value(name = "last_contact_opened", alias = "last-contact-opened")]
    LastContactOpened,
    /// When all contacts are open and velocities are non-decreasing along the chain.
    #[value(name = "disintegrated")]
    Disintegrated,
    /// As soon as the observed arrival/residence times are known.
    #[value(name = "observable_known", alias = "observable-known")]
    ObservableKnown,
}

/// A quantity of the granules table (DESIGN.md section 3 defines each).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize, ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Maximum velocity over [0, t_end].
    #[value(name = "peak_velocity")]
    PeakVelocity,
    /// First time the peak velocity is reached.
    #[value(name = "peak_time")]
    PeakTime,
    /// Time the pulse arrives at a large granule.
    #[value(name = "arrival_time")]
    ArrivalTime,
    /// Residence time T_k = arrival_{k+1} - arrival_k.
    #[value(name = "residence_time")]
    ResidenceTime,
    /// Velocity at t_end.
    #[value(name = "final_velocity")]
    FinalVelocity,
}

impl Quantity {
    /// Every quantity, in table order.
    pub const ALL: [Quantity; 5] = [
        Quantity::PeakVelocity,
        Quantity::PeakTime,
        Quantity::ArrivalTime,
        Quantity::ResidenceTime,
        Quantity::FinalVelocity,
    ];
}

/// Which granules are observed: `all`, `large`, `small`, or a list of indices from 1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GrainsSpec {
    /// Every granule.
    All,
    /// The large granules.
    Large,
    /// The small granules.
    Small,
    /// These granules (indices from 1, as in the paper).
    List(Vec<usize>),
}

const GRAINS_ALLOWED: &str = "all, large, small, or indices from 1 (1,5,10)";

impl FromStr for GrainsSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim() {
            "all" => Ok(GrainsSpec::All),
            "large" => Ok(GrainsSpec::Large),
            "small" => Ok(GrainsSpec::Small),
            list => list
                .split(',')
                .map(|i| i.trim().parse::<usize>())
                .collect::<Result<Vec<_>, _>>()
                .map(GrainsSpec::List)
                .map_err(|_| format!("allowed: {GRAINS_ALLOWED}")),
        }
    }
}

impl<'de> Deserialize<'de> for GrainsSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct GrainsVisitor;
        impl<'de> Visitor<'de> for GrainsVisitor {
            type Value = GrainsSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(GRAINS_ALLOWED)
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<GrainsSpec, E> {
                match s {
                    "all" | "large" | "small" => s.parse().map_err(E::custom),
                    _ => Err(E::invalid_value(de::Unexpected::Str(s), &self)),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<GrainsSpec, A::Error> {
                let mut list = Vec::new();
                while let Some(i) = seq.next_element::<usize>()? {
                    list.push(i);
                }
                Ok(GrainsSpec::List(list))
            }
        }
        d.deserialize_any(GrainsVisitor)
    }
}

/// The `[chain]` table (flags `--chain`, `--large`, ...): the granules and their contacts.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct ChainSection {
    /// Chain kind (TOML key `kind`). Unit: none. Default: decorated. Allowed: monodisperse,
    /// three-grain, decorated, tapered, custom.
    #[arg(long = "chain", value_name = "KIND")]
    pub kind: Option<ChainKind>,
    /// Number N of large granules (monodisperse, decorated, tapered). Unit: none (a count).
    /// Default: 50. Allowed: >= 2 (>= 1 for monodisperse).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub large: Option<usize>,
    /// Radius r of the small granules (three-grain, decorated, tapered). Unit: radius of
    /// granule 1. Default: 0.3. Allowed: finite and > 0.
    #[arg(long, value_name = "r", allow_hyphen_values = true)]
    pub small_radius: Option<f64>,
    /// Small granules per gap, M (decorated). Unit: none (a count). Default: 1. Allowed: >= 1.
    #[arg(long, value_name = "M", allow_hyphen_values = true)]
    pub smalls: Option<usize>,
    /// Radii of the small granules of a gap, one per position, the same in every gap
    /// (decorated; instead of small_radius). Unit: radius of granule 1. Default: none (every
    /// small granule has small_radius). Allowed: exactly M radii, each finite and > 0.
    #[arg(
        long,
        value_name = "a,b,...",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub small_radii: Option<Vec<f64>>,
    /// Small radii drawn uniformly from [lo, hi], each small granule its own, gap by gap
    /// (decorated; instead of small_radius; reproducible with seed). Unit: radius of granule 1.
    /// Default: none. Allowed: two numbers lo,hi, finite with 0 < lo <= hi.
    #[arg(
        long,
        value_name = "lo,hi",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub small_radius_range: Option<Vec<f64>>,
    /// Seed of the ChaCha8 generator that draws the small radii (only with small_radius_range).
    /// Unit: none. Default: 0. Allowed: 0 <= S < 2^64.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub seed: Option<u64>,
    /// Pattern repeated along the chain until N large granules are placed: L a large granule,
    /// S a gap of M small granules (decorated). Unit: none. Default: L,S (the paper's chain).
    /// Allowed: L and S, starting with L, containing S, no two S adjacent (also across the
    /// repeat).
    #[arg(
        long,
        value_name = "L,S,...",
        value_delimiter = ',',
        ignore_case = true
    )]
    pub pattern: Option<Vec<KindName>>,
    /// Taper S of the large radii R_k = 1 - S (k - 1) (tapered). Unit: radius of granule 1 per
    /// granule. Default: 0.01. Allowed: 0 <= S < 1/(N - 1).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub taper: Option<f64>,
    /// Exponent n of the contact potential r |d|^n / n. Unit: none. Default: 2.5 (Hertz; the
    /// only value allowed with physical units). Allowed: finite and > 1.
    #[arg(long, value_name = "n", allow_hyphen_values = true)]
    pub exponent: Option<f64>,
    /// Radii of every granule in chain order (custom). Unit: radius of granule 1. Default:
    /// none (required for custom). Allowed: at least 2, each finite and > 0.
    #[arg(
        long,
        value_name = "a,b,...",
        value_delimiter = ',',
        allow_hyphen_values = true
    )]
    pub radii: Option<Vec<f64>>,
    /// Kinds of every granule, L or S (custom). Unit: none. Default: a granule is small when it
    /// is smaller than both neighbours. Allowed: one of L, S per radius.
    #[arg(
        long,
        value_name = "L,S,...",
        value_delimiter = ',',
        ignore_case = true
    )]
    pub kinds: Option<Vec<KindName>>,
    /// Simulate the effective undecorated chain of Sec. III B instead. Unit: none. Default:
    /// false. Allowed: only for a chain with small granules.
    #[arg(
        long,
        num_args = 0,
        default_missing_value = "true",
        value_name = "BOOL"
    )]
    pub effective: Option<bool>,
    /// Initial velocity of the effective chain. Unit: none. Default: paper (v = 1). Allowed:
    /// paper, momentum_matched (v = 1/mu_1); only with effective.
    #[arg(long, value_name = "START")]
    pub effective_start: Option<StartName>,
}

/// The `[integrator]` table (flags `--method`, `--rtol`, ...): how the equations are solved.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct IntegratorSection {
    /// Integration method. Unit: none. Default: dop853. Allowed: dop853, verlet.
    #[arg(long, value_name = "METHOD")]
    pub method: Option<MethodName>,
    /// Relative tolerance of dop853 (also atol unless atol is given). Unit: none. Default:
    /// 1e-10. Allowed: 0 < rtol < 1; only with dop853.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of dop853, on positions and velocities. Unit: rescaled length and
    /// velocity. Default: rtol. Allowed: 0 < atol < 1; only with dop853.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub atol: Option<f64>,
    /// Fixed time step of verlet. Unit: rescaled time. Default: none (required with verlet).
    /// Allowed: finite and > 0; only with verlet.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Step budget: a run that needs more step attempts stops with step_budget. Unit: steps.
    /// Default: 50000000. Allowed: >= 1.
    #[arg(long, value_name = "STEPS", allow_hyphen_values = true)]
    pub max_steps: Option<u64>,
    /// Clusters of grains that do not touch advance with their own step sizes, synchronised
    /// at fixed intervals of time (the library's `integrate::clusters::SYNC`). Unit: none.
    /// Default: true with dop853, false with verlet. Allowed: true, false; true only with
    /// dop853.
    #[arg(long, value_name = "BOOL")]
    pub clusters: Option<bool>,
    /// Memory budget: a run whose allocation, at least grains x bytes per grain (README, 'When
    /// a run cannot finish'), exceeds it is refused before it starts. Unit: GiB. Default: 8.
    /// Allowed: finite and > 0.
    #[arg(long, value_name = "GIB", allow_hyphen_values = true)]
    pub max_memory: Option<f64>,
    /// Wall-time budget: a run that reaches it stops with wall_budget (its outputs written,
    /// completed = false, exit status 1). Unit: s. Default: none. Allowed: finite and > 0.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub max_seconds: Option<f64>,
}

/// The `[observe]` table (flags `--until`, `--t-end`, ...): what the run observes and when it
/// stops. The run computes and stores only what is named here.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct ObserveSection {
    /// Granules observed. Unit: none. Default: all. Allowed: all, large, small, or indices from
    /// 1 (TOML: a string or an array of integers).
    #[arg(long, value_name = "GRAINS")]
    pub grains: Option<GrainsSpec>,
    /// Quantities observed on them. Unit: none. Default: all five. Allowed: peak_velocity,
    /// peak_time, arrival_time, residence_time, final_velocity.
    #[arg(long, value_name = "Q,...", value_delimiter = ',')]
    pub quantities: Option<Vec<Quantity>>,
    /// When the run ends. Unit: none. Default: time when t_end is given, else
    /// last_contact_opened. Allowed: time, last_contact_opened, disintegrated,
    /// observable_known (only with quantities among arrival_time, residence_time).
    #[arg(long, value_name = "STOP")]
    pub until: Option<UntilName>,
    /// End time; with another until, the safety horizon. Unit: rescaled time. Default: none
    /// (horizon 1e7). Allowed: finite and > 0. The flag alone sets until = time.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub t_end: Option<f64>,
    /// Sampling period of the trajectory (t, x, v of every granule). Unit: rescaled time.
    /// Default: none (no trajectory). Allowed: finite and > 0.
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub sample_dt: Option<f64>,
}

/// The `[units]` table (TOML only): physical units instead of rescaled ones (n = 5/2); all five
/// fields together. Results are reported in both units.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Args)]
#[serde(deny_unknown_fields)]
pub struct UnitsSection {
    /// Radius R'_1 of granule 1 (the other radii scale with it). Unit: m. Default: none.
    /// Allowed: finite and > 0.
    #[arg(long = "units.radius", value_name = "m")]
    pub radius: Option<f64>,
    /// Density rho of every granule. Unit: kg/m^3. Default: none. Allowed: finite and > 0.
    #[arg(long = "units.density", value_name = "kg/m^3")]
    pub density: Option<f64>,
    /// Young's modulus E. Unit: Pa. Default: none. Allowed: finite and > 0.
    #[arg(long = "units.youngs_modulus", value_name = "Pa")]
    pub youngs_modulus: Option<f64>,
    /// Poisson ratio nu. Unit: none. Default: none. Allowed: -1 < nu <= 0.5.
    #[arg(long = "units.poisson_ratio", value_name = "nu")]
    pub poisson_ratio: Option<f64>,
    /// Impact velocity V_1 of granule 1. Unit: m/s. Default: none. Allowed: finite and > 0.
    #[arg(long = "units.impact_velocity", value_name = "m/s")]
    pub impact_velocity: Option<f64>,
}

/// A scene file: what is simulated, how, and what is observed.
///
/// ```toml
/// description = "Fig. 8 (figure6): arrival times, r = 0.3"
/// figure = "figure6"
/// [chain]
/// kind = "decorated"
/// large = 50
/// small_radius = 0.3
/// [integrator]
/// rtol = 1e-10
/// [observe]
/// grains = "large"
/// quantities = ["arrival_time", "residence_time"]
/// until = "observable_known"
/// ```
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// One line saying what the scene is (for listings and reports). Default: none.
    pub description: Option<String>,
    /// The paper figure's label (`figure6`), when the scene is a figure run. Default: none.
    pub figure: Option<String>,
    /// The chain.
    #[serde(default)]
    pub chain: ChainSection,
    /// The integrator.
    #[serde(default)]
    pub integrator: IntegratorSection,
    /// What is observed, until when.
    #[serde(default)]
    pub observe: ObserveSection,
    /// Physical units (optional).
    pub units: Option<UnitsSection>,
}

/// The flags of `run` that may override a scene file: the same sections as the file.
#[derive(Debug, Clone, Default, PartialEq, Args)]
pub struct Overrides {
    /// The chain.
    #[command(flatten, next_help_heading = "Chain ([chain] in a scene)")]
    pub chain: ChainSection,
    /// The integrator.
    #[command(flatten, next_help_heading = "Integrator ([integrator] in a scene)")]
    pub integrator: IntegratorSection,
    /// What is observed.
    #[command(flatten, next_help_heading = "Observation ([observe] in a scene)")]
    pub observe: ObserveSection,
}

/// Whether a chain parameter applies to a chain kind.
pub(crate) fn applies(field: ChainField, kind: ChainKind) -> bool {
    use ChainKind::*;
    match field {
        ChainField::Large => matches!(kind, Monodisperse | Decorated | Tapered),
        ChainField::SmallRadius => matches!(kind, ThreeGrain | Decorated | Tapered),
        ChainField::Taper => kind == Tapered,
        ChainField::Radii | ChainField::Kinds => kind == Custom,
        ChainField::Smalls
        | ChainField::SmallRadii
        | ChainField::SmallRadiusRange
        | ChainField::Seed
        | ChainField::Pattern => kind == Decorated,
    }
}

/// The chain parameters that apply to some kinds only.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainField {
    /// `large`.
    Large,
    /// `small_radius`.
    SmallRadius,
    /// `taper`.
    Taper,
    /// `radii`.
    Radii,
    /// `kinds`.
    Kinds,
    /// `smalls`.
    Smalls,
    /// `small_radii`.
    SmallRadii,
    /// `small_radius_range`.
    SmallRadiusRange,
    /// `seed`.
    Seed,
    /// `pattern`.
    Pattern,
}

impl ChainField {
    /// The flag name.
    pub fn flag(self) -> &'static str {
        match self {
            ChainField::Large => "large",
            ChainField::SmallRadius => "small-radius",
            ChainField::Taper => "taper",
            ChainField::Radii => "radii",
            ChainField::Kinds => "kinds",
            ChainField::Smalls => "smalls",
            ChainField::SmallRadii => "small-radii",
            ChainField::SmallRadiusRange => "small-radius-range",
            ChainField::Seed => "seed",
            ChainField::Pattern => "pattern",
        }
    }
    /// The kinds it applies to.
    pub fn allowed_with(self) -> &'static str {
        match self {
            ChainField::Large => "monodisperse, decorated, tapered",
            ChainField::SmallRadius => "three-grain, decorated, tapered",
            ChainField::Taper => "tapered",
            ChainField::Radii | ChainField::Kinds => "custom",
            ChainField::Smalls
            | ChainField::SmallRadii
            | ChainField::SmallRadiusRange
            | ChainField::Seed
            | ChainField::Pattern => "decorated",
        }
    }
}

impl ChainSection {
    /// The kind-specific fields that are given.
    pub(crate) fn given(&self) -> Vec<ChainField> {
        let mut given = Vec::new();
        let flags = [
            (self.large.is_some(), ChainField::Large),
            (self.small_radius.is_some(), ChainField::SmallRadius),
            (self.taper.is_some(), ChainField::Taper),
            (self.radii.is_some(), ChainField::Radii),
            (self.kinds.is_some(), ChainField::Kinds),
            (self.smalls.is_some(), ChainField::Smalls),
            (self.small_radii.is_some(), ChainField::SmallRadii),
            (
                self.small_radius_range.is_some(),
                ChainField::SmallRadiusRange,
            ),
            (self.seed.is_some(), ChainField::Seed),
            (self.pattern.is_some(), ChainField::Pattern),
        ];
        for (is_given, field) in flags {
            if is_given {
                given.push(field);
            }
        }
        given
    }

    /// Drops the fields that do not apply to `kind` (used when a flag changes the kind).
    fn keep_applicable(mut self, kind: ChainKind) -> Self {
        if !applies(ChainField::Large, kind) {
            self.large = None;
        }
        if !applies(ChainField::SmallRadius, kind) {
            self.small_radius = None;
        }
        if !applies(ChainField::Taper, kind) {
            self.taper = None;
        }
        if !applies(ChainField::Radii, kind) {
            self.radii = None;
            self.kinds = None;
        }
        if !applies(ChainField::Smalls, kind) {
            self.smalls = None;
            self.small_radii = None;
            self.small_radius_range = None;
            self.seed = None;
            self.pattern = None;
        }
        self
    }

    /// Whether one of the ways to size the small granules is given.
    fn sizes_given(&self) -> bool {
        self.small_radius.is_some()
            || self.small_radii.is_some()
            || self.small_radius_range.is_some()
    }

    fn overridden_by(self, flags: &ChainSection) -> ChainSection {
        let mut base = match flags.kind {
            Some(kind) if self.kind != Some(kind) => self.keep_applicable(kind),
            _ => self,
        };
        // A flag that sizes the small granules replaces the file's sizing, whichever way the
        // file gave it (the three ways exclude each other).
        if flags.sizes_given() {
            base.small_radius = None;
            base.small_radii = None;
            base.small_radius_range = None;
        }
        ChainSection {
            kind: flags.kind.or(base.kind),
            large: flags.large.or(base.large),
            small_radius: flags.small_radius.or(base.small_radius),
            smalls: flags.smalls.or(base.smalls),
            small_radii: flags.small_radii.clone().or(base.small_radii),
            small_radius_range: flags.small_radius_range.clone().or(base.small_radius_range),
            seed: flags.seed.or(base.seed),
            pattern: flags.pattern.clone().or(base.pattern),
            taper: flags.taper.or(base.taper),
            exponent: flags.exponent.or(base.exponent),
            radii: flags.radii.clone().or(base.radii),
            kinds: flags.kinds.clone().or(base.kinds),
            effective: flags.effective.or(base.effective),
            effective_start: flags.effective_start.or(base.effective_start),
        }
    }
}

impl IntegratorSection {
    fn overridden_by(self, flags: &IntegratorSection) -> IntegratorSection {
        let mut base = self;
        match flags.method {
            Some(MethodName::Verlet) if base.method != Some(MethodName::Verlet) => {
                base.rtol = None;
                base.atol = None;
            }
            Some(MethodName::Dop853) if base.method == Some(MethodName::Verlet) => base.dt = None,
            _ => {}
        }
        IntegratorSection {
            method: flags.method.or(base.method),
            rtol: flags.rtol.or(base.rtol),
            atol: flags.atol.or(base.atol),
            dt: flags.dt.or(base.dt),
            max_steps: flags.max_steps.or(base.max_steps),
            clusters: flags.clusters.or(base.clusters),
            max_memory: flags.max_memory.or(base.max_memory),
            max_seconds: flags.max_seconds.or(base.max_seconds),
        }
    }
}

impl ObserveSection {
    fn overridden_by(self, flags: &ObserveSection) -> ObserveSection {
        // `--t-end T` alone means "until T", whatever the file's `until` says.
        let until = match (flags.until, flags.t_end) {
            (Some(until), _) => Some(until),
            (None, Some(_)) => Some(UntilName::Time),
            (None, None) => self.until,
        };
        ObserveSection {
            grains: flags.grains.clone().or(self.grains),
            quantities: flags.quantities.clone().or(self.quantities),
            until,
            t_end: flags.t_end.or(self.t_end),
            sample_dt: flags.sample_dt.or(self.sample_dt),
        }
    }
}

impl SceneFile {
    /// The scene with the flags' values in place of its own. Where a flag changes the chain
    /// kind (or the method), the file's parameters that do not apply to the new kind (method)
    /// are dropped; a flag that does not apply is an error later, in resolution.
    pub fn overridden_by(self, flags: &Overrides) -> SceneFile {
        SceneFile {
            description: self.description,
            figure: self.figure,
            chain: self.chain.overridden_by(&flags.chain),
            integrator: self.integrator.overridden_by(&flags.integrator),
            observe: self.observe.overridden_by(&flags.observe),
            units: self.units,
        }
    }
}

/// Where a TOML error is: line (from 1) and dotted key (`chain.kind`), when they can be told.
#[doc(hidden)]
pub fn locate(text: &str, offset: usize) -> (usize, Option<String>) {
    let offset = offset.min(text.len());
    let line = text[..offset].matches('\n').count() + 1;
    let line_text = text.lines().nth(line - 1).unwrap_or("");
    let key = line_text
        .split_once('=')
        .map(|(k, _)| k.trim().trim_matches('"').to_string())
        .filter(|k| !k.is_empty() && !k.starts_with('['));
    let table = text
        .lines()
        .take(line)
        .filter_map(|l| {
            let l = l.trim();
            let inner = l.strip_prefix('[')?.split(']').next()?;
            Some(inner.trim().to_string())
        })
        .last();
    let key = match (table, key) {
        (Some(t), Some(k)) if !line_text.trim_start().starts_with('[') => Some(format!("{t}.{k}")),
        (Some(t), None) if line_text.trim_start().starts_with('[') => Some(t),
        (_, k) => k,
    };
    (line, key)
}
