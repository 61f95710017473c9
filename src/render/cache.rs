//! The static layer's cache for software rasterisers: grass and the scene mesh drawn once into a
//! texture that wraps around (a torus over a grid of whole pixels anchored at the scene's origin),
//! and copied to the screen each frame. Only the pixels that scroll into view are drawn again.
//!
//! With llvmpipe, shading a full-screen triangle costs more than copying the screen's bytes, and
//! the grass is the most expensive shader of the frame; so the cached frame is the copy, the cars
//! and egui. The camera is snapped to whole pixels so that the cached pixels and the cars agree
//! (the view moves in steps of one pixel, which cannot be seen at 60 frames a second).
//!
//! Pixel coordinates here are "global": X right and Y down, in pixels of the current zoom, from
//! the scene's origin (`mesh::scene_origin`); pixel (i, j) spans [i, i+1) x [j, j+1).

use glam::DVec2;

/// Pixels of margin the cache holds around the viewport on each side.
pub const MARGIN: u32 = 64;

/// A rectangle of global pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    pub x: i64,
    pub y: i64,
    pub w: u32,
    pub h: u32,
}

impl Rect {
    pub fn contains(&self, o: &Rect) -> bool {
        o.x >= self.x
            && o.y >= self.y
            && o.x + o.w as i64 <= self.x + self.w as i64
            && o.y + o.h as i64 <= self.y + self.h as i64
    }
}

/// A part of a global rectangle that does not wrap in the cache: it sits at texel (rx, ry).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Piece {
    pub rx: u32,
    pub ry: u32,
    pub global: Rect,
}

/// At most four pieces (a rectangle no larger than the cache wraps at most once per axis).
#[derive(Clone, Copy, Debug, Default)]
pub struct Pieces {
    items: [Option<Piece>; 4],
}

impl Pieces {
    pub fn iter(&self) -> impl Iterator<Item = Piece> + '_ {
        self.items.iter().flatten().copied()
    }
}

/// Splits `r` (no larger than `size`) where it wraps around a cache of `size` texels.
pub fn split(r: Rect, size: (u32, u32)) -> Pieces {
    let axis = |g: i64, len: u32, n: u32| -> [Option<(u32, i64, u32)>; 2] {
        let t = g.rem_euclid(n as i64) as u32;
        let first = len.min(n - t);
        let second = (first < len).then(|| (0, g + first as i64, len - first));
        [Some((t, g, first)), second]
    };
    let xs = axis(r.x, r.w, size.0);
    let ys = axis(r.y, r.h, size.1);
    let mut out = Pieces::default();
    let mut k = 0;
    for (rx, gx, w) in xs.iter().flatten() {
        for (ry, gy, h) in ys.iter().flatten() {
            if *w > 0 && *h > 0 {
                out.items[k] = Some(Piece {
                    rx: *rx,
                    ry: *ry,
                    global: Rect {
                        x: *gx,
                        y: *gy,
                        w: *w,
                        h: *h,
                    },
                });
                k += 1;
            }
        }
    }
    out
}

/// What the cache must draw when the rectangle it holds moves from `held` to `next` (same size):
/// the new rectangle minus the old, as at most two rectangles; the whole of `next` when they do
/// not overlap.
pub fn exposed(held: Rect, next: Rect) -> [Option<Rect>; 2] {
    let (dx, dy) = (next.x - held.x, next.y - held.y);
    if dx.unsigned_abs() >= held.w as u64 || dy.unsigned_abs() >= held.h as u64 {
        return [Some(next), None];
    }
    let mut out = [None, None];
    if dx != 0 {
        let (x, w) = if dx > 0 {
            (held.x + held.w as i64, dx as u32)
        } else {
            (next.x, (-dx) as u32)
        };
        out[0] = Some(Rect {
            x,
            y: next.y,
            w,
            h: next.h,
        });
    }
    if dy != 0 {
        let x0 = next.x.max(held.x);
        let x1 = next.x.min(held.x) + held.w as i64;
        let (y, h) = if dy > 0 {
            (held.y + held.h as i64, dy as u32)
        } else {
            (next.y, (-dy) as u32)
        };
        if x1 > x0 {
            out[1] = Some(Rect {
                x: x0,
                y,
                w: (x1 - x0) as u32,
                h,
            });
        }
    }
    out
}

