//! Loading plugins: open each bundle's binary with immediate binding, check its entry points,
//! API name and version, run load / describe / describe-in-context, and record what each plugin
//! offers ([`PluginInfo`]). Any failure is a [`Problem`] for that binary or plugin; the scan goes on.

use std::ffi::{CStr, c_void};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use interaxial_ofx_abi::*;
use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};

use crate::discovery::{Bundle, find_bundles};
use crate::effect::{Effect, ParamValue, ValueShape, default_value, lock, name};
use crate::environment::HostSuites;
use crate::error::{HostError, Result};
use crate::handles::Owned;
use crate::pixels::{BitDepth, Components};
use crate::props::PropertySet;

/// A contexts this host can instantiate plugins in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Context {
    /// One `Source` clip, one `Output` clip.
    Filter,
    /// Any clips.
    General,
}

impl Context {
    /// Both contexts, in order of preference for graph nodes (General exposes every clip).
    pub const ALL: [Context; 2] = [Context::General, Context::Filter];

    /// The OFX context string.
    pub fn ofx_name(self) -> &'static CStr {
        match self {
            Self::Filter => kOfxImageEffectContextFilter,
            Self::General => kOfxImageEffectContextGeneral,
        }
    }

    /// The short name used in pipeline files (`filter`, `general`).
    pub fn short_name(self) -> &'static str {
        match self {
            Self::Filter => "filter",
            Self::General => "general",
        }
    }

    /// Parses a short name.
    pub fn from_short_name(text: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.short_name() == text)
    }
}

/// Something wrong with one binary or one plugin of a scan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// The bundle or binary.
    pub path: PathBuf,
    /// The plugin identifier, when the binary got that far.
    pub plugin: Option<String>,
    /// What went wrong.
    pub reason: String,
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.plugin {
            Some(plugin) => write!(f, "{} (plugin {plugin}): {}", self.path.display(), self.reason),
            None => write!(f, "{}: {}", self.path.display(), self.reason),
        }
    }
}

/// The result of scanning search folders.
#[derive(Debug, Default)]
pub struct Scan {
    /// The plugins that loaded and described themselves, in search order.
    pub plugins: Vec<Arc<Plugin>>,
    /// Binaries and plugins that were skipped, with the reason.
    pub problems: Vec<Problem>,
    /// The folders searched.
    pub roots: Vec<PathBuf>,
}

impl Scan {
    /// The plugin with `identifier`: search order wins (as in other hosts), and among the versions
    /// one binary holds, the highest (openfx-misc's Misc holds Shuffle 2.0 and 3.0).
    pub fn find(&self, identifier: &str) -> Result<&Arc<Plugin>> {
        let mut matches = self.plugins.iter().filter(|p| p.info.identifier == identifier);
        let first = matches.next().ok_or_else(|| HostError::NotFound {
            identifier: identifier.to_owned(),
            searched: self.roots.clone(),
        })?;
        let same_binary = matches.filter(|p| Arc::ptr_eq(&p._binary, &first._binary));
        Ok(same_binary.fold(first, |best, p| if p.info.version > best.info.version { p } else { best }))
    }

    /// [`Scan::find`], or with `version` (`"2"`, `"2.1"`) the first plugin of that identifier
    /// whose major (and minor, when given) version match.
    pub fn find_version(&self, identifier: &str, version: Option<&str>) -> Result<&Arc<Plugin>> {
        let Some(text) = version.filter(|v| !v.trim().is_empty()) else { return self.find(identifier) };
        let best = self.find(identifier)?;
        let plugin_error = |reason: String| HostError::Plugin { plugin: identifier.to_owned(), reason };
        let wanted = parse_version(text)
            .ok_or_else(|| plugin_error(format!("version {text:?} is not MAJOR or MAJOR.MINOR")))?;
        let versions = || self.plugins.iter().filter(|p| p.info.identifier == identifier);
        let fits =
            |p: &&Arc<Plugin>| p.info.version.0 == wanted.0 && wanted.1.is_none_or(|m| p.info.version.1 == m);
        versions().find(fits).or(Some(best).filter(|p| fits(p))).ok_or_else(|| {
            let found: Vec<String> =
                versions().map(|p| format!("{}.{}", p.info.version.0, p.info.version.1)).collect();
            plugin_error(format!("no version {text} (found {})", found.join(", ")))
        })
    }
}

