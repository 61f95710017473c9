//! Input without hardware: the virtual device drives calibration, curves, pedal gating, the
//! unplug pause and NaN filtering through the same code the window uses.

#![cfg(feature = "gui")]

use influence_sim::app::drive::robot_by_name;
use influence_sim::app::drive::{Drive, Hold, Phase};
use influence_sim::input::calibration::{PedalCalibration, Profile, WheelCalibration};
use influence_sim::input::hub::{InputHub, InputMode};
use influence_sim::input::keyboard::KeyboardInput;
use influence_sim::input::virtual_device::{VirtualDevice, normalise};
use influence_sim::input::wheel::{WheelBlock, WheelInput};
use influence_sim::input::wizard::{CalibrationWizard, Step};
use influence_sim::input::{
    AxisCode, DriverInput, EventSource, ResponseCurve, SteeringFeel, to_control,
};
use influence_sim::world::{SceneKind, World};

fn feed(w: &mut WheelInput, dev: &mut VirtualDevice, now: f64) {
    let mut out = vec![];
    dev.poll(now, &mut out);
    for (t, e) in out {
        w.handle(t, e);
    }
}

#[test]
fn gui_pedal_calibration_maps_rest_to_zero_and_pressed_to_one() {
    let g29 = PedalCalibration::default();
    assert_eq!(g29.travel(normalise(255, 255)), 0.0);
    assert!((g29.travel(normalise(0, 255)) - 1.0).abs() < 0.01);
    let half = g29.travel(normalise(128, 255));
    assert!((half - 0.5).abs() < 0.03, "half travel gave {half}");
    // A pedal wired the other way round and not reaching the ends.
    let odd = PedalCalibration {
        rest: -0.9,
        pressed: 0.7,
        deadzone: 0.0,
    };
    assert_eq!(odd.travel(-0.9), 0.0);
    assert_eq!(odd.travel(0.7), 1.0);
    assert_eq!(odd.travel(1.0), 1.0);
    assert!((odd.travel(-0.1) - 0.5).abs() < 1e-6);
}

#[test]
fn gui_wheel_calibration_is_centred_and_reaches_both_locks() {
    // An off-centre wheel: centre reads 0.1, locks at -0.8 and +0.9.
    let w = WheelCalibration {
        centre: 0.1,
        left: -0.8,
        right: 0.9,
        lock_to_lock_deg: 900.0,
    };
    assert_eq!(w.position(0.1), 0.0);
    assert!(
        (w.position(-0.8) - 1.0).abs() < 1e-6,
        "left lock is +1 (left positive)"
    );
    assert!((w.position(0.9) + 1.0).abs() < 1e-6);
    assert!((w.position(-0.35) - 0.5).abs() < 1e-6);
    // Profile: full steering authority at half the physical rotation (450 of 900 degrees).
    let p = Profile {
        wheel: w,
        ..Profile::default()
    };
    assert!((p.steer(-0.35) - 1.0).abs() < 1e-6);
    assert!((p.steer(-0.125) - 0.5).abs() < 1e-6);
}

#[test]
fn gui_response_curves_linear_and_carla() {
    for x in [-1.0, -0.3, 0.0, 0.4, 1.0] {
        assert_eq!(ResponseCurve::Linear.steer(x), x);
        assert_eq!(ResponseCurve::Linear.pedal(x.abs()), x.abs());
    }
    let c = ResponseCurve::Carla;
    assert!((c.steer(0.2) - (0.22f64).tan()).abs() < 1e-12);
    assert_eq!(c.steer(0.9), 1.0, "tan(1.1 x) saturates");
    assert_eq!(c.steer(-0.3), -c.steer(0.3));
    assert_eq!(c.pedal(0.0), 0.0, "released pedal is 0 under CARLA's curve");
    assert_eq!(c.pedal(1.0), 1.0);
    let mid = c.pedal(0.5);
    // x = 0: 1.6 + (2.05 log10(1.4) - 1.2) / 0.92
    let expect = 1.6 + (2.05 * 1.4f64.log10() - 1.2) / 0.92;
    assert!((mid - expect).abs() < 1e-12);
    assert!(c.pedal(0.3) < c.pedal(0.6), "monotone");
}

