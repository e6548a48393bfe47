//! # gaitrt-features
//!
//! Causal, per-frame gait features from three rigid bodies: the waist (base) and both feet.
//! One frame in, one 34-value state vector out, in microseconds; the batch function runs
//! the same code over a whole recording, so both ways give identical results.
//!
//! ## Frames and axes
//! Input positions are metres in the source's world axes; [`geometry::UpAxis`] says which
//! axis is up (Y for Motive, NatNet, BVH and ASF/AMC; Z for most lab data). Internally the
//! world is Z-up. Every output vector is expressed in the base's **heading frame**: x
//! forward, y left, z up, i.e. the world vector rotated about the vertical by minus the
//! base yaw. The same motion therefore gives the same features whichever way the person
//! faces. The yaw comes from the base orientation (its `forward_axis` projected on the
//! floor), or, without orientation ([`config::HeadingSource::Feet`]), from the smoothed
//! pelvis velocity while moving, with the feet telling forward from backward (the left
//! foot is on the left), and from the line between the feet when slow. The feet alone do
//! not do while walking: their fore-aft swing (+-0.6 m) dwarfs their lateral spacing.
//!
//! ## Filtering (causal, real timestamps)
//! Each position goes through two cascaded first-order low-passes (default cut-off 6 Hz,
//! the usual gait-kinematics choice), then a backward difference over the actual frame
//! interval and one more first-order low-pass (6 Hz) gives the velocity; the same on the
//! velocity gives the acceleration. The orientation is smoothed the same way (normalised
//! linear interpolation), and the angular velocity is the rotation between consecutive
//! smoothed orientations over the interval, low-passed. Every filter is discretised
//! exactly for each frame's interval, so dropped frames and jitter need no special case.
//! The smoothing delays the velocity by about 3 time constants (80 ms at 6 Hz) and the
//! acceleration by about 4 (106 ms).
//!
//! ## The state vector (see [`FEATURE_NAMES`])
//! 1. base linear velocity (3), base angular velocity (3), base linear acceleration (3);
//! 2. left foot velocity (3), acceleration (3), position relative to the base (3);
//! 3. right foot: the same 9;
//! 4. step length, step width, step height, maximum foot height;
//! 5. left and right contact probability, support phase (0 single, 1 double, 2 flight).
//!
//! Angular velocity without orientation is `(0, 0, yaw rate of the feet heading)`.
//!
//! **Step metrics** are taken when a foot that struck (its contact state turned on) comes
//! to rest, and held until the next: with `d` the striking foot's footprint minus the other
//! foot's footprint (where each last stood still), in the heading frame, step length =
//! `d.x` (negative when stepping backwards), step width = `|d.y|`, step height = `d.z` (the stair rise when climbing step over step, negative going down).
//! They are zero until the first strike, and return to zero once both feet have been in
//! contact for `step_rest_s` (default 0.6 s): a person standing takes no step.
//!
//! **Maximum foot height** is the largest height of either foot above its own ground
//! estimate over the last `max_height_horizon_s` (default 1 s, about one stride).
//!
//! **Contact** is described in [`contact`]: foot speed and height above a per-foot ground
//! estimate that follows stairs and steps. The support phase uses the contact states with
//! hysteresis (on above 0.6, off below 0.4).
//!
//! ## Units
//! By default every value is in metres, seconds and radians. With `units = Body` (what the
//! shipped models read) the vector is in the dimensionless body units of
//! [`body_scale`]: lengths over a leg length estimated from the stream, speeds over
//! `sqrt(g L)`, rates times `sqrt(L / g)`, accelerations over `g`, the feet's position
//! relative to the base taken from running posture baselines. The same motion by a taller
//! or shorter person, or with the waist body worn higher or further forward, then gives
//! (nearly) the same vector.
//!
//! ## Gaps and validity
//! A body is occluded when its valid flag is false or a coordinate is not finite (and the
//! base, when the heading comes from the orientation, also when its quaternion is missing).
//! Up to `max_gap_s` (default 0.1 s) its position is extrapolated at its last velocity and
//! its orientation held; the frames stay valid. Past that the body is held still (its
//! derivatives decay to zero, never a spike) and frames are invalid; when it is seen
//! again, its filters restart from the new sample and frames stay invalid for `settle_s`
//! (default 0.25 s), as they do at the start of a stream. Outputs are always finite. A
//! frame whose time is not after the previous one is rejected with an error and changes
//! nothing.

pub mod body_scale;
pub mod config;
pub mod contact;
pub mod error;
pub mod extractor;
pub mod filters;
pub mod geometry;
pub mod tracks;

#[cfg(feature = "python")]
mod python;

pub use body_scale::Units;
pub use config::{Config, HeadingSource};
pub use error::FeatureError;
pub use extractor::{extract_batch, extract_into, Extractor, Frame, Output, FEATURE_NAMES, FEATURE_VERSION, N_FEATURES};
pub use geometry::UpAxis;
