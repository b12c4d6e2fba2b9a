//! A multi-planar plugin (Nuke extension) asking for planes per clip and fetching them through
//! the plane suite; and the reason a plugin that needs a missing host feature is skipped.

use interaxial_core::Image;
use interaxial_ofx_host::{Instance, ParamValue, RenderRequest};

use crate::{load_one, scan_built};

const DISPARITY: &str = "uk.co.thefoundry.OfxImagePlaneStereoDisparityLeft";

#[test]
fn a_multi_planar_plugin_renders_the_colour_plane_from_the_planes_it_asks_for() {
    let (_dir, plugin) = load_one("planes", "org.interaxial.test.planes");
    assert!(plugin.info.multi_planar);
    let source =
        Image::from_fn(5, 3, 4, |c, x, y| if c == 3 { (x + y) as f32 / 8.0 } else { (c + x) as f32 / 4.0 });
    let views = [source.clone()];
    let request = RenderRequest { time: 1.0, inputs: &[("Source", &views[..])] };
    let instance = Instance::new(&plugin, None).unwrap();
    let out = instance.render(&request).unwrap_or_else(|err| panic!("{err}"));
    let premultiplied = Image::from_fn(5, 3, 4, |c, x, y| {
        let alpha = (x + y) as f32 / 8.0;
        if c == 3 { alpha } else { (c + x) as f32 / 4.0 * alpha }
    });
    assert_eq!(out[0], premultiplied, "colour × alpha, alpha kept");

    // A plane the plugin needs and the input lacks is an error naming clip and plane.
    instance.set_param("disparity", ParamValue::Int(vec![1])).unwrap();
    let err = instance.render(&request).unwrap_err().to_string();
    assert!(err.contains("clip Source") && err.contains(DISPARITY), "{err}");
    // Attached, it is present on the clip and fetched.
    let disparity = Image::from_fn(5, 3, 2, |c, x, _| if c == 0 { x as f32 } else { 0.0 });
    instance.attach_plane("Source", DISPARITY, disparity).unwrap();
    let out = instance.render(&request).unwrap_or_else(|err| panic!("{err}"));
    let expected = Image::from_fn(5, 3, 4, |c, x, y| {
        premultiplied.plane(c).get(x, y) + if c == 0 { x as f32 } else { 0.0 }
    });
    assert_eq!(out[0], expected, "R gains the disparity plane's x");
}

#[test]
fn clips_have_the_frame_rate_the_host_is_given() {
    let (_dir, plugin) = load_one("planes", "org.interaxial.test.planes");
    let instance = Instance::new(&plugin, None).unwrap();
    let views = [Image::from_fn(2, 2, 4, |_, _, _| 0.5)];
    let request = RenderRequest { time: 1.0, inputs: &[("Source", &views[..])] };
    let logged =
        |instance: &Instance| instance.messages().into_iter().map(|(_, text)| text).collect::<Vec<_>>();
    instance.render(&request).unwrap();
    assert!(
        logged(&instance).contains(&"Source at 24 frames per second".to_owned()),
        "{:?}",
        logged(&instance)
    );
    instance.set_frame_rate(25.0).unwrap();
    instance.render(&request).unwrap();
    assert!(
        logged(&instance).contains(&"Source at 25 frames per second".to_owned()),
        "{:?}",
        logged(&instance)
    );
    for nonsense in [0.0, -24.0, f64::NAN, 1e6] {
        let err = instance.set_frame_rate(nonsense).unwrap_err().to_string();
        assert!(err.contains("frame_rate"), "{err}");
    }
    assert_eq!(instance.frame_rate(), 25.0);
}

#[test]
fn a_plugin_needing_a_missing_host_feature_is_skipped_with_the_feature_named() {
    let (_dir, scan) = scan_built(&[("lacking", "lacking", &[])]);
    assert!(scan.plugins.is_empty());
    let reason = &scan.problems[0].reason;
    assert!(reason.contains("kOfxStatErrMissingHostFeature"), "{reason}");
    assert!(
        reason.contains("on-screen interacts") && reason.contains("suite OfxInteractSuite v1"),
        "{reason}"
    );
    assert!(reason.contains("host property org.interaxial.test.HostPropViewer"), "{reason}");
}
