//! `diffuse`: stage 4, anisotropic diffusion of the artifacts.

use std::sync::Arc;

use interaxial_core::diffusion::{DiffusionParams, Scheme, diffuse_in_place};

use super::{IMAGE, image, plane};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{Decision, NodeContext, NodeKind, ParamProblem, PlanInput, Shortcut};
use crate::value::{Params, Value};

/// `scheme`: how the diffusion is integrated.
pub const SCHEME: &str = "scheme";

/// The words of `scheme`.
pub const SCHEMES: &[&str] = choice_names!(Scheme);

/// `iterations`: the steps of the paper's scheme.
const ITERATIONS: &str = DiffusionParams::ITERATIONS.name;

/// The declaration of `diffuse`.
pub static DECLARATION: NodeDeclaration = node!(
    "diffuse",
    "Remove artifacts",
    "Anisotropic diffusion driven by the artifact map: artifacts are smoothed, trusted pixels \
     are untouched. Skipped when the map is all zero.",
    &[
        PortDeclaration::required("image", IMAGE, "the view to clean"),
        PortDeclaration::required("confidence", PortType::Confidence, "the conductance (artifact map)"),
    ],
    &[PortDeclaration::required("image", IMAGE, "the cleaned view")],
    &[
        ParamDeclaration::choice(
            SCHEME,
            SCHEMES,
            DiffusionParams::DEFAULT.scheme.name(),
            "`paper`: the paper's explicit steps; `stable`: its final time in stable steps; `exact`: exp(−T·L) to `tolerance`",
        ),
        ParamDeclaration::float(
            DiffusionParams::TIME_STEP,
            DiffusionParams::DEFAULT.time_step as f64,
            "time step of the paper's scheme",
        ),
        ParamDeclaration::int(
            DiffusionParams::ITERATIONS,
            DiffusionParams::DEFAULT.iterations as f64,
            "steps of the paper's scheme (final time = iterations × time_step)",
        ),
        ParamDeclaration::float(
            DiffusionParams::TOLERANCE,
            DiffusionParams::DEFAULT.tolerance as f64,
            "truncation error of the `exact` scheme",
        ),
    ],
);

/// `diffuse`.
#[derive(Debug)]
pub struct Diffuse;

impl Diffuse {
    /// The core parameters of a node (validated by the core).
    pub fn core_params(params: &Params) -> Result<DiffusionParams, ParamProblem> {
        let scheme: Scheme = params.text(SCHEME)?.parse()?;
        let core = DiffusionParams {
            scheme,
            time_step: params.float(DiffusionParams::TIME_STEP.name)?,
            iterations: params.count(ITERATIONS)? as u32,
            tolerance: params.float(DiffusionParams::TOLERANCE.name)?,
        };
        core.validate()?;
        Ok(core)
    }
}

impl NodeKind for Diffuse {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        Self::core_params(params).map(|_| ())
    }

    fn decide(&self, input: &PlanInput<'_>) -> Decision {
        let reason = if input.fact("confidence").all_zero {
            "the confidence map is all zero: nothing to smooth".to_owned()
        } else if input.params.number(ITERATIONS).is_ok_and(|n| n == 0.0) {
            format!("{ITERATIONS} = 0")
        } else {
            return Decision::Run;
        };
        Decision::Shortcut {
            needs: vec!["image"],
            outputs: vec![Shortcut::PassThrough { output: "image", input: "image" }],
            reason,
        }
    }

    fn keeps_size(&self) -> bool {
        true
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = Self::core_params(context.params)?;
        let view = image(context, "image")?.clone();
        // The runner hands over the view when this node is its last reader: drop the
        // context's reference too, so that the diffusion runs in place without a copy.
        context.take_input("image");
        let conductance = plane(context, "confidence")?;
        if conductance.data().iter().all(|&c| c == 0.0) {
            context.notes.push("skipped: the confidence map is all zero".into());
            context.set_output("image", Value::Image(view));
            return Ok(());
        }
        let mut image = Arc::try_unwrap(view).unwrap_or_else(|shared| (*shared).clone());
        let stats = diffuse_in_place(&mut image, conductance, &params)?;
        context.warnings.extend(stats.warnings);
        context.set_output("image", Value::Image(Arc::new(image)));
        Ok(())
    }
}
