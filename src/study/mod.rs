//! The studies that back the docs' claims (`vrcsim study ...`): each sweeps scenarios made by code,
//! measures every run and tabulates the result. No GPU: the figures are drawn by the CLI when it has one.

pub mod adaptation;
pub mod methods;
pub mod turns;
