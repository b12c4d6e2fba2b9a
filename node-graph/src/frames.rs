//! Frame ranges (`1-100`, `1-100x2` or `1-100:2`, `-10--1`, `1,5,10-20`) and file patterns with the
//! compositing conventions: `####` (one `#` per digit), `%04d` / `%d` for the frame number,
//! `%V` for the view name (`left`, `right`) and `%v` for its initial (`l`, `r`).
//!
//! Negative frames keep their sign inside the padded width, as `printf("%04d")` does
//! (`-001`). A frame number is padded to at most [`MAX_FRAME_WIDTH`] digits: a wider `%0Nd` or
//! run of `#` is refused when the pattern is parsed.

use std::fmt;

/// The frames a run covers, in the order given (duplicates removed, first one kept).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FrameRange {
    frames: Vec<i64>,
    text: String,
}

impl FrameRange {
    /// Parses `1-100`, `1-100x2` (or `1-100:2`, the Open Job Description spelling), `-10--1`,
    /// `1001` and comma lists of those.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut frames = Vec::new();
        for item in text.split(',').map(str::trim) {
            if item.is_empty() {
                return Err(format!("frame range `{text}` has an empty item"));
            }
            frames.extend(parse_item(item).map_err(|why| format!("frame range `{text}`: {why}"))?);
        }
        let mut seen = std::collections::HashSet::new();
        frames.retain(|frame| seen.insert(*frame));
        Ok(Self { frames, text: text.to_owned() })
    }

    /// One frame.
    pub fn single(frame: i64) -> Self {
        Self { frames: vec![frame], text: frame.to_string() }
    }

    /// The frames, in order.
    pub fn frames(&self) -> &[i64] {
        &self.frames
    }

    /// The first and last frame (the smallest and largest), if any.
    pub fn span(&self) -> Option<(i64, i64)> {
        Some((*self.frames.iter().min()?, *self.frames.iter().max()?))
    }

    /// The frames of this range that `keep` accepts, in the same order (possibly none).
    pub fn filtered(&self, keep: impl Fn(i64) -> bool) -> Self {
        let frames: Vec<i64> = self.frames.iter().copied().filter(|&frame| keep(frame)).collect();
        let text = compact(&frames);
        Self { frames, text }
    }
}

/// `frames` as a short range text: runs of consecutive frames become `a-b` (`1-4,7,9-10`).
pub fn compact(frames: &[i64]) -> String {
    let mut items = Vec::new();
    let mut index = 0;
    while index < frames.len() {
        let first = frames[index];
        let mut last = first;
        while index + 1 < frames.len() && frames[index + 1] == last + 1 {
            index += 1;
            last = frames[index];
        }
        items.push(if first == last { first.to_string() } else { format!("{first}-{last}") });
        index += 1;
    }
    items.join(",")
}

impl fmt::Display for FrameRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// Largest number of frames one range may list (a typo like `1-10000000` is an error, not
/// a run that allocates forever).
const MAX_FRAMES: i64 = 1_000_000;

fn parse_item(item: &str) -> Result<Vec<i64>, String> {
    let (span, step) = match item.split_once(['x', 'X', ':']) {
        Some((span, step)) => {
            let step: i64 =
                step.trim().parse().map_err(|_| format!("step `{step}` is not a whole number"))?;
            if step <= 0 {
                return Err(format!("step {step} must be at least 1"));
            }
            (span.trim(), step)
        }
        None => (item, 1),
    };
    let (first, last) = split_span(span)?;
    if last < first {
        return Err(format!("`{span}` ends before it starts"));
    }
    // In i128: the span of two far-apart i64 frames overflows i64.
    if (i128::from(last) - i128::from(first)) / i128::from(step) >= i128::from(MAX_FRAMES) {
        return Err(format!("`{item}` lists more than {MAX_FRAMES} frames"));
    }
    Ok((first..=last).step_by(step as usize).collect())
}

/// `a-b` or `a` where either may be negative: the separator is the first `-` that follows a digit.
fn split_span(span: &str) -> Result<(i64, i64), String> {
    let number = |text: &str| -> Result<i64, String> {
        text.trim().parse().map_err(|_| format!("`{text}` is not a frame number"))
    };
    let bytes = span.as_bytes();
    let separator = (1..bytes.len()).find(|&i| bytes[i] == b'-' && bytes[i - 1].is_ascii_digit());
    match separator {
        Some(i) => Ok((number(&span[..i])?, number(&span[i + 1..])?)),
        None => {
            let frame = number(span)?;
            Ok((frame, frame))
        }
    }
}

