//! OpenSCENARIO XML 1.2 and OpenDRIVE 1.7: a case written as a scenario and its road network
//! ([`xosc`], [`xodr`], by the small writer [`xml`]), every scenario as a parameterised file
//! with the distribution of the paper's variations ([`catalogue`]), and the subset read back
//! into a case ([`import`]).

pub mod expr;
pub mod import;
pub mod xml;
pub mod xodr;
pub mod xosc;
