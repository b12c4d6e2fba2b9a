//! Regions of definition size and place the output; identity answers pass a clip through;
//! an unconnected optional clip reads as transparent black.

use std::sync::Arc;

use interaxial_core::Image;
use interaxial_ofx_host::time::FrameCache;
use interaxial_ofx_host::{Instance, ParamValue, RenderRequest};

use crate::{load_one, scan_built};

fn ramp() -> Image {
    Image::from_fn(8, 3, 4, |c, x, y| (1 + c + 4 * x + 32 * y) as f32 / 128.0)
}

fn render(instance: &Instance, image: &Image) -> Image {
    let views = [image.clone()];
    let inputs = [("Source", &views[..])];
    let mut out =
        instance.render(&RenderRequest { time: 1.0, inputs: &inputs }).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.len(), 1);
    out.remove(0)
}

#[test]
fn a_region_of_definition_twice_as_wide_gives_an_output_twice_as_wide() {
    let (_dir, plugin) = load_one("regions", "org.interaxial.test.widen");
    let instance = Instance::new(&plugin, None).unwrap();
    let image = ramp();
    let out = render(&instance, &image);
    assert_eq!(out.size(), (16, 3));
    for c in 0..4 {
        for y in 0..3 {
            for x in 0..16 {
                assert_eq!(out.plane(c).get(x, y), image.plane(c).get(x % 8, y), "pixel {x},{y} channel {c}");
            }
        }
    }
}

#[test]
fn a_region_of_definition_off_the_origin_gives_that_window() {
    let (_dir, scan) = scan_built(&[("regions", "Crop", &["CROP"])]);
    let plugin = scan.find("org.interaxial.test.crop").unwrap();
    let instance = Instance::new(plugin, None).unwrap();
    let image = ramp();
    let out = render(&instance, &image);
    assert_eq!(out.size(), (4, 3), "the middle half of 8 columns");
    for y in 0..3 {
        for x in 0..4 {
            assert_eq!(out.plane(1).get(x, y), image.plane(1).get(x + 2, y), "pixel {x},{y}");
        }
    }
}

#[test]
fn an_identity_passes_its_clip_and_an_unconnected_optional_clip_is_transparent_black() {
    let (_dir, plugin) = load_one("identity", "org.interaxial.test.identity");
    let instance = Instance::new(&plugin, None).unwrap();
    let image = ramp();
    assert_eq!(render(&instance, &image), image, "Source passed through exactly");
    instance.set_param("pass", ParamValue::Int(vec![1])).unwrap();
    let out = render(&instance, &image);
    assert_eq!(out.size(), image.size());
    assert_eq!(out.channels(), 4);
    assert!((0..4).all(|c| out.plane(c).data().iter().all(|v| *v == 0.0)), "transparent black");
}

#[test]
fn an_identity_at_another_frame_passes_that_frame_of_its_clip() {
    let (_dir, plugin) = load_one("identity", "org.interaxial.test.identity");
    let instance = Instance::new(&plugin, None).unwrap();
    instance.set_param("pass", ParamValue::Int(vec![2])).unwrap();
    let previous = Image::from_fn(8, 3, 4, |c, x, y| (c + x + y) as f32 / 16.0);
    let cache = Arc::new(FrameCache::new(4));
    cache.insert("Source", 1, Arc::from(vec![previous.clone()]));
    let current = [ramp()];
    let request = RenderRequest { time: 2.0, inputs: &[("Source", &current[..])] };
    let out = instance.render_with(&request, 1, Some(cache.clone())).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out[0], previous, "frame 1 passed through at frame 2");
    // A frame the host cannot serve is an error naming the clip and the frame, not the
    // current frame passed off as it.
    let request = RenderRequest { time: 5.0, inputs: &[("Source", &current[..])] };
    let err = instance.render_with(&request, 1, Some(cache)).unwrap_err().to_string();
    assert!(err.contains("\"Source\" at frame 4"), "{err}");
    assert!(instance.render(&request).is_err(), "without a frame source only the current frame exists");
}