/// `"2"` → `(2, None)`, `"2.1"` → `(2, Some(1))`.
fn parse_version(text: &str) -> Option<(u32, Option<u32>)> {
    let mut parts = text.trim().splitn(2, '.');
    let major = parts.next()?.parse().ok()?;
    let minor = parts.next().map(str::parse).transpose().ok()?;
    Some((major, minor))
}

/// Scans `roots` (see [`crate::discovery`]) and loads every plugin found, offering every suite.
pub fn scan(roots: &[PathBuf]) -> Scan {
    scan_offering(roots, HostSuites::ALL)
}

/// [`scan`] as a host offering only `suites`: the plugins see that host for as long as they are
/// loaded (a plugin library keeps the host it was last given).
pub fn scan_offering(roots: &[PathBuf], suites: HostSuites) -> Scan {
    let (bundles, scan_problems) = find_bundles(roots);
    let mut scan = Scan { roots: roots.to_vec(), ..Scan::default() };
    scan.problems.extend(scan_problems.into_iter().map(|p| Problem {
        path: p.path,
        plugin: None,
        reason: p.reason,
    }));
    for bundle in bundles {
        let (plugins, problems) = load_bundle_offering(&bundle, suites);
        scan.plugins.extend(plugins);
        scan.problems.extend(problems);
    }
    scan
}

/// A clip as a plugin described it in one context.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipInfo {
    /// Clip name (`Source`, `Output`, `Left`…).
    pub name: String,
    /// Label.
    pub label: String,
    /// Whether it may be left unconnected.
    pub optional: bool,
    /// Whether it is a mask.
    pub is_mask: bool,
    /// Components it accepts, in the plugin's order.
    pub components: Vec<Components>,
}

/// A parameter as a plugin described it.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamInfo {
    /// Script name.
    pub name: String,
    /// OFX type (`OfxParamTypeDouble`…).
    pub param_type: String,
    /// How values travel.
    pub shape: ValueShape,
    /// Label.
    pub label: String,
    /// Hint (tooltip).
    pub hint: String,
    /// Declared default.
    pub default: ParamValue,
    /// Declared minimum per dimension (numeric parameters).
    pub min: Vec<f64>,
    /// Declared maximum per dimension.
    pub max: Vec<f64>,
    /// Options of a choice parameter.
    pub choices: Vec<String>,
    /// Hidden from users.
    pub secret: bool,
    /// The curves of a parametric parameter, each with its label (the plugin's dimension
    /// label, else its index) and default control points.
    pub curves: Vec<(String, crate::Curve)>,
}

impl ParamInfo {
    /// The OFX type without its `OfxParamType` prefix (`Double`, `RGBA`…).
    pub fn short_type(&self) -> &str {
        self.param_type.strip_prefix("OfxParamType").unwrap_or(&self.param_type)
    }

    /// Whether the parameter carries a value (not a group, page or button).
    pub fn has_value(&self) -> bool {
        self.shape != ValueShape::None
    }

    /// Whether it is a choice whose options the plugin only builds on an instance (a host with
    /// dynamic choices; multi-planar plugins list the planes present on a clip): such a choice
    /// keeps its default and is not a graph parameter.
    pub fn is_dynamic_choice(&self) -> bool {
        self.param_type == name(kOfxParamTypeChoice) && self.choices.is_empty()
    }
}

/// The clips and parameters of one context.
#[derive(Debug, Clone, PartialEq)]
pub struct ContextInfo {
    /// The context.
    pub context: Context,
    /// Clips in definition order (the output clip included).
    pub clips: Vec<ClipInfo>,
    /// Parameters in definition order.
    pub params: Vec<ParamInfo>,
}

/// What a plugin offers, as it described itself.
#[derive(Debug, Clone, PartialEq)]
pub struct PluginInfo {
    /// Reverse-DNS identifier.
    pub identifier: String,
    /// Major and minor version.
    pub version: (u32, u32),
    /// Label.
    pub label: String,
    /// Description.
    pub description: String,
    /// Menu grouping.
    pub grouping: String,
    /// Pixel depths it renders, shallowest first.
    pub depths: Vec<BitDepth>,
    /// Whether it is view-aware (Nuke multi-view extension).
    pub view_aware: bool,
    /// Whether it reads its clips at other frames (temporal clip access).
    pub temporal: bool,
    /// Whether it is multi-planar (Nuke extension): it asks for the planes it needs per clip.
    pub multi_planar: bool,
    /// Whether it accepts clips of different depths.
    pub multiple_clip_depths: bool,
    /// Render thread safety (`OfxImageEffectRenderFullySafe`…).
    pub thread_safety: String,
    /// The contexts this host can use, in order of preference.
    pub contexts: Vec<ContextInfo>,
    /// The `.ofx` binary.
    pub binary: PathBuf,
}

