//! The crate's layout, checked on its own source: the stages depend on each other in one
//! direction, in the order they run ([`STAGES`]: each uses only those before it), the
//! matchers, their search range, their refinement and border fill, the retargeting plan, the temporal filter and the optical flow sit beside
//! that line ([`BESIDE`]: they use no stage after `backward_map`), and the shared basics ([`BASICS`]) use neither.
//!
//! A module uses another when its code (comments aside) names a path `crate::other…`, also
//! inside a `crate::{…}` group, or `super::other…`. Every file of the crate is listed here,
//! and a test checks that every `mod` declaration's file is, so a new file cannot escape.

/// The stages, in the order they run: each may use only the stages before it.
const STAGES: [&str; 6] = ["backward_map", "sampling", "synthesis", "channels", "confidence", "diffusion"];
/// Beside the stages: they may use the first stage (its disparity filling, its maps), no later
/// one.
const BESIDE: [&str; 10] = [
    "matcher",
    "refine",
    "subpixel",
    "border_fill",
    "sgm",
    "search_range",
    "disparities",
    "retarget",
    "temporal",
    "flow",
];
/// What every module may use; they use no stage and nothing beside the stages.
const BASICS: [&str; 10] = [
    "error",
    "image",
    "param",
    "small_float",
    "motion",
    "scene",
    "metrics",
    "disparity_check",
    "nuke",
    "colour",
];

/// Every source file of the crate, by its path under `src/`.
const SOURCES: &[(&str, &str)] = &[
    ("lib.rs", include_str!("lib.rs")),
    ("layout.rs", include_str!("layout.rs")),
    ("backward_map.rs", include_str!("backward_map.rs")),
    ("backward_map/beyond.rs", include_str!("backward_map/beyond.rs")),
    ("backward_map/growth.rs", include_str!("backward_map/growth.rs")),
    ("backward_map/mode.rs", include_str!("backward_map/mode.rs")),
    ("backward_map/reference.rs", include_str!("backward_map/reference.rs")),
    ("sampling.rs", include_str!("sampling.rs")),
    ("synthesis.rs", include_str!("synthesis.rs")),
    ("synthesis/hole_mean.rs", include_str!("synthesis/hole_mean.rs")),
    ("synthesis/reference.rs", include_str!("synthesis/reference.rs")),
    ("channels.rs", include_str!("channels.rs")),
    ("confidence.rs", include_str!("confidence.rs")),
    ("confidence/evidence.rs", include_str!("confidence/evidence.rs")),
    ("confidence/reference.rs", include_str!("confidence/reference.rs")),
    ("confidence/select.rs", include_str!("confidence/select.rs")),
    ("confidence/tests.rs", include_str!("confidence/tests.rs")),
    ("diffusion.rs", include_str!("diffusion.rs")),
    ("diffusion/chebyshev.rs", include_str!("diffusion/chebyshev.rs")),
    ("diffusion/operator.rs", include_str!("diffusion/operator.rs")),
    ("diffusion/tests.rs", include_str!("diffusion/tests.rs")),
    ("matcher.rs", include_str!("matcher.rs")),
    ("refine.rs", include_str!("refine.rs")),
    ("refine/reference.rs", include_str!("refine/reference.rs")),
    ("subpixel.rs", include_str!("subpixel.rs")),
    ("border_fill.rs", include_str!("border_fill.rs")),
    ("sgm.rs", include_str!("sgm.rs")),
    ("sgm/reference.rs", include_str!("sgm/reference.rs")),
    ("search_range.rs", include_str!("search_range.rs")),
    ("disparities.rs", include_str!("disparities.rs")),
    ("retarget.rs", include_str!("retarget.rs")),
    ("frame.rs", include_str!("frame.rs")),
    ("error.rs", include_str!("error.rs")),
    ("image.rs", include_str!("image.rs")),
    ("param.rs", include_str!("param.rs")),
    ("small_float.rs", include_str!("small_float.rs")),
    ("motion.rs", include_str!("motion.rs")),
    ("scene.rs", include_str!("scene.rs")),
    ("scene/sequence.rs", include_str!("scene/sequence.rs")),
    ("metrics.rs", include_str!("metrics.rs")),
    ("temporal.rs", include_str!("temporal.rs")),
    ("flow.rs", include_str!("flow.rs")),
    ("flow/patches.rs", include_str!("flow/patches.rs")),
    ("flow/pyramid.rs", include_str!("flow/pyramid.rs")),
    ("flow/variational.rs", include_str!("flow/variational.rs")),
    ("disparity_check.rs", include_str!("disparity_check.rs")),
    ("nuke.rs", include_str!("nuke.rs")),
    ("colour.rs", include_str!("colour.rs")),
];

/// The top-level module a file belongs to (`confidence/select.rs` → `confidence`).
fn module_of(path: &str) -> &str {
    path.split(['/', '.']).next().unwrap_or(path)
}

/// The modules that `module` must not use.
fn forbidden_for(module: &str) -> Vec<&'static str> {
    if let Some(position) = STAGES.iter().position(|&stage| stage == module) {
        STAGES[position + 1..].to_vec()
    } else if BESIDE.contains(&module) {
        STAGES[1..].to_vec()
    } else if BASICS.contains(&module) {
        STAGES.iter().chain(&BESIDE).copied().collect()
    } else {
        Vec::new()
    }
}

