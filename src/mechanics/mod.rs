//! Mechanics of the grain skeleton (ARCHITECTURE.md §2): fluid forces on the grains
//! (thesis §3.3, eqs. 3.11–3.19) and the DEM (contacts, solvers, walls; thesis §3.3.3,
//! eqs. 3.20–3.30). Submodules are added as they are built; see ARCHITECTURE.md for what
//! exists and what is planned.

pub mod dem;
