//! Closed-form approximations of liquid bridges, used as independent checks of the solver
//! (research/pendular.md §6.1). Coefficients as coded in YADE `ViscoelasticCapillarPM`
//! (`Willett_numeric_f`, `critDist`), from Willett et al. (2000), Langmuir 16, appendix.

/// Willett et al. (2000) numerical fit of the force between equal spheres (or with the
/// harmonic radius R = 2R1R2/(R1+R2)): F / (2πγR) = exp(f1 − f2·exp(f3 ln S⁺ + f4 ln² S⁺)),
/// S⁺ = (D/2)/√(V/R), θ in rad, coefficients f1..f4 polynomials in ln(V/R³).
pub fn willett_force(r: f64, volume: f64, gamma: f64, theta: f64, gap: f64) -> f64 {
    let l = (volume / (r * r * r)).ln();
    let (l2, l3) = (l * l, l * l * l);
    let t = theta;
    let f1 = (-0.44507 + 0.050832 * t - 1.1466 * t * t)
        + (-0.1119 - 0.000411 * t - 0.1490 * t * t) * l
        + (-0.012101 - 0.0036456 * t - 0.01255 * t * t) * l2
        + (-0.0005 - 0.0003505 * t - 0.00029076 * t * t) * l3;
    let f2 = (1.9222 - 0.57473 * t - 1.2918 * t * t)
        + (-0.0668 - 0.1201 * t - 0.22574 * t * t) * l
        + (-0.0013375 - 0.0068988 * t - 0.01137 * t * t) * l2;
    let f3 = (1.268 - 0.01396 * t - 0.23566 * t * t)
        + (0.198 + 0.092 * t - 0.06418 * t * t) * l
        + (0.02232 + 0.02238 * t - 0.009853 * t * t) * l2
        + (0.0008585 + 0.001318 * t - 0.00053 * t * t) * l3;
    let f4 = (-0.010703 + 0.073776 * t - 0.34742 * t * t)
        + (0.03345 + 0.04543 * t - 0.09056 * t * t) * l
        + (0.0018574 + 0.004456 * t - 0.006257 * t * t) * l2;
    let f_star = if gap <= 0.0 {
        f1.exp()
    } else {
        let ls = ((gap / 2.0) / (volume / r).sqrt()).ln();
        (f1 - f2 * (f3 * ls + f4 * ls * ls).exp()).exp()
    };
    f_star * 2.0 * std::f64::consts::PI * r * gamma
}

/// Lian et al. (1993) rupture distance D_rupt ≈ (1 + θ/2)·V^{1/3} (θ in rad).
pub fn lian_rupture(volume: f64, theta: f64) -> f64 {
    (1.0 + 0.5 * theta) * volume.cbrt()
}

/// Willett et al. (2000) eq. 15: D_rupt ≈ (1 + θ/2)(V^{1/3} + 0.1 V^{2/3}/R^{1/3})·… in units
/// of R: D/R = (1 + θ/2)(V*^{1/3} + 0.1 V*^{2/3}), V* = V/R³, R the harmonic radius.
pub fn willett_rupture(r: f64, volume: f64, theta: f64) -> f64 {
    let v = (volume / (r * r * r)).cbrt();
    (1.0 + 0.5 * theta) * (v + 0.1 * v * v) * r
}
