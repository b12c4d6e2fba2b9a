//! `read` and `write`: files and frame sequences through `interaxial-io`.
//!
//! With a `template`, `write` copies a stereo EXR (a Nuke plate) with its right view replaced
//! by the new view, or with the new view added, so every channel the pipeline did not touch
//! (the left view, Z, disparity, motion, masks) reaches the output bit for bit.
//!
//! A `write` node never writes its final file directly: it writes a complete temporary file
//! beside it, and the runner renames it into place only when every node of the frame
//! succeeded, so a failing frame leaves no output behind.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use interaxial_core::{Image, Plane};
use interaxial_io::{
    ExrFile, ExrWriteOptions, Format, StereoReadOptions, StereoWriteOptions, WriteOptions, read_stereo_frame,
    write_stereo,
};

use crate::declaration::NodeDeclaration;
use crate::error::NodeError;
use crate::frames::{FramePattern, View};
use crate::node::{NodeContext, NodeKind, StagedFile};
use crate::nodes::stages::image;
use crate::registry::{self, WRITE_ADD_VIEW, WRITE_TEMPLATE};
use crate::value::{Params, Value};

fn pattern(params: &Params) -> Result<FramePattern, NodeError> {
    FramePattern::parse(params.text("path")?).map_err(NodeError::new)
}

/// The `template` pattern of a `write` node, when set.
fn template(params: &Params) -> Result<Option<FramePattern>, NodeError> {
    match params.text(WRITE_TEMPLATE)? {
        "" => Ok(None),
        text => FramePattern::parse(text).map(Some).map_err(NodeError::new),
    }
}

