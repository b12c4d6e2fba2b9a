//! What the effects compute: the graph's own node implementations (looked up in the built-in
//! catalog and run on one frame), with parameter values read by the names the node
//! declarations give them. A render therefore runs exactly the code the node graph runs.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::{Arc, OnceLock};

use interaxial_core::{Image, Plane};
use interaxial_graph::declaration::{DefaultValue, ParamDeclaration, ParamType};
use interaxial_graph::node::{Catalog, NodeContext};
use interaxial_graph::value::{ParamValue, Params, Value};

use crate::error::{Failure, Result};

/// A parameter's value as the effect read it.
#[derive(Debug, Clone, PartialEq)]
pub enum Setting {
    Number(f64),
    Bool(bool),
    Word(String),
}

/// The parameter values of one render, by declaration name.
#[derive(Debug, Clone, Default)]
pub struct Settings {
    values: Vec<(String, Setting)>,
}

impl Settings {
    /// Every parameter at its declared default.
    pub fn defaults(params: &[ParamDeclaration]) -> Self {
        let values = params
            .iter()
            .filter_map(|param| {
                let value = match &param.default {
                    DefaultValue::Number(value) => Setting::Number(*value),
                    DefaultValue::Bool(value) => Setting::Bool(*value),
                    DefaultValue::Text(value) => Setting::Word(value.to_string()),
                    DefaultValue::Required => return None,
                };
                Some((param.name.to_string(), value))
            })
            .collect();
        Self { values }
    }

    /// Sets a value after checking it against its declaration.
    pub fn set(&mut self, param: &ParamDeclaration, value: Setting) -> Result<()> {
        if let (Setting::Number(number), Some(range)) = (&value, param.range)
            && !range.contains(*number)
        {
            return Err(Failure::new(
                interaxial_ofx_abi::kOfxStatErrValue,
                format!("parameter `{}` = {number} is outside {range}", param.name),
            ));
        }
        if let (Setting::Word(word), ParamType::Choice(choices)) = (&value, &param.param_type)
            && !choices.contains(&word.as_str())
        {
            return Err(Failure::new(
                interaxial_ofx_abi::kOfxStatErrValue,
                format!("parameter `{}` = {word:?} is not a choice", param.name),
            ));
        }
        match self.values.iter_mut().find(|(name, _)| *name == param.name) {
            Some((_, slot)) => *slot = value,
            None => self.values.push((param.name.to_string(), value)),
        }
        Ok(())
    }

    fn get(&self, name: &str) -> Result<&Setting> {
        self.values
            .iter()
            .find(|(known, _)| known == name)
            .map(|(_, value)| value)
            .ok_or_else(|| Failure::failed(format!("parameter `{name}` has no value")))
    }

    pub fn number(&self, name: &str) -> Result<f64> {
        match self.get(name)? {
            Setting::Number(value) => Ok(*value),
            other => Err(Failure::failed(format!("parameter `{name}` is {other:?}, not a number"))),
        }
    }

    pub fn word(&self, name: &str) -> Result<&str> {
        match self.get(name)? {
            Setting::Word(value) => Ok(value),
            other => Err(Failure::failed(format!("parameter `{name}` is {other:?}, not a choice"))),
        }
    }
}

impl Settings {
    /// The settings as the graph's parameter values. `scale` is the render scale: the
    /// matcher's search range, in pixels of the full-resolution frame, shrinks with it.
    fn graph_params(&self, scale: f64) -> Params {
        let mut params = Params::default();
        for (name, value) in &self.values {
            let value = match value {
                Setting::Number(number) if name == "max_disparity" => {
                    ParamValue::Number((number * scale).ceil())
                }
                Setting::Number(number) => ParamValue::Number(*number),
                Setting::Bool(flag) => ParamValue::Bool(*flag),
                Setting::Word(word) => ParamValue::Text(word.clone()),
            };
            params.insert(name.clone(), value);
        }
        params
    }
}

fn catalog() -> &'static Catalog {
    static CATALOG: OnceLock<Catalog> = OnceLock::new();
    CATALOG.get_or_init(Catalog::builtin)
}

