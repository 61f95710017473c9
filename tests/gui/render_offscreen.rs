//! Offscreen rendering of each scene, checked pixel by pixel against what must be where: asphalt
//! on the road, both cars in their colours at their positions, paint on the lane markings,
//! buildings and grass.

#![cfg(feature = "gui")]

use glam::DVec2;
use influence_sim::render::capture::render_offscreen;
use influence_sim::render::gpu::offscreen_or_skip;
use influence_sim::render::palette::{self, Rgba};
use influence_sim::render::{Camera, FrameView, Gpu};
use influence_sim::world::scene::Marking;
use influence_sim::world::{SceneKind, World};

const SIZE: (u32, u32) = (960, 540);

fn close(px: &image::Rgba<u8>, c: Rgba, tol: i32) -> bool {
    (0..3).all(|i| (px[i] as i32 - (c[i] * 255.0).round() as i32).abs() <= tol)
}

fn pixel(img: &image::RgbaImage, cam: &Camera, p: DVec2) -> Option<image::Rgba<u8>> {
    let (x, y) = cam.to_pixel(p);
    (x >= 0.0 && y >= 0.0 && x < img.width() as f64 && y < img.height() as f64)
        .then(|| *img.get_pixel(x as u32, y as u32))
}

struct Rendered {
    world: World,
    img: image::RgbaImage,
    frame: FrameView,
}

fn render(gpu: &Gpu, kind: SceneKind) -> Rendered {
    let world = World::from_kind(kind, 0.05);
    let s = world.start::<rand_chacha::ChaCha8Rng>(None);
    let (img, frame) =
        render_offscreen(gpu, &world.scene, &s.human, Some(&s.robot), SIZE).expect("render");
    if let Ok(dir) = std::env::var("INFLUENCE_SIM_RENDER_OUT") {
        img.save(format!("{dir}/offscreen_{}.png", kind.name()))
            .unwrap();
    }
    Rendered { world, img, frame }
}

fn check_scene(gpu: &Gpu, kind: SceneKind) {
    let r = render(gpu, kind);
    let cam = &r.frame.camera;
    let s = r.world.start::<rand_chacha::ChaCha8Rng>(None);
    // The two cars: body colour at the centre of the roof-free part, behind the windscreen.
    for (car, colour, name) in [
        (&s.human, palette::HUMAN_CAR, "human"),
        (&s.robot, palette::ROBOT_CAR, "robot"),
    ] {
        let rear = car.pos + glam::DVec2::from_angle(car.heading) * 1.4;
        let px = pixel(&r.img, cam, rear).unwrap_or_else(|| panic!("{name} car off screen"));
        assert!(
            close(&px, colour, 20),
            "{kind:?}: {name} car colour expected at {rear:?}, got {px:?}"
        );
    }
    // Asphalt along the human's route ahead of the car, a lane-width away from paint.
    let mut asphalt = 0;
    let mut tried = 0;
    let along0 = r.world.progress(&s.human);
    for k in 0..20 {
        let (p, t) = r.world.scene.human_route.at(along0 + 6.0 + k as f64 * 2.0);
        let p = p + t.perp() * 0.6;
        if let Some(px) = pixel(&r.img, cam, p) {
            tried += 1;
            asphalt += close(&px, palette::ASPHALT, 6) as u32;
        }
    }
    assert!(tried >= 10, "{kind:?}: route not on screen");
    assert!(
        asphalt as f64 >= 0.7 * tried as f64,
        "{kind:?}: only {asphalt}/{tried} route points are asphalt"
    );
    // Paint on every marking that is on screen: at least one painted pixel along it.
    for m in &r.world.scene.markings {
        let samples: Vec<DVec2> = match m {
            Marking::Line { from, to, .. } => {
                (0..400).map(|i| from.lerp(*to, i as f64 / 399.0)).collect()
            }
            Marking::Circle { center, radius, .. } => (0..400)
                .map(|i| *center + DVec2::from_angle(i as f64 * 0.0157) * *radius)
                .collect(),
            Marking::Patch(shape) => {
                let v = shape.vertices();
                vec![v.iter().copied().sum::<DVec2>() / v.len() as f64]
            }
        };
        let on: Vec<_> = samples
            .iter()
            .filter_map(|&p| pixel(&r.img, cam, p))
            .collect();
        if on.is_empty() {
            continue;
        }
        // Thin lines are drawn faded to a pixel's width: paint is clearly lighter than asphalt.
        let asphalt: i32 = (0..3).map(|i| (palette::ASPHALT[i] * 255.0) as i32).sum();
        let painted = on
            .iter()
            .filter(|px| (0..3).map(|i| px[i] as i32).sum::<i32>() > asphalt + 90)
            .count();
        assert!(painted > 0, "{kind:?}: no paint visible on {m:?}");
    }
    // Buildings: the roof colour inside each rectangular building on screen.
    for b in &r.world.scene.buildings {
        if let influence_sim::world::Shape::Rect { center, size, .. } = b {
            let p = *center + DVec2::new(size.x * 0.25, size.y * 0.25);
            if let Some(px) = pixel(&r.img, cam, p) {
                assert!(
                    close(&px, palette::BUILDING, 8),
                    "{kind:?}: building at {p:?} is {px:?}"
                );
            }
        }
    }
    // Grass somewhere off the road: green dominates.
    let corner = *r.img.get_pixel(4, SIZE.1 / 2);
    assert!(
        corner[1] > corner[0] + 20 && corner[1] > corner[2] + 20,
        "{kind:?}: expected grass at the left edge, got {corner:?}"
    );
}

