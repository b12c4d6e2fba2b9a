//! Valid ranges of numeric parameters. Each parameter struct declares its ranges once, as
//! associated constants next to its `DEFAULT`; validation here and the node declarations of
//! the graph, CLI and plugin all read them from there.

use crate::error::{CoreError, Result};

/// The name and closed valid interval of a numeric parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamRange {
    /// Parameter name, as pipeline files and the plugin spell it (snake_case).
    pub name: &'static str,
    /// Smallest valid value.
    pub min: f64,
    /// Largest valid value.
    pub max: f64,
}

impl ParamRange {
    /// A range `[min, max]` for parameter `name`.
    pub const fn new(name: &'static str, min: f64, max: f64) -> Self {
        Self { name, min, max }
    }

    /// Whether `value` is finite and inside the range.
    pub fn contains(&self, value: f64) -> bool {
        value.is_finite() && value >= self.min && value <= self.max
    }

    /// Errors (naming the parameter) unless the `f32` parameter `value` is finite and inside
    /// the range as an `f32` holds it: each end rounded to the nearest `f32`, so the ends as
    /// written (`1e-12`, `0.1`, `1.01`) are valid values of the parameter.
    pub fn check_f32(&self, value: f32) -> Result<()> {
        let inside = value.is_finite() && value >= self.min as f32 && value <= self.max as f32;
        if inside { Ok(()) } else { Err(self.refusal(f64::from(value))) }
    }

    /// Errors (naming the parameter) unless `value` is finite and inside the range.
    pub fn check(&self, value: f64) -> Result<()> {
        if self.contains(value) { Ok(()) } else { Err(self.refusal(value)) }
    }

    /// The error refusing `value`.
    fn refusal(&self, value: f64) -> CoreError {
        CoreError::InvalidParameter {
            name: self.name,
            value: value.to_string(),
            reason: format!("must be a finite number in [{}, {}]", self.min, self.max),
        }
    }
}

/// The value of choice parameter `param` whose name (`name_of`) is `name`, among `all`; errors,
/// naming the parameter and listing the choices, on anything else. The core's choice enums
/// (`SynthesisMode`, `Detection`, `MatchMethod`, `Refinement`) parse their names with it.
pub fn choice<T: Copy, const N: usize>(
    param: &'static str,
    all: [T; N],
    name_of: fn(T) -> &'static str,
    name: &str,
) -> Result<T> {
    all.into_iter().find(|&value| name_of(value) == name).ok_or_else(|| CoreError::InvalidParameter {
        name: param,
        value: name.to_owned(),
        reason: format!("must be one of: {}", all.map(name_of).join(", ")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_rejects_nan_and_out_of_range() {
        let range = ParamRange::new("alpha", 0.0, 1.0);
        assert!(range.check(0.5).is_ok());
        assert!(range.check(1.0).is_ok());
        let err = range.check(f64::NAN).unwrap_err().to_string();
        assert!(err.contains("alpha") && err.contains("[0, 1]"), "{err}");
        assert!(range.check(1.5).is_err());
    }

    #[test]
    fn an_f32_value_is_checked_against_the_ends_rounded_to_f32() {
        for range in [
            ParamRange::new("tolerance", 1e-12, 0.1),
            ParamRange::new("expansion_threshold", 1.01, 1000.0),
            ParamRange::new("alpha", 0.0, 1.0),
        ] {
            let (min, max) = (range.min as f32, range.max as f32);
            assert!(range.check_f32(min).is_ok() && range.check_f32(max).is_ok(), "{}", range.name);
            assert!(range.check_f32(min.next_down()).is_err(), "{}", range.name);
            assert!(range.check_f32(max.next_up()).is_err(), "{}", range.name);
        }
        assert!(ParamRange::new("tolerance", 1e-12, 0.1).check(f64::from(1e-12f32)).is_err());
        let err = ParamRange::new("alpha", 0.0, 1.0).check_f32(f32::NAN).unwrap_err().to_string();
        assert!(err.contains("alpha") && err.contains("[0, 1]"), "{err}");
    }
}
