//! CPU side of one frame: building the frame's instances and camera from the world state,
//! uploading them, and recording the scene's commands (target < 1 ms). Needs a GPU adapter
//! (llvmpipe will do); without one it prints a note and measures nothing.

use criterion::{Criterion, criterion_group, criterion_main};
use influence_sim::render::capture::{OFFSCREEN_FORMAT, offscreen_texture};
use influence_sim::render::{FrameView, Gpu, SceneRenderer};
use influence_sim::world::{SceneKind, World};

fn frame(c: &mut Criterion) {
    let gpu = match Gpu::offscreen() {
        Ok(g) => g,
        Err(e) => {
            eprintln!("frame benchmark skipped: {e:#}");
            return;
        }
    };
    let size = (1280, 720);
    let tex = offscreen_texture(&gpu, size, OFFSCREEN_FORMAT);
    let view = tex.create_view(&Default::default());
    for kind in SceneKind::ALL {
        let world = World::from_kind(kind, 0.05);
        let mut s = world.start::<rand_chacha::ChaCha8Rng>(None);
        let mut r = SceneRenderer::new(&gpu, OFFSCREEN_FORMAT, &world.scene);
        let mut n = 0u32;
        c.bench_function(&format!("frame_cpu/{}", kind.name()), |b| {
            b.iter(|| {
                s.human.pos.y += 0.01;
                let fv = FrameView::new(&world.scene, &s.human, Some(&s.robot), size);
                r.prepare(&gpu.queue, &fv);
                let mut enc = gpu.device.create_command_encoder(&Default::default());
                r.record(&gpu.device, &mut enc, &view, size);
                let cmd = enc.finish();
                n += 1;
                // Flush the staged uploads now and then without timing the rasteriser.
                if n.is_multiple_of(512) {
                    gpu.queue.submit([]);
                    let _ = gpu.device.poll(wgpu::PollType::Poll);
                }
                cmd
            })
        });
    }
}

criterion_group!(benches, frame);
criterion_main!(benches);
