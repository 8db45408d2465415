//! Configuration errors and the checks shared by every config section.

use serde::de::DeserializeOwned;

/// A config value that is missing, mistyped or out of range, named by its key path
/// (for example `energy.learning.learning_rate`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{problem}", key_prefix(.key))]
pub struct ConfigError {
    pub key: String,
    pub problem: String,
}

impl ConfigError {
    pub fn new(key: impl Into<String>, problem: impl Into<String>) -> Self {
        ConfigError { key: key.into(), problem: problem.into() }
    }
}

fn key_prefix(key: &str) -> String {
    if key.is_empty() {
        String::new()
    } else {
        format!("key `{key}`: ")
    }
}

/// A config section that can check its own values. `prefix` is the key path of the section.
pub trait Validate {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError>;
}

/// Parses a YAML document into a config section and validates it. Unknown keys and wrong types
/// are refused by serde (`deny_unknown_fields`); the error names the key path.
pub fn from_yaml<T: DeserializeOwned + Validate>(text: &str, prefix: &str) -> Result<T, ConfigError> {
    let value: T = serde_yaml::from_str(text).map_err(|e| yaml_error(&e, prefix))?;
    value.validate(prefix)?;
    Ok(value)
}

/// Turns a serde_yaml error into a [`ConfigError`] whose key is the path serde_yaml reports.
pub fn yaml_error(e: &serde_yaml::Error, prefix: &str) -> ConfigError {
    let text = e.to_string();
    // serde_yaml renders errors as `path.to.key: message at line L column C` once inside a map.
    if let Some((path, rest)) = text.split_once(": ") {
        if !path.contains(' ') && !path.is_empty() && path != "." {
            return ConfigError::new(join(prefix, path), rest);
        }
    }
    let key = unknown_field(&text).map(|f| join(prefix, f)).unwrap_or_else(|| prefix.to_string());
    ConfigError::new(key, text)
}

fn unknown_field(text: &str) -> Option<&str> {
    let rest = text.split_once("unknown field `")?.1;
    Some(rest.split_once('`')?.0)
}

pub fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// `value` must be a finite number in `[lo, hi]`; `open_lo` excludes `lo` itself.
pub fn check_range(prefix: &str, key: &str, value: f64, lo: f64, hi: f64, open_lo: bool) -> Result<(), ConfigError> {
    let ok = value.is_finite() && value <= hi && (value > lo || (!open_lo && value == lo));
    if ok {
        Ok(())
    } else {
        let lo_bracket = if open_lo { '(' } else { '[' };
        let hi_text = if hi.is_infinite() { "inf)".to_string() } else { format!("{hi}]") };
        Err(ConfigError::new(join(prefix, key), format!("{value} is outside {lo_bracket}{lo}, {hi_text}")))
    }
}

pub fn check_finite(prefix: &str, key: &str, value: f64) -> Result<(), ConfigError> {
    check_range(prefix, key, value, f64::MIN, f64::MAX, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_messages_name_the_key() {
        let e = check_range("energy.learning", "learning_rate", -0.1, 0.0, 1.0, true).unwrap_err();
        assert_eq!(e.key, "energy.learning.learning_rate");
        assert!(e.to_string().contains("-0.1 is outside (0, 1]"), "{e}");
        assert!(check_range("", "x", f64::NAN, 0.0, 1.0, false).is_err());
        assert!(check_range("", "x", 0.0, 0.0, 1.0, false).is_ok());
        assert!(check_range("", "x", 0.0, 0.0, 1.0, true).is_err());
    }
}