impl PluginInfo {
    /// The preferred context (General if offered, else Filter), or the one asked for.
    pub fn context(&self, wanted: Option<Context>) -> Option<&ContextInfo> {
        match wanted {
            Some(context) => self.contexts.iter().find(|c| c.context == context),
            None => self.contexts.first(),
        }
    }
}

/// An open plugin binary; closed when the last plugin of it is dropped.
#[derive(Debug)]
struct Binary {
    _library: Library,
}

/// A loaded, described plugin, ready to be instantiated.
#[derive(Debug)]
pub struct Plugin {
    /// What it offers.
    pub info: PluginInfo,
    pub(crate) entry: OfxPluginEntryPoint,
    pub(crate) descriptors: Vec<(Context, Owned<Effect>)>,
    /// Serialises renders of plugins that are not fully thread safe.
    pub(crate) render_lock: Mutex<()>,
    /// The descriptor of describe (before any context).
    #[cfg_attr(
        not(feature = "testing"),
        allow(dead_code, reason = "kept alive: the plugin may hold its handle")
    )]
    pub(crate) describe: Owned<Effect>,
    // Declared last: the library stays open until the descriptors above are gone.
    _binary: Arc<Binary>,
}

impl Drop for Plugin {
    fn drop(&mut self) {
        let status = call(self.entry, kOfxActionUnload, std::ptr::null(), None, None);
        if !succeeded(status) {
            crate::report::note(format!(
                "plugin {}: OfxActionUnload returned {}",
                self.info.identifier,
                status_name(status)
            ));
        }
    }
}

/// Calls a plugin's main entry.
pub(crate) fn call(
    entry: OfxPluginEntryPoint,
    action: &CStr,
    handle: *const c_void,
    in_args: Option<&Owned<PropertySet>>,
    out_args: Option<&Owned<PropertySet>>,
) -> OfxStatus {
    call_raw(entry, action.as_ptr(), handle, in_args, out_args)
}

/// [`call`] with the action as a pointer (the test driver also passes null, which a plugin
/// must refuse with a status).
pub(crate) fn call_raw(
    entry: OfxPluginEntryPoint,
    action: *const std::ffi::c_char,
    handle: *const c_void,
    in_args: Option<&Owned<PropertySet>>,
    out_args: Option<&Owned<PropertySet>>,
) -> OfxStatus {
    let in_args = in_args.map_or(std::ptr::null_mut(), |p| p.handle());
    let out_args = out_args.map_or(std::ptr::null_mut(), |p| p.handle());
    // SAFETY: `entry` is the plugin's non-null main entry, from a library kept open while the
    // plugin exists; the action is a NUL-terminated constant (or null, which the API lets a
    // plugin refuse) and the handles are null or live objects registered for the plugin.
    unsafe { entry(action, handle, in_args, out_args) }
}

/// OK, or "do the default": the two answers that mean an action went well.
pub(crate) fn succeeded(status: OfxStatus) -> bool {
    status == kOfxStatOK || status == kOfxStatReplyDefault
}

fn problem(path: &Path, plugin: Option<&str>, reason: impl Into<String>) -> Problem {
    Problem { path: path.to_path_buf(), plugin: plugin.map(str::to_owned), reason: reason.into() }
}

/// Opens a bundle's binary and loads each plugin in it, offering every suite.
pub fn load_bundle(bundle: &Bundle) -> (Vec<Arc<Plugin>>, Vec<Problem>) {
    load_bundle_offering(bundle, HostSuites::ALL)
}

