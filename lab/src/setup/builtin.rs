//! The built-in scenarios: the example files, compiled in.

/// The scenario that loads first.
pub const DEFAULT_SCENARIO: &str = "fig8-roll-step";

/// The example scenarios (`examples/scenarios/*.toml`), compiled in:
/// `(name, text)`.
pub const BUILTIN_SCENARIOS: &[(&str, &str)] = &[
    (
        "fig8-roll-step",
        include_str!("../../../examples/scenarios/fig8-roll-step.toml"),
    ),
    (
        "fig9-roll-step-perturbed",
        include_str!("../../../examples/scenarios/fig9-roll-step-perturbed.toml"),
    ),
    (
        "roll-step",
        include_str!("../../../examples/scenarios/roll-step.toml"),
    ),
    (
        "altitude-step",
        include_str!("../../../examples/scenarios/altitude-step.toml"),
    ),
    (
        "hover",
        include_str!("../../../examples/scenarios/hover.toml"),
    ),
    (
        "hover-open-loop",
        include_str!("../../../examples/scenarios/hover-open-loop.toml"),
    ),
    (
        "rig-single-axis",
        include_str!("../../../examples/scenarios/rig-single-axis.toml"),
    ),
    (
        "square-wave-identification",
        include_str!("../../../examples/scenarios/square-wave-identification.toml"),
    ),
    (
        "custom-motors",
        include_str!("../../../examples/scenarios/custom-motors.toml"),
    ),
    (
        "pitch-to-singularity",
        include_str!("../../../examples/scenarios/pitch-to-singularity.toml"),
    ),
];
