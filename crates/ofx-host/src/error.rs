//! The host's error type: every variant names the plugin (or binary), and for failed actions
//! the action and the status the plugin returned.

use std::path::PathBuf;

use interaxial_ofx_abi::{OfxStatus, status_name};

/// Why a plugin could not be loaded, instantiated or rendered.
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// The binary could not be opened or lacks the OFX entry points.
    #[error("{path}: {reason}")]
    Binary {
        /// The `.ofx` file.
        path: PathBuf,
        /// What went wrong (the dynamic loader's message for unresolved symbols).
        reason: String,
    },
    /// A plugin action returned a failure status.
    #[error("plugin {plugin}: {action} returned {}{}", status_name(*status), message.as_ref().map(|m| format!(": {m}")).unwrap_or_default())]
    Action {
        /// The plugin identifier.
        plugin: String,
        /// The action (`OfxActionDescribe`, `OfxImageEffectActionRender`…).
        action: String,
        /// The status it returned.
        status: OfxStatus,
        /// The last error message the plugin posted, if any.
        message: Option<String>,
    },
    /// The plugin described something this host cannot use, or broke a rule of the API.
    #[error("plugin {plugin}: {reason}")]
    Plugin {
        /// The plugin identifier.
        plugin: String,
        /// What is wrong.
        reason: String,
    },
    /// A parameter value given by the user does not fit the plugin's parameter.
    #[error("plugin {plugin}: parameter {param}: {reason}")]
    Param {
        /// The plugin identifier.
        plugin: String,
        /// The parameter name.
        param: String,
        /// What is wrong.
        reason: String,
    },
    /// A clip's input is missing or does not fit.
    #[error("plugin {plugin}: clip {clip}: {reason}")]
    Clip {
        /// The plugin identifier.
        plugin: String,
        /// The clip name.
        clip: String,
        /// What is wrong.
        reason: String,
    },
    /// No scanned plugin has this identifier.
    #[error("no OpenFX plugin {identifier} found (searched {})", searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    NotFound {
        /// The identifier asked for.
        identifier: String,
        /// The folders searched.
        searched: Vec<PathBuf>,
    },
}

/// `Result` with [`HostError`].
pub type Result<T, E = HostError> = std::result::Result<T, E>;
