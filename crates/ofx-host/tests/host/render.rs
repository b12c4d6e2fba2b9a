//! Rendering through the invert test plugin: float exactness, byte negotiation, failures.

use interaxial_core::Image;
use interaxial_ofx_host::{Context, Instance, RenderRequest};

use crate::{load_one, scan_built};

fn ramp(channels: usize) -> Image {
    Image::from_fn(7, 5, channels, |c, x, y| ((c + 1) * (x + 3 * y)) as f32 / 40.0)
}

fn render_one(instance: &Instance, image: &Image) -> Image {
    let views = [image.clone()];
    let inputs = [("Source", &views[..])];
    let mut out =
        instance.render(&RenderRequest { time: 1.0, inputs: &inputs }).unwrap_or_else(|err| panic!("{err}"));
    assert_eq!(out.len(), 1);
    out.remove(0)
}

#[test]
fn float_invert_is_exact_and_keeps_orientation_and_alpha() {
    let (_dir, plugin) = load_one("invert", "org.interaxial.test.invert");
    for context in [Context::Filter, Context::General] {
        let instance = Instance::new(&plugin, Some(context)).unwrap();
        for channels in [3, 4] {
            let image = ramp(channels);
            let out = render_one(&instance, &image);
            assert_eq!(out.channels(), channels);
            for c in 0..channels {
                for (o, i) in out.plane(c).data().iter().zip(image.plane(c).data()) {
                    let expected = if c == 3 { *i } else { 1.0 - i };
                    assert_eq!(*o, expected, "channel {c}");
                }
            }
        }
    }
}

/// Frames rendered into the last frame's views keep their planes (no image is allocated
/// again), and a frame of other content and size through the same instance still comes out
/// right: the clips' reused buffers hold nothing of the last frame.
#[test]
fn renders_into_kept_views_reuse_their_planes() {
    let (_dir, plugin) = load_one("invert", "org.interaxial.test.invert");
    let instance = Instance::new(&plugin, Some(Context::Filter)).unwrap();
    let mut views = Vec::new();
    let render = |image: &Image, views: &mut Vec<Image>| {
        let inputs = [image.clone()];
        let clips = [("Source", &inputs[..])];
        let request = RenderRequest { time: 1.0, inputs: &clips };
        instance.render_into(&request, 1, None, views).unwrap_or_else(|err| panic!("{err}"));
    };
    let image = ramp(4);
    render(&image, &mut views);
    let planes: Vec<*const f32> = views[0].planes().iter().map(|plane| plane.data().as_ptr()).collect();
    let brighter = Image::from_fn(7, 5, 4, |c, x, y| image.plane(c).get(x, y) / 2.0 + 0.25);
    render(&brighter, &mut views);
    let again: Vec<*const f32> = views[0].planes().iter().map(|plane| plane.data().as_ptr()).collect();
    assert_eq!(planes, again, "the second frame is rendered into the first one's planes");
    assert_eq!(views[0], render_one(&instance, &brighter), "the same as a render into new images");
    let small = Image::from_fn(3, 2, 4, |c, x, y| (c + x + y) as f32 / 8.0);
    render(&small, &mut views);
    assert_eq!((views.len(), views[0].size()), (1, (3, 2)));
    assert_eq!(views[0], render_one(&instance, &small));
}

#[test]
fn a_byte_only_plugin_gets_bytes_and_the_result_is_quantised() {
    let (_dir, scan) = scan_built(&[("invert", "Invert8", &["BYTE_ONLY"])]);
    let plugin = scan.find("org.interaxial.test.invert8").unwrap();
    let instance = Instance::new(plugin, None).unwrap();
    let image = ramp(4);
    let out = render_one(&instance, &image);
    for c in 0..3 {
        for (o, i) in out.plane(c).data().iter().zip(image.plane(c).data()) {
            let byte = (i.clamp(0.0, 1.0) * 255.0).round();
            let expected = (255.0 - byte) / 255.0;
            assert!((o - expected).abs() < 1e-6, "{o} vs {expected}");
        }
    }
    // A grey (one-channel) input is widened to what the clip accepts.
    let grey = ramp(1);
    let out = render_one(&instance, &grey);
    assert_eq!(out.channels(), 4);
}

