//! The one error type of configuration checks: which field is wrong, as a path in the
//! config file (`problem.wheel_section.modal.max_element_size`, `genes[2].upper`), and
//! what is allowed. Checks of a nested table name the field inside the table; the caller
//! that knows where the table sits prefixes its path with [`FieldError::within`].

use thiserror::Error;

/// An invalid config value: the field's path and what it must be.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
#[error("{field}: {message}")]
pub struct FieldError {
    pub field: String,
    pub message: String,
}

impl FieldError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error for a field of the table at `prefix` (`modal` + `max_element_size`
    /// gives `modal.max_element_size`; an empty field names the table itself).
    pub fn within(self, prefix: &str) -> Self {
        let field = match (prefix.is_empty(), self.field.is_empty()) {
            (true, _) => self.field,
            (false, true) => prefix.to_string(),
            (false, false) if self.field.starts_with('[') => format!("{prefix}{}", self.field),
            (false, false) => format!("{prefix}.{}", self.field),
        };
        Self { field, ..self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_prefixes_the_path() {
        let e = FieldError::new("max_element_size", "too small");
        assert_eq!(e.clone().within("modal").field, "modal.max_element_size");
        assert_eq!(
            e.within("modal").within("problem.wheel_section").field,
            "problem.wheel_section.modal.max_element_size"
        );
        assert_eq!(FieldError::new("", "bad").within("wheel").field, "wheel");
        assert_eq!(
            FieldError::new("[1]", "bad").within("genes").field,
            "genes[1]"
        );
        assert_eq!(FieldError::new("x", "bad").within("").field, "x");
    }
}
