//! porestudy: pore-scale studies of quasi-static two-phase drainage in granular materials,
//! after C. Yuan (Grenoble, 2016), "2PFV-DEM". See ARCHITECTURE.md for the map.
//!
//! The `analysis` feature (default) adds the polars/statrs/plotters stages: [`analysis`],
//! [`figures`] and [`report`].
#[cfg(feature = "analysis")]
pub mod analysis;
pub mod drainage;
#[cfg(feature = "analysis")]
pub mod figures;
pub mod geometry;
pub mod mechanics;
pub mod network;
pub mod observe;
pub mod packing;
pub mod pendular;
pub mod provenance;
#[cfg(feature = "analysis")]
pub mod report;
pub mod runner;
pub mod store;
pub mod study;
