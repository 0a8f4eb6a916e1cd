//! The one checked constructor of a pore network: every entry point (study runs, the
//! `oedometer`, `forces`, `drain` and `network` commands, the benches) builds its network here,
//! so a packing gets the same hygiene, validation and sliver clamp wherever it is used.
use super::{build, hygiene, validate, NetworkError, NetworkOptions, PoreNetwork};
use crate::packing::Packing;

/// Builds the network of `packing` ([`build`]), clamps its sliver pores to zero void
/// ([`hygiene::clamp_slivers`]), checks its geometry hygiene ([`hygiene::check`]: wall crossings,
/// negative void volumes) and its invariants ([`validate`]). The returned hygiene records the
/// raw smallest void volume (before clamping), so a clamp is never silent.
pub fn build_checked(
    packing: &Packing,
    opts: &NetworkOptions,
) -> Result<(PoreNetwork, hygiene::Hygiene), NetworkError> {
    let mut net = build(packing, opts)?;
    let h = check_built(packing, &mut net)?;
    Ok((net, h))
}

/// The checks of [`build_checked`] on a network already built from `packing` (sliver clamp,
/// hygiene, invariants).
pub fn check_built(
    packing: &Packing,
    net: &mut PoreNetwork,
) -> Result<hygiene::Hygiene, NetworkError> {
    let clamped = hygiene::clamp_slivers(packing, net);
    let mut h = hygiene::check(packing, net)?;
    h.min_void_volume = h.min_void_volume.min(clamped.raw_min_void_volume);
    validate(net)?;
    Ok(h)
}