fn load_bundle_offering(bundle: &Bundle, suites: HostSuites) -> (Vec<Arc<Plugin>>, Vec<Problem>) {
    let path = &bundle.binary;
    // SAFETY: opening a plugin runs its initialisers; installing a plugin is trusting it, as in
    // every OpenFX host. RTLD_NOW makes unresolved symbols fail here rather than mid-render.
    let library = match unsafe { Library::open(Some(path.as_path()), RTLD_NOW | RTLD_LOCAL) } {
        Ok(library) => library,
        Err(err) => {
            return (Vec::new(), vec![problem(path, None, format!("cannot load: {}", with_sources(&err)))]);
        }
    };
    // SAFETY: the symbol types are the OFX signatures of these mandatory exports.
    let symbols = unsafe {
        (
            library.get::<OfxGetNumberOfPluginsFn>(OFX_GET_NUMBER_OF_PLUGINS),
            library.get::<OfxGetPluginFn>(OFX_GET_PLUGIN),
        )
    };
    let (count_fn, get_fn) = match symbols {
        (Ok(count), Ok(get)) => (*count, *get),
        (Err(err), _) | (_, Err(err)) => {
            let reason = format!("not an OpenFX plugin binary: {}", with_sources(&err));
            return (Vec::new(), vec![problem(path, None, reason)]);
        }
    };
    // SAFETY: optional OFX 1.5 export with this signature, looked up by name.
    if let Ok(set_host) = unsafe { library.get::<OfxSetHostExportFn>("OfxSetHost") } {
        // SAFETY: the host struct lives for the whole process.
        let status = unsafe { set_host(crate::environment::ofx_host(suites)) };
        if status != kOfxStatOK {
            return (
                Vec::new(),
                vec![problem(path, None, format!("OfxSetHost returned {}", status_name(status)))],
            );
        }
    }
    let binary = Arc::new(Binary { _library: library });
    // SAFETY: a mandatory export called with no arguments.
    let count = unsafe { count_fn() };
    if !(0..=10_000).contains(&count) {
        return (Vec::new(), vec![problem(path, None, format!("OfxGetNumberOfPlugins returned {count}"))]);
    }
    let mut plugins = Vec::new();
    let mut problems = Vec::new();
    for index in 0..count {
        match load_plugin(&binary, path, get_fn, index, suites) {
            Ok(plugin) => plugins.push(Arc::new(plugin)),
            Err(p) => problems.push(p),
        }
    }
    (plugins, problems)
}

/// An error and its chain of sources, `: `-separated (the loader's own message is a source).
fn with_sources(err: &dyn std::error::Error) -> String {
    let mut text = err.to_string();
    let mut source = err.source();
    while let Some(inner) = source {
        text.push_str(": ");
        text.push_str(&inner.to_string());
        source = inner.source();
    }
    text
}

/// The plugin struct's fields, checked.
struct Entry {
    identifier: String,
    version: (u32, u32),
    set_host: OfxSetHostFn,
    main: OfxPluginEntryPoint,
}

fn read_entry(path: &Path, get_fn: OfxGetPluginFn, index: i32) -> Result<Entry, Problem> {
    // SAFETY: a mandatory export; `index` is below the count the plugin gave.
    let raw = unsafe { get_fn(index) };
    if raw.is_null() {
        return Err(problem(path, None, format!("OfxGetPlugin({index}) returned null")));
    }
    // SAFETY: non-null pointer to the plugin's static `OfxPlugin`, which it owns for as long as
    // the library is loaded; read by copy.
    let plugin = unsafe { raw.read() };
    let read_text = |ptr: *const std::ffi::c_char| {
        // SAFETY: the struct's strings are NUL-terminated static strings when non-null.
        (!ptr.is_null()).then(|| unsafe { CStr::from_ptr(ptr) }.to_string_lossy().into_owned())
    };
    let identifier =
        read_text(plugin.pluginIdentifier).filter(|id| !id.is_empty() && !id.contains(char::is_whitespace));
    let Some(identifier) = identifier else {
        return Err(problem(path, None, format!("plugin {index} has a missing or malformed identifier")));
    };
    let api = read_text(plugin.pluginApi).unwrap_or_default();
    if api != name(kOfxImageEffectPluginApi) {
        return Err(problem(
            path,
            Some(&identifier),
            format!("unsupported plugin API {api:?} (expected {:?})", name(kOfxImageEffectPluginApi)),
        ));
    }
    if plugin.apiVersion != kOfxImageEffectPluginApiVersion {
        return Err(problem(
            path,
            Some(&identifier),
            format!("unsupported API version {} (expected 1)", plugin.apiVersion),
        ));
    }
    let (Some(set_host), Some(main)) = (plugin.setHost, plugin.mainEntry) else {
        return Err(problem(path, Some(&identifier), "setHost or mainEntry is null"));
    };
    Ok(Entry { identifier, version: (plugin.pluginVersionMajor, plugin.pluginVersionMinor), set_host, main })
}

