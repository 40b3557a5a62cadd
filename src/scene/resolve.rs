//! From a [`SceneFile`] (all fields optional) to a validated [`Scene`] (all fields decided).

use super::file::{
    applies, ChainKind, ChainSection, GrainsSpec, IntegratorSection, KindName, MethodName,
    ObserveSection, Quantity, SceneFile, StartName, UnitsSection, UntilName,
};
use super::{Observation, Scene, SceneError, Simulated};
use crate::budget::{self, Budgets};
use crate::chain::{Chain, Decoration, Kind, SmallSizes};
use crate::effective::{EffectiveChain, EffectiveStart};
use crate::integrate::{IntegrateError, Method, Settings, State, System, Until};
use crate::units::{PhysicalUnits, HERTZ_EXPONENT};

/// Default number of large granules.
pub const DEFAULT_LARGE: usize = 50;
/// Default small radius.
pub const DEFAULT_SMALL_RADIUS: f64 = 0.3;
/// Default taper.
pub const DEFAULT_TAPER: f64 = 0.01;
/// Default exponent (Hertz).
pub const DEFAULT_EXPONENT: f64 = 2.5;
/// Default tolerance of dop853.
pub const DEFAULT_RTOL: f64 = 1e-10;
/// Default step budget.
pub const DEFAULT_MAX_STEPS: u64 = 50_000_000;
/// Default safety horizon of runs that end on an event.
pub const DEFAULT_HORIZON: f64 = 1e7;

pub(super) fn resolve(name: &str, file: SceneFile) -> Result<Scene, SceneError> {
    let kind = file.chain.kind.unwrap_or(ChainKind::Decorated);
    check_applicable(&file.chain, kind)?;
    let budgets = Budgets::new(file.integrator.max_memory, file.integrator.max_seconds)?;
    check_memory_before_building(&file, kind, &budgets)?;
    let chain = build_chain(&file.chain, kind)?;
    let units = file.units.as_ref().map(units).transpose()?;
    if units.is_some() && chain.exponent() != HERTZ_EXPONENT {
        return Err(SceneError::UnitsExponent {
            value: chain.exponent(),
        });
    }
    let effective = effective_start(&file.chain, &chain)?;
    let simulated = simulate(&chain, effective)?;
    let observation = observation(&file.observe, &simulated.kinds)?;
    let settings = settings(&file.integrator, &file.observe, observation.until)?;
    let scene = Scene {
        name: name.to_string(),
        description: file.description,
        figure: file.figure,
        kind,
        chain,
        effective,
        settings,
        budgets,
        observation,
        units,
        simulated,
    };
    budget::check_steps(&scene)?;
    Ok(scene)
}

/// The memory bound needs only the grain count and the method: checked before the chain is
/// built, so that a chain too large for the budget is never allocated.
fn check_memory_before_building(
    file: &SceneFile,
    kind: ChainKind,
    budgets: &Budgets,
) -> Result<(), SceneError> {
    let c = &file.chain;
    let effective = c.effective.unwrap_or(false);
    let grains = match kind {
        ChainKind::Decorated if !effective => decoration(c)?.granules(),
        _ => budget::grains_of(
            kind,
            c.large.unwrap_or(DEFAULT_LARGE),
            c.radii.as_ref().map_or(0, Vec::len),
            effective,
        ),
    };
    let method = file.integrator.method.unwrap_or(MethodName::Dop853);
    let clusters = file
        .integrator
        .clusters
        .unwrap_or(clusters_by_default(method));
    Ok(budget::check_memory(grains, method, clusters, budgets)?)
}

/// Whether a scene that does not say runs with clusters ([`Settings::clusters`]): wherever they
/// are allowed, which in a scene (events and the active window always on) is DOP853.
fn clusters_by_default(method: MethodName) -> bool {
    method == MethodName::Dop853
}

fn check_applicable(chain: &ChainSection, kind: ChainKind) -> Result<(), SceneError> {
    match chain.given().into_iter().find(|&f| !applies(f, kind)) {
        Some(field) => Err(SceneError::NotApplicable {
            field: field.flag(),
            to: format!("a {} chain", kind.name()),
            allowed: format!("with {}", field.allowed_with()),
        }),
        None => Ok(()),
    }
}

