//! The single declaration of a node type: its typed ports and parameters, with defaults,
//! ranges and one-line docs. Graph validation, `interaxial nodes`, `interaxial stage`, the
//! OpenFX plugin's clips and parameters and the generated docs all read these values; no
//! port or parameter is written down anywhere else.
//!
//! The types are plain data (`Cow<'static, …>` of `&'static str` and slices), so the
//! built-in node types are `const` items usable from a `cdylib` without any global
//! constructor, and a node type discovered at run time (an OpenFX plug-in loaded by the host
//! adapter) builds the same types with owned strings.

use std::borrow::Cow;
use std::fmt;

use interaxial_core::ParamRange;

/// How many channels an [`PortType::Image`] port carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channels {
    /// Any channel count (greyscale, RGB, RGBA, …).
    Any,
    /// Exactly this many.
    Exactly(usize),
}

/// The type of the value that flows through a port.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortType {
    /// A view: a stack of colour channels of one size.
    Image(Channels),
    /// One disparity map in pixels (NaN = unknown), on the pixels of one view.
    Disparity,
    /// The two backward maps of a new view (see `interaxial_core::backward_map`).
    BackwardMaps,
    /// An artifact map in [0, 1].
    Confidence,
    /// A per-pixel code map (the synthesis visibility mask).
    Mask,
    /// One number.
    Scalar,
    /// The backward motion of a view from its previous frame (see `interaxial_core::motion`).
    Motion,
    /// Any picture-like value: an image or any single-channel map (what `write` accepts).
    Raster,
}

impl PortType {
    /// Whether a value produced by an output of type `self` may feed an input of type `input`.
    pub fn fits(self, input: PortType) -> bool {
        match (self, input) {
            (PortType::Image(found), PortType::Image(wanted)) => match (found, wanted) {
                (_, Channels::Any) => true,
                (Channels::Exactly(found), Channels::Exactly(wanted)) => found == wanted,
                // A producer of unknown channel count is checked when the value arrives.
                (Channels::Any, Channels::Exactly(_)) => true,
            },
            (PortType::Raster, PortType::Raster) => true,
            (
                PortType::Image(_) | PortType::Disparity | PortType::Confidence | PortType::Mask,
                PortType::Raster,
            ) => true,
            (found, wanted) => found == wanted,
        }
    }
}

impl fmt::Display for PortType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PortType::Image(Channels::Any) => f.write_str("Image"),
            PortType::Image(Channels::Exactly(n)) => write!(f, "Image[{n}]"),
            PortType::Disparity => f.write_str("Disparity"),
            PortType::BackwardMaps => f.write_str("BackwardMaps"),
            PortType::Confidence => f.write_str("Confidence"),
            PortType::Mask => f.write_str("Mask"),
            PortType::Scalar => f.write_str("Scalar"),
            PortType::Motion => f.write_str("Motion"),
            PortType::Raster => f.write_str("Raster (image or map)"),
        }
    }
}

/// One input or output of a node type.
#[derive(Debug, Clone, PartialEq)]
pub struct PortDeclaration {
    /// Port name, as pipeline files spell it (`"<node>.<port>"`).
    pub name: Cow<'static, str>,
    /// What flows through it.
    pub port_type: PortType,
    /// Inputs: whether the node refuses to run without it. Outputs: always `true`.
    pub required: bool,
    /// One line saying what it is.
    pub doc: Cow<'static, str>,
}

impl PortDeclaration {
    /// A required port.
    pub const fn required(name: &'static str, port_type: PortType, doc: &'static str) -> Self {
        Self { name: Cow::Borrowed(name), port_type, required: true, doc: Cow::Borrowed(doc) }
    }

    /// An optional input.
    pub const fn optional(name: &'static str, port_type: PortType, doc: &'static str) -> Self {
        Self { name: Cow::Borrowed(name), port_type, required: false, doc: Cow::Borrowed(doc) }
    }
}

/// The type of a parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamType {
    /// A real number.
    Float,
    /// A whole number.
    Int,
    /// A whole number, or the word [`AUTO`]: the node works the value out itself.
    IntOrAuto,
    /// `true` or `false`.
    Bool,
    /// Free text.
    Text,
    /// A file path or frame pattern (`####`, `%04d`, `%V`, `%v`).
    Path,
    /// One of a fixed list of words.
    Choice(Cow<'static, [&'static str]>),
}

