//! Simulated humans: the role-switching Stackelberg driver (simulation 1), the rule-based humans
//! of simulation 2, and static humans (controls that never adapt), each from a spec file.

pub mod population;
pub mod role_switching;
pub mod rule_based;
pub mod spec;
pub mod static_human;

use crate::influence::history::InteractionEvents;
use crate::world::{Control, State, World};

pub use role_switching::RoleSwitchingDriver;
pub use rule_based::{ToyHuman, ToyResponse};
pub use spec::HumanSpec;

/// A simulated driver of the human's car, for headless sessions and the paper's simulations.
pub trait HumanDriver: Send {
    /// Called before each interaction; the human's z and phi evolve here from the history
    /// (eqs. I3, I4).
    fn begin_interaction(&mut self, world: &World, history: &[InteractionEvents]);

    /// The human's control for this tick, seeing the state and the robot's last control.
    fn act(&mut self, world: &World, state: &State, robot_last: Control) -> Control;

    /// The human's true short-term strategy z and adaptation rule phi, for logging.
    fn truth(&self) -> (String, String);

    /// In a watch-and-choose trial (the paper's online arm), frozen at `state`: whether this
    /// driver's rule tries to go first (pass the robot) rather than yield.
    fn goes_first(&mut self, world: &World, state: &State) -> bool;
}

/// A simulation-2 human for one environment from a spec; `seed` picks its start rule and z (and
/// seeds its random switches), so that the same seed gives the same person for every method.
pub fn toy_human(
    spec: &HumanSpec,
    kind: crate::toys::ToyKind,
    seed: u64,
) -> anyhow::Result<ToyHuman> {
    use rand::{Rng, SeedableRng};
    let params = toy_params(spec, kind)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let phi = params.start[rng.random_range(0..params.start.len())];
    let z = kind.env().random_z(&mut rng);
    Ok(ToyHuman::new(kind, params.adaptation, phi, z, rng.random()))
}

/// A simulation-2 spec's start rules and long-term dynamics g_l in one environment (a static
/// spec's g_l never switches).
pub fn toy_params(
    spec: &HumanSpec,
    kind: crate::toys::ToyKind,
) -> anyhow::Result<spec::ToyHumanParams> {
    let (toy, adaptive) = match spec {
        HumanSpec::RuleBased(s) => (s, true),
        HumanSpec::Static(s) => (s, false),
        HumanSpec::RoleSwitching(_) => anyhow::bail!(
            "a role_switching human drives the highway of simulation 1; simulation 2 needs a \
             rule_based or static spec"
        ),
    };
    toy.resolve(kind, adaptive)
}
