//! CPU tessellation of a scene into one coloured triangle list (built once per scene) and of the
//! car sprite (one unit mesh drawn instanced). Curves go through lyon.
//!
//! Vertices are f32 metres relative to the scene's origin (the centre of its bounds); the camera
//! offset is subtracted in the shader. Over the highway's 3 km the f32 error is below 0.3 mm.

use super::palette::{self, Rgba};
use crate::world::geometry::Shape;
use crate::world::scene::{Marking, Scene};
use bytemuck::{Pod, Zeroable};
use glam::DVec2;
use lyon::math::{Box2D, point};
use lyon::path::builder::BorderRadii;
use lyon::path::{FillRule, Path, Winding};
use lyon::tessellation::{BuffersBuilder, FillOptions, FillTessellator, FillVertex, VertexBuffers};

/// Curve flattening tolerance (m): invisible at 10 px/m.
const TOLERANCE: f32 = 0.02;

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// Position on the centre of a line, or the point itself for fills.
    pub pos: [f32; 2],
    /// Offset from `pos` to this side of a line (m); zero for fills. The shader widens lines that
    /// would be thinner than about a pixel (and fades them in proportion), so that paint never
    /// vanishes between pixel centres at low zoom.
    pub extrude: [f32; 2],
    pub color: [f32; 4],
}

#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

impl Mesh {
    fn push_polygon(&mut self, pts: &[[f32; 2]], color: Rgba) {
        let base = self.vertices.len() as u32;
        self.vertices.extend(pts.iter().map(|&pos| Vertex {
            pos,
            extrude: [0.0; 2],
            color,
        }));
        for i in 1..pts.len().saturating_sub(1) as u32 {
            self.indices.extend([base, base + i, base + i + 1]);
        }
    }

    fn append(&mut self, b: VertexBuffers<[f32; 2], u32>, color: Rgba) {
        let base = self.vertices.len() as u32;
        self.vertices.extend(b.vertices.iter().map(|&pos| Vertex {
            pos,
            extrude: [0.0; 2],
            color,
        }));
        self.indices.extend(b.indices.iter().map(|i| base + i));
    }

    /// A strip of paint of `width` along a polyline (closed: joined back to the start), with
    /// per-vertex extrusion so the shader can keep it at least a pixel wide.
    fn push_strip(&mut self, pts: &[[f32; 2]], width: f32, closed: bool, color: Rgba) {
        let n = pts.len();
        if n < 2 {
            return;
        }
        let base = self.vertices.len() as u32;
        let dir = |a: [f32; 2], b: [f32; 2]| {
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let l = (dx * dx + dy * dy).sqrt().max(1e-9);
            [dx / l, dy / l]
        };
        for i in 0..n {
            let prev = if i > 0 {
                Some(pts[i - 1])
            } else if closed {
                Some(pts[n - 1])
            } else {
                None
            };
            let next = if i + 1 < n {
                Some(pts[i + 1])
            } else if closed {
                Some(pts[0])
            } else {
                None
            };
            let t = match (prev, next) {
                (Some(p), Some(q)) => dir(p, q),
                (Some(p), None) => dir(p, pts[i]),
                (None, Some(q)) => dir(pts[i], q),
                (None, None) => [1.0, 0.0],
            };
            let h = width / 2.0;
            for side in [1.0f32, -1.0] {
                self.vertices.push(Vertex {
                    pos: pts[i],
                    extrude: [-t[1] * h * side, t[0] * h * side],
                    color,
                });
            }
        }
        let segs = if closed { n } else { n - 1 } as u32;
        let count = n as u32;
        for i in 0..segs {
            let (a, b) = (2 * i, 2 * ((i + 1) % count));
            self.indices.extend([
                base + a,
                base + a + 1,
                base + b,
                base + b,
                base + a + 1,
                base + b + 1,
            ]);
        }
    }

    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }

    /// The index list cut into runs, in drawing order, of opaque triangles (fills of alpha 1:
    /// drawn without blending) and the rest (lines, which the shader may fade; translucent fills).
    pub fn opaque_runs(&self) -> Vec<(std::ops::Range<u32>, bool)> {
        let opaque = |v: &Vertex| v.extrude == [0.0; 2] && v.color[3] >= 1.0;
        let mut runs: Vec<(std::ops::Range<u32>, bool)> = Vec::new();
        for (t, tri) in self.indices.chunks_exact(3).enumerate() {
            let o = tri.iter().all(|&i| opaque(&self.vertices[i as usize]));
            let (start, end) = (3 * t as u32, 3 * t as u32 + 3);
            match runs.last_mut() {
                Some((r, last)) if *last == o => r.end = end,
                _ => runs.push((start..end, o)),
            }
        }
        runs
    }
}