/// The source without its comments (line comments, doc comments included).
fn code_lines(source: &str) -> impl Iterator<Item = &str> {
    source.lines().map(|line| line.split("//").next().unwrap_or(line))
}

/// The leading identifier of `text`.
fn identifier(text: &str) -> &str {
    let end = text.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(text.len());
    &text[..end]
}

/// The first segments of the paths in a `{…}` group (`text` starts after the `{`): the
/// identifier that starts each of its top-level items.
fn group_heads(text: &str) -> Vec<&str> {
    let mut heads = vec![identifier(text.trim_start())];
    let mut depth = 0;
    for (index, c) in text.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => break,
            '}' => depth -= 1,
            ',' if depth == 0 => heads.push(identifier(text[index + 1..].trim_start())),
            _ => {}
        }
    }
    heads
}

/// The crate-level modules `source` names, sorted, each once: after `crate::` (or inside a
/// `crate::{…}` group), and after `super::` (chains of `super::` skipped) when the name is a
/// module of the crate.
fn used_modules(source: &str) -> Vec<String> {
    let code: String = code_lines(source).collect::<Vec<_>>().join("\n");
    let modules: Vec<&str> = STAGES.iter().chain(&BESIDE).chain(&BASICS).copied().collect();
    let mut used = Vec::new();
    for (prefix, only_modules) in [("crate::", false), ("super::", true)] {
        for (index, _) in code.match_indices(prefix) {
            let mut rest = &code[index + prefix.len()..];
            while let Some(after) = rest.strip_prefix("super::") {
                rest = after;
            }
            let names = match rest.strip_prefix('{') {
                Some(group) => group_heads(group),
                None => vec![identifier(rest)],
            };
            let names = names.into_iter().filter(|name| !only_modules || modules.contains(name));
            used.extend(names.map(str::to_owned));
        }
    }
    used.sort();
    used.dedup();
    used
}

/// Every use of a forbidden module in `sources`, as `file uses module`.
fn violations(sources: &[(&str, &str)]) -> Vec<String> {
    let mut found = Vec::new();
    for &(path, source) in sources {
        let forbidden = forbidden_for(module_of(path));
        for module in used_modules(source) {
            if forbidden.contains(&module.as_str()) {
                found.push(format!("{path} uses {module}"));
            }
        }
    }
    found
}

/// The files of the `mod name;` declarations in the file at `path`.
fn declared_files(path: &str, source: &str) -> Vec<String> {
    let directory = match path {
        "lib.rs" => String::new(),
        _ => format!("{}/", path.trim_end_matches(".rs")),
    };
    code_lines(source)
        .filter_map(|line| {
            let declaration = line.trim().strip_suffix(';')?;
            let (before, name) = declaration.rsplit_once("mod ")?;
            let declares = (before.is_empty() || before.ends_with(' ')) && identifier(name) == name;
            declares.then(|| format!("{directory}{name}.rs"))
        })
        .collect()
}

#[test]
fn stage_modules_use_only_the_modules_to_their_left() {
    let found = violations(SOURCES);
    assert!(found.is_empty(), "modules used against the layout: {found:?}");
}

#[test]
fn every_module_file_is_checked() {
    let listed: Vec<&str> = SOURCES.iter().map(|&(path, _)| path).collect();
    for &(path, source) in SOURCES {
        for file in declared_files(path, source) {
            assert!(listed.contains(&file.as_str()), "{path} declares {file}, which is not in SOURCES");
        }
    }
    // The declarations are found: the crate root's, a stage's and a private test module's.
    assert!(declared_files("lib.rs", SOURCES[0].1).contains(&"sampling.rs".to_owned()));
    let confidence = declared_files("confidence.rs", include_str!("confidence.rs"));
    assert!(confidence.contains(&"confidence/select.rs".to_owned()), "{confidence:?}");
    assert!(confidence.contains(&"confidence/tests.rs".to_owned()), "{confidence:?}");
}

#[test]
fn uses_against_the_layout_are_found() {
    let source = "use super::{Band, Views};\n\
                  use crate::image::Plane;\n\
                  // crate::diffusion in a comment is no use\n\
                  use crate::{error::Result, synthesis::{Synthesis, Visibility}};\n\
                  fn f() { super::super::confidence::confidence(); }\n";
    assert_eq!(used_modules(source), ["confidence", "error", "image", "synthesis"]);
    let found = violations(&[("sampling.rs", source), ("confidence/tests.rs", source)]);
    assert_eq!(found, ["sampling.rs uses confidence", "sampling.rs uses synthesis"]);
    assert_eq!(violations(&[("matcher.rs", "use crate::backward_map::x;")]), Vec::<String>::new());
    assert_eq!(violations(&[("refine.rs", "crate::sampling::x")]), ["refine.rs uses sampling"]);
    assert_eq!(violations(&[("image.rs", "crate::matcher::x")]), ["image.rs uses matcher"]);
}
