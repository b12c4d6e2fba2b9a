//! What a node type implements (its declaration, the short-cuts it can take, how it runs)
//! and the catalog of node types a pipeline may use.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::declaration::NodeDeclaration;
use crate::error::NodeError;
use crate::value::{Params, Value};

/// What is known about an output before any frame runs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Fact {
    /// Backward maps: the alpha they are built for.
    pub alpha: Option<f64>,
    /// A map that is zero everywhere.
    pub all_zero: bool,
}

/// How the runner produces an output without running the node.
#[derive(Debug, Clone, PartialEq)]
pub enum Shortcut {
    /// The output is the value of an input.
    PassThrough {
        /// Output port.
        output: &'static str,
        /// Input port whose value it is.
        input: &'static str,
    },
    /// The output is a map of the size of an input, filled with one value.
    Constant {
        /// Output port.
        output: &'static str,
        /// Input port giving the size.
        like: &'static str,
        /// The fill value.
        value: f32,
    },
}

/// Whether a node runs, as decided before any frame is read.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// The node runs on all its connected inputs.
    Run,
    /// The node is replaced by short-cuts that need only `needs`.
    Shortcut {
        /// The inputs the short-cuts read.
        needs: Vec<&'static str>,
        /// How each output is made.
        outputs: Vec<Shortcut>,
        /// Why (shown by `--explain`).
        reason: String,
    },
}

/// What a node type's planner sees: its parameters and what is known of its inputs.
#[derive(Debug)]
pub struct PlanInput<'a> {
    /// The node's parameters.
    pub params: &'a Params,
    /// Facts about each connected input.
    pub facts: &'a BTreeMap<String, Fact>,
}

impl PlanInput<'_> {
    /// The fact about input `port` (empty when not connected).
    pub fn fact(&self, port: &str) -> Fact {
        self.facts.get(port).copied().unwrap_or_default()
    }
}

/// A parameter value a node type refuses.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamProblem {
    /// The parameter at fault, if one is.
    pub param: Option<String>,
    /// Why.
    pub message: String,
}

impl From<interaxial_core::CoreError> for ParamProblem {
    fn from(err: interaxial_core::CoreError) -> Self {
        let param = match &err {
            interaxial_core::CoreError::InvalidParameter { name, .. } => Some((*name).to_owned()),
            _ => None,
        };
        Self { param, message: err.to_string() }
    }
}

impl From<NodeError> for ParamProblem {
    fn from(err: NodeError) -> Self {
        Self { param: None, message: err.message }
    }
}

impl From<ParamProblem> for NodeError {
    fn from(problem: ParamProblem) -> Self {
        Self::new(problem.message)
    }
}

/// A file a `write` node prepared: it becomes `target` only when the whole frame succeeded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StagedFile {
    /// The complete temporary file, in the target's folder.
    pub staged: PathBuf,
    /// The final name.
    pub target: PathBuf,
}

/// Everything a node sees while it runs on one frame.
#[derive(Debug)]
pub struct NodeContext<'a> {
    /// The node's name in the pipeline.
    pub node: &'a str,
    /// The frame number (`None` for a run without frame numbers).
    pub frame: Option<i64>,
    /// The node's parameters.
    pub params: &'a Params,
    /// Relative paths in parameters are relative to this folder.
    pub base_dir: &'a Path,
    /// The outputs something downstream needs (a node may skip the others).
    pub demanded: &'a [String],
    pub(crate) inputs: BTreeMap<String, Value>,
    pub(crate) outputs: Vec<(String, Value)>,
    /// Short-cuts the node took at run time (its result is still the one asked for), for
    /// the run report and the user.
    pub notes: Vec<String>,
    /// Signs that the result may be wrong (an unstable scheme, implausible input), for the
    /// run report and the user.
    pub warnings: Vec<String>,
    /// Named numbers for the run report (`compare` results).
    pub metrics: Vec<(String, f64)>,
    /// Files to move into place once the frame succeeded.
    pub staged: Vec<StagedFile>,
    /// The inputs at other frames, computed on demand (`None` outside a run).
    pub(crate) other_frames: Option<crate::other_frames::OtherFrames>,
    /// The run's free planes (`None` outside a run).
    pub(crate) pool: Option<Arc<crate::pool::PlanePool>>,
}

