//! `read`: frames from EXR, PNG/JPEG/PNM or PFM files and frame sequences, through
//! `interaxial-io`.

use std::path::Path;
use std::sync::Arc;

use interaxial_core::{Image, ParamRange, Plane};
use interaxial_io::{ExrFile, Format, StereoReadOptions, read_stereo_frame};

use super::{COLOUR_SPACE_PARAM, IMAGE, PATH, colour_space, file, pattern};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::NodeError;
use crate::frames::{FramePattern, View};
use crate::node::{NodeContext, NodeKind};
use crate::value::{Params, Value};

mod plausibility;

/// The range of `disparity_scale` (a graph-level parameter, not a core one).
pub const DISPARITY_SCALE: ParamRange = ParamRange::new("disparity_scale", 1e-6, 1e6);

/// The declaration of `read`.
pub static DECLARATION: NodeDeclaration = node!(
    "read",
    "Read",
    "Reads a file or a frame sequence. A mono file gives `image`; a stereo EXR (or a `%V`/`%v` \
     pattern naming two files) gives `left` and `right`, plus `disparity_left`/`disparity_right` \
     when the file has Nuke disparity layers; a single-channel file read as a map gives `disparity`.",
    &[],
    &[
        PortDeclaration::required("image", IMAGE, "the picture of a mono file"),
        PortDeclaration::required("left", IMAGE, "the left view of a stereo file or pattern"),
        PortDeclaration::required("right", IMAGE, "the right view of a stereo file or pattern"),
        PortDeclaration::required(
            "disparity_left",
            PortType::Disparity,
            "d_l, from a stereo EXR's disparity layer",
        ),
        PortDeclaration::required(
            "disparity_right",
            PortType::Disparity,
            "d_r, from a stereo EXR's disparity layer",
        ),
        PortDeclaration::required(
            "disparity",
            PortType::Disparity,
            "a single-channel file read as a disparity map",
        ),
        PortDeclaration::required(
            "confidence",
            PortType::Confidence,
            "a single-channel file read as an artifact map",
        ),
        PortDeclaration::required("mask", PortType::Mask, "a single-channel file read as a mask"),
    ],
    &[
        ParamDeclaration::path(
            PATH,
            "file or frame pattern (`####`, `%04d`, `%V` = left/right, `%v` = l/r), relative to the pipeline file",
        ),
        ParamDeclaration::float(
            DISPARITY_SCALE,
            1.0,
            "`disparity` of an 8/16-bit file = value / scale, 0 = unknown (Middlebury convention)",
        ),
        COLOUR_SPACE_PARAM,
    ],
);

/// `read`.
#[derive(Debug)]
pub struct Read;

/// Where a map comes from in an EXR with several channels: the channel named like the port
/// (`disparity`, `confidence`, `mask`), else that layer's `R` (`confidence.R`), else `Y`.
fn exr_map(path: &Path, preferred: &str) -> Result<Plane, NodeError> {
    let file = ExrFile::read(path)?;
    let channels = file.channels();
    let name = match channels {
        [only] => only.name.clone(),
        _ => [preferred, "Y"]
            .iter()
            .find_map(|name| file.find_map(name).map(|info| info.name.clone()))
            .ok_or_else(|| {
                let names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
                NodeError::new(format!(
                    "{}: no channel `{preferred}` (or `Y`) to read as a map; channels: {}",
                    path.display(),
                    names.join(", ")
                ))
            })?,
    };
    Ok(file.map(&name)?)
}

impl Read {
    fn read_image(path: &Path) -> Result<Arc<Image>, NodeError> {
        Ok(Arc::new(interaxial_io::read_image(path)?))
    }

    /// A view of the file `path`, scene-linear (decoded by the node's `colour_space`).
    fn read_view(params: &Params, path: &Path) -> Result<Arc<Image>, NodeError> {
        let space = colour_space(params, Format::of(path)?)?;
        Ok(Arc::new(space.to_linear(interaxial_io::read_image(path)?)))
    }

    /// A single-channel file as a map; `disparity_scale` applies the Middlebury convention
    /// (value / scale, 0 = unknown) to 8/16-bit disparity files.
    fn read_map(path: &Path, port: &str, disparity_scale: Option<f32>) -> Result<Plane, NodeError> {
        match (Format::of(path)?, disparity_scale) {
            (Format::Png | Format::Pnm, Some(scale)) => {
                Ok(interaxial_io::read_middlebury_disparity(path, scale)?)
            }
            (Format::Exr, _) => exr_map(path, port),
            (Format::Pfm, _) => Ok(interaxial_io::read_map(path, port)?),
            _ => {
                let image = Self::read_image(path)?;
                if image.channels() != 1 {
                    return Err(NodeError::new(format!(
                        "{}: a map needs one channel, the file has {}",
                        path.display(),
                        image.channels()
                    )));
                }
                Ok(image.plane(0).clone())
            }
        }
    }

