//! Stage 4: diffusion (artifact removal). Anisotropic diffusion driven by the artifact map:
//! artifacts are smoothed, pixels the map trusts are untouched.
//!
//! The equation is the paper's, on the pixel grid: `du/dt = −L·u`, where `L` is the graph
//! Laplacian with edge weights `w(p, n) = (c(p) + c(n)) / 2` between 4-neighbours and
//! replicated (Neumann) borders. Its exact solution at the final time `T = iterations ·
//! time_step` is `exp(−T·L)·u₀`. Three [`Scheme`]s approximate it:
//!
//! - [`Scheme::Paper`]: the paper's explicit steps, exactly (`Δt = 0.3`, 20 iterations). It is
//!   stable only when `Δt ≤ 1 / max d(p)`, with degree `d(p) = Σₙ w(p, n) ≤ 4`; above that it
//!   still runs and reports a warning with both numbers.
//! - [`Scheme::Stable`] (default): the same final time in `N = max(iterations, ⌈T·max d / 0.9⌉)`
//!   explicit steps, so the maximum principle holds on every input.
//! - [`Scheme::Exact`]: a Chebyshev expansion of `exp(−T·L)` to a requested tolerance.
//!
//! Every scheme touches only the *active* pixels (`c > 0` at the pixel or a 4-neighbour): the
//! set is closed under the non-zero edges, so the system restricted to it is the whole system.
//! Edges of zero weight are never read, so a NaN elsewhere in the image cannot spread.

mod chebyshev;
mod operator;
#[cfg(test)]
mod tests;

use std::fmt;
use std::str::FromStr;

pub use chebyshev::{chebyshev_coefficients, scaled_bessel, terms_for_tolerance};
pub use operator::ActiveSet;

use crate::error::{CoreError, Result};
use crate::image::{Image, Plane};
use crate::param::ParamRange;

/// How the diffusion equation is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Scheme {
    /// The paper's explicit scheme and parameters, for reproduction (may be unstable).
    Paper,
    /// The same final time in enough explicit steps to satisfy the maximum principle.
    #[default]
    Stable,
    /// `exp(−T·L)·u₀` by a Chebyshev expansion, to [`DiffusionParams::tolerance`].
    Exact,
}

impl Scheme {
    /// Every scheme, in documentation order.
    pub const ALL: [Scheme; 3] = [Scheme::Paper, Scheme::Stable, Scheme::Exact];

    /// The name pipeline files, the CLI and the plugin use.
    pub const fn name(self) -> &'static str {
        match self {
            Scheme::Paper => "paper",
            Scheme::Stable => "stable",
            Scheme::Exact => "exact",
        }
    }

    /// One line saying what the scheme is for.
    pub const fn description(self) -> &'static str {
        match self {
            Scheme::Paper => "the paper's explicit steps, unchanged (may be unstable; warns)",
            Scheme::Stable => "the paper's final time in enough explicit steps to stay in range",
            Scheme::Exact => "exp(-T L) u by a Chebyshev expansion, to `tolerance`",
        }
    }
}

impl fmt::Display for Scheme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scheme {
    type Err = CoreError;

    fn from_str(text: &str) -> Result<Self> {
        Scheme::ALL.into_iter().find(|scheme| scheme.name() == text).ok_or_else(|| {
            CoreError::InvalidParameter {
                name: "scheme",
                value: text.to_owned(),
                reason: "expected one of paper, stable, exact".into(),
            }
        })
    }
}

/// Parameters of [`diffuse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiffusionParams {
    /// Integration scheme.
    pub scheme: Scheme,
    /// Time step of the paper's scheme.
    pub time_step: f32,
    /// Number of steps of the paper's scheme; final time = `iterations · time_step`.
    pub iterations: u32,
    /// [`Scheme::Exact`] only: truncation error allowed, relative to the input's range.
    pub tolerance: f32,
}