#[test]
fn wrong_inputs_are_errors_naming_the_clip() {
    let (_dir, plugin) = load_one("invert", "org.interaxial.test.invert");
    let instance = Instance::new(&plugin, None).unwrap();
    let err = instance.render(&RenderRequest { time: 0.0, inputs: &[] }).unwrap_err().to_string();
    assert!(err.contains("clip Source") && err.contains("not connected"), "{err}");
    let image = ramp(4);
    let views = [image];
    let inputs = [("Sauce", &views[..])];
    let err = instance.render(&RenderRequest { time: 0.0, inputs: &inputs }).unwrap_err().to_string();
    assert!(err.contains("clip Sauce") && err.contains("Source"), "{err}");
}

#[test]
fn a_failing_render_names_plugin_action_status_and_message() {
    // The views plugin fails its render when the `view` it is asked for does not exist (view 1
    // of a mono input).
    let (_dir, plugin) = load_one("views", "org.interaxial.test.views");
    let instance = Instance::new(&plugin, None).unwrap();
    instance.set_param("view", interaxial_ofx_host::ParamValue::Int(vec![1])).unwrap();
    let image = ramp(4);
    let views = [image];
    let inputs = [("Source", &views[..])];
    let err = instance.render(&RenderRequest { time: 0.0, inputs: &inputs }).unwrap_err().to_string();
    assert!(err.contains("org.interaxial.test.views"), "{err}");
    assert!(err.contains("OfxImageEffectActionRender returned kOfxStatFailed"), "{err}");
}

/// The test driver: a render window over top-row-first buffers (negative row bytes) fills only
/// the window's pixels, in the right rows, and the plugin releases what it fetched.
#[test]
fn the_driver_renders_a_window_over_buffers_with_negative_row_bytes() {
    use interaxial_ofx_abi::pixels::{BitDepth, Components, PixelFormat};
    use interaxial_ofx_abi::*;
    use interaxial_ofx_host::testing::{Args, PropValues, live_images};

    let (_dir, plugin) = load_one("invert", "org.interaxial.test.invert");
    let instance = Instance::new(&plugin, Some(Context::Filter)).unwrap();
    let image = ramp(4);
    let format = PixelFormat { depth: BitDepth::Float, components: Components::Rgba };
    assert!(instance.feed("Source", 1.0, std::slice::from_ref(&image), format, true));
    assert!(!instance.feed("NoSuchClip", 1.0, std::slice::from_ref(&image), format, true));
    assert!(instance.feed_output(1.0, image.size(), format, true));
    assert_eq!(instance.output(0), None, "not fetched before the render");
    // Host rows 1‥2 (of 5, bottom up) and columns 2‥5.
    let window = [2, 1, 6, 3];
    let args = Args::new()
        .with(kOfxPropTime, PropValues::Double(vec![1.0]))
        .with(kOfxImageEffectPropRenderWindow, PropValues::Int(window.to_vec()));
    assert_eq!(instance.call_action(kOfxImageEffectActionRender, Some(&args), None), kOfxStatOK);
    assert_eq!(live_images(), 0);
    let output = instance.output(0).expect("the plugin fetched the output");
    for y in 0..5 {
        for x in 0..7 {
            let host_y = 4 - y as i32;
            let inside =
                (window[0]..window[2]).contains(&(x as i32)) && (window[1]..window[3]).contains(&host_y);
            let expected = if inside { 1.0 - image.plane(0).get(x, y) } else { 0.0 };
            assert_eq!(output.plane(0).get(x, y), expected, "pixel {x},{y}");
        }
    }
    let (status, instance_data) = instance.destroy();
    assert_eq!((status, instance_data), (kOfxStatReplyDefault, 0));
}
