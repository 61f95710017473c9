// Top-down scene: procedural grass background, static scene geometry, instanced cars.
// Colours arrive in sRGB; when the target format is *Srgb they are converted to linear here.
// That choice is a pipeline constant, not a uniform: a software rasteriser (llvmpipe) runs both
// sides of a branch for every fragment, so a uniform `if` would pay for the pow() on every pixel.

struct Camera {
    // Camera centre minus the scene origin (m).
    offset: vec2<f32>,
    // Clip-space units per metre.
    scale: vec2<f32>,
    grass: vec4<f32>,
    _pad0: u32,
    // Pixels per metre.
    zoom: f32,
    _pad1: u32,
    _pad2: u32,
};

// Lines are drawn at least this many pixels wide.
const MIN_LINE_PX: f32 = 1.3;

@group(0) @binding(0) var<uniform> cam: Camera;

// The target format is *Srgb (set per pipeline).
override SRGB_TARGET: bool = false;

fn to_target(c: vec4<f32>) -> vec4<f32> {
    if (!SRGB_TARGET) {
        return c;
    }
    let rgb = c.rgb;
    let lo = rgb / 12.92;
    let hi = pow((rgb + vec3<f32>(0.055)) / 1.055, vec3<f32>(2.4));
    return vec4<f32>(select(hi, lo, rgb <= vec3<f32>(0.04045)), c.a);
}

// ---- background ----

struct BgOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec2<f32>,
};

@vertex
fn vs_bg(@builtin(vertex_index) i: u32) -> BgOut {
    // One triangle covering the viewport.
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    let ndc = uv * 2.0 - vec2<f32>(1.0);
    var out: BgOut;
    out.clip = vec4<f32>(ndc, 0.0, 1.0);
    out.world = cam.offset + ndc / cam.scale;
    return out;
}

fn hash(p: vec2<f32>) -> f32 {
    let q = fract(p * vec2<f32>(0.1031, 0.1030));
    let r = q + dot(q, q.yx + 33.33);
    return fract((r.x + r.y) * r.x);
}

// Smooth value noise in 0..1.
fn value_noise(p: vec2<f32>) -> f32 {
    let i = floor(p);
    let f = fract(p);
    let u = f * f * (3.0 - 2.0 * f);
    let a = hash(i);
    let b = hash(i + vec2<f32>(1.0, 0.0));
    let c = hash(i + vec2<f32>(0.0, 1.0));
    let d = hash(i + vec2<f32>(1.0, 1.0));
    return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}

@fragment
fn fs_bg(in: BgOut) -> @location(0) vec4<f32> {
    // Mowing stripes across the road direction and a coarse speckle: texture that shows motion.
    let stripe = select(-0.035, 0.035, fract(in.world.y / 12.0) < 0.5);
    let speckle = (value_noise(in.world / 2.5) - 0.5) * 0.07 + (hash(floor(in.world * 4.0)) - 0.5) * 0.03;
    let c = cam.grass.rgb * (1.0 + stripe + speckle);
    return to_target(vec4<f32>(c, 1.0));
}

// ---- static scene geometry ----

struct SceneOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_scene(
    @location(0) pos: vec2<f32>,
    @location(1) extrude: vec2<f32>,
    @location(2) color: vec4<f32>,
) -> SceneOut {
    // A line thinner than MIN_LINE_PX is widened to it and faded by the same factor, which keeps
    // its apparent weight (a cheap coverage anti-aliasing).
    let width_px = 2.0 * length(extrude) * cam.zoom;
    var grow = 1.0;
    if (width_px > 0.0) {
        grow = max(1.0, MIN_LINE_PX / width_px);
    }
    var out: SceneOut;
    out.clip = vec4<f32>((pos + extrude * grow - cam.offset) * cam.scale, 0.0, 1.0);
    out.color = vec4<f32>(color.rgb, color.a / grow);
    return out;
}

@fragment
fn fs_scene(in: SceneOut) -> @location(0) vec4<f32> {
    return to_target(in.color);
}

// ---- cars, instanced ----

// palette::BRAKE_OFF, BRAKE_ON, INDICATOR_ON (sRGB).
const BRAKE_OFF: vec4<f32> = vec4<f32>(0.431, 0.078, 0.078, 1.0);
const BRAKE_ON: vec4<f32> = vec4<f32>(1.0, 0.118, 0.118, 1.0);
const INDICATOR_ON: vec4<f32> = vec4<f32>(1.0, 0.745, 0.0, 1.0);

@vertex
fn vs_car(
    @location(0) unit: vec2<f32>,
    @location(1) fixed_color: vec4<f32>,
    @location(2) part: u32,
    // Per instance: centre relative to the camera (m), heading as (cos, sin), size (m), colour.
    @location(3) centre: vec2<f32>,
    @location(4) dir: vec2<f32>,
    @location(5) size: vec2<f32>,
    @location(6) body_in: vec4<f32>,
    // Bits: 1 brake lights, 2 left indicator, 4 right indicator, 8 collision flash.
    @location(7) lights: u32,
) -> SceneOut {
    var body = body_in;
    if ((lights & 8u) != 0u) {
        body = vec4<f32>(mix(body_in.rgb, vec3<f32>(1.0, 0.15, 0.1), 0.8), body_in.a);
    }
    let local = unit * size;
    let world = centre + vec2<f32>(local.x * dir.x - local.y * dir.y, local.x * dir.y + local.y * dir.x);
    var out: SceneOut;
    out.clip = vec4<f32>(world * cam.scale, 0.0, 1.0);
    if (part == 0u) {
        out.color = body;
    } else if (part == 1u) {
        out.color = vec4<f32>(body.rgb * 0.62, body.a);
    } else if (part == 3u) {
        out.color = select(BRAKE_OFF, BRAKE_ON, (lights & 1u) != 0u);
    } else if (part == 4u || part == 5u) {
        let bit = select(4u, 2u, part == 4u);
        out.color = select(vec4<f32>(body.rgb * 0.62, body.a), INDICATOR_ON, (lights & bit) != 0u);
    } else {
        out.color = fixed_color;
    }
    return out;
}
