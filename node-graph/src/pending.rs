//! Stand-ins for the core parameter constants (`DEFAULT` and one `ParamRange` per numeric
//! field) until the core declares them itself. The core's inherent constants take precedence
//! over these trait constants as soon as they exist; then this file is deleted.
#![allow(missing_docs, dead_code, unused_imports)]

use interaxial_core::ParamRange;
use interaxial_core::backward_map::BackwardMapParams;
use interaxial_core::confidence::ConfidenceParams;
use interaxial_core::diffusion::{DiffusionParams, Scheme};
use interaxial_core::matcher::MatchParams;

pub trait PendingBackwardMapConstants {
    const DEFAULT: BackwardMapParams = BackwardMapParams::DEFAULT;
    const ALPHA: ParamRange = ParamRange::new("alpha", -1.0, 2.0);
    const EXPANSION_THRESHOLD: ParamRange = ParamRange::new("expansion_threshold", 1.0, 100.0);
}
impl PendingBackwardMapConstants for BackwardMapParams {}

pub trait PendingMatchConstants {
    const DEFAULT: MatchParams = MatchParams { window: 9, max_disparity: 64, cross_check_tolerance: 1.0 };
    const WINDOW: ParamRange = ParamRange::new("window", 1.0, 63.0);
    const MAX_DISPARITY: ParamRange = ParamRange::new("max_disparity", 0.0, 1024.0);
    const CROSS_CHECK_TOLERANCE: ParamRange = ParamRange::new("cross_check_tolerance", 0.0, 16.0);
}
impl PendingMatchConstants for MatchParams {}

pub trait PendingConfidenceConstants {
    const DEFAULT: ConfidenceParams = ConfidenceParams::DEFAULT;
    const MAX_FRACTION: ParamRange = ParamRange::new("max_fraction", 0.0, 1.0);
}
impl PendingConfidenceConstants for ConfidenceParams {}

pub trait PendingDiffusionConstants {
    const DEFAULT: DiffusionParams = DiffusionParams::DEFAULT;
    const TIME_STEP: ParamRange = ParamRange::new("time_step", 1e-4, 10.0);
    const ITERATIONS: ParamRange = ParamRange::new("iterations", 0.0, 10000.0);
}
impl PendingDiffusionConstants for DiffusionParams {}
