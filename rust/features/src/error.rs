//! The one error type of the core; the Python layer maps it to `gaitrt.FeatureError`.

use std::fmt;

#[derive(Clone, Debug, PartialEq)]
pub enum FeatureError {
    /// A frame's time is not finite or not after the previous frame's.
    Time { index: Option<usize>, time: f64, previous: f64 },
    /// A configuration value out of its range.
    Config(String),
    /// Input arrays of the wrong shape (raised by the batch entry points).
    Shape(String),
}

impl fmt::Display for FeatureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FeatureError::Time { index, time, previous } => {
                let at = index.map(|i| format!("frame {i}: ")).unwrap_or_default();
                if time.is_finite() {
                    write!(f, "{at}time {time} s is not after the previous frame's {previous} s; timestamps must increase strictly")
                } else {
                    write!(f, "{at}time is {time}; timestamps must be finite seconds")
                }
            }
            FeatureError::Config(msg) => write!(f, "invalid feature configuration: {msg}"),
            FeatureError::Shape(msg) => write!(f, "{msg}"),
        }
    }
}

impl std::error::Error for FeatureError {}
