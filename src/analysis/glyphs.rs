//! Text in the plots with the glyphs where the font puts them. plotters 0.3.7's ab_glyph text
//! drawing places each glyph's bitmap at the pen position without the glyph's left side bearing,
//! so narrow letters drift ("Lane pr og ress", "with in"). [`Canvas`] is the bitmap backend with
//! its own `draw_text` that adds the bearing (and the font's kerning), the rest unchanged.

use ab_glyph::{Font, FontRef, ScaleFont};
use plotters::backend::BitMapBackend;

use std::cell::RefCell;
use std::rc::Rc;

use super::vector::{Paint, Recording, Segment};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// The bitmap backend, drawing text with [`draw_glyphs`], and keeping every shape in a
/// [`Recording`] for the figure's SVG and PDF copies.
pub struct Canvas<'a> {
    inner: BitMapBackend<'a>,
    font: FontRef<'static>,
    /// Shared with the caller, who writes it out once plotters is done with the canvas.
    recording: Rc<RefCell<Recording>>,
}

impl<'a> Canvas<'a> {
    /// Draws into `pixels` (RGB, `size` pixels) with the embedded plot font, recording every
    /// shape into `recording` as well.
    pub fn new(
        pixels: &'a mut [u8],
        size: (u32, u32),
        recording: Rc<RefCell<Recording>>,
    ) -> anyhow::Result<Self> {
        let font = FontRef::try_from_slice(crate::assets::UBUNTU_LIGHT)
            .map_err(|e| anyhow::anyhow!("the embedded plot font could not be loaded: {e}"))?;
        Ok(Canvas {
            inner: BitMapBackend::with_buffer(pixels, size),
            font,
            recording,
        })
    }
}

fn paint(c: BackendColor) -> Paint {
    Paint {
        rgb: c.rgb,
        alpha: c.alpha,
    }
}

fn point(p: BackendCoord) -> (f64, f64) {
    (p.0 as f64, p.1 as f64)
}

/// The outline of a circle as four cubic arcs.
fn circle(c: BackendCoord, r: f64) -> Vec<Segment> {
    const K: f64 = 0.552_284_749_8;
    let (x, y) = point(c);
    let k = K * r;
    vec![
        Segment::Move(x + r, y),
        Segment::Cubic(x + r, y + k, x + k, y + r, x, y + r),
        Segment::Cubic(x - k, y + r, x - r, y + k, x - r, y),
        Segment::Cubic(x - r, y - k, x - k, y - r, x, y - r),
        Segment::Cubic(x + k, y - r, x + r, y - k, x + r, y),
        Segment::Close,
    ]
}

type Error<'a> = DrawingErrorKind<<BitMapBackend<'a> as DrawingBackend>::ErrorType>;

