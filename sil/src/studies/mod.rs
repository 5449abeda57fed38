//! What the SIL is run for (layer 5 of 6, above [`crate::report`]): each study owns its
//! configuration section, its checks, its cases and its rows. Table V ([`reproduce`]), the
//! encounters that must not brake ([`families`]), the fault sweep ([`faults`]), sweeps and
//! their V2X axes ([`sweep`], [`curves`]) cut into shards ([`shard`]), and the fixed-point
//! controller back to back with the `f32` one ([`b2b`]), the Euro NCAP crossing grid
//! ([`ncap`]), the V2X attacks ([`attacks`]), collective perception by source ([`rsu`]), the
//! trade-off chart of settings against false activations ([`trade`]);
//! the sections of `sil report`'s page, each read from its study's JSON
//! ([`sections`]).

pub mod attacks;
pub mod b2b;
pub mod curves;
pub mod families;
pub mod faults;
pub mod ncap;
pub mod reproduce;
pub mod rsu;
pub mod sections;
pub mod shard;
pub mod sweep;
pub mod trade;
