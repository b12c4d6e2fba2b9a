//! For tests (feature `testing`): the C test plugins, and a driver that runs a plugin action by
//! action through this same host.
//!
//! The plugins of `tests/plugins` are the project's own fixtures: an invert filter, a plugin
//! using every parameter type, a view-aware plugin, one with an unresolved symbol, one whose
//! describe fails, and one that misuses the API. [`build_plugin`] compiles one into a bundle
//! with the C compiler the `cc` crate finds.
//!
//! The driver is what [`Instance::render`] does, in pieces a test can vary: any action with
//! any arguments ([`call_action`], also on a descriptor, a null handle or a null action),
//! clips fed at a chosen depth and row order ([`Instance::feed`]), the output buffer as the
//! plugin left it ([`Instance::output`]), parameter values past their declared range, clips
//! taken away, and the status of `OfxActionDestroyInstance`.

use std::ffi::CStr;
use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::process::Command;

use interaxial_core::Image;
use interaxial_ofx_abi::{OfxStatus, kOfxActionDestroyInstance, kOfxPropInstanceData};

use crate::discovery::ARCH_DIR;
use crate::effect::{ClipFeed, ParamValue, lock, name};
use crate::handles::Owned;
use crate::instance::Instance;
use crate::pixels::{PixelFormat, deinterleave};
use crate::plugin::{Context, Plugin, call_raw, describe_in_context};
use crate::props::Openness;
pub use crate::props::{PropValues, PropertySet};

/// The folder holding the test plugins' C sources.
pub fn plugin_sources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("plugins")
}

