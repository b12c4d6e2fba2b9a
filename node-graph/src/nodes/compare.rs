//! `compare`: PSNR, SSIM and the largest absolute difference of two images, for the run
//! report (the metrics are the core's).

use interaxial_core::metrics::{psnr, ssim};

use super::{IMAGE, image};
use crate::declaration::{NodeDeclaration, PortDeclaration, PortType};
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
    &[],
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
        Ok(())
    }
}