/// Tessellates a scene: asphalt, paint, buildings and the island, in drawing order.
pub struct SceneMesher {
    origin: DVec2,
    mesh: Mesh,
    fill: FillTessellator,
}

impl SceneMesher {
    pub fn new(origin: DVec2) -> Self {
        SceneMesher {
            origin,
            mesh: Mesh::default(),
            fill: FillTessellator::new(),
        }
    }

    fn local(&self, p: DVec2) -> [f32; 2] {
        let d = p - self.origin;
        [d.x as f32, d.y as f32]
    }

    fn lpoint(&self, p: DVec2) -> lyon::math::Point {
        let [x, y] = self.local(p);
        point(x, y)
    }

    fn fill_path(&mut self, path: &Path, rule: FillRule, color: Rgba) {
        let mut b: VertexBuffers<[f32; 2], u32> = VertexBuffers::new();
        let opts = FillOptions::tolerance(TOLERANCE).with_fill_rule(rule);
        let r = self.fill.tessellate_path(
            path,
            &opts,
            &mut BuffersBuilder::new(&mut b, |v: FillVertex| v.position().to_array()),
        );
        if r.is_ok() {
            self.mesh.append(b, color);
        }
    }

    fn circle_path(&self, c: DVec2, r: f64) -> Path {
        let mut b = Path::builder();
        b.add_circle(self.lpoint(c), r as f32, Winding::Positive);
        b.build()
    }

    /// Fills any world shape.
    pub fn shape(&mut self, s: &Shape, color: Rgba) {
        match s {
            Shape::Circle { center, radius } => {
                let p = self.circle_path(*center, *radius);
                self.fill_path(&p, FillRule::NonZero, color);
            }
            Shape::Ring {
                center,
                inner,
                outer,
            } => {
                let mut b = Path::builder();
                b.add_circle(self.lpoint(*center), *outer as f32, Winding::Positive);
                b.add_circle(self.lpoint(*center), *inner as f32, Winding::Negative);
                self.fill_path(&b.build(), FillRule::EvenOdd, color);
            }
            _ => {
                let pts: Vec<[f32; 2]> = s.vertices().iter().map(|&p| self.local(p)).collect();
                self.mesh.push_polygon(&pts, color);
            }
        }
    }

    /// A straight line of paint, solid or dashed, as quads.
    fn line(&mut self, from: DVec2, to: DVec2, width: f64, dash: Option<(f64, f64)>, c: Rgba) {
        let len = from.distance(to);
        if len <= 0.0 {
            return;
        }
        let dir = (to - from) / len;
        let (on, off) = dash.unwrap_or((len, 0.0));
        let mut s = 0.0;
        while s < len {
            let e = (s + on).min(len);
            let pts = [self.local(from + dir * s), self.local(from + dir * e)];
            self.mesh.push_strip(&pts, width as f32, false, c);
            s += on + off;
        }
    }