#[test]
fn render_highway_shows_road_cars_and_markings() {
    if let Some(gpu) = offscreen_or_skip("render_highway") {
        check_scene(&gpu, SceneKind::Highway);
    }
}

#[test]
fn render_intersection_shows_road_cars_and_markings() {
    if let Some(gpu) = offscreen_or_skip("render_intersection") {
        check_scene(&gpu, SceneKind::Intersection);
    }
}

#[test]
fn render_roundabout_shows_road_cars_island_and_ring() {
    if let Some(gpu) = offscreen_or_skip("render_roundabout") {
        check_scene(&gpu, SceneKind::Roundabout);
        let r = render(&gpu, SceneKind::Roundabout);
        let cam = &r.frame.camera;
        // The island is planted, not paved: its kerb-free inside is island green.
        let px = pixel(&r.img, cam, DVec2::new(10.0, -10.0)).unwrap();
        assert!(close(&px, palette::ISLAND, 6), "island colour, got {px:?}");
    }
}

#[test]
fn render_follow_camera_moves_with_the_human_on_the_highway() {
    let Some(gpu) = offscreen_or_skip("render_follow_camera") else {
        return;
    };
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let mut s = world.start::<rand_chacha::ChaCha8Rng>(None);
    s.human.pos.y += 2000.0;
    let (img, frame) = render_offscreen(&gpu, &world.scene, &s.human, None, SIZE).unwrap();
    // 2 km on, the car is still where the camera puts it, and drawn in full precision.
    let rear = s.human.pos + DVec2::new(0.0, 1.4);
    let px = pixel(&img, &frame.camera, rear).unwrap();
    assert!(
        close(&px, palette::HUMAN_CAR, 20),
        "human car after 2 km: {px:?}"
    );
    let (x, y) = frame.camera.to_pixel(s.human.pos);
    assert!(
        (y - SIZE.1 as f64 / 2.0).abs() < SIZE.1 as f64 / 4.0,
        "car near the middle, y {y}"
    );
    assert!(
        (x - SIZE.0 as f64 / 2.0).abs() < 60.0,
        "road centred, car x {x}"
    );
    // No robot requested: no orange anywhere.
    let orange = img
        .pixels()
        .filter(|p| close(p, palette::ROBOT_CAR, 20))
        .count();
    assert_eq!(orange, 0, "an absent robot must not be drawn");
}

