//! A node's inputs at other frames, on demand: what a node asks for while it runs (an OpenFX
//! plugin with temporal clip access calling `clipGetImage` at another time). The upstream of
//! the input is planned once per input and run at the frame asked for through the runner (so
//! it may itself read other frames); the frame is clamped into the shot's span, as frame
//! offsets are. The last [`CACHED_VALUES`] values asked for are kept for the run.

use std::collections::{HashMap, VecDeque};
use std::fmt;
use std::sync::{Arc, Mutex, PoisonError};

use crate::error::NodeError;
use crate::pipeline::Graph;
use crate::plan::{self, Plan};
use crate::run::{Job, Silent, run_frame};
use crate::value::Value;

/// How many (node, input, frame) values a run keeps for nodes reading other frames.
pub const CACHED_VALUES: usize = 16;

/// `((node, input, frame), value)`.
type Cached = ((usize, String, i64), Value);

/// What the nodes of one run share: the graph, its plan, the plans of inputs asked for, and
/// the values asked for last.
pub(crate) struct Shared {
    graph: Graph,
    plan: Plan,
    plans: Mutex<HashMap<(usize, String), Arc<Plan>>>,
    cache: Mutex<VecDeque<Cached>>,
    /// The run's free planes.
    pub(crate) planes: Arc<crate::pool::PlanePool>,
}

impl Shared {
    pub(crate) fn new(graph: &Graph, plan: &Plan) -> Arc<Self> {
        Arc::new(Self {
            graph: graph.clone(),
            plan: plan.clone(),
            plans: Mutex::new(HashMap::new()),
            cache: Mutex::new(VecDeque::new()),
            planes: Arc::default(),
        })
    }
}

/// One node's inputs at any frame of the run's shot.
#[derive(Clone)]
pub struct OtherFrames {
    shared: Arc<Shared>,
    node: usize,
}

impl fmt::Debug for OtherFrames {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "OtherFrames({})", self.shared.graph.nodes[self.node].name)
    }
}

impl OtherFrames {
    pub(crate) fn new(shared: &Arc<Shared>, node: usize) -> Self {
        Self { shared: Arc::clone(shared), node }
    }

    /// The shot's first and last frame (`None` for a run without frame numbers).
    pub fn span(&self) -> Option<(i64, i64)> {
        self.shared.graph.span.filter(|_| self.shared.graph.frames.is_some())
    }

    /// Whether input `port` is connected.
    pub fn is_connected(&self, port: &str) -> bool {
        self.shared.plan.inputs[self.node].contains_key(port)
    }

    /// The value on input `port` at `frame` (clamped into the shot's span), computed by the
    /// nodes upstream of it; the error names the node and frame that failed.
    pub fn input_at(&self, port: &str, frame: i64) -> Result<Value, NodeError> {
        let shared = &self.shared;
        let graph = &shared.graph;
        let source = shared.plan.inputs[self.node]
            .get(port)
            .ok_or_else(|| NodeError::new(format!("input `{port}` is not connected")))?;
        let (first, last) = self.span().unwrap_or((frame, frame));
        let at = frame.saturating_add(source.offset).clamp(first, last);
        let key = (self.node, port.to_owned(), at);
        let cache = |cache: &Mutex<VecDeque<Cached>>| {
            let cache = cache.lock().unwrap_or_else(PoisonError::into_inner);
            cache.iter().find(|(known, _)| *known == key).map(|(_, value)| value.clone())
        };
        if let Some(value) = cache(&shared.cache) {
            return Ok(value);
        }
        let label = format!("{}.{}", graph.nodes[source.node].name, source.port);
        let plan = self.plan_of(source.node, &source.port, &label)?;
        let frame = graph.frames.is_some().then_some(at);
        let (report, mut outputs) = match crate::window::reads_other_frames(graph, &plan) {
            true => {
                let frames = [frame];
                let job = Job {
                    graph,
                    plan: &plan,
                    frames: &frames,
                    pool: None,
                    keep_going: false,
                    progress: &Silent,
                    shared,
                };
                crate::window::run(&job)
                    .pop()
                    .flatten()
                    .unwrap_or_else(|| (crate::run::FrameReport::empty(frame), Default::default()))
            }
            false => run_frame(graph, &plan, frame, shared),
        };
        if let Some(failure) = report.error {
            let message =
                format!("node `{}` on frame {at} (for input `{port}`): {}", failure.node, failure.message);
            return Err(NodeError::new(message));
        }
        let value = outputs
            .remove(&label)
            .ok_or_else(|| NodeError::new(format!("`{label}` gave nothing on frame {at}")))?;
        let mut cache = shared.cache.lock().unwrap_or_else(PoisonError::into_inner);
        while cache.len() >= CACHED_VALUES {
            cache.pop_front();
        }
        cache.push_back((key, value.clone()));
        Ok(value)
    }

    /// The plan that computes `node.port` (`label`) alone, made once.
    fn plan_of(&self, node: usize, port: &str, label: &str) -> Result<Arc<Plan>, NodeError> {
        let mut plans = self.shared.plans.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(plan) = plans.get(&(node, port.to_owned())) {
            return Ok(Arc::clone(plan));
        }
        let plan = plan::plan(&self.shared.graph, &[label.to_owned()], false)
            .map_err(|err| NodeError::new(format!("cannot plan `{label}`: {err}")))?;
        let plan = Arc::new(plan);
        plans.insert((node, port.to_owned()), Arc::clone(&plan));
        Ok(plan)
    }
}
