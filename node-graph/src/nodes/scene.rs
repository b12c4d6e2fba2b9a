//! `scene`: the core's procedural stereo scene, with exact ground truth, as a source node.

use std::sync::Arc;

use interaxial_core::backward_map::BackwardMapParams;
use interaxial_core::scene::sequence::SceneSequence;
use interaxial_core::scene::{DEFAULT_HEIGHT, DEFAULT_WIDTH, SyntheticScene};

use super::IMAGE;
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind};
use crate::value::Value;

/// The declaration of `scene`.
pub static DECLARATION: NodeDeclaration = node!(
    "scene",
    "Synthetic scene",
    "Renders the procedural rectified stereo scene (slanted textured background, shapes at \
     several depths, a stripe pattern, a low-texture patch) with its exact disparities and the \
     exact view at `alpha`: the embedded default data and ground truth. With `motion = \"moving\"` \
     it is a shot: each frame of the run renders that frame of the moving scene (camera pan and \
     dolly, shapes moving at their depths; frame 0 is the still scene).",
    &[],
    &[
        PortDeclaration::required("left", IMAGE, "left view (RGB)"),
        PortDeclaration::required("right", IMAGE, "right view (RGB)"),
        PortDeclaration::required("disparity_left", PortType::Disparity, "exact d_l"),
        PortDeclaration::required("disparity_right", PortType::Disparity, "exact d_r"),
        PortDeclaration::required("view", IMAGE, "the exact view at `alpha` (ground truth)"),
    ],
    &[
        ParamDeclaration::int(SyntheticScene::WIDTH, DEFAULT_WIDTH as f64, "width in pixels"),
        ParamDeclaration::int(SyntheticScene::HEIGHT, DEFAULT_HEIGHT as f64, "height in pixels"),
        ParamDeclaration::float(
            SyntheticScene::ALPHA,
            BackwardMapParams::DEFAULT.alpha as f64,
            "position of the ground-truth `view`: 0 = left camera, 1 = right camera",
        ),
        ParamDeclaration::choice(
            "motion",
            MOTIONS,
            "still",
            "`still`: every frame is the same scene; `moving`: the scene moves from frame to frame (a run without frame numbers renders frame 0)",
        ),
    ],
);

/// The choices of `motion`.
const MOTIONS: &[&str] = &["still", "moving"];

/// `scene`.
#[derive(Debug)]
pub struct Scene;

impl NodeKind for Scene {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = context.params;
        let mut scene = SyntheticScene::new(
            params.count(SyntheticScene::WIDTH.name)?,
            params.count(SyntheticScene::HEIGHT.name)?,
        )?;
        if params.text("motion")? == "moving" {
            scene = SceneSequence::from_still(scene).frame(context.frame.unwrap_or(0))?;
        }
        let demanded: Vec<String> = context.demanded.to_vec();
        for port in &demanded {
            let value = match port.as_str() {
                "left" => Value::Image(Arc::new(scene.left())),
                "right" => Value::Image(Arc::new(scene.right())),
                "disparity_left" => Value::Disparity(Arc::new(scene.disparity_left())),
                "disparity_right" => Value::Disparity(Arc::new(scene.disparity_right())),
                "view" => Value::Image(Arc::new(scene.view(params.float(SyntheticScene::ALPHA.name)?)?)),
                other => return Err(NodeError::new(format!("no output `{other}`"))),
            };
            context.set_output(port, value);
        }
        Ok(())
    }
}
