//! Pendular liquid bridges (thesis ch. 7; Scholtès et al. 2009): axisymmetric Young–Laplace
//! bridges between two spheres and their life cycle during drainage. Submodules are added as
//! they are built; see ARCHITECTURE.md for what exists and what is planned.