/// Drives the human at full throttle in `kind`, straight on or along its route, until its trial
/// ends (or 20 s, longer than any shipped protocol's trial), calling `each` on every state.
fn full_throttle(
    kind: SceneKind,
    along_route: bool,
    mut each: impl FnMut(&World, &influence_sim::world::State),
) -> (World, influence_sim::world::State) {
    use influence_sim::world::Control;
    use influence_sim::world::track::{Target, track};
    let world = World::from_kind(kind, 0.05);
    let mut s = world.start::<rand_chacha::ChaCha8Rng>(None);
    let car = world.scene.human_car;
    for _ in 0..400 {
        each(&world, &s);
        let target = Target {
            offset: 0.0,
            speed: car.max_speed,
        };
        let steer = match along_route {
            true => track(&car, &s.human, &world.scene.human_route, target).steer,
            false => 0.0,
        };
        s = world
            .step(&s, Control::new(steer, 10.0), Control::ZERO)
            .unwrap()
            .0;
        if world.trial_end(&s.human).is_some() {
            break;
        }
    }
    each(&world, &s);
    (world, s)
}

/// The cars are readable (at least 40 px long at 1280x720) and the participant's car stays in
/// the picture until its trial ends, on every tick of a full-throttle drive in every scene.
#[test]
fn the_human_car_is_large_and_on_screen_until_the_trial_ends() {
    for kind in SceneKind::ALL {
        for along_route in [false, true] {
            full_throttle(kind, along_route, |world, s| {
                let cam = Camera::for_scene(&world.scene, &s.human, Some(&s.robot), (1280, 720));
                let px = world.scene.human_car.length * cam.zoom;
                assert!(px >= 40.0, "{kind:?}: the car is {px:.1} px long");
                let (x, y) = cam.to_pixel(s.human.pos);
                assert!(
                    (0.0..=1280.0).contains(&x) && (0.0..=720.0).contains(&y),
                    "{kind:?} tick {}: the car's centre is at ({x:.0}, {y:.0}) px",
                    s.tick
                );
            });
        }
    }
}

/// The last frame of a trial at full throttle (straight on, and along the route) still shows
/// the participant's car, found by its colour, in every scene: the trial ends at the map's edge
/// and the camera keeps the car in the picture until then.
#[test]
fn render_the_last_frame_of_a_full_throttle_trial_shows_the_human_car() {
    let Some(gpu) = offscreen_or_skip("render_last_frame") else {
        return;
    };
    for kind in SceneKind::ALL {
        for along_route in [false, true] {
            let (world, s) = full_throttle(kind, along_route, |_, _| {});
            let (img, _) =
                render_offscreen(&gpu, &world.scene, &s.human, Some(&s.robot), (1280, 720))
                    .unwrap();
            if let Ok(dir) = std::env::var("INFLUENCE_SIM_RENDER_OUT") {
                img.save(format!("{dir}/last_{}_{along_route}.png", kind.name()))
                    .unwrap();
            }
            let blue = img
                .pixels()
                .filter(|p| close(p, palette::HUMAN_CAR, 20))
                .count();
            // A whole car is about 41 x 20 px; half of it at the edge is still plainly there.
            assert!(
                blue >= 250,
                "{kind:?} (along the route: {along_route}): {blue} blue pixels in the last frame"
            );
        }
    }
}

