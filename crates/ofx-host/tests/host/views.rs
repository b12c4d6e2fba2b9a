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