impl<'a> DrawingBackend for Canvas<'a> {
    type ErrorType = <BitMapBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), Error<'a>> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), Error<'a>> {
        self.inner.present()
    }
    fn draw_pixel(&mut self, p: BackendCoord, c: BackendColor) -> Result<(), Error<'a>> {
        let (x, y) = point(p);
        let square = [(x, y), (x + 1.0, y), (x + 1.0, y + 1.0), (x, y + 1.0)];
        self.recording.borrow_mut().fill_polygon(&square, paint(c));
        self.inner.draw_pixel(p, c)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), Error<'a>> {
        let width = style.stroke_width() as f64;
        self.recording.borrow_mut().stroke(
            vec![point(from), point(to)],
            paint(style.color()),
            width,
        );
        self.inner.draw_line(from, to, style)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), Error<'a>> {
        let ((x0, y0), (x1, y1)) = (point(upper_left), point(bottom_right));
        if fill {
            // The bitmap fills both corner pixels.
            let r = [
                (x0, y0),
                (x1 + 1.0, y0),
                (x1 + 1.0, y1 + 1.0),
                (x0, y1 + 1.0),
            ];
            self.recording
                .borrow_mut()
                .fill_polygon(&r, paint(style.color()));
        } else {
            let r = vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)];
            let width = style.stroke_width() as f64;
            self.recording
                .borrow_mut()
                .stroke(r, paint(style.color()), width);
        }
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), Error<'a>> {
        let path: Vec<BackendCoord> = path.into_iter().collect();
        let width = style.stroke_width() as f64;
        let points = path.iter().copied().map(point).collect();
        self.recording
            .borrow_mut()
            .stroke(points, paint(style.color()), width);
        self.inner.draw_path(path, style)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), Error<'a>> {
        if fill {
            let outline = circle(center, radius as f64);
            self.recording
                .borrow_mut()
                .fill(outline, paint(style.color()));
        } else {
            let (x, y) = point(center);
            let r = radius as f64;
            let ring = (0..=32)
                .map(|i| std::f64::consts::TAU * i as f64 / 32.0)
                .map(|a| (x + r * a.cos(), y + r * a.sin()))
                .collect();
            let width = style.stroke_width() as f64;
            self.recording
                .borrow_mut()
                .stroke(ring, paint(style.color()), width);
        }
        self.inner.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), Error<'a>> {
        let vert: Vec<BackendCoord> = vert.into_iter().collect();
        let points: Vec<(f64, f64)> = vert.iter().copied().map(point).collect();
        self.recording
            .borrow_mut()
            .fill_polygon(&points, paint(style.color()));
        self.inner.fill_polygon(vert, style)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), Error<'a>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    /// plotters' own anchoring and rotation, with the glyphs from [`draw_glyphs`].
    fn draw_text<T: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &T,
        pos: BackendCoord,
    ) -> Result<(), Error<'a>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        let font = self.font.clone();
        // The vector copy: the same glyphs as outlines, placed as the pixels are (the transform
        // is a quarter-turn rotation, applied at 1/64 px to keep the outline's precision).
        let place = |x: f64, y: f64| {
            let (ox, oy) = ((dx - min_x) as f64, (dy - min_y) as f64);
            let (tx, ty) = trans.transform(((x + ox) * 64.0) as i32, ((y + oy) * 64.0) as i32);
            (
                pos.0 as f64 + tx as f64 / 64.0,
                pos.1 as f64 + ty as f64 / 64.0,
            )
        };
        let outline = glyph_outlines(&font, style.size() as f32, text, place);
        self.recording.borrow_mut().fill(outline, paint(color));
        let mut result = Ok(());
        draw_glyphs(&font, style.size() as f32, text, |x, y, coverage| {
            let (x, y) = trans.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if result.is_ok() && x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                let c = BackendColor {
                    alpha: color.alpha * coverage as f64,
                    rgb: color.rgb,
                };
                result = self.inner.draw_pixel((x, y), c);
            }
        });
        result
    }
}

/// Calls `pixel(x, y, coverage)` for every pixel of `text` set at `size` px from (0, 0): each
/// glyph's outline at the pen position plus its bearing, the pen moved by the advance and the
/// kerning; the same vertical placement as plotters' (so layout boxes still fit).
pub fn draw_glyphs(
    font: &FontRef<'_>,
    size: f32,
    text: &str,
    mut pixel: impl FnMut(i32, i32, f32),
) {
    let scaled = font.as_scaled(size);
    for (id, pen) in pen_positions(font, size, text) {
        let glyph = id.with_scale_and_position(size, ab_glyph::point(pen, 0.0));
        if let Some(outline) = scaled.outline_glyph(glyph) {
            let b = outline.px_bounds();
            let (x0, y0) = (b.min.x as i32, (size / 2.0 + b.min.y) as i32);
            outline.draw(|x, y, coverage| pixel(x0 + x as i32, y0 + y as i32, coverage));
        }
    }
}

/// Each glyph of `text` at `size` px with its pen position: the advances plus the kerning.
fn pen_positions<'f>(
    font: &'f FontRef<'_>,
    size: f32,
    text: &'f str,
) -> impl Iterator<Item = (ab_glyph::GlyphId, f32)> + 'f {
    let scaled = font.as_scaled(size);
    let mut pen = 0f32;
    let mut prev: Option<ab_glyph::GlyphId> = None;
    text.chars().map(move |c| {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        prev = Some(id);
        let at = pen;
        pen += scaled.h_advance(id);
        (id, at)
    })
}