fn extension(path: &Path) -> String {
    path.extension().and_then(|ext| ext.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// The file of `view` on `frame`.
fn file(context: &NodeContext<'_>, view: Option<View>) -> Result<PathBuf, NodeError> {
    Ok(context.resolve(&pattern(context.params)?.render(context.frame, view)))
}

/// `read`.
#[derive(Debug)]
pub struct Read;

/// Where a map comes from in an EXR with several channels: the channel named like the port
/// (`disparity`, `confidence`, `mask`), else `Y`.
fn exr_map(path: &Path, preferred: &str) -> Result<Plane, NodeError> {
    let file = ExrFile::read(path)?;
    let channels = file.channels();
    let name = match channels {
        [only] => only.name.clone(),
        _ => [preferred, "Y"]
            .iter()
            .find_map(|name| file.find_by_name(name).map(|info| info.name.clone()))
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
        if left {
            context.set_output("left", Value::Image(Arc::new(frame.left)));
        }
        if right {
            context.set_output("right", Value::Image(Arc::new(frame.right)));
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
        &registry::READ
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
        params.text("path").map_err(|err| err.message).and_then(FramePattern::parse).map(|_| ())
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let stereo_files = pattern(context.params)?.has_view();
        let scale = context.params.float("disparity_scale")?;
        let demanded: Vec<String> = context.demanded.to_vec();
        let stereo_ports = ["left", "right", "disparity_left", "disparity_right"];
        if !stereo_files && demanded.iter().any(|port| stereo_ports.contains(&port.as_str())) {
            let path = file(context, None)?;
            Self::read_stereo(context, &path)?;
        }
        for port in &demanded {
            let value = match (port.as_str(), stereo_files) {
                ("left", true) => Value::Image(Self::read_image(&file(context, Some(View::Left))?)?),
                ("right", true) => Value::Image(Self::read_image(&file(context, Some(View::Right))?)?),
                (port, false) if stereo_ports.contains(&port) => continue,
                ("image", false) => Value::Image(Self::read_image(&file(context, None)?)?),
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
        Ok(())
    }
}

/// `write`.
#[derive(Debug)]
pub struct Write;

/// The temporary name a file is staged under: hidden, beside the target, same extension
/// (so the writer picks the same format), unique per process and frame.
fn staged_name(target: &Path) -> PathBuf {
    let name = target.file_name().and_then(|name| name.to_str()).unwrap_or("output");
    let ext = extension(target);
    target.with_file_name(format!(".{name}.partial-{}.{ext}", std::process::id()))
}

/// Files a killed run left staged for `target` (see [`staged_name`]), from any process: the
/// staged files, and the temporary files they were being written under
/// ([`interaxial_io::atomic_write_target`]).
pub fn staged_leftovers(target: &Path) -> Vec<PathBuf> {
    let (Some(name), Some(folder)) = (target.file_name().and_then(|name| name.to_str()), target.parent())
    else {
        return Vec::new();
    };
    let folder = if folder.as_os_str().is_empty() { Path::new(".") } else { folder };
    let prefix = format!(".{name}.partial-");
    let suffix = format!(".{}", extension(target));
    let is_staged = |file_name: &str| {
        file_name
            .strip_prefix(&prefix)
            .and_then(|rest| rest.strip_suffix(&suffix))
            .is_some_and(|pid| !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit()))
    };
    let Ok(entries) = std::fs::read_dir(folder) else { return Vec::new() };
    entries
        .filter_map(|entry| entry.ok())
        .filter(|entry| {
            let file_name = entry.file_name();
            let Some(file_name) = file_name.to_str() else { return false };
            is_staged(file_name) || interaxial_io::atomic_write_target(file_name).is_some_and(is_staged)
        })
        .map(|entry| folder.join(entry.file_name()))
        .collect()
}

/// The EXR channel a map is written to, by its type.
fn map_channel(value: &Value) -> &'static str {
    match value {
        Value::Disparity(_) => "disparity",
        Value::Mask(_) => "mask",
        _ => "confidence",
    }
}

/// Writes `value` to `staged` (a temporary name for `target`, which errors name).
fn write_value(staged: &Path, target: &Path, value: &Value) -> Result<(), NodeError> {
    let result = match value {
        Value::Image(image) => interaxial_io::write_image(staged, image, &WriteOptions::default()),
        Value::Disparity(plane) | Value::Confidence(plane) | Value::Mask(plane) => {
            match Format::from_extension(target) {
                Some(Format::Png) if !matches!(value, Value::Disparity(_)) => {
                    let image = Image::from_planes(vec![(**plane).clone()])?;
                    interaxial_io::write_image(staged, &image, &WriteOptions::default())
                }
                Some(Format::Exr | Format::Pfm) => interaxial_io::write_maps(
                    staged,
                    &[(map_channel(value), plane)],
                    &ExrWriteOptions::default(),
                ),
                _ => {
                    return Err(NodeError::new(format!(
                        "{}: write {} maps to .exr or .pfm",
                        target.display(),
                        value.port_type()
                    )));
                }
            }
        }
        other => {
            return Err(NodeError::new(format!("{}: cannot write {}", target.display(), other.port_type())));
        }
    };
    result.map_err(|err| name_target(err.to_string(), staged, target))
}

/// Writes a copy of the stereo EXR `template` to `staged` with `view` as its right view, or
/// added as the view `add_view` when that is not empty.
fn write_into_template(
    staged: &Path,
    target: &Path,
    template: &Path,
    view: &Image,
    add_view: &str,
) -> Result<(), NodeError> {
    let frame = read_stereo_frame(template, &StereoReadOptions::default())?;
    let options = ExrWriteOptions::default();
    let written = if add_view.is_empty() {
        frame.write_with_new_view(staged, view, &options)
    } else {
        frame.write_with_added_view(staged, add_view, view, &options)
    };
    written.map_err(|err| name_target(err.to_string(), staged, target))
}

/// The checks of a `write` node with a `template`: only `image` connected, an EXR path.
fn check_template(connected: &[&str], params: &Params) -> Result<(), String> {
    let template = template(params).map_err(|err| err.message)?;
    let add_view = params.text(WRITE_ADD_VIEW).map_err(|err| err.message)?;
    let Some(template) = template else {
        if add_view.is_empty() {
            return Ok(());
        }
        return Err(format!(
            "`{WRITE_ADD_VIEW}` needs `{WRITE_TEMPLATE}`: the stereo EXR to add the view to"
        ));
    };
    if template.has_view() {
        return Err(format!("`{WRITE_TEMPLATE}` names one stereo EXR per frame: `%V`/`%v` is not supported"));
    }
    if add_view.contains('.') {
        return Err(format!("`{WRITE_ADD_VIEW}` = {add_view:?}: a view name has no dot"));
    }
    if !connected.contains(&"image") || connected.iter().any(|port| ["left", "right"].contains(port)) {
        return Err(format!(
            "with `{WRITE_TEMPLATE}`, connect only `image` (the new view): the template gives every other channel"
        ));
    }
    let path = params.text("path").map_err(|err| err.message)?;
    if extension(Path::new(path)) != "exr" {
        return Err(format!("with `{WRITE_TEMPLATE}`, `path` must be an .exr file, not {path:?}"));
    }
    Ok(())
}

fn write_pair(staged: &Path, target: &Path, left: &Image, right: &Image) -> Result<(), NodeError> {
    write_stereo(staged, left, right, None, &StereoWriteOptions::default())
        .map_err(|err| name_target(err.to_string(), staged, target))
}

/// An error about the staged file, naming the file the user asked for instead.
fn name_target(message: String, staged: &Path, target: &Path) -> NodeError {
    NodeError::new(message.replace(&staged.display().to_string(), &target.display().to_string()))
}

impl NodeKind for Write {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::WRITE
    }

    fn writes_files(&self) -> bool {
        true
    }

    fn is_sink(&self) -> bool {
        true
    }

    fn uses_frames(&self, params: &Params) -> bool {
        let template_frames = template(params).is_ok_and(|t| t.is_some_and(|t| t.has_frame()));
        pattern(params).is_ok_and(|pattern| pattern.has_frame()) || template_frames
    }

    fn describe(&self, params: &Params, frame: Option<i64>, base_dir: &Path) -> Option<String> {
        let render = |pattern: FramePattern| base_dir.join(pattern.render(frame, None)).display().to_string();
        let written = format!("writes {}", render(pattern(params).ok()?));
        Some(match template(params).ok()? {
            Some(template) => format!("{written} (a copy of {})", render(template)),
            None => written,
        })
    }

    fn output_files(&self, params: &Params, frame: Option<i64>, base_dir: &Path) -> Vec<PathBuf> {
        pattern(params).map(|pattern| vec![base_dir.join(pattern.render(frame, None))]).unwrap_or_default()
    }

    fn check(&self, connected: &[&str], params: &Params) -> Result<(), String> {
        check_template(connected, params)?;
        let has = |port| connected.contains(&port);
        match (has("image"), has("left"), has("right")) {
            (true, false, false) | (false, true, true) => {}
            (true, _, _) => return Err("connect either `image` or `left` + `right`, not both".into()),
            (false, true, false) => return Err("`left` is connected but `right` is not".into()),
            (false, false, true) => return Err("`right` is connected but `left` is not".into()),
            (false, false, false) => {
                return Err("nothing to write: connect `image` (or `left` + `right`)".into());
            }
        }
        let pattern = params.text("path").map_err(|err| err.message).and_then(FramePattern::parse)?;
        if pattern.has_view() {
            return Err("`%V`/`%v` in a write path is not supported: write one file per view".into());
        }
        Ok(())
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let target = file(context, None)?;
        if let Some(parent) = target.parent().filter(|parent| !parent.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(|err| NodeError::new(format!("{}: {err}", parent.display())))?;
        }
        let staged = staged_name(&target);
        let template = template(context.params)?;
        // A run stopped by SIGINT or SIGTERM removes it (once renamed into place, it is gone).
        interaxial_io::remove_on_termination(&staged);
        let written = match (template, context.input("image")) {
            (Some(template), Some(_)) => {
                let template = context.resolve(&template.render(context.frame, None));
                let add_view = context.params.text(WRITE_ADD_VIEW)?;
                write_into_template(&staged, &target, &template, image(context, "image")?, add_view)
            }
            (None, Some(value)) => write_value(&staged, &target, value),
            (_, None) => {
                let (left, right) = (image(context, "left")?, image(context, "right")?);
                write_pair(&staged, &target, left, right)
            }
        };
        if let Err(err) = written {
            let _ = std::fs::remove_file(&staged);
            interaxial_io::keep_on_termination(&staged);
            return Err(err);
        }
        context.staged.push(StagedFile { staged, target });
        Ok(())
    }
}
