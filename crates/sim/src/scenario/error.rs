//! Why a scenario was refused: the field and the rule.

use thiserror::Error;

/// Why a scenario was refused.
#[derive(Debug, Error, PartialEq)]
pub enum ScenarioError {
    /// TOML syntax, unknown or missing field, wrong type.
    #[error("scenario: {0}")]
    Parse(String),
    /// A value breaks a rule.
    #[error("scenario field `{field}`: {rule}")]
    Invalid {
        /// the field
        field: String,
        /// what is wrong
        rule: String,
    },
}

pub(crate) fn invalid(field: &str, rule: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        rule: rule.into(),
    }
}
