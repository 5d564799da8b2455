//! The scenario file's sections below the top level, one file per concern: each struct is one TOML
//! table, each field's doc comment states its default and valid range (`sim::ranges` holds the ranges
//! themselves; `docs/scenarios.md` tabulates them).

mod control;
mod formation;
mod leader;
mod noise;
mod robot;
mod sensing;

pub use control::*;
pub use formation::*;
pub use leader::*;
pub use noise::*;
pub use robot::*;
pub use sensing::*;