    /// A circular line of paint, solid or dashed, flattened to within [`TOLERANCE`].
    fn circle_line(&mut self, c: DVec2, r: f64, width: f64, dash: Option<(f64, f64)>, col: Rgba) {
        let tau = std::f64::consts::TAU;
        // Chord error r (1 - cos(da / 2)) <= tolerance.
        let da = 2.0
            * (1.0 - TOLERANCE as f64 / r.max(TOLERANCE as f64))
                .clamp(-1.0, 1.0)
                .acos();
        let arc = |m: &mut Self, a0: f64, sweep: f64, closed: bool| {
            let steps = ((sweep / da.max(1e-3)).ceil() as usize).max(2);
            let last = if closed { steps - 1 } else { steps };
            let pts: Vec<[f32; 2]> = (0..=last)
                .map(|i| m.local(c + DVec2::from_angle(a0 + sweep * i as f64 / steps as f64) * r))
                .collect();
            m.mesh.push_strip(&pts, width as f32, closed, col);
        };
        match dash {
            None => arc(self, 0.0, tau, true),
            Some((on, off)) => {
                let n = (tau * r / (on + off)).round().max(1.0);
                let period = tau / n;
                for k in 0..n as usize {
                    arc(self, k as f64 * period, period * on / (on + off), false);
                }
            }
        }
    }

    fn marking(&mut self, m: &Marking) {
        match m {
            Marking::Line {
                from,
                to,
                width,
                dash,
            } => self.line(*from, *to, *width, *dash, palette::PAINT),
            Marking::Circle {
                center,
                radius,
                width,
                dash,
            } => self.circle_line(*center, *radius, *width, *dash, palette::PAINT),
            Marking::Patch(s) => self.shape(s, palette::PAINT),
        }
    }

    /// A building seen from above: dark edge, roof, a ridge along its longer side.
    fn building(&mut self, s: &Shape) {
        match s {
            Shape::Circle { center, radius } => self.island(*center, *radius),
            Shape::Rect {
                center,
                size,
                heading,
            } => {
                self.shape(s, palette::BUILDING_EDGE);
                let inset = (size.min_element() * 0.06).clamp(0.3, 1.2);
                let roof = Shape::Rect {
                    center: *center,
                    size: *size - DVec2::splat(2.0 * inset),
                    heading: *heading,
                };
                self.shape(&roof, palette::BUILDING);
                let ridge = if size.x >= size.y {
                    DVec2::new(size.x - 2.0 * inset, 0.4)
                } else {
                    DVec2::new(0.4, size.y - 2.0 * inset)
                };
                self.shape(
                    &Shape::Rect {
                        center: *center,
                        size: ridge,
                        heading: *heading,
                    },
                    palette::ROOF_RIDGE,
                );
            }
            other => self.shape(other, palette::BUILDING),
        }
    }

    /// The roundabout's island: a kerb ring around planted grass with a few shrubs.
    fn island(&mut self, c: DVec2, r: f64) {
        self.shape(
            &Shape::Circle {
                center: c,
                radius: r,
            },
            palette::KERB,
        );
        self.shape(
            &Shape::Circle {
                center: c,
                radius: r - 0.6,
            },
            palette::ISLAND,
        );
        let shrub = [0.22, 0.40, 0.16, 1.0];
        for k in 0..8 {
            let p = c + DVec2::from_angle(k as f64 * std::f64::consts::TAU / 8.0) * (r * 0.6);
            self.shape(
                &Shape::Circle {
                    center: p,
                    radius: 2.2,
                },
                shrub,
            );
        }
        self.shape(
            &Shape::Circle {
                center: c,
                radius: 4.0,
            },
            shrub,
        );
    }

    /// Rounded shape with lyon, in local coordinates (the car sprite).
    fn rounded_rect(&mut self, min: [f32; 2], max: [f32; 2], radius: f32, color: Rgba) {
        let mut b = Path::builder();
        b.add_rounded_rectangle(
            &Box2D::new(point(min[0], min[1]), point(max[0], max[1])),
            &BorderRadii::new(radius),
            Winding::Positive,
        );
        self.fill_path(&b.build(), FillRule::NonZero, color);
    }

    pub fn finish(self) -> Mesh {
        self.mesh
    }
}

/// The scene's static geometry, relative to `scene_origin(scene)`.
pub fn scene_mesh(scene: &Scene) -> Mesh {
    let mut m = SceneMesher::new(scene_origin(scene));
    for s in &scene.drivable {
        m.shape(s, palette::ASPHALT);
    }
    for mk in &scene.markings {
        m.marking(mk);
    }
    for b in &scene.buildings {
        m.building(b);
    }
    m.finish()
}

pub fn scene_origin(scene: &Scene) -> DVec2 {
    (scene.bounds.0 + scene.bounds.1) * 0.5
}

