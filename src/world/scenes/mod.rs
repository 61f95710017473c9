//! The three scenes of the paper's studies, built in code.

mod highway;
mod intersection;
mod roundabout;

pub use highway::{HIGHWAY_LANES, LANE_WIDTH, highway};
pub use intersection::intersection;
pub use roundabout::{RING_INNER, RING_OUTER, roundabout};

use super::vehicle::{Model, VehicleParams};

/// The paper's driving study drove CARLO's point-mass car; `steer` is then a curvature (1/m).
fn point_mass_car(max_speed: f64) -> VehicleParams {
    VehicleParams {
        model: Model::PointMass,
        max_speed,
        max_steer: 0.1,
        ..VehicleParams::default()
    }
}
