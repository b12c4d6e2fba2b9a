//! Which two views of a scene are the input pair and which views are synthesized from them.
//!
//! A scene's views lie on one line, equally spaced ([`Scene::positioned_views`]): any two
//! make a [`Pair`] and any other view a [`Target`], at
//! `alpha = (target − left) / (right − left)`. Middlebury 2005/2006: from (view1, view3),
//! view4 is alpha 1.5 and view5 is alpha 2; from (view1, view5), view3 is alpha 0.5.

use std::path::{Path, PathBuf};

use crate::middlebury::Scene;

/// Two alphas closer than this name the same view.
const SAME_ALPHA: f32 = 1e-4;

/// The alpha of the view at `target` between the views at `left` (alpha 0) and `right` (1).
pub fn alpha(left: f32, right: f32, target: f32) -> f32 {
    (target - left) / (right - left)
}

/// One view of a scene and its position on the camera line.
#[derive(Debug, Clone, PartialEq)]
pub struct View {
    /// The image file.
    pub path: PathBuf,
    /// Its position: 0 at the index's left view, 1 at its right view.
    pub position: f32,
}

impl View {
    fn new((position, path): (f32, &Path)) -> Self {
        Self { path: path.to_owned(), position }
    }

    /// Its file name (`view3.png`).
    pub fn name(&self) -> String {
        self.path.file_name().map(|name| name.to_string_lossy().into_owned()).unwrap_or_default()
    }

    /// Its file name without the extension (`view3`).
    pub fn stem(&self) -> String {
        self.path.file_stem().map(|stem| stem.to_string_lossy().into_owned()).unwrap_or_default()
    }
}

/// The two views a scene's disparities and syntheses are computed from.
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    /// The left view (alpha 0).
    pub left: View,
    /// The right view (alpha 1).
    pub right: View,
}

/// A view to synthesize from a [`Pair`], and where it lies.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// The captured view, the ground truth.
    pub view: View,
    /// Its alpha from the pair (outside [0, 1]: extrapolation).
    pub alpha: f32,
}

impl Pair {
    /// The scene's pair: the index's left and right views when `names` is `None`, else the
    /// views called `names` (see [`Scene::find_view`]); `None` when the scene lacks either.
    pub fn of(scene: &Scene, names: Option<&[String; 2]>) -> Option<Pair> {
        let Some([left, right]) = names else {
            let views = scene.positioned_views();
            return Some(Pair { left: View::new(views[0]), right: View::new(views[1]) });
        };
        Some(Pair { left: View::new(scene.find_view(left)?), right: View::new(scene.find_view(right)?) })
    }

    /// Whether this is the index's own pair, the one the ground-truth disparity maps belong to.
    pub fn is_index_pair(&self, scene: &Scene) -> bool {
        self.left.path == scene.left && self.right.path == scene.right
    }

    /// The pair's baseline, in units of the index pair's: disparities scale by this.
    pub fn baseline(&self) -> f32 {
        self.right.position - self.left.position
    }

    /// `left_right`, from the views' stems (`view1_view5`): the name of the pair's folder of
    /// external maps.
    pub fn folder_name(&self) -> String {
        format!("{}_{}", self.left.stem(), self.right.stem())
    }

    /// The views to synthesize, by position: those called `names` that the scene has, or when
    /// `names` is empty, every view other than the pair's whose alpha is one of `alphas` (the
    /// target then carries the alpha as asked).
    pub fn targets(&self, scene: &Scene, names: &[String], alphas: &[f32]) -> Vec<Target> {
        let at = |view: View| Target {
            alpha: alpha(self.left.position, self.right.position, view.position),
            view,
        };
        let mut targets: Vec<Target> = if names.is_empty() {
            scene
                .positioned_views()
                .into_iter()
                .map(View::new)
                .filter(|view| view.path != self.left.path && view.path != self.right.path)
                .map(at)
                .filter_map(|target| {
                    let asked = alphas.iter().find(|alpha| (*alpha - target.alpha).abs() < SAME_ALPHA)?;
                    Some(Target { alpha: *asked, ..target })
                })
                .collect()
        } else {
            names.iter().filter_map(|name| scene.find_view(name)).map(View::new).map(at).collect()
        };
        targets.sort_by(|a, b| a.view.position.total_cmp(&b.view.position));
        targets
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        let folder = PathBuf::from("Art");
        Scene {
            name: "Art".into(),
            left: folder.join("view1.png"),
            right: folder.join("view5.png"),
            disparity_left: folder.join("disp1.png"),
            disparity_right: folder.join("disp5.png"),
            divisor: 2.0,
            views: [(0.25, "view2.png"), (0.5, "view3.png"), (0.75, "view4.png")]
                .map(|(alpha, name)| (alpha, folder.join(name)))
                .to_vec(),
            folder,
        }
    }

    fn names(pair: &[&str; 2]) -> [String; 2] {
        pair.map(str::to_owned)
    }

    #[test]
    fn alpha_follows_the_view_positions_beyond_the_pair_too() {
        let scene = scene();
        let narrow = Pair::of(&scene, Some(&names(&["view1", "view3"]))).unwrap();
        assert!(!narrow.is_index_pair(&scene));
        assert_eq!(narrow.baseline(), 0.5);
        assert_eq!(narrow.folder_name(), "view1_view3");
        let targets = narrow.targets(&scene, &["view5".into(), "view4.png".into(), "view9".into()], &[]);
        let found: Vec<(String, f32)> = targets.iter().map(|t| (t.view.name(), t.alpha)).collect();
        assert_eq!(found, [("view4.png".to_owned(), 1.5), ("view5.png".to_owned(), 2.0)]);
        // By alpha: the views other than the pair's at the alphas asked for.
        let by_alpha = narrow.targets(&scene, &[], &[2.0, 0.5]);
        let found: Vec<(String, f32)> = by_alpha.iter().map(|t| (t.view.name(), t.alpha)).collect();
        assert_eq!(found, [("view2.png".to_owned(), 0.5), ("view5.png".to_owned(), 2.0)]);
    }

    #[test]
    fn the_default_pair_is_the_index_pair_and_a_missing_view_leaves_the_scene_out() {
        let scene = scene();
        let pair = Pair::of(&scene, None).unwrap();
        assert!(pair.is_index_pair(&scene) && pair.baseline() == 1.0);
        let targets = pair.targets(&scene, &[], &[0.75, 0.25]);
        let found: Vec<(String, f32)> = targets.iter().map(|t| (t.view.name(), t.alpha)).collect();
        assert_eq!(found, [("view2.png".to_owned(), 0.25), ("view4.png".to_owned(), 0.75)]);
        assert_eq!(Pair::of(&scene, Some(&names(&["view1", "view7"]))), None);
        let reversed = Pair::of(&scene, Some(&names(&["view5", "view1"]))).unwrap();
        assert_eq!(reversed.targets(&scene, &["view2".into()], &[])[0].alpha, 0.75);
    }
}