/// The most host features a failed load lists.
const MAX_LACKING_LISTED: usize = 6;

fn load_plugin(
    binary: &Arc<Binary>,
    path: &Path,
    get_fn: OfxGetPluginFn,
    index: i32,
    suites: HostSuites,
) -> Result<Plugin, Problem> {
    let entry = read_entry(path, get_fn, index)?;
    let (loaded, lacking) = crate::report::lacking_during(|| load_entry(binary, path, &entry, suites));
    loaded.map_err(|mut problem| {
        problem.reason.push_str(&lacking_reason(&lacking));
        problem
    })
}

/// Why a load failed, in host features: what the plugin asked for that this host lacks, or
/// that it asked for nothing this host lacks.
fn lacking_reason(lacking: &[String]) -> String {
    if lacking.is_empty() {
        return "; it asked for no suite or host property this host lacks (so it needs a host capability \
                this host describes as off, or fails on its own)"
            .to_owned();
    }
    let mut listed = lacking[..lacking.len().min(MAX_LACKING_LISTED)].join("; ");
    if lacking.len() > MAX_LACKING_LISTED {
        listed.push_str(&format!("; and {} more", lacking.len() - MAX_LACKING_LISTED));
    }
    format!("; it asked for what this host lacks: {listed}")
}

fn load_entry(
    binary: &Arc<Binary>,
    path: &Path,
    entry: &Entry,
    suites: HostSuites,
) -> Result<Plugin, Problem> {
    let id = entry.identifier.as_str();
    let fail = |action: &CStr, status: OfxStatus, effect: Option<&Effect>| {
        let message =
            effect.and_then(Effect::last_error_message).map(|m| format!(": {m}")).unwrap_or_default();
        problem(path, Some(id), format!("{} returned {}{message}", name(action), status_name(status)))
    };
    // SAFETY: non-null `setHost` of the plugin; the host struct lives for the whole process.
    unsafe { (entry.set_host)(crate::environment::ofx_host(suites)) };
    let status = call(entry.main, kOfxActionLoad, std::ptr::null(), None, None);
    if !succeeded(status) {
        return Err(fail(kOfxActionLoad, status, None));
    }
    // From here on the plugin must be unloaded if we give up on it.
    let unload = || {
        call(entry.main, kOfxActionUnload, std::ptr::null(), None, None);
    };
    let describe = Owned::new(Effect::descriptor(id, &path.to_string_lossy()));
    let status = call(entry.main, kOfxActionDescribe, describe.handle(), None, None);
    if !succeeded(status) {
        unload();
        return Err(fail(kOfxActionDescribe, status, Some(&describe)));
    }
    let supported = describe.props.strings(name(kOfxImageEffectPropSupportedContexts));
    let mut descriptors = Vec::new();
    let mut context_failures = Vec::new();
    for context in Context::ALL {
        if !supported.iter().any(|c| c == name(context.ofx_name())) {
            continue;
        }
        let (status, descriptor) = describe_in_context(entry.main, &describe, context.ofx_name());
        if succeeded(status) {
            descriptors.push((context, descriptor));
        } else {
            let reason = fail(kOfxImageEffectActionDescribeInContext, status, Some(&descriptor)).reason;
            context_failures.push((context.short_name(), reason));
        }
    }
    if descriptors.is_empty() {
        unload();
        let reason = if context_failures.is_empty() {
            format!("supports none of the contexts this host offers (it lists {})", supported.join(", "))
        } else {
            grouped_by_reason(&context_failures)
        };
        return Err(problem(path, Some(id), reason));
    }
    let info = describe_info(entry, path, &describe, &descriptors);
    Ok(Plugin {
        info,
        entry: entry.main,
        descriptors,
        render_lock: Mutex::new(()),
        describe,
        _binary: Arc::clone(binary),
    })
}

/// `(context, reason)` pairs as one text, each reason once with its contexts:
/// `"… returned kOfxStatFailed (general, filter)"`.
fn grouped_by_reason(failures: &[(&str, String)]) -> String {
    let mut reasons: Vec<(&str, Vec<&str>)> = Vec::new();
    for (context, reason) in failures {
        match reasons.iter_mut().find(|(known, _)| known == reason) {
            Some((_, contexts)) => contexts.push(context),
            None => reasons.push((reason, vec![context])),
        }
    }
    let parts: Vec<String> = reasons
        .iter()
        .map(|(reason, contexts)| format!("{reason} (context {})", contexts.join(", ")))
        .collect();
    parts.join("; ")
}

