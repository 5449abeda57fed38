//! The radio path between a sending station's antenna and the ego's, for the channel model:
//! its length and whether an obstruction blocks it (every station of a case uses it: the
//! opponent, the clutter and oncoming cars, an attacker).

use crate::model::geometry::{Aabb, Point2};
use crate::model::World;
use v2x::channel::Path;
use v2x::radio::Link;

/// The radio path between the two antennas: line of sight unless an obstruction is in the
/// way (a building, or a parked row: the scenario says which).
pub fn link(tx: Point2<f64>, world: &World, obstructions: &[Aabb], blocked: Path) -> Link {
    let rx = world
        .ego
        .behind_front(world.ego.shape.antenna_behind_front_m);
    let path = if obstructions.iter().any(|o| o.blocks(&tx, &rx)) {
        blocked
    } else {
        Path::Los
    };
    Link {
        distance_m: (tx - rx).norm(),
        path,
    }
}