impl DiffusionParams {
    /// The paper's time step and iterations, with the [`Scheme::Stable`] scheme.
    pub const DEFAULT: Self =
        Self { scheme: Scheme::Stable, time_step: 0.3, iterations: 20, tolerance: 1e-6 };
    /// Valid `time_step` (0 turns the diffusion off).
    pub const TIME_STEP: ParamRange = ParamRange::new("time_step", 0.0, 1.0);
    /// Valid `iterations` (0 turns the diffusion off).
    pub const ITERATIONS: ParamRange = ParamRange::new("iterations", 0.0, 1000.0);
    /// Valid `tolerance` (below about 1e-7 the `f32` rounding floor dominates).
    pub const TOLERANCE: ParamRange = ParamRange::new("tolerance", 1e-12, 0.1);

    /// Errors, naming the parameter, unless every parameter is in its range.
    pub fn validate(&self) -> Result<()> {
        Self::TIME_STEP.check_f32(self.time_step)?;
        Self::ITERATIONS.check(f64::from(self.iterations))?;
        Self::TOLERANCE.check_f32(self.tolerance)?;
        Ok(())
    }

    /// The final time `T = iterations · time_step`.
    pub fn final_time(&self) -> f64 {
        f64::from(self.iterations) * f64::from(self.time_step)
    }

    /// What the scheme will do on `set`: its steps or its Chebyshev terms.
    pub fn plan(&self, set: &ActiveSet) -> Plan {
        let max_degree = f64::from(set.max_degree());
        match self.scheme {
            Scheme::Paper => Plan::Explicit { time_step: self.time_step, steps: self.iterations },
            Scheme::Stable => {
                let final_time = self.final_time();
                let needed = (final_time * max_degree / STABLE_SAFETY).ceil();
                let steps = self.iterations.max(needed.min(f64::from(u32::MAX)) as u32);
                let time_step = if steps == 0 { 0.0 } else { (final_time / f64::from(steps)) as f32 };
                Plan::Explicit { time_step, steps }
            }
            Scheme::Exact => {
                let final_time = self.final_time();
                let terms = terms_for_tolerance(final_time * max_degree, f64::from(self.tolerance));
                Plan::Chebyshev { final_time, terms }
            }
        }
    }
}

impl Default for DiffusionParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `Δt · max d(p)` that [`Scheme::Stable`] never exceeds (1 is the maximum-principle bound).
pub const STABLE_SAFETY: f64 = 0.9;

/// A scheme's work on one active set: what [`run_plan`] executes. [`DiffusionParams::plan`]
/// makes one; the error-against-time report builds its own to sweep a scheme's cost knob.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Plan {
    /// `steps` explicit steps `u ← u − Δt·L·u`.
    Explicit {
        /// `Δt`.
        time_step: f32,
        /// Number of steps.
        steps: u32,
    },
    /// The first `terms` terms of the Chebyshev expansion of `exp(−final_time·L)`.
    Chebyshev {
        /// `T`.
        final_time: f64,
        /// Number of terms `K` (operator applications).
        terms: u32,
    },
}

impl Plan {
    /// Operator applications per pixel: explicit steps, or Chebyshev terms beyond the first.
    pub fn applications(&self) -> u32 {
        match *self {
            Plan::Explicit { steps, .. } => steps,
            Plan::Chebyshev { terms, .. } => terms.saturating_sub(1),
        }
    }
}

/// What a diffusion run did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DiffusionStats {
    /// Pixels updated (conductance > 0 at the pixel or a 4-neighbour).
    pub active_pixels: usize,
    /// Explicit steps taken ([`Scheme::Paper`], [`Scheme::Stable`]) or operator applications
    /// of the Chebyshev expansion ([`Scheme::Exact`]: its number of terms minus one).
    pub steps: u32,
    /// Pixel updates done: `active_pixels · steps` (each updates every channel).
    pub work: u64,
    /// Largest degree `d(p) = Σₙ (c(p) + c(n)) / 2` over the image (0 when nothing is active).
    pub max_degree: f32,
    /// Stability warnings (e.g. the paper's time step above the bound).
    pub warnings: Vec<String>,
}

