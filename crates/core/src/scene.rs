//! A procedural rectified stereo scene with exact ground truth at any alpha.
