//! Reading back the names the reports hold as `&'static str` (`"mid"`, `"two_stage"`, a
//! family, a fault's kind): a name read from a file is looked up among the program's own
//! names, so a report read back holds the same `&'static str` it was written with, and a
//! name the program does not know is an error that names it.

use crate::model::config::{SensorSet, System};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

/// A name of the program's own (`"mid"`, `"two_stage"`, …), the type of the report fields
/// that hold one. An alias, so that serde does not take the field for text borrowed from the
/// input (which would tie a report read back to the input's lifetime): the field's
/// `deserialize_with` looks the name up instead.
pub type Name = &'static str;

/// The name among `names` that equals the string read; `what` names the field in the error.
pub fn one_of<'de, D: Deserializer<'de>>(
    d: D,
    names: impl IntoIterator<Item = &'static str>,
    what: &str,
) -> Result<Name, D::Error> {
    let read = String::deserialize(d)?;
    names
        .into_iter()
        .find(|n| *n == read)
        .ok_or_else(|| D::Error::custom(format!("`{read}` is not a {what} this program knows")))
}

/// A sensor set's name (`min`, `mid`, `prem`), as [`SensorSet::name`] gives it.
pub fn sensor_set<'de, D: Deserializer<'de>>(d: D) -> Result<Name, D::Error> {
    SensorSet::deserialize(d).map(SensorSet::name)
}

/// A system's name (`aeb`, `two_stage`), as [`System::name`] gives it.
pub fn system<'de, D: Deserializer<'de>>(d: D) -> Result<Name, D::Error> {
    System::deserialize(d).map(System::name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::de::value::{Error, StrDeserializer};
    use serde::de::IntoDeserializer;

    fn de(s: &str) -> StrDeserializer<'_, Error> {
        s.into_deserializer()
    }

    #[test]
    fn every_sensor_set_and_system_reads_back_as_its_name() {
        for s in [SensorSet::Min, SensorSet::Mid, SensorSet::Prem] {
            assert_eq!(serde_json::to_value(s).unwrap(), s.name());
            assert_eq!(sensor_set(de(s.name())).unwrap(), s.name());
        }
        for s in [System::Aeb, System::TwoStage] {
            assert_eq!(serde_json::to_value(s).unwrap(), s.name());
            assert_eq!(system(de(s.name())).unwrap(), s.name());
        }
        assert!(sensor_set(de("max")).is_err());
        assert!(system(de("abs")).is_err());
    }

    #[test]
    fn an_unknown_name_is_named() {
        assert_eq!(one_of(de("b"), ["a", "b"], "letter").unwrap(), "b");
        let e = one_of(de("c"), ["a", "b"], "letter").unwrap_err();
        assert_eq!(e.to_string(), "`c` is not a letter this program knows");
    }
}