/// The image after diffusion and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Diffused {
    /// The smoothed image.
    pub image: Image,
    /// Counters and warnings.
    pub stats: DiffusionStats,
}

/// Diffuses `image` with conductance `conductance` (the artifact map, in [0, 1]).
pub fn diffuse(image: &Image, conductance: &Plane, params: &DiffusionParams) -> Result<Diffused> {
    let mut image = image.clone();
    let stats = diffuse_in_place(&mut image, conductance, params)?;
    Ok(Diffused { image, stats })
}

/// [`diffuse`] without copying the image: only the active pixels are written.
/// On error the image is unchanged.
pub fn diffuse_in_place(
    image: &mut Image,
    conductance: &Plane,
    params: &DiffusionParams,
) -> Result<DiffusionStats> {
    diffuse_listed_in_place(image, conductance, None, params)
}

/// [`diffuse_in_place`]; when `nonzero` is given it lists the non-zero samples of
/// `conductance` (see [`ActiveSet::from_nonzero`]), which is then not scanned.
pub(crate) fn diffuse_listed_in_place(
    image: &mut Image,
    conductance: &Plane,
    nonzero: Option<&[u32]>,
    params: &DiffusionParams,
) -> Result<DiffusionStats> {
    params.validate()?;
    conductance.expect_size("conductance", image.width(), image.height())?;
    let set = match nonzero {
        Some(nonzero) => ActiveSet::from_nonzero(conductance, nonzero)?,
        None => ActiveSet::new(conductance)?,
    };
    let plan = params.plan(&set);
    let mut warnings = Vec::new();
    if params.scheme == Scheme::Paper
        && let Some(warning) = stability_warning(params.time_step, set.max_degree())
    {
        warnings.push(warning);
    }
    let work = run_plan(image, &set, &plan);
    Ok(DiffusionStats {
        active_pixels: set.len(),
        steps: if set.is_empty() { 0 } else { plan.applications() },
        work,
        max_degree: set.max_degree(),
        warnings,
    })
}

/// The paper scheme's warning when `time_step > 1 / max_degree` (ITK's "unstable time step").
pub fn stability_warning(time_step: f32, max_degree: f32) -> Option<String> {
    let bound = 1.0 / f64::from(max_degree);
    (f64::from(time_step) > bound).then(|| {
        format!(
            "unstable time step: time_step {time_step} exceeds 1/max d(p) = {bound:.4} \
             (max d(p) = {max_degree:.4}); the paper scheme may leave the input's range \
             (scheme = stable keeps it)"
        )
    })
}

/// Executes `plan` on the active pixels of `image` in place; returns the pixel updates done.
/// Does nothing (and returns 0) when the set is empty. `set` must come from a conductance of
/// `image`'s size.
pub fn run_plan(image: &mut Image, set: &ActiveSet, plan: &Plan) -> u64 {
    if set.is_empty() {
        return 0;
    }
    assert_eq!(set.size(), image.size(), "active set built for another image size");
    match *plan {
        Plan::Explicit { time_step, steps } => set.explicit(image, time_step, steps),
        Plan::Chebyshev { final_time, terms } => {
            let coefficients =
                chebyshev_coefficients(final_time * f64::from(set.max_degree()), terms as usize);
            set.chebyshev(image, &coefficients)
        }
    }
    set.len() as u64 * u64::from(plan.applications())
}

/// `exp(−T·L)·u₀` in `f64` on the active pixels of `image`, one `Vec` per channel in the
/// order of [`ActiveSet::pixels`]: the reference the schemes are measured against.
/// Its truncation error is below 1e-14 of the input's range.
pub fn reference(image: &Image, set: &ActiveSet, final_time: f64) -> Vec<Vec<f64>> {
    let z = final_time * f64::from(set.max_degree());
    let coefficients = chebyshev_coefficients(z, terms_for_tolerance(z, 1e-15) as usize);
    set.chebyshev_f64(image, &coefficients)
}