#[test]
fn gui_trial_waits_until_every_pedal_has_reported() {
    let mut w = WheelInput::new(Profile::default());
    let mut dev = VirtualDevice::builder()
        .connect(0.0)
        .wheel(0.1, 32767)
        .pedal(0.2, AxisCode::Throttle, 255)
        .pedal(0.3, AxisCode::Brake, 255)
        .pedal(0.4, AxisCode::Clutch, 250)
        .build();
    feed(&mut w, &mut dev, 0.0);
    assert_eq!(
        w.block(),
        Some(WheelBlock::PedalsSilent(vec![
            AxisCode::Throttle,
            AxisCode::Brake,
            AxisCode::Clutch
        ]))
    );
    feed(&mut w, &mut dev, 0.35);
    assert_eq!(
        w.block(),
        Some(WheelBlock::PedalsSilent(vec![AxisCode::Clutch]))
    );
    assert!(w.block().unwrap().message().contains("clutch"));
    feed(&mut w, &mut dev, 1.0);
    assert_eq!(w.block(), None);
    // Without the clutch requirement, throttle and brake suffice.
    let mut w2 = WheelInput::new(Profile {
        require_clutch: false,
        ..Profile::default()
    });
    let mut dev2 = VirtualDevice::builder()
        .connect(0.0)
        .pedal(0.1, AxisCode::Throttle, 255)
        .pedal(0.2, AxisCode::Brake, 255)
        .build();
    feed(&mut w2, &mut dev2, 1.0);
    assert_eq!(w2.block(), None);
}

#[test]
fn gui_nan_and_out_of_range_values_never_pass() {
    let mut w = WheelInput::new(Profile::default());
    let mut dev = VirtualDevice::builder()
        .connect(0.0)
        .wheel(0.0, 24575)
        .pedal(0.0, AxisCode::Throttle, 0)
        .pedal(0.0, AxisCode::Brake, 255)
        .pedal(0.0, AxisCode::Clutch, 255)
        .axis(0.1, AxisCode::Wheel, f32::NAN)
        .axis(0.1, AxisCode::Throttle, f32::INFINITY)
        .axis(0.1, AxisCode::Brake, f32::NEG_INFINITY)
        .axis(0.2, AxisCode::Brake, -7.0)
        .build();
    feed(&mut w, &mut dev, 0.05);
    let before = w.input();
    feed(&mut w, &mut dev, 0.15);
    let after = w.input();
    assert_eq!(before, after, "non-finite values keep the last good value");
    assert_eq!(w.rejected(), 3);
    assert!(
        before.steer > 0.45 && before.steer < 0.55,
        "an eighth of the lock to the left is half steering: {}",
        before.steer
    );
    assert!((before.throttle - 1.0).abs() < 0.02);
    feed(&mut w, &mut dev, 0.25);
    let clamped = w.input();
    assert!(
        (clamped.brake - 1.0).abs() < 0.02,
        "-7 clamps to fully pressed"
    );
    for x in [clamped.steer, clamped.throttle, clamped.brake] {
        assert!(x.is_finite());
    }
    let nan = DriverInput {
        steer: f64::NAN,
        throttle: f64::INFINITY,
        brake: -3.0,
    }
    .sanitized();
    assert_eq!(nan, DriverInput::NEUTRAL);
}

fn ready_script() -> influence_sim::input::virtual_device::ScriptBuilder {
    VirtualDevice::builder()
        .connect(0.0)
        .wheel(0.0, 32767)
        .pedal(0.0, AxisCode::Throttle, 255)
        .pedal(0.0, AxisCode::Brake, 255)
        .pedal(0.0, AxisCode::Clutch, 255)
}

