//! What flows along the edges (images and maps, shared, never copied) and the parameter
//! values a node runs with.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use interaxial_core::backward_map::BackwardMaps;
use interaxial_core::motion::Motion;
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
    /// The backward motion of a view from its previous frame.
    Motion(Arc<Motion>),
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
            Value::Motion(_) => PortType::Motion,
        }
    }

    /// `(width, height)` of a picture-like value.
    pub fn size(&self) -> Option<(usize, usize)> {
        match self {
            Value::Image(image) => Some(image.size()),
            Value::Disparity(plane) | Value::Confidence(plane) | Value::Mask(plane) => Some(plane.size()),
            Value::BackwardMaps(maps) => maps.left.as_ref().or(maps.right.as_ref()).map(Plane::size),
            Value::Scalar(_) => None,
            Value::Motion(motion) => Some(motion.size()),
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
    /// A number animated over frames (a float parameter written `{ 1001 = 0.2, 1010 = 0.5 }`).
    Keyed(Keys),
}

/// How an animated value moves between two keys.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// A straight line between neighbouring keys (the default).
    #[default]
    Linear,
    /// The earlier key's value until the next key.
    Constant,
}

impl Interpolation {
    /// The words a pipeline file writes: `interpolation = "linear"` or `"constant"`.
    pub const NAMES: [&'static str; 2] = ["linear", "constant"];

    /// The interpolation called `word`.
    pub fn named(word: &str) -> Option<Self> {
        match word {
            "linear" => Some(Self::Linear),
            "constant" => Some(Self::Constant),
            _ => None,
        }
    }

    /// Its name, as written.
    pub fn name(self) -> &'static str {
        match self {
            Self::Linear => "linear",
            Self::Constant => "constant",
        }
    }
}

/// Keyframes of an animated number: values at frames, held before the first key and after
/// the last.
#[derive(Debug, Clone, PartialEq)]
pub struct Keys {
    keys: Vec<(i64, f64)>,
    interpolation: Interpolation,
}

impl Keys {
    /// Keys in any order; `Err` when there are none or two share a frame.
    pub fn new(mut keys: Vec<(i64, f64)>, interpolation: Interpolation) -> Result<Self, String> {
        keys.sort_by_key(|(frame, _)| *frame);
        if keys.is_empty() {
            return Err("no keyframes".into());
        }
        if let Some(pair) = keys.windows(2).find(|pair| pair[0].0 == pair[1].0) {
            return Err(format!("two keys at frame {}", pair[0].0));
        }
        Ok(Self { keys, interpolation })
    }

    /// `(frame, value)` in ascending frame order.
    pub fn keys(&self) -> &[(i64, f64)] {
        &self.keys
    }

    /// How values between keys are found.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// The value at `frame`.
    pub fn at(&self, frame: i64) -> f64 {
        let after = self.keys.partition_point(|(key, _)| *key <= frame);
        match (after.checked_sub(1).map(|i| self.keys[i]), self.keys.get(after)) {
            (Some((_, value)), None) | (None, Some(&(_, value))) => value,
            (Some((f0, v0)), Some(&(f1, v1))) => match self.interpolation {
                Interpolation::Constant => v0,
                Interpolation::Linear => v0 + (v1 - v0) * ((frame - f0) as f64 / (f1 - f0) as f64),
            },
            (None, None) => f64::NAN,
        }
    }
}

impl fmt::Display for Keys {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let keys: Vec<String> = self
            .keys
            .iter()
            .map(|(frame, value)| format!("{frame} = {}", crate::declaration::format_number(*value)))
            .collect();
        write!(f, "{{ {}", keys.join(", "))?;
        if self.interpolation != Interpolation::default() {
            write!(f, ", interpolation = {:?}", self.interpolation.name())?;
        }
        f.write_str(" }")
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Number(value) => f.write_str(&crate::declaration::format_number(*value)),
            ParamValue::Bool(value) => write!(f, "{value}"),
            ParamValue::Text(value) => write!(f, "{value:?}"),
            ParamValue::Keyed(keys) => write!(f, "{keys}"),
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

    /// The keyframes of `name`, if it is animated.
    pub fn keys(&self, name: &str) -> Option<&Keys> {
        match self.values.get(name) {
            Some(ParamValue::Keyed(keys)) => Some(keys),
            _ => None,
        }
    }

    /// Whether any parameter is animated.
    pub fn is_animated(&self) -> bool {
        self.values.values().any(|value| matches!(value, ParamValue::Keyed(_)))
    }

    /// The parameters at `frame` (frame 0 for a graph without frames): every animated value
    /// replaced by its number at that frame.
    pub fn at_frame(&self, frame: Option<i64>) -> Params {
        let frame = frame.unwrap_or(0);
        let values = self.values.iter().map(|(name, value)| {
            let value = match value {
                ParamValue::Keyed(keys) => ParamValue::Number(keys.at(frame)),
                other => other.clone(),
            };
            (name.clone(), value)
        });
        Params { values: values.collect() }
    }

    /// The parameters at each frame that holds a key (once, unchanged, when nothing is
    /// animated): what a node's own checks see, so they hold at every key.
    pub fn at_key_frames(&self) -> Vec<Params> {
        let mut frames: Vec<i64> = self
            .values
            .keys()
            .filter_map(|name| self.keys(name))
            .flat_map(|keys| keys.keys().iter().map(|(f, _)| *f))
            .collect();
        frames.sort_unstable();
        frames.dedup();
        match frames.is_empty() {
            true => vec![self.clone()],
            false => frames.into_iter().map(|frame| self.at_frame(Some(frame))).collect(),
        }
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
