//! Nuke's (and Ocula's) disparity layers in the core's convention, the one rule every reader
//! and writer of them uses.
//!
//! Nuke stores layers `disparityL` and `disparityR` (`.x`, `.y`, in pixels). `disparityR`
//! lives on left-view pixels (`x_right = x_left + disparityR.x`), `disparityL` on right-view
//! pixels (`x_left = x_right + disparityL.x`). In the core's convention (`d_l` maps `x_l` to
//! `x_l − d_l`, `d_r` maps `x_r` to `x_r + d_r`): **`d_l = −disparityR.x`, `d_r =
//! disparityL.x`**.

/// Which of the core's two disparity maps: by the view whose pixels it lives on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Eye {
    /// `d_l`, on left-view pixels.
    Left,
    /// `d_r`, on right-view pixels.
    Right,
}

impl Eye {
    /// The Nuke layer holding this map: `disparityR` for `d_l`, `disparityL` for `d_r`.
    pub const fn nuke_layer(self) -> &'static str {
        match self {
            Self::Left => "disparityR",
            Self::Right => "disparityL",
        }
    }

    /// The factor turning the Nuke layer's `.x` into this map, and back (it is its own
    /// inverse): `−1` for `d_l`, `+1` for `d_r`.
    pub const fn nuke_x_factor(self) -> f32 {
        match self {
            Self::Left => -1.0,
            Self::Right => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point 3 px right in the left view of a pair whose right view sees it at 1: Nuke's
    /// `disparityR.x` is 1 − 3 = −2 and the core's `d_l` (x_r = x_l − d_l) is 2.
    #[test]
    fn nuke_x_becomes_the_core_disparity_and_back() {
        let (x_left, x_right) = (3.0f32, 1.0f32);
        let disparity_r_x = x_right - x_left;
        let d_l = Eye::Left.nuke_x_factor() * disparity_r_x;
        assert_eq!(x_left - d_l, x_right);
        let disparity_l_x = x_left - x_right;
        let d_r = Eye::Right.nuke_x_factor() * disparity_l_x;
        assert_eq!(x_right + d_r, x_left);
        for eye in [Eye::Left, Eye::Right] {
            assert_eq!(eye.nuke_x_factor() * eye.nuke_x_factor(), 1.0, "its own inverse");
        }
        assert_eq!((Eye::Left.nuke_layer(), Eye::Right.nuke_layer()), ("disparityR", "disparityL"));
    }
}