#[test]
fn gui_unplug_mid_trial_pauses_and_replug_resumes() {
    let script = ready_script()
        .pedal(0.5, AxisCode::Throttle, 60)
        .disconnect(5.0)
        .connect(7.0)
        .pedal(7.5, AxisCode::Throttle, 60)
        .pedal(7.5, AxisCode::Brake, 255)
        .pedal(7.5, AxisCode::Clutch, 255)
        .wheel(7.5, 32767)
        .build();
    let mut hub = InputHub::new(InputMode::Auto, Profile::default());
    hub.add_source(Box::new(script));
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let mut drive = Drive::new(world.clone(), robot_by_name("none", &world, 1).unwrap());
    let dt = 1.0 / 60.0;
    let mut t = 0.0;
    let mut phases = vec![];
    let mut ticks_while_unplugged = None;
    while t < 12.0 {
        t += dt;
        hub.update(t, dt);
        let hold = Hold {
            focus_lost: false,
            device: hub.block().map(|b| b.message()),
        };
        drive.update(dt, hub.input(), &hold);
        if (5.5..6.9).contains(&t) {
            assert!(
                matches!(&drive.phase, Phase::Paused { reason } if reason.contains("disconnected")),
                "at {t:.2} s: {:?}",
                drive.phase
            );
            let n = drive.state().tick;
            assert_eq!(
                *ticks_while_unplugged.get_or_insert(n),
                n,
                "physics frozen while unplugged"
            );
        }
        phases.push((t, drive.phase.clone()));
    }
    assert!(hub.uses_wheel());
    let events = hub.wheel.device_events();
    assert_eq!(
        events.len(),
        3,
        "connect, disconnect, reconnect: {events:?}"
    );
    assert!(!events[1].connected && (events[1].t - 5.0).abs() < 1e-9);
    assert!(drive.events.iter().any(|e| e.what.starts_with("pause")));
    assert!(drive.events.iter().any(|e| e.what == "resume"));
    assert!(
        matches!(drive.phase, Phase::Running),
        "running again: {:?}",
        drive.phase
    );
    assert!(
        drive.state().tick > ticks_while_unplugged.unwrap(),
        "physics resumed"
    );
    // Between replug and the pedals reporting again it waited (pedals silent message).
    assert!(phases.iter().any(|(t, p)| (7.0..7.5).contains(t)
        && matches!(p, Phase::Paused { reason } if reason.contains("Press each pedal"))));
}

#[test]
fn gui_focus_loss_pauses_and_countdown_resumes() {
    let world = World::from_kind(SceneKind::Intersection, 0.05);
    let mut drive = Drive::new(world.clone(), robot_by_name("none", &world, 1).unwrap());
    let go = DriverInput {
        throttle: 0.5,
        ..DriverInput::NEUTRAL
    };
    let free = Hold::default();
    for _ in 0..(4.0 * 60.0) as usize {
        drive.update(1.0 / 60.0, go, &free);
    }
    assert!(matches!(drive.phase, Phase::Running));
    let ticks = drive.state().tick;
    assert!(ticks > 10);
    let lost = Hold {
        focus_lost: true,
        device: None,
    };
    for _ in 0..60 {
        drive.update(1.0 / 60.0, go, &lost);
    }
    assert!(matches!(drive.phase, Phase::Paused { .. }));
    assert_eq!(drive.state().tick, ticks);
    drive.update(1.0 / 60.0, go, &free);
    assert!(matches!(drive.phase, Phase::Countdown { .. }));
}

#[test]
fn gui_physics_runs_at_fixed_dt_whatever_the_frame_rate() {
    let run = |fps: f64| {
        let world = World::from_kind(SceneKind::Highway, 0.05);
        let mut d = Drive::new(world.clone(), robot_by_name("none", &world, 1).unwrap());
        let input = DriverInput {
            throttle: 0.3,
            steer: 0.1,
            brake: 0.0,
        };
        let mut t = 0.0;
        while d.state().tick < 100 {
            d.update(1.0 / fps, input, &Hold::default());
            t += 1.0 / fps;
            assert!(t < 60.0);
        }
        *d.state()
    };
    let (a, b) = (run(60.0), run(144.0));
    // Same input, same ticks: identical states at tick 100 regardless of the display rate.
    assert_eq!(a.tick, b.tick);
    assert_eq!(a.human, b.human);
}

#[test]
fn gui_keyboard_ramps_are_smooth_not_bang_bang() {
    let mut k = KeyboardInput::new();
    k.keys.left = true;
    k.keys.up = true;
    let first = k.update(0.05);
    assert!(
        first.steer > 0.0 && first.steer < 0.2,
        "ramps up: {}",
        first.steer
    );
    assert!(first.throttle > 0.0 && first.throttle < 0.2);
    let mut last = first;
    for _ in 0..40 {
        let now = k.update(0.05);
        assert!(now.steer >= last.steer && now.steer - last.steer <= 0.081);
        last = now;
    }
    assert_eq!(last.steer, 1.0);
    assert_eq!(last.throttle, 1.0);
    k.keys = Default::default();
    let rel = k.update(0.1);
    assert!(
        rel.steer < 1.0 && rel.steer > 0.0,
        "returns gradually: {}",
        rel.steer
    );
    for _ in 0..20 {
        k.update(0.05);
    }
    assert_eq!(k.current(), DriverInput::NEUTRAL);
}

