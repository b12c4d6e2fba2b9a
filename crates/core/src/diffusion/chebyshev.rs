//! Coefficients of the Chebyshev expansion of `exp(−z·(x + 1))` on `[−1, 1]`:
//! `a_k = (2 − δ_k0)·(−1)ᵏ·e^{−z}·I_k(z)` with the modified Bessel functions `I_k`, their
//! a-priori tail bound, and the correction of `a₀` that makes the polynomial exactly 1 at
//! `x = −1` (eigenvalue 0 of the Laplacian: constants and mass are kept).

/// `e^{−z}·I_k(z)` for `k = 0..count`, by Miller's backward recurrence normalised with
/// `I₀ + 2·Σ_{k≥1} I_k = e^z`. Accurate to a few ulps for every `z ≥ 0`.
pub fn scaled_bessel(z: f64, count: usize) -> Vec<f64> {
    let mut values = vec![0.0; count];
    if count == 0 {
        return values;
    }
    if z.is_nan() || z <= 1e-300 {
        values[0] = 1.0;
        return values;
    }
    // Start far enough above both `count` and the indices that matter: I_k(z)/I_0(z)
    // decays like exp(−k²/2z) for large z and faster than any power for small z.
    let start = count + (160.0 * z).sqrt().ceil() as usize + 60;
    let mut above = 0.0_f64; // I_{k+1}
    let mut current = 1e-30_f64; // I_k, unnormalised
    let mut sum = 0.0_f64; // Σ_{k≥1} I_k over the computed terms
    for k in (1..=start).rev() {
        if k < count {
            values[k] = current;
        }
        sum += current;
        let below = (2.0 * k as f64 / z) * current + above;
        above = current;
        current = below;
        if current > 1e250 {
            // Rescale everything computed so far; the final normalisation removes the factor.
            let factor = 1e-250;
            current *= factor;
            above *= factor;
            sum *= factor;
            for value in &mut values {
                *value *= factor;
            }
        }
    }
    values[0] = current;
    let norm = current + 2.0 * sum;
    for value in &mut values {
        *value /= norm;
    }
    values
}

/// The smallest number of terms `K ≥ 1` whose a-priori truncation bound
/// `2·Σ_{k≥K} e^{−z}·I_k(z)` is at most `tolerance` (`z = T·h`, `h` = half the spectral bound).
/// With `|T_k| ≤ 1` on the spectrum, this bounds the error relative to the input's range.
pub fn terms_for_tolerance(z: f64, tolerance: f64) -> u32 {
    if z.is_nan() || z <= 1e-300 {
        return 1;
    }
    let count = (160.0 * z).sqrt().ceil() as usize + 60;
    let bessel = scaled_bessel(z, count);
    let mut tail = 0.0;
    let mut terms = count;
    for k in (1..count).rev() {
        tail += 2.0 * bessel[k];
        if tail > tolerance {
            break;
        }
        terms = k;
    }
    terms.min(u32::MAX as usize) as u32
}

/// The first `terms` coefficients `a_k` for `exp(−z·(x + 1))`, with `a₀` corrected so that
/// `Σ a_k·T_k(−1) = Σ a_k·(−1)ᵏ = 1` exactly.
pub fn chebyshev_coefficients(z: f64, terms: usize) -> Vec<f64> {
    let terms = terms.max(1);
    let bessel = scaled_bessel(z, terms);
    let mut coefficients: Vec<f64> = bessel
        .iter()
        .enumerate()
        .map(|(k, &value)| {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let weight = if k == 0 { 1.0 } else { 2.0 };
            sign * weight * value
        })
        .collect();
    let at_zero: f64 = coefficients.iter().enumerate().map(|(k, &a)| if k % 2 == 0 { a } else { -a }).sum();
    coefficients[0] += 1.0 - at_zero;
    coefficients
}