impl<'a> NodeContext<'a> {
    /// A context with the given inputs.
    pub fn new(
        node: &'a str,
        frame: Option<i64>,
        params: &'a Params,
        base_dir: &'a Path,
        demanded: &'a [String],
        inputs: BTreeMap<String, Value>,
    ) -> Self {
        Self {
            node,
            frame,
            params,
            base_dir,
            demanded,
            inputs,
            outputs: Vec::new(),
            notes: Vec::new(),
            warnings: Vec::new(),
            metrics: Vec::new(),
            staged: Vec::new(),
            other_frames: None,
            pool: None,
        }
    }

    /// A `width × height` plane for an output the node writes in full with a core `_into`
    /// function: one of the run's free planes when there is one (see [`crate::pool`]), else
    /// a new plane of zeros.
    pub fn reused_plane(&self, width: usize, height: usize) -> interaxial_core::Plane {
        match &self.pool {
            Some(pool) => pool.take(width, height),
            None => interaxial_core::Plane::zeros(width, height),
        }
    }

    /// A `width × height` image of `channels` planes, as [`reused_plane`](Self::reused_plane).
    pub fn reused_image(&self, width: usize, height: usize, channels: usize) -> interaxial_core::Image {
        match &self.pool {
            Some(pool) => pool.take_image(width, height, channels),
            None => interaxial_core::Image::zeros(width, height, channels),
        }
    }

    /// The node's inputs at other frames of the shot, computed by the nodes upstream on demand
    /// (for a node that reads frames it cannot name ahead, such as an OpenFX plugin with
    /// temporal clip access); `None` outside a run.
    pub fn other_frames(&self) -> Option<&crate::other_frames::OtherFrames> {
        self.other_frames.as_ref()
    }

    /// The value on input `port`, if connected.
    pub fn input(&self, port: &str) -> Option<&Value> {
        self.inputs.get(port)
    }

    /// Takes the value on input `port` out of the context (a node that owns the only
    /// reference to it may then change it in place).
    pub fn take_input(&mut self, port: &str) -> Option<Value> {
        self.inputs.remove(port)
    }

    /// The value on required input `port`.
    pub fn required(&self, port: &str) -> Result<&Value, NodeError> {
        self.input(port).ok_or_else(|| NodeError::new(format!("input `{port}` is not connected")))
    }

    /// Whether output `port` is needed downstream.
    pub fn is_demanded(&self, port: &str) -> bool {
        self.demanded.iter().any(|name| name == port)
    }

    /// Sets output `port`.
    pub fn set_output(&mut self, port: &str, value: Value) {
        self.outputs.push((port.to_owned(), value));
    }

    /// The outputs set so far.
    pub fn outputs(&self) -> &[(String, Value)] {
        &self.outputs
    }

    /// Takes the outputs set so far.
    pub fn take_outputs(&mut self) -> Vec<(String, Value)> {
        std::mem::take(&mut self.outputs)
    }

    /// A parameter path resolved against the pipeline's folder.
    pub fn resolve(&self, path: &str) -> PathBuf {
        self.base_dir.join(path)
    }
}

/// A node type: its declaration, its short-cuts, its work. (A method added here is also
/// forwarded by the `impl` for `&'static` node types below.)
pub trait NodeKind: Send + Sync + fmt::Debug {
    /// The single declaration of this type.
    fn declaration(&self) -> &NodeDeclaration;

    /// Checks that go beyond the declaration (e.g. "`image` or `left` + `right`"), given the
    /// names of the connected inputs. The message names the inputs or parameters at fault.
    fn check(&self, connected: &[&str], params: &Params) -> Result<(), String> {
        let _ = (connected, params);
        Ok(())
    }

    /// Checks which outputs are used downstream (`used`), given the connected inputs (e.g. "a
    /// right-view output needs a right-view input"). The message names the ports at fault.
    fn check_outputs(&self, connected: &[&str], used: &[&str]) -> Result<(), String> {
        let _ = (connected, used);
        Ok(())
    }

