//! The core's single error type. The binding crate maps each variant to one Python
//! exception class, so variants carry the offending field or value as data.

use thiserror::Error;

/// Every failure a caller of the core can see.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// A configuration key that no parameter struct knows.
    #[error("unknown configuration key `{field}`: {reason}")]
    UnknownKey { field: String, reason: String },
    /// A configuration value of the wrong JSON type (a string for a number, ...).
    #[error("configuration key `{field}` has the wrong type: {reason}")]
    ConfigType { field: String, reason: String },
    /// A well-typed value that is physically or logically invalid.
    #[error("invalid configuration value for `{field}`: {reason}")]
    Config { field: String, reason: String },
    /// A saved state that cannot be restored: from another format version, or with a
    /// value its configuration, its episode seed or its own invariants rule out.
    #[error("invalid saved state at `{field}`: {reason}")]
    State { field: String, reason: String },
    /// An action that cannot be applied (wrong length, NaN or inf).
    #[error("invalid action: {reason}")]
    Action { reason: String },
    /// `step` was called before the first `reset`.
    #[error("step() called before reset(): call reset() first")]
    ResetNeeded,
    /// `step` was called after the episode terminated or was truncated.
    #[error("the episode has ended (terminated or truncated): call reset() before stepping again")]
    EpisodeOver,
    /// A batch without autoreset was stepped while env `env` had ended.
    #[error(
        "env {env} of the batch has ended (or was never reset) and autoreset is disabled: \
         reset it with reset(options={{'reset_mask': mask}}) before stepping"
    )]
    BatchEnvOver { env: usize },
    /// A policy export ([`crate::policy`]) that cannot be loaded or does not fit: the
    /// file at fault and the manifest field or tensor name.
    #[error("policy export `{file}`: `{field}`: {reason}")]
    Policy {
        file: String,
        field: String,
        reason: String,
    },
}

impl CoreError {
    /// Shorthand for a [`CoreError::Config`].
    pub fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        CoreError::Config {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Shorthand for a [`CoreError::Policy`].
    pub fn policy(file: impl Into<String>, field: impl Into<String>, reason: impl Into<String>) -> Self {
        CoreError::Policy {
            file: file.into(),
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Result alias used across the core.
pub type CoreResult<T> = Result<T, CoreError>;
