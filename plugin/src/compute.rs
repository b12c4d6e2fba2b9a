//! What the effects compute, on core images: the stage nodes and the Novel View chain, with
//! parameter values read by the names the node declarations give them. These call the same
//! core functions as the node graph, so a render equals the graph's result.

use interaxial_core::backward_map::{BackwardMapParams, BackwardMaps, backward_maps};
use interaxial_core::confidence::{ConfidenceParams, confidence};
use interaxial_core::diffusion::{DiffusionParams, diffuse};
use interaxial_core::matcher::{MatchParams, block_match};
use interaxial_core::synthesis::synthesize;
use interaxial_core::{Image, Plane};
use interaxial_graph::declaration::{DefaultValue, ParamDeclaration, ParamType};
use interaxial_graph::node::ParamProblem;
use interaxial_graph::nodes::stages::{BackwardMapsNode, Confidence, Diffuse, Match};
use interaxial_graph::value::{ParamValue, Params};

use crate::error::{Failure, Result};

/// A value flowing through a port, in core types.
#[derive(Debug, Clone)]
pub enum Value {
    Image(Image),
    Disparity(Plane),
    Maps(BackwardMaps),
    Confidence(Plane),
    Mask(Plane),
}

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

/// The settings as the graph's parameter values, so the plugin builds the core parameter
/// structs with the graph nodes' own `core_params` (one mapping for both).
fn graph_params(settings: &Settings) -> Params {
    let mut params = Params::default();
    for (name, value) in &settings.values {
        let value = match value {
            Setting::Number(number) => ParamValue::Number(*number),
            Setting::Bool(flag) => ParamValue::Bool(*flag),
            Setting::Word(word) => ParamValue::Text(word.clone()),
        };
        params.insert(name.clone(), value);
    }
    params
}

fn problem(problem: ParamProblem) -> Failure {
    Failure::new(interaxial_ofx_abi::kOfxStatErrValue, problem.message)
}

/// Core parameters of the stages. `scale` is the render scale: the matcher's search range,
/// in pixels of the full-resolution frame, shrinks with it.
pub fn backward_map_params(settings: &Settings) -> Result<BackwardMapParams> {
    BackwardMapsNode::core_params(&graph_params(settings)).map_err(problem)
}

pub fn match_params(settings: &Settings, scale: f64) -> Result<MatchParams> {
    let mut params = graph_params(settings);
    let max_disparity = settings.number("max_disparity")?;
    params.insert("max_disparity", ParamValue::Number((max_disparity * scale).ceil()));
    Match::core_params(&params).map_err(problem)
}

pub fn confidence_params(settings: &Settings) -> Result<ConfidenceParams> {
    Confidence::core_params(&graph_params(settings)).map_err(problem)
}

pub fn diffusion_params(settings: &Settings) -> Result<DiffusionParams> {
    Diffuse::core_params(&graph_params(settings)).map_err(problem)
}

/// The inputs of one stage, by port name.
#[derive(Debug, Default)]
pub struct Inputs {
    values: Vec<(String, Value)>,
}

impl Inputs {
    pub fn insert(&mut self, port: &str, value: Value) {
        self.values.push((port.to_owned(), value));
    }

    pub fn has(&self, port: &str) -> bool {
        self.values.iter().any(|(name, _)| name == port)
    }

    fn get(&self, port: &str) -> Result<&Value> {
        self.values
            .iter()
            .find(|(name, _)| name == port)
            .map(|(_, value)| value)
            .ok_or_else(|| Failure::failed(format!("input `{port}` is not connected")))
    }

    pub fn image(&self, port: &str) -> Result<&Image> {
        match self.get(port)? {
            Value::Image(image) => Ok(image),
            _ => Err(Failure::failed(format!("input `{port}` is not an image"))),
        }
    }

    pub fn plane(&self, port: &str) -> Result<&Plane> {
        match self.get(port)? {
            Value::Disparity(plane) | Value::Confidence(plane) | Value::Mask(plane) => Ok(plane),
            _ => Err(Failure::failed(format!("input `{port}` is not a single-channel map"))),
        }
    }

    pub fn maps(&self, port: &str) -> Result<&BackwardMaps> {
        match self.get(port)? {
            Value::Maps(maps) => Ok(maps),
            _ => Err(Failure::failed(format!("input `{port}` is not a pair of backward maps"))),
        }
    }
}

/// Runs the stage node `type_name`; returns its outputs by port name.
pub fn run_stage(
    type_name: &str,
    inputs: &Inputs,
    settings: &Settings,
    scale: f64,
) -> Result<Vec<(&'static str, Value)>> {
    Ok(match type_name {
        "match" => {
            let pair =
                block_match(inputs.image("left")?, inputs.image("right")?, &match_params(settings, scale)?)?;
            vec![
                ("disparity_left", Value::Disparity(pair.left)),
                ("disparity_right", Value::Disparity(pair.right)),
            ]
        }
        "backward_maps" => {
            let params = backward_map_params(settings)?;
            let maps =
                backward_maps(inputs.plane("disparity_left")?, inputs.plane("disparity_right")?, &params)?;
            vec![("maps", Value::Maps(maps))]
        }
        "synthesize" => {
            let result = synthesize(inputs.image("left")?, inputs.image("right")?, inputs.maps("maps")?)?;
            vec![("image", Value::Image(result.image)), ("mask", Value::Mask(result.mask))]
        }
        "confidence" => {
            let map = confidence(
                inputs.image("image")?,
                inputs.image("left")?,
                inputs.image("right")?,
                inputs.maps("maps")?,
                &confidence_params(settings)?,
            )?;
            vec![("confidence", Value::Confidence(map))]
        }
        "diffuse" => {
            let result =
                diffuse(inputs.image("image")?, inputs.plane("confidence")?, &diffusion_params(settings)?)?;
            vec![("image", Value::Image(result.image))]
        }
        other => return Err(Failure::failed(format!("node type `{other}` has no plugin implementation"))),
    })
}

/// The Novel View chain: disparities (given, or from the matcher), backward maps, synthesis,
/// artifact map, diffusion. Returns the new right view.
pub fn novel_view(
    left: &Image,
    right: &Image,
    disparities: Option<(Plane, Plane)>,
    settings: &Settings,
    scale: f64,
) -> Result<Image> {
    let (disparity_left, disparity_right) = match disparities {
        Some(pair) => pair,
        None => {
            let pair = block_match(left, right, &match_params(settings, scale)?)?;
            (pair.left, pair.right)
        }
    };
    let maps = backward_maps(&disparity_left, &disparity_right, &backward_map_params(settings)?)?;
    let synthesis = synthesize(left, right, &maps)?;
    let artifacts = confidence(&synthesis.image, left, right, &maps, &confidence_params(settings)?)?;
    Ok(diffuse(&synthesis.image, &artifacts, &diffusion_params(settings)?)?.image)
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
