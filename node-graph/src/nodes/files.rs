//! `read` and `write`: files and frame sequences through `interaxial-io`.
//!
//! A `write` node never writes its final file directly: it writes a complete temporary file
//! beside it, and the runner renames it into place only when every node of the frame
//! succeeded, so a failing frame leaves no output behind.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::declaration::{NodeDeclaration, PortType};
use crate::error::NodeError;
use crate::frames::{FramePattern, View};
use crate::node::{NodeContext, NodeKind, StagedFile};
use crate::registry;
use crate::value::{Params, Value};

fn pattern(params: &Params) -> Result<FramePattern, NodeError> {
    FramePattern::parse(params.text("path")?).map_err(NodeError::new)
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

impl Read {
    fn read_image(path: &Path) -> Result<Arc<interaxial_core::Image>, NodeError> {
        match extension(path).as_str() {
            "png" | "jpg" | "jpeg" | "ppm" | "pgm" | "pnm" => Ok(Arc::new(interaxial_io::read_image(path)?)),
            other => Err(NodeError::new(format!(
                "{}: reading `.{other}` files is not supported by this build",
                path.display()
            ))),
        }
    }

    /// A single-channel file as a map; `disparity_scale` applies the Middlebury convention
    /// (value / scale, 0 = unknown) to 8/16-bit disparity files.
    fn read_map(path: &Path, disparity_scale: Option<f32>) -> Result<interaxial_core::Plane, NodeError> {
        match (extension(path).as_str(), disparity_scale) {
            ("png" | "pgm", Some(scale)) => Ok(interaxial_io::read_middlebury_disparity(path, scale)?),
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
        for port in &demanded {
            let value = match (port.as_str(), stereo_files) {
                ("left", true) => Value::Image(Self::read_image(&file(context, Some(View::Left))?)?),
                ("right", true) => Value::Image(Self::read_image(&file(context, Some(View::Right))?)?),
                ("image", false) => Value::Image(Self::read_image(&file(context, None)?)?),
                ("disparity", false) => {
                    Value::Disparity(Arc::new(Self::read_map(&file(context, None)?, Some(scale))?))
                }
                ("confidence", false) => {
                    Value::Confidence(Arc::new(Self::read_map(&file(context, None)?, None)?))
                }
                ("mask", false) => Value::Mask(Arc::new(Self::read_map(&file(context, None)?, None)?)),
                (port, _) => {
                    let path = file(context, None)?;
                    return Err(NodeError::new(format!(
                        "{}: has no `{port}` (a {} gives {})",
                        path.display(),
                        if stereo_files { "`%V`/`%v` pattern" } else { "mono file" },
                        if stereo_files {
                            "`left` and `right`"
                        } else {
                            "`image`, `disparity`, `confidence` or `mask`"
                        }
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

fn write_value(path: &Path, value: &Value) -> Result<(), NodeError> {
    let _ = value;
    Err(NodeError::new(format!(
        "{}: writing `.{}` files is not supported by this build",
        path.display(),
        extension(path)
    )))
}

impl NodeKind for Write {
    fn declaration(&self) -> &NodeDeclaration {
        &registry::WRITE
    }

    fn is_sink(&self) -> bool {
        true
    }

    fn uses_frames(&self, params: &Params) -> bool {
        pattern(params).is_ok_and(|pattern| pattern.has_frame())
    }

    fn describe(&self, params: &Params, frame: Option<i64>, base_dir: &Path) -> Option<String> {
        let pattern = pattern(params).ok()?;
        Some(format!("writes {}", base_dir.join(pattern.render(frame, None)).display()))
    }

    fn check(&self, connected: &[&str], params: &Params) -> Result<(), String> {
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
        let _ = PortType::Raster;
        Ok(())
    }

    fn run(&self, context: &mut NodeContext<'_>) -> Result<(), NodeError> {
        let target = file(context, None)?;
        if let Some(parent) = target.parent().filter(|parent| !parent.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent)
                .map_err(|err| NodeError::new(format!("{}: {err}", parent.display())))?;
        }
        let staged = staged_name(&target);
        let value = context.required("image")?.clone();
        if let Err(err) = write_value(&staged, &value) {
            let _ = std::fs::remove_file(&staged);
            return Err(err);
        }
        context.staged.push(StagedFile { staged, target });
        Ok(())
    }
}