    /// Both views (and the Nuke disparity, when asked for) of a stereo EXR.
    fn read_stereo(context: &mut NodeContext<'_>, path: &Path) -> Result<(), NodeError> {
        let frame = read_stereo_frame(path, &StereoReadOptions::default())?;
        let wants = |port: &str| context.is_demanded(port);
        let wants_disparity = wants("disparity_left") || wants("disparity_right");
        let (left, right) = (wants("left"), wants("right"));
        if wants_disparity {
            let Some(disparity) = frame.disparity else {
                return Err(no_disparity(path, &frame.file));
            };
            context.set_output("disparity_left", Value::Disparity(Arc::new(disparity.d_l)));
            context.set_output("disparity_right", Value::Disparity(Arc::new(disparity.d_r)));
        }
        let space = colour_space(context.params, Format::Exr)?;
        if left {
            context.set_output("left", Value::Image(Arc::new(space.to_linear(frame.left))));
        }
        if right {
            context.set_output("right", Value::Image(Arc::new(space.to_linear(frame.right))));
        }
        Ok(())
    }
}

/// The error of a stereo EXR read for its disparity that has none: names the channels it
/// lacks and the ones it has.
fn no_disparity(path: &Path, file: &ExrFile) -> NodeError {
    let channels: Vec<&str> = file.channels().iter().map(|c| c.name.as_str()).collect();
    NodeError::new(format!(
        "{}: no Nuke disparity layers: channels `disparityL.x` and `disparityR.x` are needed, \
         the file has {}; compute the disparities instead (a `match` node, `interaxial synth --match`)",
        path.display(),
        channels.join(", ")
    ))
}

impl NodeKind for Read {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
    }

    fn uses_frames(&self, params: &Params) -> bool {
        pattern(params).is_ok_and(|pattern| pattern.has_frame())
    }

    fn describe(&self, params: &Params, frame: Option<i64>, base_dir: &Path) -> Option<String> {
        let pattern = pattern(params).ok()?;
        let render = |view| base_dir.join(pattern.render(frame, view)).display().to_string();
        Some(if pattern.has_view() {
            format!("reads {} + {}", render(Some(View::Left)), render(Some(View::Right)))
        } else {
            format!("reads {}", render(None))
        })
    }

    fn check(&self, _connected: &[&str], params: &Params) -> Result<(), String> {
        params.text(PATH).map_err(|err| err.message).and_then(FramePattern::parse).map(|_| ())
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let stereo_files = pattern(context.params)?.has_view();
        let scale = context.params.float(DISPARITY_SCALE.name)?;
        let demanded: Vec<String> = context.demanded.to_vec();
        let stereo_ports = ["left", "right", "disparity_left", "disparity_right"];
        if !stereo_files && demanded.iter().any(|port| stereo_ports.contains(&port.as_str())) {
            let path = file(context, None)?;
            Self::read_stereo(context, &path)?;
        }
        for port in &demanded {
            let value = match (port.as_str(), stereo_files) {
                ("left", true) => {
                    Value::Image(Self::read_view(context.params, &file(context, Some(View::Left))?)?)
                }
                ("right", true) => {
                    Value::Image(Self::read_view(context.params, &file(context, Some(View::Right))?)?)
                }
                (port, false) if stereo_ports.contains(&port) => continue,
                ("image", false) => Value::Image(Self::read_view(context.params, &file(context, None)?)?),
                ("disparity", false) => {
                    Value::Disparity(Arc::new(Self::read_map(&file(context, None)?, port, Some(scale))?))
                }
                ("confidence", false) => {
                    Value::Confidence(Arc::new(Self::read_map(&file(context, None)?, port, None)?))
                }
                ("mask", false) => Value::Mask(Arc::new(Self::read_map(&file(context, None)?, port, None)?)),
                (port, _) => {
                    return Err(NodeError::new(format!(
                        "a `%V`/`%v` pattern gives `left` and `right`, not `{port}` (read it with its own node)"
                    )));
                }
            };
            context.set_output(port, value);
        }
        plausibility::warn_about_disparities(context);
        Ok(())
    }
}