/// The outlines of `text` set at `size` px from (0, 0), as [`draw_glyphs`] places their pixels
/// (baseline at `size / 2`), each point mapped through `place`.
pub fn glyph_outlines(
    font: &FontRef<'_>,
    size: f32,
    text: &str,
    place: impl Fn(f64, f64) -> (f64, f64),
) -> Vec<Segment> {
    use ab_glyph::OutlineCurve;
    let scaled = font.as_scaled(size);
    let (sx, sy) = (
        scaled.h_scale_factor() as f64,
        scaled.v_scale_factor() as f64,
    );
    let baseline = size as f64 / 2.0;
    let mut out = Vec::new();
    for (id, pen) in pen_positions(font, size, text) {
        let at =
            |p: ab_glyph::Point| place(pen as f64 + p.x as f64 * sx, baseline - p.y as f64 * sy);
        let mut last: Option<ab_glyph::Point> = None;
        for curve in font.outline(id).map(|o| o.curves).unwrap_or_default() {
            let (start, end) = match curve {
                OutlineCurve::Line(a, b) => (a, b),
                OutlineCurve::Quad(a, _, b) => (a, b),
                OutlineCurve::Cubic(a, _, _, b) => (a, b),
            };
            if last != Some(start) {
                if last.is_some() {
                    out.push(Segment::Close);
                }
                let (x, y) = at(start);
                out.push(Segment::Move(x, y));
            }
            out.push(match curve {
                OutlineCurve::Line(_, b) => {
                    let (x, y) = at(b);
                    Segment::Line(x, y)
                }
                OutlineCurve::Quad(a, q, b) => {
                    // The cubic with the quadratic's shape: control points 2/3 of the way to q.
                    let lerp = |p: ab_glyph::Point| {
                        ab_glyph::point(
                            p.x + (q.x - p.x) * 2.0 / 3.0,
                            p.y + (q.y - p.y) * 2.0 / 3.0,
                        )
                    };
                    let ((x1, y1), (x2, y2), (x, y)) = (at(lerp(a)), at(lerp(b)), at(b));
                    Segment::Cubic(x1, y1, x2, y2, x, y)
                }
                OutlineCurve::Cubic(_, c1, c2, b) => {
                    let ((x1, y1), (x2, y2), (x, y)) = (at(c1), at(c2), at(b));
                    Segment::Cubic(x1, y1, x2, y2, x, y)
                }
            });
            last = Some(end);
        }
        if last.is_some() {
            out.push(Segment::Close);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The leftmost inked column of each glyph of `text`, as drawn.
    fn ink_starts(text: &str) -> Vec<i32> {
        let font = FontRef::try_from_slice(crate::assets::UBUNTU_LIGHT).unwrap();
        let scaled = font.as_scaled(20.0);
        let mut starts = Vec::new();
        let mut pen = 0f32;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            let mut first = i32::MAX;
            let one = c.to_string();
            draw_glyphs(&font, 20.0, &one, |x, _, cov| {
                if cov > 0.3 {
                    first = first.min(x);
                }
            });
            starts.push(pen.round() as i32 + first);
            pen += scaled.h_advance(id);
        }
        starts
    }

    #[test]
    fn a_narrow_letter_keeps_its_bearing() {
        // In "with", 'i' has a wide left side bearing: its ink starts after the pen position, so
        // the gap between 'h' and 'i' is the font's, not a missing bearing's.
        let font = FontRef::try_from_slice(crate::assets::UBUNTU_LIGHT).unwrap();
        let scaled = font.as_scaled(60.0);
        let bearing = scaled.h_side_bearing(scaled.glyph_id('i'));
        assert!(
            bearing > 3.0,
            "Ubuntu's i has a left side bearing ({bearing})"
        );
        let mut xs = Vec::new();
        draw_glyphs(&font, 60.0, "i", |x, _, cov| {
            if cov > 0.3 {
                xs.push(x);
            }
        });
        let first = *xs.iter().min().unwrap();
        assert!(
            (first as f32 - bearing).abs() <= 1.0,
            "ink starts at {first}, the bearing is {bearing}"
        );
        // And a word's letters come in order, never overlapping their predecessor's start.
        let s = ink_starts("within");
        assert!(s.windows(2).all(|w| w[1] > w[0]), "{s:?}");
    }
}