/// Brake lights light up red at the car's rear, and a collision's flash turns the body red.
#[test]
fn render_brake_lights_and_the_collision_flash() {
    use influence_sim::render::view::CarLights;
    let Some(gpu) = offscreen_or_skip("render_lights") else {
        return;
    };
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let s = world.start::<rand_chacha::ChaCha8Rng>(None);
    let shot = |lights: CarLights| {
        let mut frame = FrameView::new(&world.scene, &s.human, None, (1280, 720));
        frame.set_lights(lights, CarLights::default());
        influence_sim::render::capture::render_frame(&gpu, &world.scene, &frame, (1280, 720))
            .expect("render")
    };
    let cam = Camera::for_scene(&world.scene, &s.human, None, (1280, 720));
    let dir = DVec2::from_angle(s.human.heading);
    let left = dir.perp();
    // The left brake light: at the rear, a quarter of the width to the left.
    let brake_at = s.human.pos - dir * 1.9 + left * 0.55;
    let body_at = s.human.pos + dir * 1.4; // the bonnet
    let off = shot(CarLights::default());
    let on = shot(CarLights {
        brake: true,
        ..Default::default()
    });
    let flash = shot(CarLights {
        flash: true,
        ..Default::default()
    });
    let red = |img: &image::RgbaImage, p: DVec2| {
        let px = pixel(img, &cam, p).unwrap();
        px[0] as i32 - px[1].max(px[2]) as i32
    };
    assert!(
        red(&on, brake_at) > red(&off, brake_at) + 80,
        "brake lights on"
    );
    assert!(close(
        &pixel(&off, &cam, body_at).unwrap(),
        palette::HUMAN_CAR,
        20
    ));
    assert!(red(&flash, body_at) > 100, "the flash turns the body red");
}

/// Pixels of `a` and `b` farther apart than 24 levels in a channel: the count, and the most in
/// any one row or column (a seam of the cache would fill a row or a column).
fn differences(a: &image::RgbaImage, b: &image::RgbaImage) -> (usize, usize) {
    let (w, h) = a.dimensions();
    let mut rows = vec![0usize; h as usize];
    let mut cols = vec![0usize; w as usize];
    let mut n = 0;
    for (x, y, p) in a.enumerate_pixels() {
        let q = b.get_pixel(x, y);
        if (0..3).any(|i| (p[i] as i32 - q[i] as i32).abs() > 24) {
            n += 1;
            rows[y as usize] += 1;
            cols[x as usize] += 1;
        }
    }
    (n, rows.into_iter().chain(cols).max().unwrap_or(0))
}

#[test]
fn the_static_cache_draws_what_direct_drawing_does_while_the_view_moves() {
    use influence_sim::render::cache::snapped_camera;
    use influence_sim::render::capture::{render_frame, render_frame_window};
    use influence_sim::render::mesh::scene_origin;
    use influence_sim::render::{SceneRenderer, capture::OFFSCREEN_FORMAT};
    let Some(gpu) = offscreen_or_skip("static cache") else {
        return;
    };
    for kind in [SceneKind::Highway, SceneKind::Intersection] {
        let world = World::from_kind(kind, 0.05);
        let s = world.start::<rand_chacha::ChaCha8Rng>(None);
        let origin = scene_origin(&world.scene);
        let mut cached = SceneRenderer::new(&gpu, OFFSCREEN_FORMAT, &world.scene);
        let start = FrameView::new(&world.scene, &s.human, Some(&s.robot), SIZE).camera;
        // Small steps, steps of more than the cache's margin, back, diagonal, a jump.
        let steps = [
            (0.0, 0.0),
            (0.0, 0.31),
            (0.0, 2.7),
            (0.0, 9.0),
            (0.0, 40.0),
            (0.4, -3.3),
            (-5.0, -6.0),
            (7.0, 0.0),
            (0.0, 500.0),
            (0.0, 0.05),
        ];
        let mut cam = start;
        for (i, (dx, dy)) in steps.iter().enumerate() {
            cam.centre += DVec2::new(*dx, *dy);
            let snapped = snapped_camera(&cam, origin);
            let frame = |c: Camera| FrameView {
                camera: c,
                cars: vec![],
            };
            let got = render_frame_window(&gpu, &mut cached, &frame(cam), SIZE).unwrap();
            let want = render_frame(&gpu, &world.scene, &frame(snapped), SIZE).unwrap();
            let (n, line) = differences(&got, &want);
            // Rounding differs between the cache's pieces and a direct draw at a few edge and
            // speckle pixels; a missing or misplaced piece would differ along whole lines.
            assert!(
                n < (SIZE.0 * SIZE.1 / 200) as usize && line < 40,
                "{kind:?} step {i}: {n} pixels differ, {line} in one line"
            );
        }
        assert!(cached.uses_cache() || gpu.adapter.get_info().device_type != wgpu::DeviceType::Cpu);
    }
}