/// Compiles `tests/plugins/<source>.c` (with `-D` `defines`) into
/// `<out_dir>/<bundle>.ofx.bundle/Contents/<arch>/<bundle>.ofx` and returns the bundle folder.
/// The library is linked without `-z defs`, so unresolved symbols stay for the loader to find.
pub fn build_plugin(source: &str, bundle: &str, defines: &[&str], out_dir: &Path) -> Result<PathBuf, String> {
    let target = env!("INTERAXIAL_OFX_HOST_TARGET");
    let compiler = cc::Build::new()
        .target(target)
        .host(target)
        .opt_level(1)
        .cargo_metadata(false)
        .cargo_warnings(false)
        .try_get_compiler()
        .map_err(|err| format!("no C compiler: {err}"))?;
    let bundle_dir = out_dir.join(format!("{bundle}.ofx.bundle"));
    let arch_dir = bundle_dir.join("Contents").join(ARCH_DIR);
    std::fs::create_dir_all(&arch_dir).map_err(|err| format!("{}: {err}", arch_dir.display()))?;
    let binary = arch_dir.join(format!("{bundle}.ofx"));
    let source_path = plugin_sources().join(format!("{source}.c"));
    let mut command: Command = compiler.to_command();
    command.args(["-shared", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror"]);
    command.args(defines.iter().map(|d| format!("-D{d}")));
    command.arg("-o").arg(&binary).arg(&source_path);
    let output = command.output().map_err(|err| format!("cannot run the C compiler: {err}"))?;
    if !output.status.success() {
        return Err(format!(
            "{} failed to build:\n{}",
            source_path.display(),
            String::from_utf8_lossy(&output.stderr)
        ));
    }
    Ok(bundle_dir)
}

/// Action arguments: an open property set registered as a handle, so a plugin can read and
/// write it.
#[derive(Debug)]
pub struct Args(Owned<PropertySet>);

impl Args {
    /// An empty set.
    pub fn new() -> Self {
        Self(Owned::new(PropertySet::new("test action arguments", Openness::Open)))
    }

    /// The set with property `key` holding `values`.
    pub fn with(self, key: &CStr, values: PropValues) -> Self {
        self.0.set_all(name(key), values);
        self
    }
}

impl Default for Args {
    fn default() -> Self {
        Self::new()
    }
}

impl Deref for Args {
    type Target = PropertySet;
    fn deref(&self) -> &PropertySet {
        &self.0
    }
}

/// The handle an action is called on.
#[derive(Debug, Clone, Copy)]
pub enum Target<'a> {
    /// An instance.
    Instance(&'a Instance),
    /// The plugin's descriptor of a context.
    Descriptor(Context),
    /// A null handle.
    Null,
}

/// Runs `action` (`None`: a null action pointer) on `target` of `plugin`; the status as is.
pub fn call_action(
    plugin: &Plugin,
    target: Target<'_>,
    action: Option<&CStr>,
    in_args: Option<&Args>,
    out_args: Option<&Args>,
) -> OfxStatus {
    let handle: *mut std::ffi::c_void = match target {
        Target::Instance(instance) => instance.effect.handle(),
        Target::Descriptor(context) => plugin
            .descriptors
            .iter()
            .find(|(described, _)| *described == context)
            .map_or(std::ptr::null_mut(), |(_, effect)| effect.handle()),
        Target::Null => std::ptr::null_mut(),
    };
    let action = action.map_or(std::ptr::null(), CStr::as_ptr);
    call_raw(plugin.entry, action, handle.cast_const(), in_args.map(|a| &a.0), out_args.map(|a| &a.0))
}

/// Images the host handed out and the plugin did not release yet.
pub fn live_images() -> usize {
    crate::suites::image_effect::live_images()
}

impl Plugin {
    /// The properties the plugin set in describe.
    pub fn describe_props(&self) -> &PropertySet {
        &self.describe.props
    }

    /// Messages `(type, text)` the plugin posted on its descriptor of `context`.
    pub fn descriptor_messages(&self, context: Context) -> Vec<(String, String)> {
        let descriptor = self.descriptors.iter().find(|(described, _)| *described == context);
        descriptor.map(|(_, effect)| lock(&effect.messages).clone()).unwrap_or_default()
    }

    /// Describes the plugin afresh in `context` (any context name): the status and the clips the
    /// plugin defined, in order.
    pub fn describe_in_context(&self, context: &CStr) -> (OfxStatus, Vec<String>) {
        let (status, descriptor) = describe_in_context(self.entry, &self.describe, context);
        let clips = lock(&descriptor.clips).iter().map(|clip| clip.name.clone()).collect();
        (status, clips)
    }

    /// Describes the plugin afresh in `context`: the status and the messages `(type, text)` the
    /// plugin posted meanwhile (a host shows them to its users).
    pub fn describe_in_context_messages(&self, context: &CStr) -> (OfxStatus, Vec<(String, String)>) {
        let (status, descriptor) = describe_in_context(self.entry, &self.describe, context);
        let messages = lock(&descriptor.messages).clone();
        (status, messages)
    }
}

impl Instance {
    /// Runs `action` on this instance; the status as is.
    pub fn call_action(&self, action: &CStr, in_args: Option<&Args>, out_args: Option<&Args>) -> OfxStatus {
        call_action(self.plugin(), Target::Instance(self), Some(action), in_args, out_args)
    }

    /// Connects input `clip` at frame `time` with one view (mono) or two (left, right; the
    /// instance then has two views), served as `format`, top row first in memory when
    /// `top_down` (a negative row stride). False when there is no such clip.
    pub fn feed(&self, clip: &str, time: f64, views: &[Image], format: PixelFormat, top_down: bool) -> bool {
        let Some(first) = views.first() else { return false };
        let (width, height) = first.size();
        self.set_project(width, height, views.len());
        self.install(clip, time, ClipFeed::input(time, format, views, top_down, Vec::new()))
    }

    /// Connects the Output clip at frame `time` with a zeroed `width × height` buffer per view.
    pub fn feed_output(&self, time: f64, size: (usize, usize), format: PixelFormat, top_down: bool) -> bool {
        let output = name(interaxial_ofx_abi::kOfxImageEffectOutputClipName);
        self.install(output, time, ClipFeed { top_down, ..ClipFeed::output(time, format, size) })
    }

    /// Makes `view` the one being rendered: `clipGetImage` serves it, and the Output buffers
    /// start afresh.
    pub fn set_render_view(&self, view: usize) {
        self.select_view(view);
    }

    fn install(&self, clip: &str, time: f64, feed: ClipFeed) -> bool {
        let format = feed.format;
        let installed = self.effect.with_clip(clip, |found| {
            found.set_connected(true, time);
            found.set_format(format, format);
            *lock(&found.feed) = Some(feed);
        });
        installed.is_some()
    }

    /// The Output buffer of `view` as the plugin left it, as an image; `None` when the plugin
    /// never fetched it.
    pub fn output(&self, view: usize) -> Option<Image> {
        let output = name(interaxial_ofx_abi::kOfxImageEffectOutputClipName);
        let read = self.effect.with_clip(output, |clip| {
            let feed = lock(&clip.feed);
            let feed = feed.as_ref()?;
            deinterleave(feed.buffers.get(&view)?, feed.layout()).ok()
        });
        read.flatten()
    }

    /// Sets a parameter without checking its shape or declared range, and without telling the
    /// plugin: what a careless host might do. False when there is no such parameter.
    pub fn set_param_unchecked(&self, param_name: &str, value: ParamValue) -> bool {
        let params = lock(&self.effect.params.params);
        let found = params.iter().find(|param| param.name == param_name);
        found.map(|param| *lock(&param.value) = value).is_some()
    }

    /// Removes clip `clip` from the instance, as a host that built it without that clip.
    pub fn remove_clip(&self, clip: &str) {
        lock(&self.effect.clips).retain(|known| known.name != clip);
    }

    /// Clears the messages the plugin posted on this instance.
    pub fn clear_messages(&self) {
        lock(&self.effect.messages).clear();
    }

    /// Runs `OfxActionDestroyInstance`; its status, and the instance-data pointer the plugin
    /// left (0 when it freed its data).
    pub fn destroy(self) -> (OfxStatus, usize) {
        let status = self.call_action(kOfxActionDestroyInstance, None, None);
        self.destroyed.store(true, std::sync::atomic::Ordering::SeqCst);
        let data = match self.effect.props.get_all(name(kOfxPropInstanceData)) {
            Some(PropValues::Pointer(values)) => values.first().copied().unwrap_or(0),
            _ => 0,
        };
        (status, data)
    }
}
