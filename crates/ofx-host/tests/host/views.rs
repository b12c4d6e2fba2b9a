//! A view-aware plugin fetching a chosen view through the Nuke plane suite v2.

use interaxial_core::Image;
use interaxial_ofx_host::{Instance, ParamValue, RenderRequest};

use crate::load_one;

#[test]
fn a_view_aware_plugin_fetches_the_view_it_asks_for() {
    let (_dir, plugin) = load_one("views", "org.interaxial.test.views");
    assert!(plugin.info.view_aware);
    let left = Image::from_fn(6, 4, 4, |c, x, y| (c + x + y) as f32 / 16.0);
    let right = Image::from_fn(6, 4, 4, |c, x, y| 1.0 - (c * x + y) as f32 / 32.0);
    let views = [left.clone(), right.clone()];
    let inputs = [("Source", &views[..])];
    let instance = Instance::new(&plugin, None).unwrap();
    for (choice, expected) in [(0, &left), (1, &right)] {
        instance.set_param("view", ParamValue::Int(vec![choice])).unwrap();
        let out = instance
            .render(&RenderRequest { time: 0.0, inputs: &inputs })
            .unwrap_or_else(|err| panic!("{err}"));
        assert_eq!(out.len(), 2, "a stereo input renders both views");
        assert_eq!(&out[0], expected, "left output view, choice {choice}");
        assert_eq!(&out[1], expected, "right output view, choice {choice}");
    }
    let names = ["left", "right"];
    let logged: Vec<String> = instance.messages().into_iter().map(|(_, text)| text).collect();
    assert!(logged.contains(&format!("view 1 of 2 is {}", names[1])), "{logged:?}");
}

#[test]
fn a_plugin_that_is_not_view_aware_mixes_the_views_through_the_vegas_suite() {
    let (_dir, plugin) = load_one("mixer", "org.interaxial.test.mixer");
    assert!(!plugin.info.view_aware);
    let left = Image::from_fn(5, 3, 4, |c, x, y| (c + x + y) as f32 / 8.0);
    let right = Image::from_fn(5, 3, 4, |c, x, y| 1.0 - (c * x + y) as f32 / 16.0);
    let views = [left.clone(), right.clone()];
    let instance = Instance::new(&plugin, None).unwrap();
    instance.set_param("mix", ParamValue::Double(vec![0.25])).unwrap();
    let out = instance.render(&RenderRequest { time: 0.0, inputs: &[("Source", &views[..])] }).unwrap();
    assert_eq!(out.len(), 2);
    for view in &out {
        for c in 0..4 {
            for (i, o) in view.plane(c).data().iter().enumerate() {
                let expected = 0.75 * left.plane(c).data()[i] + 0.25 * right.plane(c).data()[i];
                assert!((o - expected).abs() < 1e-6, "{o} vs {expected}");
            }
        }
    }
    // A mono input gives the plugin no second view to mix.
    let mono = [left.clone()];
    let err = instance.render(&RenderRequest { time: 0.0, inputs: &[("Source", &mono[..])] }).unwrap_err();
    assert!(err.to_string().contains("needs a stereo input"), "{err}");
}

#[test]
fn a_general_context_joiner_puts_its_right_input_into_the_right_view() {
    let (_dir, plugin) = load_one("joiner", "org.interaxial.test.joiner");
    let left = [Image::from_fn(4, 2, 4, |c, x, y| (c + x + y) as f32 / 8.0)];
    let right = [Image::from_fn(4, 2, 4, |c, x, y| 0.5 + (c * x + y) as f32 / 16.0)];
    let instance = Instance::new(&plugin, None).unwrap();
    let inputs = [("Left", &left[..]), ("Right", &right[..])];
    let out = instance.render_views(&RenderRequest { time: 0.0, inputs: &inputs }, 2).unwrap();
    assert_eq!(out, vec![left[0].clone(), right[0].clone()]);
    let mono = instance.render(&RenderRequest { time: 0.0, inputs: &inputs }).unwrap();
    assert_eq!(mono, vec![left[0].clone()], "a mono render is the left view");
}