impl fmt::Display for ParamType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamType::Float => f.write_str("float"),
            ParamType::Int => f.write_str("int"),
            ParamType::IntOrAuto => write!(f, "int or \"{AUTO}\""),
            ParamType::Bool => f.write_str("bool"),
            ParamType::Text => f.write_str("text"),
            ParamType::Path => f.write_str("path"),
            ParamType::Choice(choices) => write!(f, "one of: {}", choices.join(", ")),
        }
    }
}

/// The word of an [`ParamType::IntOrAuto`] parameter that leaves the value to the node.
pub const AUTO: &str = interaxial_core::disparities::Bound::AUTO;

/// A parameter's default value.
#[derive(Debug, Clone, PartialEq)]
pub enum DefaultValue {
    /// No default: the parameter must be set.
    Required,
    /// A number (for `Float` and `Int` parameters).
    Number(f64),
    /// A boolean.
    Bool(bool),
    /// A word or text (for `Text`, `Path` and `Choice` parameters).
    Text(Cow<'static, str>),
}

impl fmt::Display for DefaultValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DefaultValue::Required => f.write_str("required"),
            DefaultValue::Number(value) => f.write_str(&format_number(*value)),
            DefaultValue::Bool(value) => write!(f, "{value}"),
            DefaultValue::Text(value) => write!(f, "{value:?}"),
        }
    }
}

/// The closed interval a numeric parameter must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueRange {
    /// Smallest valid value.
    pub min: f64,
    /// Largest valid value.
    pub max: f64,
}

impl ValueRange {
    /// The interval of a core parameter range.
    pub const fn of(range: ParamRange) -> Self {
        Self { min: range.min, max: range.max }
    }

    /// Whether `value` is finite and inside the interval.
    pub fn contains(&self, value: f64) -> bool {
        value.is_finite() && value >= self.min && value <= self.max
    }
}

impl fmt::Display for ValueRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}]", format_number(self.min), format_number(self.max))
    }
}

/// One parameter of a node type.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDeclaration {
    /// Parameter name, as pipeline files, `--set` and the plugin spell it (snake_case).
    pub name: Cow<'static, str>,
    /// Its type.
    pub param_type: ParamType,
    /// Its default.
    pub default: DefaultValue,
    /// For numbers: the valid interval.
    pub range: Option<ValueRange>,
    /// One line saying what it does.
    pub doc: Cow<'static, str>,
}

impl ParamDeclaration {
    /// A real-valued parameter with a core range and default.
    pub const fn float(range: ParamRange, default: f64, doc: &'static str) -> Self {
        Self {
            name: Cow::Borrowed(range.name),
            param_type: ParamType::Float,
            default: DefaultValue::Number(default),
            range: Some(ValueRange::of(range)),
            doc: Cow::Borrowed(doc),
        }
    }

    /// A whole-number parameter with a core range and default.
    pub const fn int(range: ParamRange, default: f64, doc: &'static str) -> Self {
        Self {
            name: Cow::Borrowed(range.name),
            param_type: ParamType::Int,
            default: DefaultValue::Number(default),
            range: Some(ValueRange::of(range)),
            doc: Cow::Borrowed(doc),
        }
    }

    /// A whole-number parameter with a core range that may also be [`AUTO`], its default.
    pub const fn int_or_auto(range: ParamRange, doc: &'static str) -> Self {
        Self {
            name: Cow::Borrowed(range.name),
            param_type: ParamType::IntOrAuto,
            default: DefaultValue::Text(Cow::Borrowed(AUTO)),
            range: Some(ValueRange::of(range)),
            doc: Cow::Borrowed(doc),
        }
    }

    /// A path parameter without default (must be set).
    pub const fn path(name: &'static str, doc: &'static str) -> Self {
        Self {
            name: Cow::Borrowed(name),
            param_type: ParamType::Path,
            default: DefaultValue::Required,
            range: None,
            doc: Cow::Borrowed(doc),
        }
    }

    /// A path parameter that may be left unset (empty by default: not used).
    pub const fn optional_path(name: &'static str, doc: &'static str) -> Self {
        Self {
            name: Cow::Borrowed(name),
            param_type: ParamType::Path,
            default: DefaultValue::Text(Cow::Borrowed("")),
            range: None,
            doc: Cow::Borrowed(doc),
        }
    }