/// The widest a frame number may be padded (`%032d`, 32 `#`): well past the 20 characters of
/// the longest 64-bit frame number, and far below what would make a file name too long.
pub const MAX_FRAME_WIDTH: usize = 32;

/// The padding width `width` of a frame placeholder written `spelled`, unless it is too wide.
fn frame_width(text: &str, spelled: &str, width: Option<usize>) -> Result<usize, String> {
    match width {
        Some(width) if width <= MAX_FRAME_WIDTH => Ok(width),
        _ => Err(format!(
            "`{text}`: frame placeholder `{spelled}` is too wide (at most {MAX_FRAME_WIDTH} digits)"
        )),
    }
}

/// One piece of a [`FramePattern`].
#[derive(Debug, Clone, PartialEq, Eq)]
enum Piece {
    Text(String),
    Frame { width: usize },
    ViewName,
    ViewInitial,
}

/// A file name with frame and view placeholders.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FramePattern {
    pieces: Vec<Piece>,
}

/// The two views of a stereo pair, as `%V` and `%v` spell them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// `left` / `l`.
    Left,
    /// `right` / `r`.
    Right,
}

impl View {
    /// `left` or `right`.
    pub fn name(self) -> &'static str {
        match self {
            View::Left => "left",
            View::Right => "right",
        }
    }
}

