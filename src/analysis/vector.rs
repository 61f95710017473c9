//! Vector copies of the plots: every shape the plotting code draws on a [`Canvas`](super::glyphs::Canvas)
//! is also kept in a [`Recording`], written beside the PNG as SVG and as PDF, so that a figure
//! can go into a paper at any size. Text is recorded as the glyph outlines the PNG is drawn
//! from (the same font, bearing and kerning), so the vector files need no font and look the same
//! in every viewer.
//!
//! The PDF is written by hand (one page, paths only, opacity through ExtGState): the primitives
//! are five, and a PDF crate would bring a font and image stack the figures do not use.

use std::fmt::Write as _;

/// An RGB colour with its opacity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Paint {
    pub rgb: (u8, u8, u8),
    pub alpha: f64,
}

/// One piece of an outline, in pixels of the figure (y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Segment {
    Move(f64, f64),
    Line(f64, f64),
    Cubic(f64, f64, f64, f64, f64, f64),
    Close,
}

/// A drawn shape.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// An open polyline.
    Stroke {
        points: Vec<(f64, f64)>,
        paint: Paint,
        width: f64,
    },
    /// A closed outline, filled (non-zero winding).
    Fill { outline: Vec<Segment>, paint: Paint },
}

/// Everything drawn on a figure, in order.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    pub shapes: Vec<Shape>,
}

impl Recording {
    pub fn stroke(&mut self, points: Vec<(f64, f64)>, paint: Paint, width: f64) {
        if paint.alpha > 0.0 && points.len() > 1 {
            self.shapes.push(Shape::Stroke {
                points,
                paint,
                width,
            });
        }
    }

    pub fn fill(&mut self, outline: Vec<Segment>, paint: Paint) {
        if paint.alpha > 0.0 && !outline.is_empty() {
            self.shapes.push(Shape::Fill { outline, paint });
        }
    }

    /// A filled polygon through `points`.
    pub fn fill_polygon(&mut self, points: &[(f64, f64)], paint: Paint) {
        let mut outline: Vec<Segment> = Vec::with_capacity(points.len() + 1);
        for (i, &(x, y)) in points.iter().enumerate() {
            outline.push(if i == 0 {
                Segment::Move(x, y)
            } else {
                Segment::Line(x, y)
            });
        }
        if !outline.is_empty() {
            outline.push(Segment::Close);
        }
        self.fill(outline, paint);
    }

    /// An SVG document of `size` pixels.
    pub fn svg(&self, (w, h): (u32, u32)) -> String {
        let mut s = format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" \
             width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n"
        );
        for shape in &self.shapes {
            match shape {
                Shape::Stroke {
                    points,
                    paint,
                    width,
                } => {
                    let pts: Vec<String> = points
                        .iter()
                        .map(|&(x, y)| format!("{},{}", n(x), n(y)))
                        .collect();
                    let _ = writeln!(
                        s,
                        "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-opacity=\"{}\" \
                         stroke-width=\"{}\" stroke-linejoin=\"round\"/>",
                        pts.join(" "),
                        rgb(paint),
                        n(paint.alpha),
                        n(*width)
                    );
                }
                Shape::Fill { outline, paint } => {
                    let _ = writeln!(
                        s,
                        "<path d=\"{}\" fill=\"{}\" fill-opacity=\"{}\"/>",
                        svg_path(outline),
                        rgb(paint),
                        n(paint.alpha)
                    );
                }
            }
        }
        s.push_str("</svg>\n");
        s
    }

    /// A one-page PDF, the figure at 150 pixels per inch.
    pub fn pdf(&self, (w, h): (u32, u32)) -> Vec<u8> {
        const PT_PER_PX: f64 = 72.0 / 150.0;
        let (pw, ph) = (w as f64 * PT_PER_PX, h as f64 * PT_PER_PX);
        let mut alphas: Vec<f64> = Vec::new();
        let mut gs = |a: f64| match alphas.iter().position(|&x| x == a) {
            Some(i) => i,
            None => {
                alphas.push(a);
                alphas.len() - 1
            }
        };
        // Pixels (y down) to points (y up).
        let mut c = format!("{} 0 0 {} 0 {} cm\n", n(PT_PER_PX), n(-PT_PER_PX), n(ph));
        for shape in &self.shapes {
            match shape {
                Shape::Stroke {
                    points,
                    paint,
                    width,
                } => {
                    let _ = writeln!(
                        c,
                        "/G{} gs {} RG {} w 1 j 1 J",
                        gs(paint.alpha),
                        pdf_rgb(paint),
                        n(*width)
                    );
                    for (i, &(x, y)) in points.iter().enumerate() {
                        let op = if i == 0 { "m" } else { "l" };
                        let _ = writeln!(c, "{} {} {op}", n(x), n(y));
                    }
                    c.push_str("S\n");
                }
                Shape::Fill { outline, paint } => {
                    let _ = writeln!(c, "/G{} gs {} rg", gs(paint.alpha), pdf_rgb(paint));
                    for seg in outline {
                        let _ = match *seg {
                            Segment::Move(x, y) => writeln!(c, "{} {} m", n(x), n(y)),
                            Segment::Line(x, y) => writeln!(c, "{} {} l", n(x), n(y)),
                            Segment::Cubic(a, b, d, e, x, y) => writeln!(
                                c,
                                "{} {} {} {} {} {} c",
                                n(a),
                                n(b),
                                n(d),
                                n(e),
                                n(x),
                                n(y)
                            ),
                            Segment::Close => writeln!(c, "h"),
                        };
                    }
                    c.push_str("f\n");
                }
            }
        }
        let states: String = alphas
            .iter()
            .enumerate()
            .map(|(i, a)| format!("/G{i} << /Type /ExtGState /ca {} /CA {} >> ", n(*a), n(*a)))
            .collect();
        let objects = [
            "<< /Type /Catalog /Pages 2 0 R >>".to_string(),
            "<< /Type /Pages /Kids [3 0 R] /Count 1 >>".to_string(),
            format!(
                "<< /Type /Page /Parent 2 0 R /MediaBox [0 0 {} {}] /Resources << /ExtGState << \
                 {states}>> >> /Contents 4 0 R >>",
                n(pw),
                n(ph)
            ),
            format!("<< /Length {} >>\nstream\n{c}endstream", c.len()),
        ];
        let mut out = b"%PDF-1.4\n".to_vec();
        let mut offsets = Vec::new();
        for (i, body) in objects.iter().enumerate() {
            offsets.push(out.len());
            out.extend_from_slice(format!("{} 0 obj\n{body}\nendobj\n", i + 1).as_bytes());
        }
        let xref = out.len();
        let mut tail = format!("xref\n0 {}\n0000000000 65535 f \n", objects.len() + 1);
        for o in offsets {
            let _ = writeln!(tail, "{o:010} 00000 n ");
        }
        let _ = write!(
            tail,
            "trailer\n<< /Size {} /Root 1 0 R >>\nstartxref\n{xref}\n%%EOF\n",
            objects.len() + 1
        );
        out.extend_from_slice(tail.as_bytes());
        out
    }
}

