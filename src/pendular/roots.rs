//! Small scalar root and extremum finders used by the bridge solvers (no allocation, fixed
//! iteration order, so results are bit-reproducible).

/// Illinois regula falsi for f(a) and f(b) of opposite signs; stops when |b − a| ≤ `xtol` or
/// f = 0. Returns the last evaluated point and its value, or `None` if f fails inside.
pub fn illinois<T>(
    mut f: impl FnMut(f64) -> Option<(f64, T)>,
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
    xtol: f64,
) -> Option<(f64, T)> {
    let mut side = 0i32;
    let mut last: Option<(f64, T)> = None;
    for it in 0..200 {
        let mut c = (a * fb - b * fa) / (fb - fa);
        if !(c > a.min(b) && c < a.max(b)) || it % 8 == 7 {
            c = 0.5 * (a + b); // bisection safeguard
        }
        let (fc, t) = f(c)?;
        last = Some((c, t));
        if fc == 0.0 || (b - a).abs() <= xtol {
            break;
        }
        if (fc < 0.0) == (fa < 0.0) {
            a = c;
            fa = fc;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = c;
            fb = fc;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        if (b - a).abs() <= xtol {
            // one more evaluation at the better end is not needed: the last point is within xtol
            break;
        }
    }
    last
}

/// Golden-section maximisation of f on [a, b] (f unimodal there); returns (x, f(x), payload).
pub fn golden_max<T: Clone>(
    mut f: impl FnMut(f64) -> Option<(f64, T)>,
    mut a: f64,
    mut b: f64,
    iters: usize,
) -> Option<(f64, f64, T)> {
    const R: f64 = 0.618_033_988_749_894_9;
    let mut c = b - R * (b - a);
    let mut d = a + R * (b - a);
    let (mut fc, mut tc) = f(c)?;
    let (mut fd, mut td) = f(d)?;
    for _ in 0..iters {
        if fc >= fd {
            b = d;
            d = c;
            fd = fc;
            td = tc.clone();
            c = b - R * (b - a);
            let r = f(c)?;
            fc = r.0;
            tc = r.1;
        } else {
            a = c;
            c = d;
            fc = fd;
            tc = td.clone();
            d = a + R * (b - a);
            let r = f(d)?;
            fd = r.0;
            td = r.1;
        }
    }
    if fc >= fd {
        Some((c, fc, tc))
    } else {
        Some((d, fd, td))
    }
}