impl FramePattern {
    /// Parses `####`, `%0Nd`, `%d`, `%V`, `%v`; `%%` is a literal `%`.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut pieces = Vec::new();
        let mut literal = String::new();
        let mut chars = text.chars().peekable();
        let flush = |literal: &mut String, pieces: &mut Vec<Piece>| {
            if !literal.is_empty() {
                pieces.push(Piece::Text(std::mem::take(literal)));
            }
        };
        while let Some(c) = chars.next() {
            match c {
                '#' => {
                    let mut width = 1;
                    while chars.peek() == Some(&'#') {
                        chars.next();
                        width += 1;
                    }
                    let width = frame_width(text, &"#".repeat(width), Some(width))?;
                    flush(&mut literal, &mut pieces);
                    pieces.push(Piece::Frame { width });
                }
                '%' => {
                    let mut digits = String::new();
                    while let Some(d) = chars.peek().copied().filter(char::is_ascii_digit) {
                        digits.push(d);
                        chars.next();
                    }
                    let piece = match chars.next() {
                        Some('d') if digits.is_empty() => Piece::Frame { width: 0 },
                        Some('d') => {
                            let spelled = format!("%{digits}d");
                            Piece::Frame { width: frame_width(text, &spelled, digits.parse().ok())? }
                        }
                        Some('V') if digits.is_empty() => Piece::ViewName,
                        Some('v') if digits.is_empty() => Piece::ViewInitial,
                        Some('%') if digits.is_empty() => {
                            literal.push('%');
                            continue;
                        }
                        _ => {
                            return Err(format!(
                                "`{text}`: unknown placeholder after `%` (expected %d, %04d, %V, %v or %%)"
                            ));
                        }
                    };
                    flush(&mut literal, &mut pieces);
                    pieces.push(piece);
                }
                other => literal.push(other),
            }
        }
        flush(&mut literal, &mut pieces);
        Ok(Self { pieces })
    }

    /// Whether the pattern names a different file per frame.
    pub fn has_frame(&self) -> bool {
        self.pieces.iter().any(|piece| matches!(piece, Piece::Frame { .. }))
    }

    /// Whether the pattern names a different file per view.
    pub fn has_view(&self) -> bool {
        self.pieces.iter().any(|piece| matches!(piece, Piece::ViewName | Piece::ViewInitial))
    }

    /// The file name for `frame` (ignored without a frame placeholder) and `view`.
    pub fn render(&self, frame: Option<i64>, view: Option<View>) -> String {
        let mut out = String::new();
        for piece in &self.pieces {
            match piece {
                Piece::Text(text) => out.push_str(text),
                Piece::Frame { width } => {
                    out.push_str(&format!("{:0width$}", frame.unwrap_or(0), width = *width));
                }
                Piece::ViewName => out.push_str(view.map_or("left", View::name)),
                Piece::ViewInitial => out.push_str(&view.map_or("left", View::name)[..1]),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_steps_negatives_and_lists() {
        assert_eq!(FrameRange::parse("1-5").unwrap().frames(), &[1, 2, 3, 4, 5]);
        assert_eq!(FrameRange::parse("1-10x3").unwrap().frames(), &[1, 4, 7, 10]);
        assert_eq!(FrameRange::parse("-3--1").unwrap().frames(), &[-3, -2, -1]);
        assert_eq!(FrameRange::parse("-2-1").unwrap().frames(), &[-2, -1, 0, 1]);
        assert_eq!(FrameRange::parse("7, 1-2,2").unwrap().frames(), &[7, 1, 2]);
        assert_eq!(FrameRange::parse("1001").unwrap().frames(), &[1001]);
        assert_eq!(FrameRange::parse("1-10:3").unwrap().frames(), &[1, 4, 7, 10]);
    }

    #[test]
    fn filtered_ranges_keep_order_and_read_back() {
        let range = FrameRange::parse("1-6,9,-2--1").unwrap();
        let odd = range.filtered(|frame| frame % 2 != 0);
        assert_eq!(odd.frames(), &[1, 3, 5, 9, -1]);
        let tail = range.filtered(|frame| !(0..4).contains(&frame));
        assert_eq!(tail.to_string(), "4-6,9,-2--1");
        assert_eq!(FrameRange::parse(&tail.to_string()).unwrap(), tail);
        assert!(range.filtered(|_| false).frames().is_empty());
    }

    #[test]
    fn bad_ranges_say_what_is_wrong() {
        assert!(FrameRange::parse("5-1").unwrap_err().contains("ends before it starts"));
        assert!(FrameRange::parse("1-5x0").unwrap_err().contains("step"));
        assert!(FrameRange::parse("a-b").unwrap_err().contains("not a frame number"));
        assert!(FrameRange::parse("1,,2").unwrap_err().contains("empty"));
        assert!(FrameRange::parse("1-100000000").unwrap_err().contains("more than"));
        let extremes = format!("{}-{}", i64::MIN, i64::MAX);
        assert!(FrameRange::parse(&extremes).unwrap_err().contains("more than"), "no overflow");
        assert_eq!(FrameRange::parse(&format!("{0}-{0}", i64::MAX)).unwrap().frames(), &[i64::MAX]);
    }

    #[test]
    fn patterns_follow_compositing_conventions() {
        let hashes = FramePattern::parse("shot.####.exr").unwrap();
        assert_eq!(hashes.render(Some(42), None), "shot.0042.exr");
        assert_eq!(hashes.render(Some(-1), None), "shot.-001.exr");
        let printf = FramePattern::parse("%V/shot_%v.%04d.exr").unwrap();
        assert!(printf.has_frame() && printf.has_view());
        assert_eq!(printf.render(Some(1001), Some(View::Right)), "right/shot_r.1001.exr");
        assert_eq!(FramePattern::parse("a%d%%.png").unwrap().render(Some(7), None), "a7%.png");
        assert!(!FramePattern::parse("still.png").unwrap().has_frame());
        assert!(FramePattern::parse("bad%x.png").is_err());
    }

    #[test]
    fn frame_widths_past_the_limit_are_refused_when_parsed() {
        let widest = format!("a.%0{MAX_FRAME_WIDTH}d.png");
        assert_eq!(FramePattern::parse(&widest).unwrap().render(Some(7), None).len(), MAX_FRAME_WIDTH + 6);
        for text in
            ["left.%4294967296d.png", "left.%65536d.png", "a.%033d.png", "a.%99999999999999999999999d"]
        {
            let err = FramePattern::parse(text).unwrap_err();
            assert!(err.contains("is too wide (at most 32 digits)"), "{text}: {err}");
        }
        let hashes = "#".repeat(MAX_FRAME_WIDTH + 1);
        let err = FramePattern::parse(&format!("a.{hashes}.exr")).unwrap_err();
        assert!(err.contains(&format!("`{hashes}` is too wide")), "{err}");
    }
}