/// Runs describe-in-context for `context` on a fresh descriptor made from `describe`.
pub(crate) fn describe_in_context(
    entry: OfxPluginEntryPoint,
    describe: &Effect,
    context: &CStr,
) -> (OfxStatus, Owned<Effect>) {
    let descriptor = Owned::new(Effect::context_descriptor(describe, context));
    let in_args =
        Owned::new(PropertySet::new("describe-in-context arguments", crate::props::Openness::Closed));
    in_args.define(name(kOfxImageEffectPropContext), crate::effect::strings(&[context]), true, false);
    let status =
        call(entry, kOfxImageEffectActionDescribeInContext, descriptor.handle(), Some(&in_args), None);
    (status, descriptor)
}

fn describe_info(
    entry: &Entry,
    path: &Path,
    describe: &Effect,
    descriptors: &[(Context, Owned<Effect>)],
) -> PluginInfo {
    let props = &describe.props;
    let text = |key: &CStr| props.string(name(key)).unwrap_or_default();
    let mut depths: Vec<BitDepth> = props
        .strings(name(kOfxImageEffectPropSupportedPixelDepths))
        .iter()
        .filter_map(|d| BitDepth::from_ofx_name(d))
        .collect();
    depths.sort();
    depths.dedup();
    let contexts = descriptors.iter().map(|(context, effect)| context_info(*context, effect)).collect();
    PluginInfo {
        identifier: entry.identifier.clone(),
        version: entry.version,
        label: text(kOfxPropLabel),
        description: text(kOfxPropPluginDescription),
        grouping: text(kOfxImageEffectPluginPropGrouping),
        depths,
        view_aware: props.int(name(kFnOfxImageEffectPropViewAware)).unwrap_or(0) != 0,
        temporal: props.int(name(kOfxImageEffectPropTemporalClipAccess)).unwrap_or(0) != 0,
        multi_planar: props.int(name(kFnOfxImageEffectPropMultiPlanar)).unwrap_or(0) != 0,
        multiple_clip_depths: props.int(name(kOfxImageEffectPropSupportsMultipleClipDepths)).unwrap_or(0)
            != 0,
        thread_safety: text(kOfxImageEffectPluginRenderThreadSafety),
        contexts,
        binary: path.to_path_buf(),
    }
}

fn context_info(context: Context, effect: &Effect) -> ContextInfo {
    let clips = lock(&effect.clips)
        .iter()
        .map(|clip| ClipInfo {
            name: clip.name.clone(),
            label: clip.props.string(name(kOfxPropLabel)).unwrap_or_else(|| clip.name.clone()),
            optional: clip.is_optional(),
            is_mask: clip.props.int(name(kOfxImageClipPropIsMask)).unwrap_or(0) != 0,
            components: clip.supported_components(),
        })
        .collect();
    let params = lock(&effect.params.params)
        .iter()
        .map(|param| {
            let props = &param.props;
            ParamInfo {
                name: param.name.clone(),
                param_type: param.param_type.clone(),
                shape: param.shape,
                label: props.string(name(kOfxPropLabel)).unwrap_or_else(|| param.name.clone()),
                hint: props.string(name(kOfxParamPropHint)).unwrap_or_default(),
                default: default_value(props, param.shape),
                min: props.doubles(name(kOfxParamPropMin)),
                max: props.doubles(name(kOfxParamPropMax)),
                choices: props.strings(name(kOfxParamPropChoiceOption)),
                secret: props.int(name(kOfxParamPropSecret)).unwrap_or(0) != 0,
                curves: default_curves(param),
            }
        })
        .collect();
    ContextInfo { context, clips, params }
}

/// The labelled default curves of a parametric parameter (none for other parameters).
fn default_curves(param: &crate::effect::Param) -> Vec<(String, crate::Curve)> {
    if param.param_type != name(kOfxParamTypeParametric) {
        return Vec::new();
    }
    let labels = param.props.strings(name(kOfxParamPropDimensionLabel));
    let curves = lock(&param.curves);
    (0..crate::suites::parametric::dimension(param))
        .map(|i| {
            let label = labels.get(i).filter(|l| !l.is_empty()).cloned().unwrap_or_else(|| i.to_string());
            (label, curves.get(i).cloned().unwrap_or_default())
        })
        .collect()
}
