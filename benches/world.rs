//! World steps per second with two cars in each scene (target: >= 2 million on one core).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use influence_sim::world::{Control, SceneKind, World};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("world_step");
    const N: u64 = 1000;
    group.throughput(Throughput::Elements(N));
    for kind in SceneKind::ALL {
        let world = World::from_kind(kind, 0.05);
        let start = world.start::<ChaCha8Rng>(None);
        let (uh, ur) = (Control::new(0.01, 0.5), Control::new(-0.01, 0.3));
        group.bench_function(kind.name(), |b| {
            b.iter(|| {
                let mut s = start;
                for _ in 0..N {
                    s = world.step(&s, black_box(uh), black_box(ur)).unwrap().0;
                }
                s
            })
        });
    }
    group.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
