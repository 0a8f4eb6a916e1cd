//! Spatial insertion order: BRIO rounds (Amenta, Choi & Rote 2003), each round sorted along a
//! 3-D Hilbert curve (Skilling 2004, "Programming the Hilbert curve"). Deterministic: the
//! random round assignment uses a fixed-seed SplitMix64 generator.

use rayon::prelude::*;

/// Bits per axis of the Hilbert key (3 × 21 = 63 bits).
const BITS: u32 = 21;
/// A round keeps this fraction of the remaining points for earlier rounds (BRIO ratio).
const ROUND_RATIO: usize = 4;
/// Rounds smaller than this are not split further.
const MIN_ROUND: usize = 64;

/// SplitMix64 step (Steele, Lea & Flood 2014).
pub(crate) fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Hilbert index of a point with integer coordinates in [0, 2^BITS) (Skilling's
/// AxesToTranspose, then bit interleaving of the transposed index).
pub fn hilbert_key(mut x: [u32; 3]) -> u64 {
    let m = 1u32 << (BITS - 1);
    // Inverse undo excess work.
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    for i in 1..3 {
        x[i] ^= x[i - 1];
    }
    let mut t = 0u32;
    let mut q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for xi in x.iter_mut() {
        *xi ^= t;
    }
    let mut key = 0u64;
    for b in (0..BITS).rev() {
        for xi in x {
            key = (key << 1) | ((xi >> b) & 1) as u64;
        }
    }
    key
}

/// Hilbert keys of `points` on a 2^21 grid over their bounding cube.
pub fn hilbert_keys(points: &[[f64; 3]]) -> Vec<u64> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let span = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max);
    let scale = if span > 0.0 {
        ((1u64 << BITS) - 1) as f64 / span
    } else {
        0.0
    };
    points
        .par_iter()
        .map(|p| {
            let mut q = [0u32; 3];
            for k in 0..3 {
                let v = ((p[k] - lo[k]) * scale).clamp(0.0, ((1u64 << BITS) - 1) as f64);
                q[k] = v as u32;
            }
            hilbert_key(q)
        })
        .collect()
}

/// Rank of every point along the Hilbert curve (a permutation of 0..n; ties by index).
pub fn hilbert_ranks(keys: &[u64]) -> Vec<u32> {
    let mut order: Vec<u32> = (0..keys.len() as u32).collect();
    order.sort_unstable_by_key(|&i| (keys[i as usize], i));
    let mut rank = vec![0u32; keys.len()];
    for (r, &i) in order.iter().enumerate() {
        rank[i as usize] = r as u32;
    }
    rank
}

/// Insertion order of `points` (indices into the slice): BRIO rounds, each Hilbert-sorted
/// by `keys` ([`hilbert_keys`]).
pub fn brio_order(keys: &[u64]) -> Vec<u32> {
    let n = keys.len();
    if n == 0 {
        return Vec::new();
    }
    // Fisher–Yates shuffle, fixed seed.
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut s = 0x005E_ED0F_B410_u64;
    for i in (1..n).rev() {
        let j = (splitmix(&mut s) % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
    // Rounds: the last (largest) part of the shuffled sequence is the last round.
    let mut end = n;
    loop {
        let start = if end <= MIN_ROUND {
            0
        } else {
            end / ROUND_RATIO
        };
        order[start..end].sort_unstable_by_key(|&i| (keys[i as usize], i));
        if start == 0 {
            break;
        }
        end = start;
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_keys_are_a_bijection_on_a_small_grid_and_adjacent() {
        // On the 2^BITS grid restricted to the first 8×8×8 block… check adjacency instead: the
        // curve visits neighbouring cells, so consecutive keys of the full curve differ by one
        // step. Sample the first 512 keys of a 8×8×8 subcube at the origin.
        let mut pts: Vec<([u32; 3], u64)> = Vec::new();
        for x in 0..8u32 {
            for y in 0..8u32 {
                for z in 0..8u32 {
                    pts.push(([x, y, z], hilbert_key([x, y, z])));
                }
            }
        }
        pts.sort_by_key(|p| p.1);
        let mut keys: Vec<u64> = pts.iter().map(|p| p.1).collect();
        keys.dedup();
        assert_eq!(keys.len(), 512);
        // The first octant of a Hilbert curve is itself a Hilbert curve: keys 0..511, unit steps.
        assert_eq!(keys[511], 511);
        for w in pts.windows(2) {
            let d: u32 = (0..3).map(|k| w[0].0[k].abs_diff(w[1].0[k])).sum();
            assert_eq!(d, 1);
        }
    }

    #[test]
    fn brio_is_a_permutation_and_deterministic() {
        let mut s = 7u64;
        let pts: Vec<[f64; 3]> = (0..1000)
            .map(|_| {
                [
                    (splitmix(&mut s) >> 11) as f64,
                    (splitmix(&mut s) >> 11) as f64,
                    (splitmix(&mut s) >> 11) as f64,
                ]
            })
            .collect();
        let a = brio_order(&hilbert_keys(&pts));
        let b = brio_order(&hilbert_keys(&pts));
        assert_eq!(a, b);
        let mut c = a.clone();
        c.sort_unstable();
        assert_eq!(c, (0..1000).collect::<Vec<u32>>());
    }
}
