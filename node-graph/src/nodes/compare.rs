//! `compare`: PSNR, SSIM and the largest absolute difference of two images, for the run
//! report (the metrics are the core's); on request, the flicker of the error from the previous
//! frame, both frames' inputs computed by the graph.

use interaxial_core::Image;
use interaxial_core::metrics::{TemporalMeter, error_image, psnr, ssim};
use interaxial_core::motion::Motion;

use super::{IMAGE, image};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind};
use crate::value::Value;

/// The declaration of `compare`.
pub static DECLARATION: NodeDeclaration = node!(
    "compare",
    "Compare",
    "PSNR, SSIM and largest absolute difference of `image` against `reference`, written to the \
     run report (every compare node is an output of the graph).",
    &[
        PortDeclaration::required("image", IMAGE, "the image under test"),
        PortDeclaration::required("reference", IMAGE, "the ground truth"),
    ],
    &[
        PortDeclaration::required("psnr", PortType::Scalar, "PSNR in dB, peak 1"),
        PortDeclaration::required("ssim", PortType::Scalar, "mean SSIM"),
        PortDeclaration::required("max_error", PortType::Scalar, "largest absolute difference"),
    ],
    &[ParamDeclaration::choice(
        "flicker",
        &["off", "on"],
        "off",
        "`on`: also report `flicker`, the RMS change of the error (`image` − `reference`) from the previous frame, both inputs computed by the graph at that frame (the change in place: no motion input yet); none on the shot's first frame. It costs the upstream nodes a second run per frame",
    )],
);

/// `compare`.
#[derive(Debug)]
pub struct Compare;

impl NodeKind for Compare {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn is_sink(&self) -> bool {
        true
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let test = image(context, "image")?.clone();
        let reference = image(context, "reference")?.clone();
        reference.expect_same_shape("compared image", &test)?;
        let psnr = psnr(&reference, &test, 1.0)?;
        let ssim = ssim(&reference, &test, 1.0)?;
        let max_error = test
            .planes()
            .iter()
            .zip(reference.planes())
            .flat_map(|(a, b)| a.data().iter().zip(b.data()).map(|(a, b)| f64::from((a - b).abs())))
            .fold(0.0, f64::max);
        for (name, value) in [("psnr", psnr), ("ssim", ssim), ("max_error", max_error)] {
            context.metrics.push((name.to_owned(), value));
            context.set_output(name, Value::Scalar(value));
        }
        if context.params.text("flicker")? == "on"
            && let Some(flicker) = flicker(context, &test, &reference)?
        {
            context.metrics.push(("flicker".to_owned(), flicker));
        }
        Ok(())
    }
}

/// The RMS change of `test − reference` from the previous frame, its inputs there computed by
/// the graph; `None` on the shot's first frame or outside a run with frame numbers.
fn flicker(context: &NodeContext<'_>, test: &Image, reference: &Image) -> Result<Option<f64>, NodeError> {
    let (Some(frame), Some(other)) = (context.frame, context.other_frames()) else { return Ok(None) };
    if other.span().is_none_or(|(first, _)| frame <= first) {
        return Ok(None);
    }
    let before = |port: &str| match other.input_at(port, frame - 1)? {
        Value::Image(image) => Ok(image),
        value => Err(NodeError::new(format!("input `{port}` is {}, not an image", value.port_type()))),
    };
    let mut meter = TemporalMeter::new();
    let (previous, previous_reference) = (before("image")?, before("reference")?);
    meter.push(error_image(&previous, &previous_reference)?, None)?;
    let (width, height) = test.size();
    Ok(meter.push(error_image(test, reference)?, Some(&Motion::still(width, height)))?)
}
