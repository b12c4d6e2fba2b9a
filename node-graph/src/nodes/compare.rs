//! `compare`: PSNR, SSIM and the largest absolute difference of two images, for the run
//! report (the metrics are the core's).

use interaxial_core::metrics::{psnr, ssim};

use crate::declaration::NodeDeclaration;
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind};
use crate::nodes::stages::image;
use crate::registry;
use crate::value::Value;

/// `compare`.
#[derive(Debug)]
pub struct Compare;

impl NodeKind for Compare {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::COMPARE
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
