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

    /// Errors (naming the parameter) unless `value` is finite and inside the range.
    pub fn check(&self, value: f64) -> Result<()> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(CoreError::InvalidParameter {
                name: self.name,
                value: value.to_string(),
                reason: format!("must be a finite number in [{}, {}]", self.min, self.max),
            })
        }
    }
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
}
