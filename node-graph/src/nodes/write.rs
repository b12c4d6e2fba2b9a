//! `write`: an image or map to a file, through `interaxial-io`.
//!
//! With a `template`, `write` copies a stereo EXR (a Nuke plate) with its right view replaced
//! by the new view, or with the new view added. Given the new view's backward maps and
//! visibility mask (`maps`, `mask`), the right view's other channels (alpha, Z, masks, motion)
//! and the disparity layers are re-synthesized for the new view; every other channel (the
//! left view's, those of no view, those named in `keep`) reaches the output bit for bit.
//!
//! A `write` node never writes its final file directly: it writes a complete temporary file
//! beside it, and the runner renames it into place only when every node of the frame
//! succeeded, so a failing frame leaves no output behind.

use std::path::{Path, PathBuf};

use interaxial_core::Image;
use interaxial_io::{
    ColourSpace, ExrWriteOptions, Format, Resynthesis, StereoReadOptions, StereoWriteOptions, WriteOptions,
    read_stereo_frame, write_stereo,
};

use super::{COLOUR_SPACE_PARAM, IMAGE, PATH, colour_space, extension, file, image, maps, pattern, plane};
use crate::declaration::{NodeDeclaration, ParamDeclaration, PortDeclaration, PortType};
use crate::error::{BoxedError, NodeError};
use crate::frames::FramePattern;
use crate::node::{NodeContext, NodeKind, StagedFile};
use crate::value::{Params, Value};

/// `template`: the stereo EXR the new view is written into.
pub const TEMPLATE: &str = "template";
/// `add_view`: the name of an added view, instead of replacing the right one.
pub const ADD_VIEW: &str = "add_view";
/// `keep`: channels of the template kept as they are instead of re-synthesized.
pub const KEEP: &str = "keep";

/// The declaration of `write`.
pub static DECLARATION: NodeDeclaration = node!(
    "write",
    "Write",
    "Writes `image` (a view or any map) to an EXR, PNG or PFM file chosen by extension, or \
     `left` + `right` to a stereo EXR. With `template`, writes a copy of that stereo EXR whose \
     right view is `image` (or which gains `image` as view `add_view`). With `maps` and `mask`, \
     the right view's alpha, depth, masks and motion vectors and the disparity layers are \
     re-synthesized for the new view; every other channel, part and attribute is kept bit for \
     bit. The file appears only once it is complete.",
    &[
        PortDeclaration::optional(
            "image",
            PortType::Raster,
            "the view or map to write (with `template`: the new view)",
        ),
        PortDeclaration::optional("left", IMAGE, "left view of a stereo EXR"),
        PortDeclaration::optional("right", IMAGE, "right view of a stereo EXR"),
        PortDeclaration::optional(
            "maps",
            PortType::BackwardMaps,
            "with `template`: the new view's backward maps, to re-synthesize the right view's alpha, \
             depth, masks, motion and the disparity layers (with `mask`)",
        ),
        PortDeclaration::optional("mask", PortType::Mask, "with `maps`: the new view's visibility mask"),
    ],
    &[],
    &[
        ParamDeclaration::path(
            PATH,
            "output file or frame pattern (`####`, `%04d`), relative to the pipeline file",
        ),
        ParamDeclaration::optional_path(
            TEMPLATE,
            "stereo EXR (or frame pattern) copied into the output with its right view replaced by \
             `image`; every untouched channel is kept (empty: no template)",
        ),
        ParamDeclaration::text(
            ADD_VIEW,
            "",
            "with `template`: add `image` as a view of this name and keep the right view (empty: replace the right view)",
        ),
        ParamDeclaration::text(
            KEEP,
            "",
            "with `template` and `maps`: comma-separated channels (`Z`), base names (`forward.u`) or \
             layers (`disparityL`) kept bit for bit instead of re-synthesized",
        ),
        COLOUR_SPACE_PARAM,
    ],
);

