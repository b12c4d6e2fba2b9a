//! A minimal OpenFX image-effect host: finds `.ofx` bundles, loads them with immediate symbol
//! binding, and runs their effects on the project's planar `f32` images.
//!
//! - [`discovery`]: `OFX_PLUGIN_PATH` then `/usr/OFX/Plugins`, bundle layout, `@` folders skipped.
//! - [`scan`] / [`Plugin`]: load, describe and describe-in-context; failures are [`Problem`]s.
//! - [`Instance`]: parameters, depth and component negotiation, isIdentity and render per view.
//! - `planes`: multi-planar plugins (the planes present on each clip, get-clip-components).
//! - The host suites (property, image effect, parameter, memory, multithread, message v1/v2,
//!   progress v1/v2, timeline, Nuke plane suite v1/v2, Vegas stereoscopic) live in `suites`;
//!   the C-variadic entries of the parameter and message suites in a small C shim (`csrc/`).
//!
//! `unsafe` appears only where the host calls into a plugin or a plugin calls back, each block
//! with its `// SAFETY:` reasoning; no panic crosses into a plugin (every callback catches them).
//! The feature `testing` adds the C test plugins and an action-by-action driver (module `testing`).
//!
//! Scanning a folder with no bundles finds nothing, and nothing wrong:
//!
//! ```
//! let folder = tempfile::tempdir()?;
//! let scan = interaxial_ofx_host::scan(&[folder.path().to_path_buf()]);
//! assert!(scan.plugins.is_empty() && scan.problems.is_empty());
//! assert!(scan.find("org.example.blur").is_err());
//! # Ok::<(), std::io::Error>(())
//! ```

pub mod discovery;
mod effect;
mod environment;
mod error;
mod handles;
mod instance;
pub mod node;
pub mod pixels;
mod planes;
mod plugin;
mod props;
mod regions;
mod report;
mod suites;
#[cfg(feature = "testing")]
pub mod testing;
pub mod time;
mod variadic;

pub use effect::{ParamValue, ValueShape, value_shape};
pub use environment::{HOST_NAME, HostSuites};
pub use error::{HostError, Result};
pub use instance::{DEFAULT_FRAME_RATE, Instance, MAX_FRAME_RATE, RenderRequest, STEREO_VIEW_NAMES};
pub use plugin::{
    ClipInfo, Context, ContextInfo, ParamInfo, Plugin, PluginInfo, Problem, Scan, load_bundle, scan,
    scan_offering,
};
pub use report::{Diagnostics, take_diagnostics, take_diagnostics_by_kind};
pub use suites::parametric::Curve;

/// Scans the default search path (`OFX_PLUGIN_PATH`, then `/usr/OFX/Plugins`).
pub fn scan_default() -> Scan {
    scan(&discovery::default_search_roots())
}