    /// Checks the parameter values together (the core's `validate()`), before any frame is
    /// read. The error names the parameter at fault, when there is one.
    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        let _ = params;
        Ok(())
    }

    /// What is known about each output before any frame is read.
    fn facts(&self, input: &PlanInput<'_>) -> Vec<(&'static str, Fact)> {
        let _ = input;
        Vec::new()
    }

    /// Whether the node must run or can be replaced by short-cuts.
    fn decide(&self, input: &PlanInput<'_>) -> Decision {
        let _ = input;
        Decision::Run
    }

    /// Whether this node is an output of the graph (it writes a file or reports numbers).
    fn is_sink(&self) -> bool {
        false
    }

    /// Whether the node writes files (each frame must then name its own).
    fn writes_files(&self) -> bool {
        false
    }

    /// Whether every output has the size of the node's image inputs, so that the node can be
    /// an image-processing effect (the OpenFX plugin offers each such built-in node as one).
    fn keeps_size(&self) -> bool {
        false
    }

    /// How many rows above and below an output row the node reads to compute it, or `None`
    /// when its result at a pixel may depend on the whole frame (the default). A host that
    /// renders a window of rows (an OpenFX tile) fetches this margin only.
    fn vertical_reach(&self) -> Option<usize> {
        None
    }

    /// Whether the node reads or writes a different file per frame (a frame placeholder).
    fn uses_frames(&self, params: &Params) -> bool {
        let _ = params;
        false
    }

    /// What the node touches on `frame`, for `--explain` (the file it reads or writes).
    fn describe(&self, params: &Params, frame: Option<i64>, base_dir: &Path) -> Option<String> {
        let _ = (params, frame, base_dir);
        None
    }

    /// The files the node writes on `frame` (resolved against `base_dir`), so a re-run can
    /// tell a finished frame (`--skip-existing`) and clear what a killed run left staged.
    fn output_files(&self, params: &Params, frame: Option<i64>, base_dir: &Path) -> Vec<PathBuf> {
        let _ = (params, frame, base_dir);
        Vec::new()
    }

    /// Whether the node is handed animated parameters as keyframes ([`crate::value::Keys`],
    /// an OpenFX plugin reading values at other times); otherwise (the default) it sees each
    /// animated parameter's number at the frame it runs on.
    fn takes_keys(&self) -> bool {
        false
    }

    /// Runs on one frame: reads inputs from `context`, sets its demanded outputs.
    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError>;
}

/// A node type in a `static` list (the built-in ones) is a node type a [`Catalog`] can share.
impl<K: NodeKind + ?Sized> NodeKind for &'static K {
    fn declaration(&self) -> &NodeDeclaration {
        (**self).declaration()
    }
    fn check(&self, connected: &[&str], params: &Params) -> Result<(), String> {
        (**self).check(connected, params)
    }
    fn check_outputs(&self, connected: &[&str], used: &[&str]) -> Result<(), String> {
        (**self).check_outputs(connected, used)
    }
    fn check_params(&self, params: &Params) -> Result<(), ParamProblem> {
        (**self).check_params(params)
    }
    fn facts(&self, input: &PlanInput<'_>) -> Vec<(&'static str, Fact)> {
        (**self).facts(input)
    }
    fn decide(&self, input: &PlanInput<'_>) -> Decision {
        (**self).decide(input)
    }
    fn is_sink(&self) -> bool {
        (**self).is_sink()
    }
    fn writes_files(&self) -> bool {
        (**self).writes_files()
    }
    fn keeps_size(&self) -> bool {
        (**self).keeps_size()
    }
    fn vertical_reach(&self) -> Option<usize> {
        (**self).vertical_reach()
    }
    fn uses_frames(&self, params: &Params) -> bool {
        (**self).uses_frames(params)
    }
    fn describe(&self, params: &Params, frame: Option<i64>, base_dir: &Path) -> Option<String> {
        (**self).describe(params, frame, base_dir)
    }
    fn output_files(&self, params: &Params, frame: Option<i64>, base_dir: &Path) -> Vec<PathBuf> {
        (**self).output_files(params, frame, base_dir)
    }
    fn takes_keys(&self) -> bool {
        (**self).takes_keys()
    }
    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        (**self).run(context)
    }
}

/// A node type whose concrete kind depends on the node's own settings: `type = "ofx"` with
/// `plugin = "<identifier>"` becomes the node type of that OpenFX plug-in. The pipeline reader
/// asks the family to resolve each node of its type before checking the node's keys.
pub trait NodeFamily: Send + Sync + fmt::Debug {
    /// The `type = "…"` name.
    fn type_name(&self) -> &str;

    /// The concrete node type for a node whose string-valued keys are read by `setting`
    /// (`setting("plugin")`); relative paths are relative to `base_dir`. The error says what
    /// is missing or unknown, naming the key.
    fn resolve(
        &self,
        setting: &dyn Fn(&str) -> Option<String>,
        base_dir: &Path,
    ) -> Result<Arc<dyn NodeKind>, String>;
}