/// The `template` pattern of a `write` node, when set.
fn template(params: &Params) -> Result<Option<FramePattern>, NodeError> {
    match params.text(TEMPLATE)? {
        "" => Ok(None),
        text => FramePattern::parse(text).map(Some).map_err(NodeError::new),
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

/// The EXR channel a map is written to, by its type: the artifact map in a `confidence`
/// layer (which Nuke lists as a layer, not under "other").
fn map_channel(value: &Value) -> &'static str {
    match value {
        Value::Disparity(_) => "disparity",
        Value::Mask(_) => "mask",
        _ => "confidence.R",
    }
}

/// Writes `value` to `staged` (a temporary name for `target`, which errors name); an image is
/// encoded in `space` first.
fn write_value(staged: &Path, target: &Path, value: &Value, space: ColourSpace) -> Result<(), NodeError> {
    let result = match value {
        Value::Image(image) => {
            interaxial_io::write_image(staged, &space.from_linear(image), &WriteOptions::default())
        }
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
    result.map_err(|err| name_target(err, staged, target))
}

/// What a template is written with: the new view, the view name to add it as (empty:
/// replace the right view), and the maps and mask to re-synthesize the other channels with.
struct TemplateWrite<'a> {
    view: &'a Image,
    add_view: &'a str,
    resynthesis: Option<Resynthesis<'a>>,
}

/// Writes a copy of the stereo EXR `template` to `staged` with `view` as its right view, or
/// added as the view `add_view` when that is not empty.
fn write_into_template(
    staged: &Path,
    target: &Path,
    template: &Path,
    write: &TemplateWrite<'_>,
) -> Result<(), NodeError> {
    let frame = read_stereo_frame(template, &StereoReadOptions::default())?;
    let options = ExrWriteOptions::default();
    let TemplateWrite { view, add_view, resynthesis } = write;
    let written = if add_view.is_empty() {
        frame.write_with_new_view(staged, view, resynthesis.as_ref(), &options)
    } else {
        frame.write_with_added_view(staged, add_view, view, &options)
    };
    written.map_err(|err| name_target(err, staged, target))
}

/// The checks of a `write` node with a `template`: only `image` connected, an EXR path.
fn check_template(connected: &[&str], params: &Params) -> Result<(), String> {
    let template = template(params).map_err(|err| err.message)?;
    let add_view = params.text(ADD_VIEW).map_err(|err| err.message)?;
    let Some(template) = template else {
        if connected.iter().any(|port| ["maps", "mask"].contains(port)) {
            return Err(format!("`maps` and `mask` re-synthesize the channels of a `{TEMPLATE}`: set one"));
        }
        if add_view.is_empty() {
            return Ok(());
        }
        return Err(format!("`{ADD_VIEW}` needs `{TEMPLATE}`: the stereo EXR to add the view to"));
    };
    if template.has_view() {
        return Err(format!("`{TEMPLATE}` names one stereo EXR per frame: `%V`/`%v` is not supported"));
    }
    if add_view.contains('.') {
        return Err(format!("`{ADD_VIEW}` = {add_view:?}: a view name has no dot"));
    }
    if connected.contains(&"maps") != connected.contains(&"mask") {
        return Err("connect both `maps` and `mask` (the new view's backward maps and visibility)".into());
    }
    if !connected.contains(&"image") || connected.iter().any(|port| ["left", "right"].contains(port)) {
        return Err(format!(
            "with `{TEMPLATE}`, connect only `image` (the new view): the template gives every other channel"
        ));
    }
    let path = params.text(PATH).map_err(|err| err.message)?;
    if extension(Path::new(path)) != "exr" {
        return Err(format!("with `{TEMPLATE}`, `path` must be an .exr file, not {path:?}"));
    }
    Ok(())
}

fn write_pair(staged: &Path, target: &Path, left: &Image, right: &Image) -> Result<(), NodeError> {
    write_stereo(staged, left, right, None, &StereoWriteOptions::default())
        .map_err(|err| name_target(err, staged, target))
}

/// An error about the staged file, naming the file the user asked for instead (the error
/// itself, naming the staged file, stays its source).
fn name_target(err: impl Into<BoxedError>, staged: &Path, target: &Path) -> NodeError {
    let err = err.into();
    let message = err.to_string().replace(&staged.display().to_string(), &target.display().to_string());
    NodeError::with_source(message, err)
}

impl NodeKind for Write {
    fn declaration(&self) -> &NodeDeclaration {
        &DECLARATION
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
        let pattern = params.text(PATH).map_err(|err| err.message).and_then(FramePattern::parse)?;
        if pattern.has_view() {
            return Err("`%V`/`%v` in a write path is not supported: write one file per view".into());
        }
        Ok(())
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let target = file(context, None)?;
        if let Some(parent) = target.parent().filter(|parent| !parent.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|err| folder_error(parent, err))?;
        }
        let staged = staged_name(&target);
        let template = template(context.params)?;
        // An unknown extension is refused by the writer.
        let space = colour_space(context.params, Format::from_extension(&target).unwrap_or(Format::Exr))?;
        // A run stopped by SIGINT or SIGTERM removes it (once renamed into place, it is gone).
        interaxial_io::remove_on_termination(&staged);
        let written = match (template, context.input("image")) {
            (Some(template), Some(_)) => {
                let template = context.resolve(&template.render(context.frame, None));
                let keep: Vec<String> = context
                    .params
                    .text(KEEP)?
                    .split(',')
                    .map(str::trim)
                    .filter(|name| !name.is_empty())
                    .map(str::to_owned)
                    .collect();
                let resynthesis = match (context.input("maps"), context.input("mask")) {
                    (Some(_), Some(_)) => Some(Resynthesis {
                        maps: maps(context, "maps")?,
                        mask: plane(context, "mask")?,
                        keep: &keep,
                    }),
                    _ => None,
                };
                let view = space.from_linear(image(context, "image")?);
                let write =
                    TemplateWrite { view: &view, add_view: context.params.text(ADD_VIEW)?, resynthesis };
                write_into_template(&staged, &target, &template, &write)
            }
            (None, Some(value)) => write_value(&staged, &target, value, space),
            (_, None) => {
                let (left, right) = (image(context, "left")?, image(context, "right")?);
                write_pair(&staged, &target, &space.from_linear(left), &space.from_linear(right))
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

/// Why the output folder `folder` could not be made: names the file standing in its way.
fn folder_error(folder: &Path, err: std::io::Error) -> NodeError {
    let blocking = folder.ancestors().find(|ancestor| ancestor.is_file());
    let message = match blocking {
        Some(file) => format!(
            "{}: cannot make the output folder: {} is a file, not a folder ({err})",
            folder.display(),
            file.display()
        ),
        None => format!("{}: cannot make the output folder: {err}", folder.display()),
    };
    NodeError::with_source(message, err)
}
