//! The static human: a control that never adapts (phi is constant, z follows phi's rule).

use super::rule_based::ToyHuman;
use crate::toys::ToyKind;
use crate::toys::adaptation::Adaptation;

/// A simulation-2 human whose rule phi never changes.
pub fn static_toy_human(kind: ToyKind, phi: usize, z: f64, seed: u64) -> ToyHuman {
    ToyHuman::new(kind, Adaptation::never(), phi, z, seed)
}
