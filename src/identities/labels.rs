//! The map from the paper's equation labels to the functions that compute them.

use serde::Serialize;

/// One labelled formula of the paper and the function that computes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Label {
    /// The equation's LaTeX `\label` in the paper (or a name for an unlabelled equation).
    pub label: &'static str,
    /// The paper's section.
    pub section: &'static str,
    /// The function's path in this crate.
    pub function: &'static str,
}

/// A special case the paper prints beside the general formula: the printed form (typed from the
/// paper, the function of [`LABELS`]) and the general formula specialized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SpecialCase {
    /// The printed form's label.
    pub label: &'static str,
    /// The printed form.
    pub printed: &'static str,
    /// The general formula with the special arguments.
    pub specialized: &'static str,
    /// The identity check comparing them.
    pub check: &'static str,
}

/// Builds [`LABELS`] and makes the compiler resolve every path, so that a renamed or removed
/// function breaks the build rather than the table.
macro_rules! label_table {
    ($($label:literal, $section:literal => $f:path;)*) => {
        /// Every labelled formula of Sec. II-IV and the printed special cases of Sec. V A, each
        /// mapped to exactly one function (whose doc comment starts with "Paper label" and the
        /// label). `interior-eom` names the unlabelled interior equation of motion of Sec. V A.
        pub const LABELS: &[Label] = &[
            $(Label { label: $label, section: $section, function: stringify!($f) },)*
        ];

        #[allow(dead_code)]
        fn resolve_every_path() {
            $(let _ = $f;)*
        }
    };
}

label_table! {
    "r-prime", "II" => crate::chain::contact_stiffness;
    "radiusren", "III A" => crate::effective::three_grain_stiffness;
    "displacement-1", "III A" => crate::effective::oscillating_position;
    "a", "III A" => crate::effective::small_granule_net_force::<f64>;
    "b", "III A" => crate::effective::small_granule_restoring_stiffness;
    "eq-3", "III A" => crate::effective::small_granule_frequency;
    "eq-1aa", "III A" => crate::effective::mean_small_position_equal;
    "eq-1aaaa", "III A" => crate::effective::three_grain_net_force;
    "massren", "III A" => crate::effective::three_grain_mass;
    "eq-5", "III A" => crate::effective::three_grain_effective_accelerations;
    "effective-potential", "III A" => crate::effective::three_grain_effective_potential;
    "lg-2", "III B" => crate::effective::mean_small_position;
    "lg-3", "III B" => crate::effective::xbar_alpha;
    "ma", "III B" => crate::effective::interior_mass;
    "mb", "III B" => crate::effective::first_mass;
    "mc", "III B" => crate::effective::last_mass;
    "lg-5", "III B" => crate::effective::effective_potential;
    "lg-6", "III B" => crate::effective::effective_stiffness;
    "binary-1", "IV" => crate::bca::bca_velocities;
    "variable", "IV" => crate::bca::compression;
    "eom-11", "IV" => crate::bca::pair_accelerations;
    "eq-z1", "IV" => crate::bca::compression_acceleration;
    "reducedmass", "IV" => crate::bca::reduced_mass;
    "max1", "IV" => crate::bca::compression_energy;
    "max", "IV" => crate::bca::compression_rate;
    "TK-eq", "IV" => crate::quadrature::residence_time_quadrature;
    "compress-time", "IV" => crate::bca::residence_time;
    "totaltime", "IV" => crate::bca::total_times;
    "max-force-general", "IV" => crate::bca::max_force;
    "max-force", "IV" => crate::bca::max_force_three_grain_printed;
    "freq-1", "IV" => crate::bca::frequency_three_grain_printed;
    "interiorrenmass", "V A" => crate::effective::interior_mass_simple_printed;
    "TK", "V A" => crate::bca::residence_time_simple_printed;
    "interior-eom", "V A" => crate::effective::interior_acceleration_printed;
}

/// The printed special cases beside their specializations.
pub const SPECIAL_CASES: &[SpecialCase] = &[
    SpecialCase {
        label: "TK",
        printed: "crate::bca::residence_time_simple_printed",
        specialized: "crate::bca::residence_time_simple",
        check: "crate::identities::tk_printed_vs_specialized",
    },
    SpecialCase {
        label: "max-force",
        printed: "crate::bca::max_force_three_grain_printed",
        specialized: "crate::bca::max_force_three_grain",
        check: "crate::identities::max_force_printed_vs_specialized",
    },
    SpecialCase {
        label: "freq-1",
        printed: "crate::bca::frequency_three_grain_printed",
        specialized: "crate::bca::frequency_three_grain",
        check: "crate::identities::freq1_vs_eq3",
    },
    SpecialCase {
        label: "interiorrenmass",
        printed: "crate::effective::interior_mass_simple_printed",
        specialized: "crate::effective::interior_mass_simple",
        check: "crate::identities::interiorrenmass_printed_vs_specialized",
    },
    SpecialCase {
        label: "interior-eom",
        printed: "crate::effective::interior_acceleration_printed",
        specialized: "crate::effective::interior_acceleration",
        check: "crate::identities::interior_eom",
    },
];
