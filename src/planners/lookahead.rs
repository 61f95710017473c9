//! A planner-owned look-ahead world, so that the coarse copy of the scene is built once.

use crate::influence::human::Lookahead;
use crate::world::World;
use std::borrow::Cow;

#[derive(Clone, Debug, Default)]
pub struct LookaheadCache {
    cached: Option<(u64, World, usize)>,
}

impl LookaheadCache {
    /// The look-ahead for `world` stepping about `step` seconds.
    pub fn get<'a>(&'a mut self, world: &'a World, step: f64) -> Lookahead<'a> {
        let ratio = ((step / world.dt).round() as usize).max(1);
        if ratio == 1 {
            return Lookahead {
                world: Cow::Borrowed(world),
                ticks_per_step: 1,
            };
        }
        let key = key(world, ratio);
        if self.cached.as_ref().map(|c| c.0) != Some(key) {
            let coarse = World::new(world.scene.clone(), world.dt * ratio as f64, world.weights);
            self.cached = Some((key, coarse, ratio));
        }
        let (_, w, r) = self.cached.as_ref().expect("just filled");
        Lookahead {
            world: Cow::Borrowed(w),
            ticks_per_step: *r,
        }
    }
}

fn key(world: &World, ratio: usize) -> u64 {
    let kind = world.scene.kind as u64;
    world.dt.to_bits()
        ^ (kind << 60)
        ^ ((ratio as u64) << 48)
        ^ world.weights.human_speed.to_bits().rotate_left(7)
}
