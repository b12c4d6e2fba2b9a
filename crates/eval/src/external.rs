//! Disparity maps made by another tool, scored through the same synthesis.
//!
//! Layout: one folder per scene and pair, named after the views' stems,
//!
//! ```text
//! <folder>/<Scene>/<left>_<right>/left.pfm    the left view's map:  x_right = x_left − d
//! <folder>/<Scene>/<left>_<right>/right.pfm   the right view's map: x_left = x_right + d
//! <folder>/<Scene>/<left>_<right>/match_ms.txt   optional: the tool's time for the pair, ms
//! ```
//!
//! e.g. `Art/view1_view5/left.pfm` (Cones: `Cones/im2_im6/left.pfm`). Disparities are in
//! pixels of the views' own resolution, the Middlebury sign convention (positive for a
//! parallel rig). Each map is the first file found of:
//!
//! - `left.pfm`: one-channel (`Pf`) PFM, as is; a non-finite value is unknown.
//! - `left.exr`: the only channel of a one-channel EXR, else its `Y` channel, as is; NaN or
//!   infinite is unknown.
//! - `left.png`: 8- or 16-bit grey in the scene's own convention, `d = value / divisor`
//!   (the divisor of `scenes.tsv`), 0 = unknown.
//!
//! Unknown pixels are filled along the scanline, as the ground truth's are.

use std::path::{Path, PathBuf};

use interaxial_core::Plane;
use interaxial_io::{ExrFile, check_size, read_middlebury_disparity, read_pfm};

use crate::error::{Error, Result};
use crate::middlebury::Scene;
use crate::pairs::Pair;

/// The extensions looked for, in order.
pub const EXTENSIONS: [&str; 3] = ["pfm", "exr", "png"];

/// The file holding the optional time of the tool, in milliseconds.
pub const TIME_FILE: &str = "match_ms.txt";

/// The external maps of one pair.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalMaps {
    /// The left view's map (NaN = unknown).
    pub left: Plane,
    /// The right view's map (NaN = unknown).
    pub right: Plane,
    /// The time the tool reported, ms.
    pub match_ms: Option<f64>,
}

/// The folder of `pair`'s maps for `scene` under `root`.
pub fn pair_folder(root: &Path, scene: &Scene, pair: &Pair) -> PathBuf {
    root.join(&scene.name).join(pair.folder_name())
}

/// Reads `pair`'s maps for `scene` from `root`, each checked to be `size` (the views').
pub fn read(root: &Path, scene: &Scene, pair: &Pair, size: (usize, usize)) -> Result<ExternalMaps> {
    let folder = pair_folder(root, scene, pair);
    let left = read_side(&folder, "left", scene.divisor, size)?;
    let right = read_side(&folder, "right", scene.divisor, size)?;
    let time = folder.join(TIME_FILE);
    let match_ms = match std::fs::read_to_string(&time) {
        Ok(text) => Some(text.trim().parse().map_err(|_| Error::BadTime { path: time, text })?),
        Err(_) => None,
    };
    Ok(ExternalMaps { left, right, match_ms })
}

/// The map `<folder>/<side>.<ext>`, the first extension of [`EXTENSIONS`] that exists.
fn read_side(folder: &Path, side: &'static str, divisor: f32, size: (usize, usize)) -> Result<Plane> {
    let Some(path) =
        EXTENSIONS.iter().map(|ext| folder.join(format!("{side}.{ext}"))).find(|path| path.exists())
    else {
        return Err(Error::MissingExternalMap { side, expected: folder.join(format!("{side}.pfm")) });
    };
    let map = match path.extension().and_then(|ext| ext.to_str()) {
        Some("png") => read_middlebury_disparity(&path, divisor)?,
        Some("exr") => exr_map(&path)?,
        _ => pfm_map(&path)?,
    };
    check_size(&path, &format!("{side} disparity map"), map.size(), size)?;
    let mut map = map;
    for d in map.data_mut().iter_mut().filter(|d| !d.is_finite()) {
        *d = f32::NAN;
    }
    Ok(map)
}

fn pfm_map(path: &Path) -> Result<Plane> {
    let image = read_pfm(path)?;
    if image.channels() != 1 {
        let problem = format!("has {} channels; a disparity map is a one-channel (Pf) PFM", image.channels());
        return Err(Error::ExternalMap { path: path.to_owned(), problem });
    }
    Ok(image.into_planes().remove(0))
}

fn exr_map(path: &Path) -> Result<Plane> {
    let file = ExrFile::read(path)?;
    match file.channels() {
        [only] => Ok(file.plane(only, f32::NAN)?),
        _ => Ok(file.map("Y")?),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use interaxial_core::Image;
    use interaxial_io::write_pfm;

    fn scene(folder: &Path) -> Scene {
        Scene {
            name: "Art".into(),
            folder: folder.to_owned(),
            left: folder.join("view1.png"),
            right: folder.join("view5.png"),
            disparity_left: folder.join("disp1.png"),
            disparity_right: folder.join("disp5.png"),
            divisor: 2.0,
            views: Vec::new(),
        }
    }

    #[test]
    fn maps_are_read_from_the_pair_folder_and_a_missing_one_is_named() {
        let root = tempfile::tempdir().unwrap();
        let scene = scene(root.path());
        let pair = Pair::of(&scene, None).unwrap();
        let folder = pair_folder(root.path(), &scene, &pair);
        assert_eq!(folder, root.path().join("Art").join("view1_view5"));
        std::fs::create_dir_all(&folder).unwrap();
        let map = Plane::from_fn(4, 2, |x, _| if x == 3 { f32::INFINITY } else { x as f32 });
        write_pfm(&folder.join("left.pfm"), &Image::from_planes(vec![map]).unwrap()).unwrap();
        let missing = read(root.path(), &scene, &pair, (4, 2)).unwrap_err();
        assert!(matches!(&missing, Error::MissingExternalMap { side: "right", .. }), "{missing}");
        assert!(missing.to_string().contains(&folder.join("right.pfm").display().to_string()), "{missing}");

        std::fs::copy(folder.join("left.pfm"), folder.join("right.pfm")).unwrap();
        std::fs::write(folder.join(TIME_FILE), "12.5\n").unwrap();
        let maps = read(root.path(), &scene, &pair, (4, 2)).unwrap();
        assert_eq!(maps.match_ms, Some(12.5));
        assert_eq!(maps.left.get(2, 1), 2.0);
        assert!(maps.right.get(3, 0).is_nan(), "infinite is unknown");
        let wrong_size = read(root.path(), &scene, &pair, (5, 2)).unwrap_err();
        assert!(wrong_size.to_string().contains("left.pfm"), "{wrong_size}");
        std::fs::write(folder.join(TIME_FILE), "soon").unwrap();
        assert!(matches!(read(root.path(), &scene, &pair, (4, 2)), Err(Error::BadTime { .. })));
    }
}
