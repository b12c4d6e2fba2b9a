//! Status codes (`ofxCore.h`).

use crate::types::OfxStatus;

/// Success.
pub const kOfxStatOK: OfxStatus = 0;
/// The action or call failed.
pub const kOfxStatFailed: OfxStatus = 1;
/// Unrecoverable failure.
pub const kOfxStatErrFatal: OfxStatus = 2;
/// Unknown status.
pub const kOfxStatErrUnknown: OfxStatus = 3;
/// A required host feature is missing.
pub const kOfxStatErrMissingHostFeature: OfxStatus = 4;
/// Unsupported request.
pub const kOfxStatErrUnsupported: OfxStatus = 5;
/// The object already exists.
pub const kOfxStatErrExists: OfxStatus = 6;
/// Wrong format.
pub const kOfxStatErrFormat: OfxStatus = 7;
/// Out of memory.
pub const kOfxStatErrMemory: OfxStatus = 8;
/// Bad handle.
pub const kOfxStatErrBadHandle: OfxStatus = 9;
/// Bad index.
pub const kOfxStatErrBadIndex: OfxStatus = 10;
/// Bad value.
pub const kOfxStatErrValue: OfxStatus = 11;
/// "Yes" reply.
pub const kOfxStatReplyYes: OfxStatus = 12;
/// "No" reply.
pub const kOfxStatReplyNo: OfxStatus = 13;
/// The action is not handled: the host applies its default behaviour.
pub const kOfxStatReplyDefault: OfxStatus = 14;
/// The plugin is not licensed.
pub const kOfxStatErrUnlicensed: OfxStatus = 15;

/// The C name of a status code (`"kOfxStatReplyDefault"`), for messages and logs.
pub fn status_name(status: OfxStatus) -> &'static str {
    match status {
        kOfxStatOK => "kOfxStatOK",
        kOfxStatFailed => "kOfxStatFailed",
        kOfxStatErrFatal => "kOfxStatErrFatal",
        kOfxStatErrUnknown => "kOfxStatErrUnknown",
        kOfxStatErrMissingHostFeature => "kOfxStatErrMissingHostFeature",
        kOfxStatErrUnsupported => "kOfxStatErrUnsupported",
        kOfxStatErrExists => "kOfxStatErrExists",
        kOfxStatErrFormat => "kOfxStatErrFormat",
        kOfxStatErrMemory => "kOfxStatErrMemory",
        kOfxStatErrBadHandle => "kOfxStatErrBadHandle",
        kOfxStatErrBadIndex => "kOfxStatErrBadIndex",
        kOfxStatErrValue => "kOfxStatErrValue",
        kOfxStatReplyYes => "kOfxStatReplyYes",
        kOfxStatReplyNo => "kOfxStatReplyNo",
        kOfxStatReplyDefault => "kOfxStatReplyDefault",
        kOfxStatErrUnlicensed => "kOfxStatErrUnlicensed",
        _ => "unknown OfxStatus",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_values_follow_the_header_order() {
        let in_order = [
            kOfxStatOK,
            kOfxStatFailed,
            kOfxStatErrFatal,
            kOfxStatErrUnknown,
            kOfxStatErrMissingHostFeature,
            kOfxStatErrUnsupported,
            kOfxStatErrExists,
            kOfxStatErrFormat,
            kOfxStatErrMemory,
            kOfxStatErrBadHandle,
            kOfxStatErrBadIndex,
            kOfxStatErrValue,
            kOfxStatReplyYes,
            kOfxStatReplyNo,
            kOfxStatReplyDefault,
            kOfxStatErrUnlicensed,
        ];
        for (expected, status) in in_order.into_iter().enumerate() {
            assert_eq!(status, expected as OfxStatus, "{}", status_name(status));
        }
        assert_eq!(status_name(14), "kOfxStatReplyDefault");
        assert_eq!(status_name(99), "unknown OfxStatus");
    }
}