#[test]
fn gui_steering_authority_drops_with_speed() {
    let world = World::from_kind(SceneKind::Highway, 0.05);
    let car = &world.scene.human_car;
    let feel = SteeringFeel::default();
    let full_left = DriverInput {
        steer: 1.0,
        ..DriverInput::NEUTRAL
    };
    let slow = to_control(full_left, car, 5.0, &feel);
    let fast = to_control(full_left, car, 25.0, &feel);
    assert_eq!(slow.steer, car.max_steer);
    // At 25 m/s a full command asks for max_lateral_accel: v^2 * kappa = 6 m/s^2.
    assert!((fast.steer * 25.0 * 25.0 - feel.max_lateral_accel).abs() < 1e-9);
    let brake = to_control(
        DriverInput {
            brake: 1.0,
            throttle: 1.0,
            steer: 0.0,
        },
        car,
        20.0,
        &feel,
    );
    assert!(brake.accel < 0.0, "brake wins over throttle");
}

#[test]
fn gui_calibration_wizard_with_the_virtual_device_and_profile_roundtrip() {
    let mut wiz = CalibrationWizard::new(Profile::default());
    // Wheel: left lock 2000, right lock 63000, back to centre 33000.
    let mut dev = VirtualDevice::builder()
        .wheel(0.0, 32000)
        .wheel(0.1, 2000)
        .wheel(0.2, 63000)
        .wheel(0.3, 33000)
        .build();
    let mut out = vec![];
    dev.poll(1.0, &mut out);
    wiz.confirm();
    assert_eq!(wiz.step, Step::Wheel, "nothing confirmed before input");
    for (_, e) in &out {
        wiz.handle(*e);
    }
    wiz.confirm();
    assert_eq!(wiz.step, Step::Pedal(AxisCode::Throttle));
    // A too-short throttle stroke is refused.
    wiz.handle(influence_sim::input::RawEvent::Axis {
        code: AxisCode::Throttle,
        value: normalise(250, 255),
    });
    wiz.confirm();
    assert!(wiz.error.is_some());
    for (code, pressed) in [
        (AxisCode::Throttle, 10),
        (AxisCode::Brake, 0),
        (AxisCode::Clutch, 30),
    ] {
        let mut d = VirtualDevice::builder()
            .pedal(0.0, code, 255)
            .pedal(0.1, code, pressed)
            .pedal(0.2, code, 253)
            .build();
        let mut o = vec![];
        d.poll(1.0, &mut o);
        for (_, e) in &o {
            wiz.handle(*e);
        }
        wiz.confirm();
    }
    assert!(wiz.is_done());
    let p = wiz.profile().clone();
    assert!((p.wheel.left - normalise(2000, 65535)).abs() < 1e-6);
    assert!((p.wheel.right - normalise(63000, 65535)).abs() < 1e-6);
    assert!((p.wheel.centre - normalise(33000, 65535)).abs() < 1e-6);
    assert!((p.throttle.rest - normalise(253, 255)).abs() < 1e-6);
    assert!((p.throttle.pressed - normalise(10, 255)).abs() < 1e-6);
    assert!((p.brake.pressed - normalise(0, 255)).abs() < 1e-6);
    // The calibrated throttle reads 0 at its rest and 1 at its pressed value.
    assert_eq!(p.pedal(&p.throttle, normalise(253, 255)), 0.0);
    assert!((p.pedal(&p.throttle, normalise(10, 255)) - 1.0).abs() < 1e-9);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub").join("wheel.toml");
    p.save(&path).unwrap();
    assert_eq!(Profile::load(&path).unwrap(), p);
    std::fs::write(&path, "wheel = 3").unwrap();
    let err = format!("{:#}", Profile::load(&path).unwrap_err());
    assert!(
        err.contains("calibrate"),
        "bad profile error says what to do: {err}"
    );
}