/// Which colour a car-sprite vertex takes: the instance's body colour or a fixed one.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CarPart {
    Body = 0,
    /// Darker shade of the body colour (outline, roof).
    BodyDark = 1,
    Fixed = 2,
    /// Brake lights: on or off per the instance's [`super::view::CarLights`].
    Brake = 3,
    IndicatorLeft = 4,
    IndicatorRight = 5,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct CarVertex {
    /// Unit coordinates: x along the heading in [-0.5, 0.5] (front at +0.5), y across.
    pub pos: [f32; 2],
    /// Used when `part` is Fixed.
    pub color: [f32; 4],
    pub part: u32,
    pub _pad: u32,
}

/// The car seen from above, in unit coordinates (scaled by length and width per instance):
/// shadow, outline, body, dark roof, windscreen at the front and rear window, headlights, so
/// that the heading reads at a glance.
pub fn car_mesh() -> (Vec<CarVertex>, Vec<u32>) {
    let mut out: (Vec<CarVertex>, Vec<u32>) = (vec![], vec![]);
    let mut add = |m: Mesh, part: CarPart| {
        let base = out.0.len() as u32;
        out.0.extend(m.vertices.iter().map(|v| CarVertex {
            pos: v.pos,
            color: v.color,
            part: part as u32,
            _pad: 0,
        }));
        out.1.extend(m.indices.iter().map(|i| base + i));
    };
    let rounded = |min: [f32; 2], max: [f32; 2], r: f32, c: Rgba| {
        let mut s = SceneMesher::new(DVec2::ZERO);
        s.rounded_rect(min, max, r, c);
        s.finish()
    };
    let poly = |pts: &[[f32; 2]], c: Rgba| {
        let mut m = Mesh::default();
        m.push_polygon(pts, c);
        m
    };
    add(
        rounded([-0.47, -0.5], [0.55, 0.58], 0.14, palette::CAR_SHADOW),
        CarPart::Fixed,
    );
    add(
        rounded([-0.5, -0.5], [0.5, 0.5], 0.14, [0.0; 4]),
        CarPart::BodyDark,
    );
    add(
        rounded([-0.48, -0.45], [0.48, 0.45], 0.12, [0.0; 4]),
        CarPart::Body,
    );
    add(
        poly(
            &[[0.05, -0.38], [0.27, -0.32], [0.27, 0.32], [0.05, 0.38]],
            palette::GLASS,
        ),
        CarPart::Fixed,
    );
    add(
        poly(
            &[[-0.25, -0.36], [0.05, -0.36], [0.05, 0.36], [-0.25, 0.36]],
            [0.0; 4],
        ),
        CarPart::BodyDark,
    );
    add(
        poly(
            &[[-0.40, -0.33], [-0.27, -0.36], [-0.27, 0.36], [-0.40, 0.33]],
            palette::GLASS,
        ),
        CarPart::Fixed,
    );
    for side in [-1.0f32, 1.0] {
        let (a, b) = (side * 0.18, side * 0.38);
        let (lo, hi) = (a.min(b), a.max(b));
        add(
            poly(
                &[[0.44, lo], [0.5, lo], [0.5, hi], [0.44, hi]],
                palette::HEADLIGHT,
            ),
            CarPart::Fixed,
        );
        // Brake lights at the rear, where the headlights are at the front.
        add(
            poly(
                &[[-0.5, lo], [-0.41, lo], [-0.41, hi], [-0.5, hi]],
                [0.0; 4],
            ),
            CarPart::Brake,
        );
        // Indicators at the four corners (left is +y).
        let part = if side > 0.0 {
            CarPart::IndicatorLeft
        } else {
            CarPart::IndicatorRight
        };
        let (a, b) = (side * 0.40, side * 0.5);
        let (lo, hi) = (a.min(b), a.max(b));
        for (x0, x1) in [(0.38, 0.5), (-0.5, -0.38)] {
            add(
                poly(&[[x0, lo], [x1, lo], [x1, hi], [x0, hi]], [0.0; 4]),
                part,
            );
        }
    }
    out
}
