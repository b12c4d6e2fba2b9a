//! Time: a plugin reading the previous frame through temporal clip access, with an animated
//! parameter.

use std::sync::Arc;

use interaxial_core::Image;
use interaxial_ofx_host::time::{FrameCache, Interpolation, Keyframes};
use interaxial_ofx_host::{Instance, RenderRequest};

use crate::load_one;

fn frame(value: f32) -> Image {
    Image::from_fn(4, 3, 4, |c, x, y| value + (c + x + 4 * y) as f32 / 64.0)
}

#[test]
fn a_temporal_plugin_reads_the_previous_frame_at_its_animated_gain() {
    let (_dir, plugin) = load_one("previous", "org.interaxial.test.previous");
    let instance = Instance::new(&plugin, None).unwrap();
    let cache = Arc::new(FrameCache::new(8));
    cache.insert("Source", 4, Arc::from(vec![frame(0.25)]));
    let current = [frame(0.5)];
    let request = RenderRequest { time: 5.0, inputs: &[("Source", &current[..])] };
    let keys = Keyframes::new(vec![(4.0, vec![0.5]), (6.0, vec![1.5])], Interpolation::Linear).unwrap();
    instance.set_param_keys("gain", keys).unwrap();
    let out = instance.render_with(&request, 1, Some(cache.clone())).unwrap_or_else(|e| panic!("{e}"));
    // gain(5) = 1 between the keys 0.5 and 1.5: the output is frame 4 itself.
    assert_eq!(out[0], frame(0.25));

    // A frame the source does not have is an error naming it.
    let request = RenderRequest { time: 7.0, inputs: &[("Source", &current[..])] };
    let err = instance.render_with(&request, 1, Some(cache)).unwrap_err().to_string();
    assert!(
        err.contains("frame 6 of clip Source is not available") && err.contains("frames kept: 4"),
        "{err}"
    );
    // Without a source only the current frame exists.
    assert!(instance.render(&request).is_err());

    // Keys outside the declared range are refused, naming the key.
    let keys = Keyframes::new(vec![(1.0, vec![0.5]), (2.0, vec![9.0])], Interpolation::Linear).unwrap();
    let err = instance.set_param_keys("gain", keys).unwrap_err().to_string();
    assert!(err.contains("gain") && err.contains("key at 2"), "{err}");
}