/// The node types a pipeline may use: the built-in ones ([`Catalog::builtin`], in
/// [`crate::registry`]) plus any added at run time (for example, OpenFX plug-ins found by the
/// host adapter).
#[derive(Debug, Clone)]
pub struct Catalog {
    kinds: Vec<Arc<dyn NodeKind>>,
    families: Vec<Arc<dyn NodeFamily>>,
}

impl Catalog {
    /// A catalog of the node types of a `static` list, in its order.
    pub fn of(kinds: &[&'static dyn NodeKind]) -> Self {
        let kinds = kinds.iter().map(|&kind| Arc::new(kind) as Arc<dyn NodeKind>).collect();
        Self { kinds, families: Vec::new() }
    }

    /// An empty catalog (for tests and embedders that bring their own types).
    pub fn empty() -> Self {
        Self { kinds: Vec::new(), families: Vec::new() }
    }

    /// Adds (or replaces, by type name) a node type.
    pub fn add(&mut self, kind: Arc<dyn NodeKind>) {
        let name = kind.declaration().type_name.clone();
        self.kinds.retain(|existing| existing.declaration().type_name != name);
        self.kinds.push(kind);
    }

    /// The type called `type_name`.
    pub fn find(&self, type_name: &str) -> Option<&Arc<dyn NodeKind>> {
        self.kinds.iter().find(|kind| kind.declaration().type_name == type_name)
    }

    /// Adds (or replaces, by type name) a family of node types.
    pub fn add_family(&mut self, family: Arc<dyn NodeFamily>) {
        self.families.retain(|existing| existing.type_name() != family.type_name());
        self.families.push(family);
    }

    /// The family called `type_name`.
    pub fn find_family(&self, type_name: &str) -> Option<&Arc<dyn NodeFamily>> {
        self.families.iter().find(|family| family.type_name() == type_name)
    }

    /// Every type name, in catalog order, families last.
    pub fn type_names(&self) -> impl Iterator<Item = &str> {
        let kinds = self.kinds.iter().map(|kind| kind.declaration().type_name.as_ref());
        kinds.chain(self.families.iter().map(|family| family.type_name()))
    }

    /// Every node type.
    pub fn kinds(&self) -> &[Arc<dyn NodeKind>] {
        &self.kinds
    }
}

#[cfg(test)]
mod tests {
    use std::borrow::Cow;

    use super::*;
    use crate::declaration::{
        Channels, DefaultValue, ParamDeclaration, ParamType, PortDeclaration, PortType,
    };
    use crate::pipeline::{LoadOptions, parse};

    /// A family whose members are named by their `variant` key.
    #[derive(Debug)]
    struct Variants;

    #[derive(Debug)]
    struct Variant(NodeDeclaration);

    impl NodeKind for Variant {
        fn declaration(&self) -> &NodeDeclaration {
            &self.0
        }
        fn run(&self, _context: &mut NodeContext<'_>) -> Result<(), NodeError> {
            Ok(())
        }
    }

    impl NodeFamily for Variants {
        fn type_name(&self) -> &str {
            "family"
        }
        fn resolve(
            &self,
            setting: &dyn Fn(&str) -> Option<String>,
            _base_dir: &Path,
        ) -> Result<Arc<dyn NodeKind>, String> {
            let variant = setting("variant").ok_or("`variant` is not set")?;
            if variant != "known" {
                return Err(format!("no variant `{variant}`"));
            }
            let param = ParamDeclaration {
                name: Cow::Borrowed("variant"),
                param_type: ParamType::Text,
                default: DefaultValue::Text(Cow::Owned(variant)),
                range: None,
                doc: Cow::Borrowed("which one"),
            };
            let output = PortDeclaration::required("out", PortType::Image(Channels::Any), "a picture");
            Ok(Arc::new(Variant(NodeDeclaration {
                type_name: Cow::Borrowed("family"),
                label: Cow::Borrowed("Family"),
                doc: Cow::Borrowed("test"),
                inputs: Cow::Owned(Vec::new()),
                outputs: Cow::Owned(vec![output]),
                params: Cow::Owned(vec![param]),
            })))
        }
    }

