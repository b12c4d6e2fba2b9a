//! Nuke's motion-vector layers: `forward` and `backward`, channels `.u` and `.v`, per view
//! (`forward.left.u`, `forward.right.v`…), in pixels.
//!
//! **Convention** (checked on the Beachball sample, whose files carry `forward` only): the
//! `forward` vector of a pixel of frame `t` points to where its point is in frame `t + 1`,
//! `x_{t+1} = x_t + u`, and `v` points **up** like Nuke's y axis, so the point is
//! `v` rows *above* in the EXR's row order: `row_{t+1} = row_t − v` ([`YAxis::Up`], the
//! default, as for disparity). On that sample, moving frame 1 along its vectors lands on the
//! next file best when the vectors are taken three times over (mean green error 0.022
//! against 0.081 taken once and 0.111 for no motion): its files are three vector lengths
//! apart (frames of a longer render, it seems); the direction holds at any length. The
//! vectors are read as stored. `backward` points to frame `t − 1` the same way. The planes of
//! [`NukeMotion`] are in rows-down pixels: `x + dx`, `row + dy`; the core's backward
//! [`Motion`] of frame `t` is then `m_t = −backward` (see [`NukeMotion::backward_motion`]).
//! Pixels outside a channel's data window are NaN (no motion known).

use interaxial_core::Plane;
use interaxial_core::motion::Motion;

use crate::error::Result;
use crate::exr_file::ExrFile;
use crate::stereo::{YAxis, read_scaled};

/// Where each pixel's point is in a neighbouring frame, in rows-down pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Displacement {
    /// Columns: the point is at `x + dx`.
    pub dx: Plane,
    /// Rows: the point is at `row + dy`.
    pub dy: Plane,
}

/// One view's motion layers in one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct NukeMotion {
    /// To frame `t + 1`, when the file has `forward.u`.
    pub forward: Option<Displacement>,
    /// To frame `t − 1`, when the file has `backward.u`.
    pub backward: Option<Displacement>,
}

impl NukeMotion {
    /// The core's backward motion of this frame (`m_t = −backward`), visible wherever the
    /// backward vector is known (the layers carry no occlusion); `None` without `backward`.
    pub fn backward_motion(&self) -> Option<interaxial_core::Result<Motion>> {
        let backward = self.backward.as_ref()?;
        let negate = |plane: &Plane| Plane::from_fn(plane.width(), plane.height(), |x, y| -plane.get(x, y));
        let known = Plane::from_fn(backward.dx.width(), backward.dx.height(), |x, y| {
            f32::from(u8::from(backward.dx.get(x, y).is_finite() && backward.dy.get(x, y).is_finite()))
        });
        Some(Motion::new(negate(&backward.dx), negate(&backward.dy), known))
    }
}

/// Reads `view`'s `forward` and `backward` layers (`None` when the file has neither `.u`);
/// a missing `.v` reads as 0. Motion may be NaN (unknown) but not infinite.
pub fn read_nuke_motion(file: &ExrFile, view: &str, y_axis: YAxis) -> Result<Option<NukeMotion>> {
    let layer = |name: &str| -> Result<Option<Displacement>> {
        let Some(u) = file.find(Some(view), &format!("{name}.u")) else { return Ok(None) };
        let read = |info, scale| read_scaled(file, info, scale, "motion");
        let dx = read(Some(u), 1.0)?;
        let dy = read(file.find(Some(view), &format!("{name}.v")), y_axis.row_sign())?;
        Ok(Some(Displacement { dx, dy }))
    };
    let (forward, backward) = (layer("forward")?, layer("backward")?);
    Ok((forward.is_some() || backward.is_some()).then_some(NukeMotion { forward, backward }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_core_motion_is_the_negated_backward_vector_known_where_it_is_finite() {
        let mut dx = Plane::filled(3, 2, 1.5);
        dx.set(2, 1, f32::NAN);
        let motion =
            NukeMotion { forward: None, backward: Some(Displacement { dx, dy: Plane::filled(3, 2, -2.0) }) };
        let core = motion.backward_motion().unwrap().unwrap();
        assert_eq!((core.x.get(0, 0), core.y.get(0, 0)), (-1.5, 2.0));
        assert_eq!(core.visible.get(2, 1), 0.0);
        assert_eq!(core.visible.get(1, 1), 1.0);
        assert!(NukeMotion { forward: None, backward: None }.backward_motion().is_none());
    }
}
