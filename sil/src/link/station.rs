//! The V2X station a road user of the world is: its ETSI `StationType` and size, as every
//! sender of a case (the opponent's CAMs, the roadside unit's objects) and the information
//! bound take it.

use crate::model::config::{OpponentKind, VehicleShape};
use v2x::cam::station_type::{CYCLIST, PASSENGER_CAR};
use v2x::chain::Station;

/// The `StationType` of an opponent (ETSI TS 102 894-2, the CDD: passengerCar(5),
/// cyclist(2)).
///
/// ```
/// use sil::link::station::station_type;
/// use sil::model::config::OpponentKind;
/// assert_eq!((station_type(OpponentKind::Car), station_type(OpponentKind::Bicycle)), (5, 2));
/// ```
pub fn station_type(kind: OpponentKind) -> u8 {
    match kind {
        OpponentKind::Car => PASSENGER_CAR,
        OpponentKind::Bicycle => CYCLIST,
    }
}

/// The opponent of kind `kind` and shape `shape` as a CAM station.
pub fn opponent_station(kind: OpponentKind, shape: &VehicleShape) -> Station {
    Station {
        station_type: station_type(kind),
        length_m: shape.length_m,
        width_m: shape.width_m,
    }
}
