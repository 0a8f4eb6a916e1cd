//! Uniform cell grid for neighbour queries among spheres (O(n) pair enumeration).

/// Bins sphere centres into cubic cells of edge `cell` covering `[lo, hi]`.
pub struct Grid {
    lo: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    /// Builds the grid; `cell` should be ≥ the largest interaction distance.
    pub fn new(centers: &[[f64; 3]], lo: [f64; 3], hi: [f64; 3], cell: f64) -> Self {
        let mut dims = [1usize; 3];
        for k in 0..3 {
            let n = ((hi[k] - lo[k]) / cell).floor();
            dims[k] = if n.is_finite() && n >= 1.0 {
                (n as usize).min(1 << 10)
            } else {
                1
            };
        }
        let cell = (0..3)
            .map(|k| (hi[k] - lo[k]) / dims[k] as f64)
            .fold(cell, f64::max);
        let mut g = Grid {
            lo,
            cell,
            dims,
            start: Vec::new(),
            items: Vec::new(),
        };
        let ncell = dims[0] * dims[1] * dims[2];
        let mut count = vec![0u32; ncell + 1];
        let idx: Vec<usize> = centers.iter().map(|c| g.cell_of(c)).collect();
        for &i in &idx {
            count[i + 1] += 1;
        }
        for i in 0..ncell {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut items = vec![0u32; centers.len()];
        for (s, &i) in idx.iter().enumerate() {
            items[fill[i] as usize] = s as u32;
            fill[i] += 1;
        }
        g.start = count;
        g.items = items;
        g
    }

    fn coord(&self, c: &[f64; 3]) -> [usize; 3] {
        let mut ijk = [0usize; 3];
        for k in 0..3 {
            let v = ((c[k] - self.lo[k]) / self.cell).floor();
            ijk[k] = if v.is_finite() && v > 0.0 {
                (v as usize).min(self.dims[k] - 1)
            } else {
                0
            };
        }
        ijk
    }

    fn cell_of(&self, c: &[f64; 3]) -> usize {
        let [i, j, k] = self.coord(c);
        (i * self.dims[1] + j) * self.dims[2] + k
    }

    /// Calls `f(j)` for every sphere j binned in the 27 cells around point `c`.
    pub fn for_near(&self, c: &[f64; 3], mut f: impl FnMut(usize)) {
        let [i0, j0, k0] = self.coord(c);
        for i in i0.saturating_sub(1)..=(i0 + 1).min(self.dims[0] - 1) {
            for j in j0.saturating_sub(1)..=(j0 + 1).min(self.dims[1] - 1) {
                for k in k0.saturating_sub(1)..=(k0 + 1).min(self.dims[2] - 1) {
                    let cell = (i * self.dims[1] + j) * self.dims[2] + k;
                    for &s in &self.items[self.start[cell] as usize..self.start[cell + 1] as usize]
                    {
                        f(s as usize);
                    }
                }
            }
        }
    }
}

/// Calls `f(i, j, gap)` for every pair i < j whose surfaces are closer than `reach`
/// (gap = |c_i − c_j| − r_i − r_j, negative for overlaps). Pairs come in a fixed order.
pub fn for_pairs_within(
    centers: &[[f64; 3]],
    radii: &[f64],
    reach: f64,
    mut f: impl FnMut(usize, usize, f64),
) {
    if centers.is_empty() {
        return;
    }
    let rmax = radii.iter().cloned().fold(0.0, f64::max);
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for c in centers {
        for k in 0..3 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    let cell = (2.0 * rmax + reach).max(1e-300);
    let grid = Grid::new(centers, lo, hi, cell);
    for (i, ci) in centers.iter().enumerate() {
        grid.for_near(ci, |j| {
            if j > i {
                let cj = &centers[j];
                let d =
                    ((ci[0] - cj[0]).powi(2) + (ci[1] - cj[1]).powi(2) + (ci[2] - cj[2]).powi(2))
                        .sqrt();
                let gap = d - radii[i] - radii[j];
                if gap < reach {
                    f(i, j, gap);
                }
            }
        });
    }
}
