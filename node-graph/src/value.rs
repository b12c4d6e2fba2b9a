//! What flows along the edges (images and maps, shared, never copied) and the parameter
//! values a node runs with.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use interaxial_core::backward_map::BackwardMaps;
use interaxial_core::{Image, Plane};

use crate::declaration::{Channels, PortType};
use crate::error::NodeError;

/// A value on an edge. Clones share the pixels.
#[derive(Debug, Clone)]
pub enum Value {
    /// A view.
    Image(Arc<Image>),
    /// A disparity map.
    Disparity(Arc<Plane>),
    /// Both backward maps.
    BackwardMaps(Arc<BackwardMaps>),
    /// An artifact map.
    Confidence(Arc<Plane>),
    /// A code map.
    Mask(Arc<Plane>),
    /// A number.
    Scalar(f64),
}

impl Value {
    /// The port type of this value.
    pub fn port_type(&self) -> PortType {
        match self {
            Value::Image(image) => PortType::Image(Channels::Exactly(image.channels())),
            Value::Disparity(_) => PortType::Disparity,
            Value::BackwardMaps(_) => PortType::BackwardMaps,
            Value::Confidence(_) => PortType::Confidence,
            Value::Mask(_) => PortType::Mask,
            Value::Scalar(_) => PortType::Scalar,
        }
    }

    /// `(width, height)` of a picture-like value.
    pub fn size(&self) -> Option<(usize, usize)> {
        match self {
            Value::Image(image) => Some(image.size()),
            Value::Disparity(plane) | Value::Confidence(plane) | Value::Mask(plane) => Some(plane.size()),
            Value::BackwardMaps(maps) => maps.left.as_ref().or(maps.right.as_ref()).map(Plane::size),
            Value::Scalar(_) => None,
        }
    }

    /// A map of the given type (`Disparity`, `Confidence` or `Mask`) holding `plane`.
    pub fn plane_of(port_type: PortType, plane: Plane) -> Option<Value> {
        let plane = Arc::new(plane);
        match port_type {
            PortType::Disparity => Some(Value::Disparity(plane)),
            PortType::Confidence => Some(Value::Confidence(plane)),
            PortType::Mask => Some(Value::Mask(plane)),
            _ => None,
        }
    }
}

/// A parameter value, checked against its declaration.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A number (float or int parameters; ints are whole).
    Number(f64),
    /// A boolean.
    Bool(bool),
    /// Text, a path or a choice.
    Text(String),
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Number(value) => f.write_str(&crate::declaration::format_number(*value)),
            ParamValue::Bool(value) => write!(f, "{value}"),
            ParamValue::Text(value) => write!(f, "{value:?}"),
        }
    }
}

/// The parameters of one node, defaults filled in.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params {
    values: BTreeMap<String, ParamValue>,
}

impl Params {
    /// Sets `name`.
    pub fn insert(&mut self, name: impl Into<String>, value: ParamValue) {
        self.values.insert(name.into(), value);
    }

    /// The value of `name`, if set.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.values.get(name)
    }

    /// Every set parameter, by name.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &ParamValue)> {
        self.values.iter().map(|(name, value)| (name.as_str(), value))
    }

    /// A numeric parameter.
    pub fn number(&self, name: &str) -> Result<f64, NodeError> {
        match self.values.get(name) {
            Some(ParamValue::Number(value)) => Ok(*value),
            other => Err(NodeError::new(format!("parameter `{name}` is not a number: {other:?}"))),
        }
    }

    /// A numeric parameter as `f32`.
    pub fn float(&self, name: &str) -> Result<f32, NodeError> {
        self.number(name).map(|value| value as f32)
    }

    /// A whole, non-negative numeric parameter.
    pub fn count(&self, name: &str) -> Result<usize, NodeError> {
        let value = self.number(name)?;
        if value < 0.0 || value.fract() != 0.0 {
            return Err(NodeError::new(format!("parameter `{name}` = {value} is not a count")));
        }
        Ok(value as usize)
    }

    /// A whole-number-or-`auto` parameter: `None` for `auto`.
    pub fn whole_or_auto(&self, name: &str) -> Result<Option<i64>, NodeError> {
        match self.values.get(name) {
            Some(ParamValue::Text(word)) if word == crate::declaration::AUTO => Ok(None),
            Some(ParamValue::Number(value)) if value.fract() == 0.0 => Ok(Some(*value as i64)),
            other => {
                Err(NodeError::new(format!("parameter `{name}` is not a whole number or `auto`: {other:?}")))
            }
        }
    }

    /// A text, path or choice parameter.
    pub fn text(&self, name: &str) -> Result<&str, NodeError> {
        match self.values.get(name) {
            Some(ParamValue::Text(value)) => Ok(value),
            other => Err(NodeError::new(format!("parameter `{name}` is not text: {other:?}"))),
        }
    }
}
