//! Pendular liquid bridges (thesis ch. 7; Scholtès et al. 2009): axisymmetric Young–Laplace
//! bridges between two spheres and their life cycle during drainage.
//!
//! - [`shoot`]: one integration of the meridian (eq. 7.1) from sphere 1 to sphere 2, with
//!   volume (eq. 7.2), gap (eq. 7.3), force (eq. 7.4, exact first integral), area, neck.
//! - [`pc_mode`]: imposed pressure (eq. 7.5), fixed-pc-stable branch and D_rupt(pc).
//! - [`volume_mode`]: constant volume (eq. 7.6), the branch from contact to its true rupture.
//! - [`bridge`]: the physical-unit API ([`solve_pc`], [`solve_volume`]).
//! - [`closed_form`]: Willett et al. (2000) and Lian et al. (1993) approximations (checks).
//! - [`table`]: cached interpolation tables built by the same solver, for the DEM loop.
//! - [`bank`]: the curves of many bridges stored contiguously; the per-DEM-step update.
//! - [`cycle`]: bridge life cycle on the drainage events of a static packing (Fun+Pen without
//!   the DEM): per-step bridge table, pendular saturation.
//!
//! Decisions (research/pendular.md §8): D1 overlap is clamped to D = 0; D4 constant-volume
//! rupture is the exact first maximum of D along the branch (not a table limit).
pub mod bank;
pub mod bridge;
pub mod closed_form;
pub mod cycle;
pub mod pc_mode;
mod roots;
pub mod shoot;
pub mod table;
pub mod volume_mode;

pub use bridge::{rupture_pc, rupture_volume, solve_pc, solve_volume, Bridge, BridgeError, Pair};