/// A number with at most two decimals and no trailing zeros (small files, stable bytes).
fn n(x: f64) -> String {
    let s = format!("{x:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

fn rgb(p: &Paint) -> String {
    format!("#{:02x}{:02x}{:02x}", p.rgb.0, p.rgb.1, p.rgb.2)
}

fn pdf_rgb(p: &Paint) -> String {
    let c = |v: u8| n(v as f64 / 255.0);
    format!("{} {} {}", c(p.rgb.0), c(p.rgb.1), c(p.rgb.2))
}

fn svg_path(outline: &[Segment]) -> String {
    let mut d = String::new();
    for seg in outline {
        let _ = match *seg {
            Segment::Move(x, y) => write!(d, "M{} {}", n(x), n(y)),
            Segment::Line(x, y) => write!(d, "L{} {}", n(x), n(y)),
            Segment::Cubic(a, b, c, e, x, y) => {
                write!(d, "C{} {} {} {} {} {}", n(a), n(b), n(c), n(e), n(x), n(y))
            }
            Segment::Close => write!(d, "Z"),
        };
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Recording {
        let mut r = Recording::default();
        let red = Paint {
            rgb: (214, 39, 40),
            alpha: 1.0,
        };
        r.stroke(vec![(0.0, 0.0), (10.0, 5.5)], red, 2.0);
        r.fill_polygon(
            &[(1.0, 1.0), (4.0, 1.0), (4.0, 3.0)],
            Paint { alpha: 0.25, ..red },
        );
        r
    }

    /// Every object the cross-reference table points at starts where it says, so readers that
    /// trust the table (most do) find the page.
    #[test]
    fn the_pdf_cross_reference_table_points_at_its_objects() {
        let pdf = sample().pdf((200, 100));
        let text = String::from_utf8(pdf.clone()).unwrap();
        let start: usize = text
            .rsplit("startxref\n")
            .next()
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(text[start..].starts_with("xref\n0 5\n"));
        let offsets: Vec<usize> = text[start..]
            .lines()
            .skip(3)
            .take(4)
            .map(|l| l[..10].parse().unwrap())
            .collect();
        for (i, o) in offsets.iter().enumerate() {
            assert!(
                text[*o..].starts_with(&format!("{} 0 obj", i + 1)),
                "object {}",
                i + 1
            );
        }
        let length: usize = text
            .split("/Length ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let at = text.find(">>\nstream\n").unwrap() + ">>\nstream\n".len();
        let stream = &text[at..];
        assert_eq!(&stream[length..length + 9], "endstream");
        assert!(text.contains("/ca 0.25"), "the band's opacity is kept");
    }

    #[test]
    fn the_svg_holds_every_shape_with_its_colour_and_opacity() {
        let svg = sample().svg((200, 100));
        assert!(svg.contains("<polyline points=\"0,0 10,5.5\""));
        assert!(svg.contains("stroke=\"#d62728\""));
        assert!(svg.contains("<path d=\"M1 1L4 1L4 3Z\" fill=\"#d62728\" fill-opacity=\"0.25\"/>"));
        assert!(svg.trim_end().ends_with("</svg>"));
    }
}
