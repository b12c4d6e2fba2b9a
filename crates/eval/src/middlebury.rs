//! The Middlebury folder layout: an index `scenes.tsv` and one folder per scene.
//!
//! The index has a header line, then one tab-separated line per scene with the columns scene,
//! set, size, WxH, left, right, disp_left, disp_right, divisor and ground-truth views
//! (`file@alpha,…`); file names are relative to the scene's folder, and a disparity file
//! holds `disparity × divisor` (0 = unknown).
//!
//! The views lie on one line, equally spaced: the left view at position 0, the right view at
//! 1 and each ground-truth view at its alpha ([`Scene::positioned_views`]), so any two of
//! them make a pair and any third a target ([`crate::pairs`]).

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The name of the index file in a data folder.
pub const INDEX: &str = "scenes.tsv";

/// One scene of the index, its files resolved against the data folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The scene's name (its folder's).
    pub name: String,
    /// Its folder.
    pub folder: PathBuf,
    /// The left view.
    pub left: PathBuf,
    /// The right view.
    pub right: PathBuf,
    /// The left view's ground-truth disparity.
    pub disparity_left: PathBuf,
    /// The right view's ground-truth disparity.
    pub disparity_right: PathBuf,
    /// What the disparity files' values are divided by.
    pub divisor: f32,
    /// Ground-truth views and their alpha.
    pub views: Vec<(f32, PathBuf)>,
}

impl Scene {
    /// Every view with its position on the camera line: the left view at 0, the right view at
    /// 1, the ground-truth views at their alpha, in that order.
    pub fn positioned_views(&self) -> Vec<(f32, &Path)> {
        let mut all = vec![(0.0, self.left.as_path()), (1.0, self.right.as_path())];
        all.extend(self.views.iter().map(|(position, path)| (*position, path.as_path())));
        all
    }

    /// The view called `name` (its file name, or its file name without the extension) and its
    /// position, if the scene has it.
    pub fn find_view(&self, name: &str) -> Option<(f32, &Path)> {
        let named =
            |path: &Path| [path.file_name(), path.file_stem()].into_iter().flatten().any(|part| part == name);
        self.positioned_views().into_iter().find(|(_, path)| named(path))
    }
}

/// Reads `data/scenes.tsv`. Scenes without a right disparity map (`-`) or a ground-truth view
/// are left out.
pub fn read_index(data: &Path) -> Result<Vec<Scene>> {
    let path = data.join(INDEX);
    let text =
        std::fs::read_to_string(&path).map_err(|source| Error::ReadIndex { path: path.clone(), source })?;
    let mut scenes = Vec::new();
    for (line_number, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let bad_line = |problem: String, source| Error::Index {
            path: path.clone(),
            line: line_number + 1,
            problem,
            source,
        };
        let fields: Vec<&str> = line.split('\t').collect();
        if fields.len() < 10 {
            return Err(bad_line("expected at least 10 tab-separated columns".to_owned(), None));
        }
        let views: Vec<(f32, PathBuf)> = fields[9]
            .split(',')
            .filter_map(|item| {
                let (file, alpha) = item.split_once('@')?;
                Some((alpha.trim().parse().ok()?, PathBuf::from(file.trim())))
            })
            .collect();
        if fields[7] == "-" || views.is_empty() {
            continue;
        }
        let folder = data.join(fields[0]);
        let divisor: f32 = fields[8]
            .parse()
            .map_err(|err| bad_line(format!("bad disparity divisor {:?}", fields[8]), Some(err)))?;
        scenes.push(Scene {
            name: fields[0].to_owned(),
            left: folder.join(fields[4]),
            right: folder.join(fields[5]),
            disparity_left: folder.join(fields[6]),
            disparity_right: folder.join(fields[7]),
            divisor,
            views: views.into_iter().map(|(alpha, file)| (alpha, folder.join(file))).collect(),
            folder,
        });
    }
    Ok(scenes)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "scene\tset\tsize\tWxH\tleft\tright\tdisp_left\tdisp_right\tdivisor\tviews\n";

    fn index(lines: &str) -> (tempfile::TempDir, Result<Vec<Scene>>) {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(INDEX), format!("{HEADER}{lines}")).unwrap();
        let scenes = read_index(dir.path());
        (dir, scenes)
    }

    #[test]
    fn scenes_resolve_their_files_and_views_against_their_folder() {
        let (dir, scenes) = index(
            "A\t-\t-\t4x3\tl.png\tr.png\tdl.png\tdr.png\t2\tv2.png@0.25, v3.png@0.5,junk\n\
             \n\
             NoRight\t-\t-\t4x3\tl.png\tr.png\tdl.png\t-\t2\tv.png@0.5\n\
             NoViews\t-\t-\t4x3\tl.png\tr.png\tdl.png\tdr.png\t2\t-\n",
        );
        let scenes = scenes.unwrap();
        assert_eq!(scenes.len(), 1, "{scenes:?}");
        let folder = dir.path().join("A");
        assert_eq!(scenes[0].left, folder.join("l.png"));
        assert_eq!(scenes[0].disparity_right, folder.join("dr.png"));
        assert_eq!(scenes[0].divisor, 2.0);
        assert_eq!(scenes[0].views, [(0.25, folder.join("v2.png")), (0.5, folder.join("v3.png"))]);
        let found =
            |name: &str| scenes[0].find_view(name).map(|(position, path)| (position, path.to_owned()));
        assert_eq!(found("l.png"), Some((0.0, folder.join("l.png"))));
        assert_eq!(found("r"), Some((1.0, folder.join("r.png"))));
        assert_eq!(found("v3"), Some((0.5, folder.join("v3.png"))));
        assert_eq!(found("v4"), None);
    }

    #[test]
    fn a_malformed_line_is_named_with_its_number() {
        let (_dir, scenes) = index("A\t-\t-\t4x3\tl.png\n");
        let message = scenes.unwrap_err().to_string();
        assert!(message.ends_with("scenes.tsv:2: expected at least 10 tab-separated columns"), "{message}");
        let (_dir, scenes) = index("A\t-\t-\t4x3\tl.png\tr.png\tdl.png\tdr.png\ttwo\tv.png@0.5\n");
        let err = scenes.unwrap_err();
        assert!(err.to_string().ends_with("scenes.tsv:2: bad disparity divisor \"two\""), "{err}");
        assert!(std::error::Error::source(&err).is_some(), "the parse failure is kept");
    }

    #[test]
    fn a_missing_index_names_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let err = read_index(&dir.path().join("nowhere")).unwrap_err();
        assert!(
            err.to_string().starts_with("cannot read the scene index") && err.to_string().contains(INDEX)
        );
        assert!(std::error::Error::source(&err).is_some());
    }
}
