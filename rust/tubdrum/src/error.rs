//! The host crate's error: every failure a user can cause, with the field or argument named.

use std::fmt;
use tubdrum_core::ModelError;

/// What went wrong, in a form the bindings map onto the Python exception tree.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// A bad scenario file or dict: `path` is the TOML path (`spring[1].stiffness`).
    Scenario {
        /// TOML path of the offending field.
        path: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A bad argument to an analysis call (speeds, tolerances, ...).
    Argument {
        /// Argument name.
        name: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A numerical failure on valid input (singular system, no convergence).
    Numerical(String),
    /// A request refused up front because it would need too much memory or time.
    Resource(String),
    /// The call was cancelled (Ctrl-C) before it finished; see [`crate::cancel`].
    Interrupted,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Scenario { path, message } if path.is_empty() => write!(f, "{message}"),
            Error::Scenario { path, message } => write!(f, "{path}: {message}"),
            Error::Argument { name, message } => write!(f, "{name}: {message}"),
            Error::Numerical(m) | Error::Resource(m) => write!(f, "{m}"),
            Error::Interrupted => write!(f, "interrupted before the computation finished"),
        }
    }
}

impl std::error::Error for Error {}

impl Error {
    /// A scenario error at `path`.
    pub fn scenario(path: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Scenario { path: path.into(), message: message.into() }
    }
    /// An argument error.
    pub fn argument(name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Argument { name: name.into(), message: message.into() }
    }
    /// Maps a core validation error onto the scenario path it came from.
    pub fn from_model(e: ModelError) -> Self {
        use tubdrum_core::{ErrorKind, Item};
        let text = e.to_string();
        // The core's message starts with "item.field: "; keep only the description.
        let message = text.split_once(": ").map(|(_, m)| m.to_string()).unwrap_or(text.clone());
        match e.item {
            Item::Argument => Error::argument(e.field, message),
            Item::System => match e.kind {
                ErrorKind::Singular | ErrorKind::NoConvergence | ErrorKind::NonFinite => {
                    Error::Numerical(format!("{}: {}", e.field, message))
                }
                _ => Error::scenario("", format!("the machine's {}: {}", e.field, message)),
            },
            item => {
                // an element's "direction" is the way it is given, not a key; a stop's is a key
                let path = if e.field == "direction" && !matches!(item, Item::Stop(_)) { item.to_string() } else { format!("{item}.{}", e.field) };
                Error::scenario(path, message)
            }
        }
    }
}

impl From<ModelError> for Error {
    fn from(e: ModelError) -> Self {
        Error::from_model(e)
    }
}

/// Result alias of the host crate.
pub type Result<T> = std::result::Result<T, Error>;