/// The inputs of one node, by port name.
pub type Inputs = BTreeMap<String, Value>;

/// Runs the built-in node `type_name` on `inputs`; returns its outputs by port name.
pub fn run_node(
    type_name: &str,
    inputs: Inputs,
    settings: &Settings,
    scale: f64,
) -> Result<Vec<(String, Value)>> {
    let kind = catalog()
        .find(type_name)
        .ok_or_else(|| Failure::failed(format!("node type `{type_name}` is not built in")))?;
    let params = settings.graph_params(scale);
    kind.check_params(&params)
        .map_err(|problem| Failure::new(interaxial_ofx_abi::kOfxStatErrValue, problem.message))?;
    let demanded: Vec<String> = kind.declaration().outputs.iter().map(|port| port.name.to_string()).collect();
    let mut context = NodeContext::new(type_name, None, &params, Path::new("."), &demanded, inputs);
    kind.run(&mut context).map_err(|error| Failure::failed(format!("{type_name}: {error}")))?;
    Ok(context.take_outputs())
}

/// Output `port` of a node's outputs.
fn output(outputs: Vec<(String, Value)>, port: &str) -> Result<Value> {
    outputs
        .into_iter()
        .find(|(name, _)| name == port)
        .map(|(_, value)| value)
        .ok_or_else(|| Failure::failed(format!("no output `{port}`")))
}

/// The Novel View chain, node by node as a pipeline file would wire it: disparities (given,
/// or from `match`), `backward_maps`, `synthesize`, `confidence`, `diffuse`. Returns the new
/// right view.
pub fn novel_view(
    left: Image,
    right: Image,
    disparities: Option<(Plane, Plane)>,
    settings: &Settings,
    scale: f64,
) -> Result<Image> {
    let (left, right) = (Value::Image(Arc::new(left)), Value::Image(Arc::new(right)));
    let pair = |a: (&str, &Value), b: (&str, &Value)| {
        Inputs::from([(a.0.to_owned(), a.1.clone()), (b.0.to_owned(), b.1.clone())])
    };
    let (disparity_left, disparity_right) = match disparities {
        Some((dl, dr)) => (Value::Disparity(Arc::new(dl)), Value::Disparity(Arc::new(dr))),
        None => {
            let outputs = run_node("match", pair(("left", &left), ("right", &right)), settings, scale)?;
            let dl = output(outputs.clone(), "disparity_left")?;
            (dl, output(outputs, "disparity_right")?)
        }
    };
    let inputs = pair(("disparity_left", &disparity_left), ("disparity_right", &disparity_right));
    let maps = output(run_node("backward_maps", inputs, settings, scale)?, "maps")?;
    let mut inputs = pair(("left", &left), ("right", &right));
    inputs.insert("maps".to_owned(), maps.clone());
    let synthesized = output(run_node("synthesize", inputs.clone(), settings, scale)?, "image")?;
    inputs.insert("image".to_owned(), synthesized.clone());
    let artifacts = output(run_node("confidence", inputs, settings, scale)?, "confidence")?;
    // Moved, not cloned: with the only reference to the view, `diffuse` works in place.
    let inputs = Inputs::from([("image".to_owned(), synthesized), ("confidence".to_owned(), artifacts)]);
    match output(run_node("diffuse", inputs, settings, scale)?, "image")? {
        Value::Image(image) => Ok(Arc::unwrap_or_clone(image)),
        other => Err(Failure::failed(format!("diffuse gave {}, not an image", other.port_type()))),
    }
}

/// How many rows above and below the render window a stage needs, or `None` when its result
/// at a pixel depends on the whole frame (the artifact map keeps the top fraction of the
/// frame; diffusion and the matcher reach across rows).
pub fn vertical_reach(type_name: &str) -> Option<usize> {
    match type_name {
        // Synthesis works one scanline at a time (Devernay & Ramos Peon, section 3).
        "synthesize" => Some(0),
        // Per scanline too, after the enhanced mode's 3×3 foreground growth of the disparities.
        "backward_maps" => Some(1),
        _ => None,
    }
}