fn build_chain(c: &ChainSection, kind: ChainKind) -> Result<Chain, SceneError> {
    let n = c.exponent.unwrap_or(DEFAULT_EXPONENT);
    let large = c.large.unwrap_or(DEFAULT_LARGE);
    let r = c.small_radius.unwrap_or(DEFAULT_SMALL_RADIUS);
    let chain = match kind {
        ChainKind::Monodisperse => Chain::monodisperse(large, n),
        ChainKind::ThreeGrain => Chain::three_grain(r, n),
        ChainKind::Decorated => Chain::decoration(&decoration(c)?, n),
        ChainKind::Tapered => {
            Chain::tapered_decorated(large, r, c.taper.unwrap_or(DEFAULT_TAPER), n)
        }
        ChainKind::Custom => {
            let radii = c.radii.clone().ok_or(SceneError::MissingRadii)?;
            let kinds = c
                .kinds
                .as_ref()
                .map(|ks| ks.iter().copied().map(kind_of).collect());
            Chain::custom(radii, kinds, n)
        }
    };
    Ok(chain?)
}

fn kind_of(name: KindName) -> Kind {
    match name {
        KindName::L => Kind::Large,
        KindName::S => Kind::Small,
    }
}

/// The decorated chain's recipe from the `[chain]` fields (defaults: one small granule of
/// radius 0.3 per gap, pattern `L,S`); ranges are checked when the chain is built.
fn decoration(c: &ChainSection) -> Result<Decoration, SceneError> {
    let pattern = c.pattern.as_ref().map_or_else(
        || vec![Kind::Large, Kind::Small],
        |p| p.iter().copied().map(kind_of).collect(),
    );
    Ok(Decoration {
        large: c.large.unwrap_or(DEFAULT_LARGE),
        smalls: c.smalls.unwrap_or(1),
        sizes: small_sizes(c)?,
        pattern,
    })
}

/// How the small granules are sized: at most one of `small_radius`, `small_radii`,
/// `small_radius_range` (with `seed` only beside the range).
fn small_sizes(c: &ChainSection) -> Result<SmallSizes, SceneError> {
    let given = [
        ("small-radius", c.small_radius.is_some()),
        ("small-radii", c.small_radii.is_some()),
        ("small-radius-range", c.small_radius_range.is_some()),
    ];
    let mut named = given.iter().filter(|g| g.1).map(|g| g.0);
    if let (Some(first), Some(second)) = (named.next(), named.next()) {
        return Err(SceneError::SmallSizesTwice { first, second });
    }
    if c.seed.is_some() && c.small_radius_range.is_none() {
        return Err(SceneError::NotApplicable {
            field: "seed",
            to: "small radii that are not drawn at random".to_string(),
            allowed: "with small-radius-range".to_string(),
        });
    }
    if let Some(radii) = &c.small_radii {
        return Ok(SmallSizes::PerPosition {
            radii: radii.clone(),
        });
    }
    match c.small_radius_range.as_deref() {
        Some(&[lo, hi]) => Ok(SmallSizes::Random {
            lo,
            hi,
            seed: c.seed.unwrap_or(0),
        }),
        Some(other) => Err(SceneError::SmallRadiusRangeLength { count: other.len() }),
        None => Ok(SmallSizes::One {
            radius: c.small_radius.unwrap_or(DEFAULT_SMALL_RADIUS),
        }),
    }
}

fn units(u: &UnitsSection) -> Result<PhysicalUnits, SceneError> {
    let field = |value: Option<f64>, name: &'static str| {
        value.ok_or(SceneError::MissingUnit { field: name })
    };
    Ok(PhysicalUnits::new(
        field(u.radius, "radius")?,
        field(u.density, "density")?,
        field(u.youngs_modulus, "youngs_modulus")?,
        field(u.poisson_ratio, "poisson_ratio")?,
        field(u.impact_velocity, "impact_velocity")?,
    )?)
}

fn effective_start(c: &ChainSection, chain: &Chain) -> Result<Option<EffectiveStart>, SceneError> {
    let start = match c.effective_start {
        Some(StartName::MomentumMatched) => EffectiveStart::MomentumMatched,
        Some(StartName::Paper) | None => EffectiveStart::Paper,
    };
    match (c.effective.unwrap_or(false), c.effective_start) {
        (false, Some(_)) => Err(SceneError::NotApplicable {
            field: "effective-start",
            to: "an exact (not effective) run".to_string(),
            allowed: "with --effective".to_string(),
        }),
        (false, None) => Ok(None),
        (true, _) if !chain.has_small() => Err(SceneError::NotApplicable {
            field: "effective",
            to: "a chain without small granules".to_string(),
            allowed: "with three-grain, decorated, tapered, or custom with small granules"
                .to_string(),
        }),
        (true, _) => Ok(Some(start)),
    }
}

