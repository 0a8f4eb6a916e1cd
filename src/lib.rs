//! porestudy: pore-scale studies of quasi-static two-phase drainage in granular materials,
//! after C. Yuan (Grenoble, 2016), "2PFV-DEM". See ARCHITECTURE.md for the map.
pub mod drainage;
pub mod geometry;
pub mod network;
pub mod observe;
pub mod packing;
