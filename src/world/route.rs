//! Paths made of straight and circular pieces: lane centre lines and the human's route, along
//! which lane progress is measured (arc length of the projection onto the route).

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// One piece of a path.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Piece {
    Line {
        from: DVec2,
        to: DVec2,
    },
    /// A circular arc from angle `start` sweeping `sweep` rad (positive = counter-clockwise).
    Arc {
        center: DVec2,
        radius: f64,
        start: f64,
        sweep: f64,
    },
}

impl Piece {
    pub fn length(&self) -> f64 {
        match *self {
            Piece::Line { from, to } => from.distance(to),
            Piece::Arc { radius, sweep, .. } => radius * sweep.abs(),
        }
    }

    /// The point and unit tangent at arc length `s` from the piece's start (clamped).
    pub fn at(&self, s: f64) -> (DVec2, DVec2) {
        let s = s.clamp(0.0, self.length());
        match *self {
            Piece::Line { from, to } => {
                let dir = (to - from).normalize_or_zero();
                (from + dir * s, dir)
            }
            Piece::Arc {
                center,
                radius,
                start,
                sweep,
            } => {
                let a = start + sweep.signum() * s / radius;
                let radial = DVec2::from_angle(a);
                (center + radial * radius, radial.perp() * sweep.signum())
            }
        }
    }

    /// Arc length of the closest point to `p` on this piece, and the distance to it.
    pub fn project(&self, p: DVec2) -> (f64, f64) {
        match *self {
            Piece::Line { from, to } => {
                let d = to - from;
                let len = d.length();
                let s = if len > 0.0 {
                    ((p - from).dot(d) / len).clamp(0.0, len)
                } else {
                    0.0
                };
                (s, p.distance(from + d * (s / len.max(f64::MIN_POSITIVE))))
            }
            Piece::Arc {
                center,
                radius,
                start,
                sweep,
            } => {
                let rel = p - center;
                let angle = rel.y.atan2(rel.x);
                // Angle travelled from `start` in the sweep's direction, in [0, 2 pi).
                let tau = std::f64::consts::TAU;
                let along = ((angle - start) * sweep.signum()).rem_euclid(tau);
                let s = if along <= sweep.abs() {
                    along * radius
                } else if along - sweep.abs() < tau - along {
                    sweep.abs() * radius
                } else {
                    0.0
                };
                (s, p.distance(self.at(s).0))
            }
        }
    }
}

/// A connected path of pieces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Route {
    pub pieces: Vec<Piece>,
}

impl Route {
    pub fn new(pieces: Vec<Piece>) -> Self {
        Route { pieces }
    }

    pub fn line(from: DVec2, to: DVec2) -> Self {
        Route {
            pieces: vec![Piece::Line { from, to }],
        }
    }

    pub fn length(&self) -> f64 {
        self.pieces.iter().map(Piece::length).sum()
    }

    /// Arc length along the route of the closest point to `p`, and the lateral distance.
    pub fn project(&self, p: DVec2) -> (f64, f64) {
        let mut offset = 0.0;
        let mut best = (0.0, f64::INFINITY);
        for piece in &self.pieces {
            let (s, d) = piece.project(p);
            if d < best.1 {
                best = (offset + s, d);
            }
            offset += piece.length();
        }
        best
    }

    /// Whether any curved piece lies between arc lengths `from` and `to` (clamped to the route).
    pub fn bends_within(&self, from: f64, to: f64) -> bool {
        let mut start = 0.0;
        self.pieces.iter().any(|piece| {
            let end = start + piece.length();
            let overlaps = start <= to && from <= end;
            start = end;
            overlaps && matches!(piece, Piece::Arc { .. })
        })
    }

    /// Signed curvature (1/m, left turns positive) at arc length `s` of the line running
    /// `offset` m to the left of the route: 0 on straight pieces, 1/(R - offset) on a left arc
    /// of radius R, -1/(R + offset) on a right one.
    pub fn curvature(&self, s: f64, offset: f64) -> f64 {
        match self.piece_at(s) {
            Piece::Line { .. } => 0.0,
            Piece::Arc { radius, sweep, .. } => {
                let k = sweep.signum() / radius;
                k / (1.0 - k * offset)
            }
        }
    }

    /// The piece that arc length `s` falls on (clamped to the route's ends).
    fn piece_at(&self, mut s: f64) -> &Piece {
        for piece in &self.pieces {
            let len = piece.length();
            if s <= len {
                return piece;
            }
            s -= len;
        }
        self.pieces.last().expect("a route has at least one piece")
    }

    /// Point and unit tangent at arc length `s` along the route (clamped to its ends).
    pub fn at(&self, mut s: f64) -> (DVec2, DVec2) {
        for piece in &self.pieces {
            let len = piece.length();
            if s <= len {
                return piece.at(s);
            }
            s -= len;
        }
        let last = self.pieces.last().expect("a route has at least one piece");
        last.at(last.length())
    }
}
