//! Regions and frames a plugin asks for before rendering: its region of definition (which
//! sizes and places the output), the regions of interest on its inputs, and the frames it
//! needs. Rectangles are in pixel coordinates (render scale 1, pixel aspect 1, so canonical
//! and pixel coordinates agree); the inputs start at the origin.

use interaxial_ofx_abi::*;

use crate::effect::{lock, name};
use crate::error::{HostError, Result};
use crate::handles::Owned;
use crate::instance::Instance;
use crate::props::{Openness, PropValues, PropertySet};

/// Frame ranges `(first, last)` a clip must offer.
pub(crate) type FrameRanges = Vec<(f64, f64)>;

/// The largest width or height an output may have (a guard against nonsense regions).
pub const MAX_OUTPUT_SIDE: i32 = 1 << 16;

/// Coordinates this far out stand for "infinite" (`kOfxFlagInfiniteMin/Max` and the like);
/// they are bounded by the inputs' region.
const INFINITE: f64 = 1e9;

fn as_doubles(rect: [i32; 4]) -> PropValues {
    PropValues::Double(rect.iter().map(|v| f64::from(*v)).collect())
}

/// A plugin's rectangle in whole pixels (outwards), infinite sides bounded by `default`;
/// `None` when it is not four finite numbers.
pub(crate) fn pixel_rect(values: &[f64], default: [i32; 4]) -> Option<[i32; 4]> {
    let &[x1, y1, x2, y2] = values else { return None };
    if [x1, y1, x2, y2].iter().any(|v| v.is_nan()) {
        return None;
    }
    let bound = |v: f64, round: fn(f64) -> f64, fallback: i32| {
        if v.abs() >= INFINITE { fallback } else { round(v) as i32 }
    };
    Some([
        bound(x1, f64::floor, default[0]),
        bound(y1, f64::floor, default[1]),
        bound(x2, f64::ceil, default[2]),
        bound(y2, f64::ceil, default[3]),
    ])
}

impl Instance {
    /// The union of the connected inputs' bounds: the region of definition a plugin that
    /// answers "default" gets.
    fn inputs_region(&self) -> [i32; 4] {
        let mut union: Option<[i32; 4]> = None;
        for clip in lock(&self.effect.clips).iter() {
            let feed = lock(&clip.feed);
            let Some(feed) = feed.as_ref().filter(|f| f.is_input()) else { continue };
            let [x1, y1, x2, y2] = feed.bounds();
            union = Some(match union {
                None => [x1, y1, x2, y2],
                Some([a, b, c, d]) => [a.min(x1), b.min(y1), c.max(x2), d.max(y2)],
            });
        }
        union.unwrap_or_default()
    }

    /// Runs `OfxImageEffectActionGetRegionOfDefinition`: the output's pixel rectangle.
    pub(crate) fn region_of_definition(&self, time: f64, view: usize, view_count: usize) -> Result<[i32; 4]> {
        let default = self.inputs_region();
        let args = self.frame_args("region-of-definition arguments", time, view, view_count);
        let out = Owned::new(PropertySet::new("region-of-definition results", Openness::Open));
        let key = name(kOfxImageEffectPropRegionOfDefinition);
        out.set_all(key, as_doubles(default));
        self.action(kOfxImageEffectActionGetRegionOfDefinition, Some(&args), Some(&out), true)?;
        let values = out.doubles(key);
        let bad = |why: String| HostError::Plugin {
            plugin: self.plugin.info.identifier.clone(),
            reason: format!("{} gave {values:?}: {why}", name(kOfxImageEffectActionGetRegionOfDefinition)),
        };
        let rect = pixel_rect(&values, default).ok_or_else(|| bad("not four numbers".into()))?;
        let [x1, y1, x2, y2] = rect;
        let (width, height) = (i64::from(x2) - i64::from(x1), i64::from(y2) - i64::from(y1));
        if width <= 0 || height <= 0 {
            return Err(bad("an empty region".into()));
        }
        if width > i64::from(MAX_OUTPUT_SIDE) || height > i64::from(MAX_OUTPUT_SIDE) {
            return Err(bad(format!("{width}x{height} is larger than {MAX_OUTPUT_SIDE} pixels a side")));
        }
        Ok(rect)
    }

    /// Runs `OfxImageEffectActionGetRegionsOfInterest` for a render of `window`: the region
    /// each input clip must cover, per clip. Inputs are served whole, which covers any region
    /// inside them (a plugin reads outside its input's bounds as black, per the API).
    pub(crate) fn regions_of_interest(
        &self,
        time: f64,
        view: usize,
        view_count: usize,
        window: [i32; 4],
    ) -> Result<Vec<(String, [i32; 4])>> {
        let args = self.frame_args("regions-of-interest arguments", time, view, view_count);
        args.define(name(kOfxImageEffectPropRegionOfInterest), as_doubles(window), true, false);
        let out = Owned::new(PropertySet::new("regions-of-interest results", Openness::Open));
        let inputs = self.input_clip_names();
        for clip in &inputs {
            out.set_all(&format!("{}{clip}", name(kOfxImageClipPropRoI)), as_doubles(window));
        }
        self.action(kOfxImageEffectActionGetRegionsOfInterest, Some(&args), Some(&out), true)?;
        let regions = inputs.into_iter().filter_map(|clip| {
            let values = out.doubles(&format!("{}{clip}", name(kOfxImageClipPropRoI)));
            pixel_rect(&values, window).map(|rect| (clip, rect))
        });
        Ok(regions.collect())
    }

    /// Runs `OfxImageEffectActionGetFramesNeeded`: the frame ranges each input clip must
    /// offer for frame `time` (`[time, time]` unless the plugin says otherwise).
    pub(crate) fn frames_needed(
        &self,
        time: f64,
        view: usize,
        view_count: usize,
    ) -> Result<Vec<(String, FrameRanges)>> {
        let args = self.frame_args("frames-needed arguments", time, view, view_count);
        let out = Owned::new(PropertySet::new("frames-needed results", Openness::Open));
        let inputs = self.input_clip_names();
        for clip in &inputs {
            out.set_all(
                &format!("{}{clip}", name(kOfxImageClipPropFrameRange)),
                PropValues::Double(vec![time, time]),
            );
        }
        self.action(kOfxImageEffectActionGetFramesNeeded, Some(&args), Some(&out), true)?;
        let needed = inputs.into_iter().map(|clip| {
            let values = out.doubles(&format!("{}{clip}", name(kOfxImageClipPropFrameRange)));
            let ranges =
                values.chunks_exact(2).map(|pair| (pair[0].min(pair[1]), pair[0].max(pair[1]))).collect();
            (clip, ranges)
        });
        Ok(needed.collect())
    }

    fn input_clip_names(&self) -> Vec<String> {
        let output = name(kOfxImageEffectOutputClipName);
        lock(&self.effect.clips).iter().map(|c| c.name.clone()).filter(|c| c != output).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::pixel_rect;

    #[test]
    fn plugin_rectangles_round_outwards_and_infinite_sides_take_the_default() {
        let default = [0, 0, 10, 8];
        assert_eq!(pixel_rect(&[0.5, -0.5, 19.2, 8.0], default), Some([0, -1, 20, 8]));
        assert_eq!(pixel_rect(&[-2147483648.0, 0.0, 2147483647.0, 4.0], default), Some([0, 0, 10, 4]));
        assert_eq!(pixel_rect(&[f64::NAN, 0.0, 1.0, 1.0], default), None);
        assert_eq!(pixel_rect(&[0.0, 0.0, 1.0], default), None);
    }
}
