//! Discovery and loading: good plugins load, bad ones are reported and skipped.

use crate::scan_built;

#[test]
fn bad_plugins_are_reported_and_the_scan_goes_on() {
    let (_dir, scan) = scan_built(&[
        ("invert", "Invert", &[]),
        ("missing_symbol", "MissingSymbol", &[]),
        ("describe_error", "DescribeError", &[]),
    ]);
    let ids: Vec<&str> = scan.plugins.iter().map(|p| p.info.identifier.as_str()).collect();
    assert_eq!(ids, ["org.interaxial.test.invert"]);
    assert_eq!(scan.problems.len(), 2, "{:?}", scan.problems);

    let missing =
        scan.problems.iter().find(|p| p.path.ends_with("MissingSymbol.ofx")).expect("missing-symbol problem");
    assert!(
        missing.reason.contains("interaxial_test_function_that_does_not_exist"),
        "immediate binding must name the unresolved symbol: {missing}"
    );
    let describe =
        scan.problems.iter().find(|p| p.path.ends_with("DescribeError.ofx")).expect("describe problem");
    assert_eq!(describe.plugin.as_deref(), Some("org.interaxial.test.describeError"));
    assert!(describe.reason.contains("OfxActionDescribe returned kOfxStatFailed"), "{describe}");
    assert!(
        describe.reason.contains("licence TEST-42 not found"),
        "the plugin's message is kept: {describe}"
    );
}

#[test]
fn a_plugin_misusing_the_api_gets_error_statuses_not_a_crash() {
    // The plugin checks each status itself; describe fails with the first wrong answer.
    let (_dir, scan) = scan_built(&[("garbage", "Garbage", &[])]);
    assert!(scan.problems.is_empty(), "{:?}", scan.problems);
    let plugin = scan.find("org.interaxial.test.garbage").unwrap();
    let notes = interaxial_ofx_host::take_diagnostics();
    assert!(notes.iter().any(|n| n.contains("not a property set handle")), "{notes:?}");

    // Its clip preferences ask for a depth that does not exist: a clear error naming the clip.
    let instance = interaxial_ofx_host::Instance::new(plugin, None).unwrap();
    let image = interaxial_core::Image::zeros(4, 2, 4);
    let views = [image];
    let inputs = [("Source", &views[..])];
    let err = instance
        .render(&interaxial_ofx_host::RenderRequest { time: 1.0, inputs: &inputs })
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("org.interaxial.test.garbage")
            && err.contains("clip Output")
            && err.contains("OfxBitDepthBogus"),
        "{err}"
    );
}

#[test]
fn describe_records_contexts_clips_and_depths() {
    let (_dir, scan) = scan_built(&[("invert", "Invert", &[]), ("invert", "Invert8", &["BYTE_ONLY"])]);
    assert!(scan.problems.is_empty(), "{:?}", scan.problems);
    let invert = &scan.find("org.interaxial.test.invert").unwrap().info;
    assert_eq!(invert.label, "Invert");
    assert_eq!(invert.version, (1, 0));
    let contexts: Vec<_> = invert.contexts.iter().map(|c| c.context).collect();
    assert_eq!(contexts, [interaxial_ofx_host::Context::General, interaxial_ofx_host::Context::Filter]);
    let clips: Vec<&str> = invert.contexts[0].clips.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(clips, ["Source", "Output"]);
    use interaxial_ofx_host::pixels::BitDepth;
    assert_eq!(invert.depths, [BitDepth::Byte, BitDepth::Float]);
    assert_eq!(scan.find("org.interaxial.test.invert8").unwrap().info.depths, [BitDepth::Byte]);
    assert!(
        scan.find("org.interaxial.test.nothing")
            .unwrap_err()
            .to_string()
            .contains("no OpenFX plugin org.interaxial.test.nothing")
    );
}

#[test]
fn a_version_picks_one_of_several_versions_of_an_identifier() {
    let (_dir, scan) = scan_built(&[("invert", "Invert", &[]), ("invert", "Invert2", &["PLUGIN_MAJOR=2"])]);
    assert!(scan.problems.is_empty(), "{:?}", scan.problems);
    let id = "org.interaxial.test.invert";
    let version = |wanted: Option<&str>| scan.find_version(id, wanted).map(|p| p.info.version);
    assert_eq!(version(Some("2")).unwrap(), (2, 0));
    assert_eq!(version(Some("1.0")).unwrap(), (1, 0));
    assert_eq!(version(None).unwrap(), version(Some("")).unwrap(), "no version: as find");
    let err = version(Some("3")).unwrap_err().to_string();
    assert!(err.contains("no version 3") && err.contains("1.0") && err.contains("2.0"), "{err}");
    let err = version(Some("two")).unwrap_err().to_string();
    assert!(err.contains("MAJOR or MAJOR.MINOR"), "{err}");
}
