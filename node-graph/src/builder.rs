//! Pipeline text built in code: the CLI's one-shot commands (`synth`, `demo`, `stage`)
//! describe their work as a pipeline and run it through the same checker, planner and
//! runner as a pipeline file.

use std::fmt::Write as _;

/// Builds pipeline TOML, one node table at a time.
#[derive(Debug, Clone, Default)]
pub struct PipelineText {
    text: String,
}

/// A TOML basic string holding `value`.
pub fn quote(value: &str) -> String {
    let mut quoted = String::with_capacity(value.len() + 2);
    quoted.push('"');
    for c in value.chars() {
        match c {
            '"' => quoted.push_str("\\\""),
            '\\' => quoted.push_str("\\\\"),
            '\n' => quoted.push_str("\\n"),
            '\r' => quoted.push_str("\\r"),
            '\t' => quoted.push_str("\\t"),
            c if c.is_control() => {
                let _ = write!(quoted, "\\u{:04X}", c as u32);
            }
            c => quoted.push(c),
        }
    }
    quoted.push('"');
    quoted
}

impl PipelineText {
    /// An empty pipeline.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the frame range (call before the first node).
    pub fn frames(&mut self, range: &str) -> &mut Self {
        let _ = writeln!(self.text, "frames = {}", quote(range));
        self
    }

    /// Starts node `name` of type `type_name`.
    pub fn node(&mut self, name: &str, type_name: &str) -> &mut Self {
        let _ = writeln!(self.text, "\n[nodes.{}]\ntype = {}", quote(name), quote(type_name));
        self
    }

    /// Connects input `port` of the current node to `source` (`"node.port"`).
    pub fn input(&mut self, port: &str, source: &str) -> &mut Self {
        self.text(port, source)
    }

    /// Sets a text, path or choice parameter of the current node.
    pub fn text(&mut self, key: &str, value: &str) -> &mut Self {
        let _ = writeln!(self.text, "{} = {}", quote(key), quote(value));
        self
    }

    /// Sets a numeric parameter of the current node.
    pub fn number(&mut self, key: &str, value: f64) -> &mut Self {
        let _ = writeln!(self.text, "{} = {value:?}", quote(key));
        self
    }

    /// Sets a whole-number parameter of the current node.
    pub fn integer(&mut self, key: &str, value: i64) -> &mut Self {
        let _ = writeln!(self.text, "{} = {value}", quote(key));
        self
    }

    /// The TOML text.
    pub fn as_str(&self) -> &str {
        &self.text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_survives_awkward_paths() {
        let value = "C:\\shots\\\"a\"\tb";
        let text = format!("key = {}", quote(value));
        let parsed: toml::Table = toml::from_str(&text).unwrap();
        assert_eq!(parsed["key"].as_str(), Some(value));
    }
}