fn simulate(chain: &Chain, effective: Option<EffectiveStart>) -> Result<Simulated, SceneError> {
    match effective {
        None => Ok(Simulated {
            system: System::of_chain(chain)?,
            initial: State::impact(chain.len(), 1.0),
            kinds: chain.kinds().to_vec(),
            radii: chain.radii().to_vec(),
            masses: chain.masses().to_vec(),
        }),
        Some(start) => {
            let eff = EffectiveChain::of(chain, start)?;
            Ok(Simulated {
                system: System::new(
                    eff.masses().to_vec(),
                    eff.stiffnesses().to_vec(),
                    eff.exponent(),
                )?,
                initial: State::impact(eff.len(), eff.initial_velocity()),
                kinds: vec![Kind::Large; eff.len()],
                radii: eff.radii().to_vec(),
                masses: eff.masses().to_vec(),
            })
        }
    }
}

fn observation(o: &ObserveSection, kinds: &[Kind]) -> Result<Observation, SceneError> {
    let grains = o.grains.clone().unwrap_or(GrainsSpec::All);
    if let GrainsSpec::List(list) = &grains {
        if let Some(&index) = list.iter().find(|&&i| i == 0 || i > kinds.len()) {
            return Err(SceneError::NoSuchGranule {
                index,
                count: kinds.len(),
            });
        }
    }
    let mut quantities = o.quantities.clone().unwrap_or(Quantity::ALL.to_vec());
    quantities.sort();
    quantities.dedup();
    let until = o.until.unwrap_or(if o.t_end.is_some() {
        UntilName::Time
    } else {
        UntilName::LastContactOpened
    });
    let early = [Quantity::ArrivalTime, Quantity::ResidenceTime];
    if until == UntilName::ObservableKnown
        && (quantities.is_empty() || quantities.iter().any(|q| !early.contains(q)))
    {
        return Err(SceneError::ObservableNeverKnown);
    }
    if let Some(dt) = o.sample_dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SceneError::SampleDt { value: dt });
        }
    }
    Ok(Observation {
        grains,
        quantities,
        until,
        sample_dt: o.sample_dt,
    })
}

fn settings(
    i: &IntegratorSection,
    o: &ObserveSection,
    until: UntilName,
) -> Result<Settings, SceneError> {
    let name = i.method.unwrap_or(MethodName::Dop853);
    let until = match (until, o.t_end) {
        (UntilName::Time, Some(t)) => Until::Time(t),
        (UntilName::Time, None) => return Err(SceneError::TimeWithoutTEnd),
        (UntilName::Disintegrated, _) => Until::Disintegrated,
        (UntilName::LastContactOpened | UntilName::ObservableKnown, _) => Until::LastContactOpened,
    };
    if name == MethodName::Verlet {
        for (given, field) in [(i.rtol.is_some(), "rtol"), (i.atol.is_some(), "atol")] {
            if given {
                return Err(SceneError::NotApplicable {
                    field,
                    to: "--method verlet".to_string(),
                    allowed: "with dop853".to_string(),
                });
            }
        }
    }
    let max_steps = i.max_steps.unwrap_or(DEFAULT_MAX_STEPS);
    if max_steps == 0 {
        return Err(SceneError::MaxSteps);
    }
    // A run to a time stops there: the horizon is for the runs that end on an event.
    let t_max = match until {
        Until::Time(_) => DEFAULT_HORIZON,
        Until::LastContactOpened | Until::Disintegrated => {
            let horizon = o.t_end.unwrap_or(DEFAULT_HORIZON);
            if !(horizon.is_finite() && horizon > 0.0) {
                return Err(IntegrateError::TEnd { value: horizon }.into());
            }
            horizon
        }
    };
    let settings = Settings {
        t_max,
        max_steps,
        clusters: i.clusters.unwrap_or(clusters_by_default(name)),
        ..Settings::new(method(i, name)?, until)
    };
    settings.validate()?;
    budget::check_tolerances(&settings)?;
    Ok(settings)
}

/// The method named `name`, with the tolerances or the step `i` gives: `dt` is required with
/// verlet and refused with dop853, after dop853's tolerances are checked (an out-of-range
/// tolerance is the error named first). Verlet's step is checked with the other settings.
fn method(i: &IntegratorSection, name: MethodName) -> Result<Method, SceneError> {
    match name {
        MethodName::Dop853 => {
            let rtol = i.rtol.unwrap_or(DEFAULT_RTOL);
            let dop853 = Method::Dop853 {
                rtol,
                atol: i.atol.unwrap_or(rtol),
            };
            dop853.validate()?;
            match i.dt {
                Some(_) => Err(SceneError::DtWithDop853),
                None => Ok(dop853),
            }
        }
        MethodName::Verlet => {
            i.dt.map(|dt| Method::Verlet { dt })
                .ok_or(SceneError::VerletWithoutDt)
        }
    }
}
