//! The logged values replay compares, by column name, and what "equal" means for them: the same
//! bits for floats (so -0.0 differs from 0.0 and a NaN only equals the same NaN), equality for
//! counts and flags.

use crate::study::log::TickRow;
use std::fmt;

/// One logged value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Float(f64),
    Count(u64),
    Flag(bool),
}

impl Value {
    /// Bit-for-bit equality (`f64::to_bits` for floats).
    pub fn same(self, other: Value) -> bool {
        match (self, other) {
            (Value::Float(a), Value::Float(b)) => a.to_bits() == b.to_bits(),
            (a, b) => a == b,
        }
    }

    /// The float's bits in hex, so that two values that print alike can still be told apart.
    pub fn bits(self) -> Option<String> {
        match self {
            Value::Float(x) => Some(format!("{:#018x}", x.to_bits())),
            _ => None,
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            // Debug is Rust's shortest round-trip form, with an exponent for tiny and huge values.
            Value::Float(x) => write!(f, "{x:?}"),
            Value::Count(n) => write!(f, "{n}"),
            Value::Flag(b) => write!(f, "{b}"),
        }
    }
}

/// Number of columns of a tick file.
pub const TICK_COLUMNS: usize = 27;

/// Every column of a tick row, in the file's column order (so the first differing field
/// reported is the leftmost one). `tests::tick_fields_cover_the_header` keeps this list in step
/// with the logger's header.
pub fn tick_fields(r: &TickRow) -> [(&'static str, Value); TICK_COLUMNS] {
    use Value::{Count, Flag, Float};
    [
        ("tick", Count(r.tick as u64)),
        ("t", Float(r.t)),
        ("human_x", Float(r.human_x)),
        ("human_y", Float(r.human_y)),
        ("human_heading", Float(r.human_heading)),
        ("human_speed", Float(r.human_speed)),
        ("human_yaw_rate", Float(r.human_yaw_rate)),
        ("human_accel", Float(r.human_accel)),
        ("robot_x", Float(r.robot_x)),
        ("robot_y", Float(r.robot_y)),
        ("robot_heading", Float(r.robot_heading)),
        ("robot_speed", Float(r.robot_speed)),
        ("robot_yaw_rate", Float(r.robot_yaw_rate)),
        ("robot_accel", Float(r.robot_accel)),
        ("human_ctrl_steer", Float(r.human_ctrl_steer)),
        ("human_ctrl_accel", Float(r.human_ctrl_accel)),
        ("robot_ctrl_steer", Float(r.robot_ctrl_steer)),
        ("robot_ctrl_accel", Float(r.robot_ctrl_accel)),
        ("contact", Flag(r.contact)),
        ("collision", Flag(r.collision)),
        ("lane_progress_tick", Float(r.lane_progress)),
        ("distance", Float(r.distance)),
        ("human_on_road", Flag(r.human_on_road)),
        ("robot_on_road", Flag(r.robot_on_road)),
        ("robot_reward_tick", Float(r.robot_reward)),
        ("human_score_tick", Float(r.human_score)),
        ("planned", Flag(r.planned)),
    ]
}

/// The first column where `logged` and `replayed` differ: (name, logged, replayed).
pub fn first_difference(
    logged: &TickRow,
    replayed: &TickRow,
) -> Option<(&'static str, Value, Value)> {
    tick_fields(logged)
        .into_iter()
        .zip(tick_fields(replayed))
        .find(|((_, a), (_, b))| !a.same(*b))
        .map(|((name, a), (_, b))| (name, a, b))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{SceneKind, World};

    fn row() -> TickRow {
        let w = World::from_kind(SceneKind::Highway, 0.05);
        TickRow::start(&w, &w.start::<rand_chacha::ChaCha8Rng>(None))
    }

    #[test]
    fn tick_fields_cover_the_header() {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(row()).unwrap();
        let bytes = w.into_inner().unwrap();
        let text = String::from_utf8(bytes).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let names: Vec<&str> = tick_fields(&row()).iter().map(|(n, _)| *n).collect();
        assert_eq!(header, names);
    }

    #[test]
    fn floats_compare_by_bits() {
        assert!(Value::Float(0.1 + 0.2).same(Value::Float(0.1 + 0.2)));
        assert!(!Value::Float(0.0).same(Value::Float(-0.0)));
        assert!(!Value::Float(1.0).same(Value::Float(1.0 + f64::EPSILON)));
        assert!(Value::Float(f64::NAN).same(Value::Float(f64::NAN)));
        assert!(!Value::Flag(true).same(Value::Flag(false)));
    }

    #[test]
    fn first_difference_is_the_leftmost_column() {
        let a = row();
        let mut b = a;
        assert_eq!(first_difference(&a, &b), None);
        b.human_score = 1.0;
        b.human_y = f64::from_bits(a.human_y.to_bits() + 1);
        let (name, logged, replayed) = first_difference(&a, &b).unwrap();
        assert_eq!(name, "human_y");
        assert_eq!(logged, Value::Float(a.human_y));
        assert_eq!(replayed, Value::Float(b.human_y));
    }
}