    /// A free-text parameter, defaulting to `default`.
    pub const fn text(name: &'static str, default: &'static str, doc: &'static str) -> Self {
        Self {
            name: Cow::Borrowed(name),
            param_type: ParamType::Text,
            default: DefaultValue::Text(Cow::Borrowed(default)),
            range: None,
            doc: Cow::Borrowed(doc),
        }
    }

    /// A choice among `choices`, defaulting to `default`.
    pub const fn choice(
        name: &'static str,
        choices: &'static [&'static str],
        default: &'static str,
        doc: &'static str,
    ) -> Self {
        Self {
            name: Cow::Borrowed(name),
            param_type: ParamType::Choice(Cow::Borrowed(choices)),
            default: DefaultValue::Text(Cow::Borrowed(default)),
            range: None,
            doc: Cow::Borrowed(doc),
        }
    }
}

/// Everything a node type says about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeDeclaration {
    /// Type name, as pipeline files spell it (`type = "…"`).
    pub type_name: Cow<'static, str>,
    /// Human-readable name (plugin label, docs heading).
    pub label: Cow<'static, str>,
    /// What the node does, in a sentence or two.
    pub doc: Cow<'static, str>,
    /// Inputs.
    pub inputs: Cow<'static, [PortDeclaration]>,
    /// Outputs.
    pub outputs: Cow<'static, [PortDeclaration]>,
    /// Parameters.
    pub params: Cow<'static, [ParamDeclaration]>,
}

impl NodeDeclaration {
    /// The input called `name`.
    pub fn input(&self, name: &str) -> Option<&PortDeclaration> {
        self.inputs.iter().find(|port| port.name == name)
    }

    /// The output called `name`.
    pub fn output(&self, name: &str) -> Option<&PortDeclaration> {
        self.outputs.iter().find(|port| port.name == name)
    }

    /// The parameter called `name`.
    pub fn param(&self, name: &str) -> Option<&ParamDeclaration> {
        self.params.iter().find(|param| param.name == name)
    }
}

/// A number as people write it: the shortest text that reads back as the same `f32` when
/// the value is one (core parameters are `f32`), scientific notation when very small or large.
pub fn format_number(value: f64) -> String {
    let narrow = value as f32;
    let exact_f32 = f64::from(narrow) == value;
    let magnitude = value.abs();
    let scientific = magnitude != 0.0 && !(1e-4..1e7).contains(&magnitude);
    match (exact_f32, scientific) {
        (true, true) => format!("{narrow:e}"),
        (true, false) => format!("{narrow}"),
        (false, true) => format!("{value:e}"),
        (false, false) => format!("{value}"),
    }
}

/// `items` joined by `", "`, each in backquotes (for "expected one of …" messages).
pub fn list_names<'a>(items: impl IntoIterator<Item = &'a str>) -> String {
    items.into_iter().map(|name| format!("`{name}`")).collect::<Vec<_>>().join(", ")
}

/// `noun` after its indefinite article: "a string", "an integer", "an array".
pub fn with_article(noun: &str) -> String {
    let vowel = noun.starts_with(['a', 'e', 'i', 'o', 'u']);
    format!("{} {noun}", if vowel { "an" } else { "a" })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_as_written() {
        assert_eq!(format_number(f64::from(0.3f32)), "0.3");
        assert_eq!(format_number(f64::from(1e-6f32)), "1e-6");
        assert_eq!(format_number(1e-12), "1e-12");
        assert_eq!(format_number(20.0), "20");
        assert_eq!(format_number(0.1), "0.1");
    }

    #[test]
    fn nouns_take_a_or_an() {
        assert_eq!(with_article("integer"), "an integer");
        assert_eq!(with_article("array"), "an array");
        assert_eq!(with_article("string"), "a string");
        assert_eq!(with_article("float"), "a float");
    }

    #[test]
    fn image_channels_must_agree_when_both_are_fixed() {
        let rgb = PortType::Image(Channels::Exactly(3));
        let grey = PortType::Image(Channels::Exactly(1));
        assert!(rgb.fits(PortType::Image(Channels::Any)));
        assert!(!rgb.fits(grey));
        assert!(!PortType::Disparity.fits(PortType::Confidence));
        assert!(PortType::Confidence.fits(PortType::Raster));
        assert!(!PortType::BackwardMaps.fits(PortType::Raster));
    }
}
