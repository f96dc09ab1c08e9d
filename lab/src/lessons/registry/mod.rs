//! The registries a lesson is checked against: the widgets (with their
//! parameters, defaults and the `compute` that turns parameter values into a
//! [`WidgetView`] through `quadlab-core`), the core functions a lesson may
//! cite in `code`, and the exercise functions that compute an exercise's
//! answer through `quadlab-core`.
//!
//! Each table is a plain `const` so that `lessons/README.md` can list it and a
//! reader can see, in one place, everything a lesson may name. No widget or
//! exercise re-implements physics: each calls the core and only converts
//! units (degrees to radians) or arranges the results for display.

mod control;
mod core_functions;
mod dh;
mod dynamics;
mod estimation;
mod exercises;
mod figures;
mod frames;
mod helpers;
mod lagrange;
mod lagrange_steps;
mod linear;
mod loops;
mod sampling;
#[cfg(test)]
mod tests;
mod thrust;
mod types;
mod widgets;

pub use super::error::ComputeError;
pub use core_functions::CORE_FUNCTIONS;
pub use exercises::EXERCISE_FUNCTIONS;
pub use widgets::WIDGETS;

pub use types::{ComputeFn, ExerciseFn, ParamKind, Quantity, Widget, WidgetParam};

/// Looks a widget up by name.
pub fn widget(name: &str) -> Option<&'static Widget> {
    WIDGETS.iter().find(|w| w.name == name)
}

/// Looks an exercise function up by name.
pub fn exercise_fn(name: &str) -> Option<&'static ExerciseFn> {
    EXERCISE_FUNCTIONS.iter().find(|f| f.name == name)
}