/// The viewport's rectangle of global pixels for a camera at `centre` (relative to the scene's
/// origin), and the centre snapped so that the viewport's pixels are whole global pixels.
pub fn snap(centre: DVec2, zoom: f64, viewport: (u32, u32)) -> (Rect, DVec2) {
    let (w, h) = (viewport.0 as f64, viewport.1 as f64);
    let x = (centre.x * zoom - w / 2.0).round();
    let y = (-centre.y * zoom - h / 2.0).round();
    let snapped = DVec2::new((x + w / 2.0) / zoom, -(y + h / 2.0) / zoom);
    (
        Rect {
            x: x as i64,
            y: y as i64,
            w: viewport.0,
            h: viewport.1,
        },
        snapped,
    )
}

/// `camera` moved to its snapped centre ([`snap`]; `origin` is the scene's, `mesh::scene_origin`).
pub fn snapped_camera(camera: &super::Camera, origin: DVec2) -> super::Camera {
    let (_, c) = snap(camera.centre - origin, camera.zoom, camera.viewport);
    super::Camera {
        centre: origin + c,
        ..*camera
    }
}

/// The camera centre (relative to the scene's origin) that draws global pixel (gx, gy) at texel
/// (rx, ry) of a target of `size` texels.
pub fn centre_for(piece: &Piece, size: (u32, u32), zoom: f64) -> DVec2 {
    let tx = piece.global.x - piece.rx as i64;
    let ty = piece.global.y - piece.ry as i64;
    DVec2::new(
        (tx as f64 + size.0 as f64 / 2.0) / zoom,
        -(ty as f64 + size.1 as f64 / 2.0) / zoom,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(x: i64, y: i64, w: u32, h: u32) -> Rect {
        Rect { x, y, w, h }
    }

    fn area(p: &Pieces) -> u64 {
        p.iter()
            .map(|p| p.global.w as u64 * p.global.h as u64)
            .sum()
    }

    #[test]
    fn split_covers_the_rectangle_once_at_wrapped_texels() {
        let size = (100, 80);
        for rect in [r(0, 0, 100, 80), r(-30, 55, 70, 60), r(250, -7, 100, 80)] {
            let p = split(rect, size);
            assert_eq!(area(&p), rect.w as u64 * rect.h as u64);
            for q in p.iter() {
                assert!(rect.contains(&q.global));
                assert_eq!(q.rx as i64, q.global.x.rem_euclid(100));
                assert_eq!(q.ry as i64, q.global.y.rem_euclid(80));
                assert!(q.rx + q.global.w <= 100 && q.ry + q.global.h <= 80);
            }
        }
    }

    #[test]
    fn exposed_is_the_new_rectangle_minus_the_old() {
        let held = r(10, 20, 100, 80);
        for (dx, dy) in [(7, 0), (0, -9), (-13, 21), (30, 30), (0, 0), (100, 0)] {
            let next = r(10 + dx, 20 + dy, 100, 80);
            let bands = exposed(held, next);
            let mut n = 0u64;
            for x in next.x..next.x + 100 {
                for y in next.y..next.y + 80 {
                    let old = held.contains(&r(x, y, 1, 1));
                    let hits = bands
                        .iter()
                        .flatten()
                        .filter(|b| b.contains(&r(x, y, 1, 1)))
                        .count();
                    let want = if old && dx.abs() < 100 { 0 } else { 1 };
                    assert_eq!(hits, want, "({dx},{dy}) pixel ({x},{y})");
                    n += hits as u64;
                }
            }
            assert!(n <= 100 * 80);
        }
    }

    #[test]
    fn snapping_moves_the_centre_less_than_a_pixel() {
        let zoom = 12.0;
        for c in [
            DVec2::new(0.0, 0.0),
            DVec2::new(-3.21, 1234.567),
            DVec2::new(7.0, -0.04),
        ] {
            let (v, s) = snap(c, zoom, (1920, 1080));
            assert!(((s - c) * zoom).abs().max_element() <= 0.5 + 1e-9);
            let again = snap(s, zoom, (1920, 1080));
            assert_eq!(again.0, v);
            // The piece at the viewport's own origin reproduces the snapped centre.
            let p = Piece {
                rx: 0,
                ry: 0,
                global: v,
            };
            assert!((centre_for(&p, (1920, 1080), zoom) - s).length() < 1e-9);
        }
    }
}