    #[test]
    fn a_family_resolves_each_node_from_its_own_settings() {
        let mut catalog = Catalog::empty();
        catalog.add_family(Arc::new(Variants));
        assert_eq!(catalog.type_names().collect::<Vec<_>>(), ["family"]);
        let options = LoadOptions { catalog: &catalog, overrides: &[], frames: None };
        let graph =
            parse("[nodes.a]\ntype = \"family\"\nvariant = \"known\"\n", "t.toml", Path::new("."), options)
                .expect("resolves");
        assert_eq!(graph.nodes[0].declaration().label, "Family");

        let err =
            parse("[nodes.a]\ntype = \"family\"\nvariant = \"other\"\n", "t.toml", Path::new("."), options)
                .unwrap_err()
                .to_string();
        assert!(err.contains("2:8") && err.contains("node `a`: no variant `other`"), "{err}");
        let err = parse("[nodes.a]\ntype = \"family\"\n", "t.toml", Path::new("."), options)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`variant` is not set"), "{err}");
    }

    /// A node type whose every answer differs from the trait's defaults.
    #[derive(Debug)]
    struct Unusual;

    static UNUSUAL: NodeDeclaration = NodeDeclaration {
        type_name: Cow::Borrowed("unusual"),
        label: Cow::Borrowed("Unusual"),
        doc: Cow::Borrowed("test"),
        inputs: Cow::Borrowed(&[]),
        outputs: Cow::Borrowed(&[]),
        params: Cow::Borrowed(&[]),
    };

    impl NodeKind for Unusual {
        fn declaration(&self) -> &NodeDeclaration {
            &UNUSUAL
        }
        fn check(&self, _connected: &[&str], _params: &Params) -> Result<(), String> {
            Err("check".into())
        }
        fn check_outputs(&self, _connected: &[&str], _used: &[&str]) -> Result<(), String> {
            Err("check_outputs".into())
        }
        fn check_params(&self, _params: &Params) -> Result<(), ParamProblem> {
            Err(ParamProblem { param: None, message: "check_params".into() })
        }
        fn facts(&self, _input: &PlanInput<'_>) -> Vec<(&'static str, Fact)> {
            vec![("out", Fact { alpha: Some(0.5), all_zero: true })]
        }
        fn decide(&self, _input: &PlanInput<'_>) -> Decision {
            Decision::Shortcut { needs: vec!["in"], outputs: Vec::new(), reason: "decide".into() }
        }
        fn is_sink(&self) -> bool {
            true
        }
        fn writes_files(&self) -> bool {
            true
        }
        fn keeps_size(&self) -> bool {
            true
        }
        fn vertical_reach(&self) -> Option<usize> {
            Some(7)
        }
        fn uses_frames(&self, _params: &Params) -> bool {
            true
        }
        fn describe(&self, _params: &Params, _frame: Option<i64>, _base_dir: &Path) -> Option<String> {
            Some("describe".into())
        }
        fn output_files(&self, _params: &Params, _frame: Option<i64>, base_dir: &Path) -> Vec<PathBuf> {
            vec![base_dir.join("out.exr")]
        }
        fn run(&self, _context: &mut NodeContext<'_>) -> Result<(), NodeError> {
            Err(NodeError::new("run"))
        }
    }

    #[test]
    fn a_node_type_of_a_static_list_answers_as_itself() {
        let catalog = Catalog::of(&[&Unusual]);
        let kind = catalog.find("unusual").expect("listed");
        let (params, facts) = (Params::default(), BTreeMap::new());
        let input = PlanInput { params: &params, facts: &facts };
        let base = Path::new("base");
        assert!(std::ptr::eq(kind.declaration(), &UNUSUAL));
        assert_eq!(kind.check(&[], &params), Unusual.check(&[], &params));
        assert_eq!(kind.check_outputs(&[], &[]), Unusual.check_outputs(&[], &[]));
        assert_eq!(kind.check_params(&params), Unusual.check_params(&params));
        assert_eq!(kind.facts(&input), Unusual.facts(&input));
        assert_eq!(kind.decide(&input), Unusual.decide(&input));
        assert!(kind.is_sink() && kind.writes_files() && kind.keeps_size() && kind.uses_frames(&params));
        assert_eq!(kind.vertical_reach(), Some(7));
        assert_eq!(kind.describe(&params, None, base).as_deref(), Some("describe"));
        assert_eq!(kind.output_files(&params, None, base), [base.join("out.exr")]);
        let mut context = NodeContext::new("u", None, &params, base, &[], BTreeMap::new());
        assert_eq!(kind.run(&mut context).unwrap_err().to_string(), "run");
    }
}
