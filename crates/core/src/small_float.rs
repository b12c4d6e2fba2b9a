//! Rounding and indexing of small non-negative floats without `as` casts: a saturating cast
//! keeps a loop from vectorising, two additions do not. Shared by the inner loops of the
//! backward maps and of synthesis.

/// Largest value (and row width) [`round_small`] and [`small_index`] handle exactly, 2^22.
pub(crate) const SMALL_LIMIT: f32 = 4_194_304.0;
/// Adding then subtracting 2^23 rounds a float in `[0, 2^22]` to the nearest integer (ties to
/// even) exactly: at 2^23 the float spacing is 1.
const ROUNDING: f32 = 8_388_608.0;

/// `value` (in `[0, 2^22]`) rounded to the nearest integer, in two additions.
#[inline(always)]
pub(crate) fn round_small(value: f32) -> f32 {
    (value + ROUNDING) - ROUNDING
}

/// The integer-valued `value` (in `[0, 2^22]`) as an index: after adding 2^23 its mantissa
/// bits hold it.
#[inline(always)]
pub(crate) fn small_index(value: f32) -> u32 {
    (value + ROUNDING).to_bits() - ROUNDING.to_bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_and_indices_equal_the_casts_over_the_exact_range() {
        for value in [0.0f32, 0.25, 0.5, 1.5, 2.5, 7.49, 1023.5, 4_194_303.0, SMALL_LIMIT] {
            assert_eq!(round_small(value), value.round_ties_even(), "{value}");
            assert_eq!(small_index(value.round_ties_even()), value.round_ties_even() as u32, "{value}");
        }
    }
}
