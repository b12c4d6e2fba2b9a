//! Multi-planar plugins (the Nuke extension, `uk.co.thefoundry.OfxImageEffectPropMultiPlanar`):
//! each clip lists the planes present on it (`…ClipPropPlanesPresent`: the colour plane, plus
//! the planes attached to an input), a multi-planar plugin says which planes it needs and makes
//! (`…ActionGetClipComponents`) and is told the planes to render (`OfxImageEffectPropRenderPlanes`).
//! This host renders the colour plane; other planes travel only into a plugin (fetched through
//! the plane suite), and a plugin's pass-through of planes it does not render has nothing to
//! pass on, since the graph carries the colour plane between nodes.

use interaxial_ofx_abi::*;

use crate::effect::{Clip, lock, name, strings};
use crate::error::Result;
use crate::handles::Owned;
use crate::instance::Instance;
use crate::props::{Openness, PropValues, PropertySet};

/// The planes present on `clip`: the colour plane, then its attached planes.
pub(crate) fn planes_present(clip: &Clip) -> Vec<String> {
    let mut present = vec![name(kFnOfxImagePlaneColour).to_owned()];
    present.extend(lock(&clip.planes).iter().map(|(plane, _)| plane.clone()));
    present
}

/// Writes [`planes_present`] into the clip's `…ClipPropPlanesPresent` property.
pub(crate) fn publish_planes_present(clip: &Clip) {
    let present = planes_present(clip);
    let present: Vec<&str> = present.iter().map(String::as_str).collect();
    clip.props.set_all(name(kFnOfxImageEffectPropComponentsPresent), PropValues::strings(&present));
}

/// The out-argument naming the planes of `clip` in the get-clip-components action.
fn needed_key(clip: &str) -> String {
    format!("{}{clip}", name(kFnOfxImageEffectActionGetClipComponentsPropString))
}

impl Instance {
    /// Whether the plugin declared itself multi-planar (it may only when the host is).
    pub(crate) fn is_multi_planar(&self) -> bool {
        self.plugin.info.multi_planar
    }

    /// Asks a multi-planar plugin which planes it needs and makes, and checks this host can
    /// serve them: every plane it needs on a connected input must be present there, and its
    /// output must make the colour plane (the one this host renders). Other plugins: nothing.
    pub(crate) fn check_clip_components(&self, time: f64, view: usize, view_count: usize) -> Result<()> {
        if !self.is_multi_planar() {
            return Ok(());
        }
        let args = self.frame_args("get-clip-components arguments", time, view, view_count);
        let out = Owned::new(PropertySet::new("get-clip-components results", Openness::Open));
        let clips: Vec<(String, Vec<String>, bool)> = lock(&self.effect.clips)
            .iter()
            .map(|clip| {
                let connected = clip.props.int(name(kOfxImageClipPropConnected)).unwrap_or(0) != 0;
                (clip.name.clone(), planes_present(clip), connected)
            })
            .collect();
        for (clip, _, _) in &clips {
            out.set_all(&needed_key(clip), PropValues::String(Vec::new()));
        }
        out.set_all(name(kFnOfxImageEffectPropPassThroughClip), PropValues::strings(&[""]));
        out.set_all(name(kFnOfxImageEffectPropPassThroughTime), PropValues::Double(vec![time]));
        out.set_all(name(kFnOfxImageEffectPropPassThroughView), PropValues::Int(vec![view as i32]));
        self.action(kFnOfxImageEffectActionGetClipComponents, Some(&args), Some(&out), true)?;
        let output = name(kOfxImageEffectOutputClipName);
        let colour = name(kFnOfxImagePlaneColour);
        for (clip, present, connected) in clips {
            let needed = out.strings(&needed_key(&clip));
            if clip == output {
                if !needed.is_empty() && !needed.iter().any(|p| p == colour) {
                    let reason = format!(
                        "the plugin makes only the planes {} on its output; this host renders the colour plane",
                        needed.join(", ")
                    );
                    return Err(self.clip_error(&clip, reason));
                }
            } else if let Some(missing) = needed.iter().find(|p| connected && !present.contains(p)) {
                let reason = format!(
                    "the plugin needs plane {missing}, which the input lacks (present: {})",
                    present.join(", ")
                );
                return Err(self.clip_error(&clip, reason));
            }
        }
        Ok(())
    }
}

/// Defines the planes to render in render arguments: the colour plane.
pub(crate) fn define_render_planes(args: &PropertySet) {
    args.define(name(kOfxImageEffectPropRenderPlanes), strings(&[kFnOfxImagePlaneColour]), true, false);
}
