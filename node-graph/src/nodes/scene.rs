//! `scene`: the core's procedural stereo scene as a source node.

use std::sync::Arc;

use interaxial_core::scene::SyntheticScene;

use crate::declaration::NodeDeclaration;
use crate::error::NodeError;
use crate::node::{NodeContext, NodeKind};
use crate::registry;
use crate::value::Value;

/// `scene`.
#[derive(Debug)]
pub struct Scene;

impl NodeKind for Scene {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::SCENE
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let params = context.params;
        let scene = SyntheticScene::new(params.count("width")?, params.count("height")?)?;
        let demanded: Vec<String> = context.demanded.to_vec();
        for port in &demanded {
            let value = match port.as_str() {
                "left" => Value::Image(Arc::new(scene.left())),
                "right" => Value::Image(Arc::new(scene.right())),
                "disparity_left" => Value::Disparity(Arc::new(scene.disparity_left())),
                "disparity_right" => Value::Disparity(Arc::new(scene.disparity_right())),
                "view" => Value::Image(Arc::new(scene.view(params.float("alpha")?)?)),
                other => return Err(NodeError::new(format!("no output `{other}`"))),
            };
            context.set_output(port, value);
        }
        Ok(())
    }
}
