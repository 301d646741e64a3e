//! Keywords given as a preset name or as an object of fields over a preset (`perturbation=`,
//! `compliance=`): the expansion of such a keyword in a configuration override into the preset's
//! fields with the given ones over them, each given field checked by the keyword's own rule so that an
//! error names `keyword.field`, not the whole configuration.

use serde::Serialize;

use crate::error::{Error, Result};

/// One preset keyword: its name in the override, the preset a bare field object sits over, the
/// preset names (for errors) and how a preset is built.
pub(crate) struct PresetKeyword<'a, P> {
    /// The override's key, e.g. `"perturbation"`.
    pub key: &'a str,
    /// The preset a field object without `"preset"` sits over.
    pub default_preset: &'a str,
    /// The allowed preset names, quoted and comma-separated (for error messages).
    pub presets: &'a str,
    /// The preset of a name (an error names the allowed ones).
    pub preset: fn(&str) -> Result<P>,
}

impl<P: Serialize> PresetKeyword<'_, P> {
    /// Replaces `overrides[key]` (if present) by the full field object. `check(field, default, value)`
    /// returns what is allowed when `value` does not fit the field whose preset value is `default`.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] for an unknown preset or field, a non-string preset, a value that is
    /// neither a preset name nor an object, or a field that `check` rejects.
    pub fn expand(
        &self,
        overrides: &mut serde_json::Value,
        check: impl Fn(
            &str,
            &serde_json::Value,
            &serde_json::Value,
        ) -> std::result::Result<(), &'static str>,
    ) -> Result<()> {
        let Some(slot) = overrides.get_mut(self.key) else {
            return Ok(());
        };
        let (name, fields) = self.split(slot)?;
        let mut base = match serde_json::to_value((self.preset)(&name)?) {
            Ok(serde_json::Value::Object(map)) => map,
            _ => serde_json::Map::new(),
        };
        for (k, v) in fields {
            let Some(default) = base.get(&k) else {
                let mut allowed: Vec<&str> = base.keys().map(|s| s.as_str()).collect();
                allowed.push("preset");
                allowed.sort_unstable();
                return Err(Error::InvalidOption {
                    name: format!("{}.{k}", self.key),
                    value: "(unknown option)".into(),
                    allowed: allowed.join(", "),
                });
            };
            if let Err(allowed) = check(&k, default, &v) {
                return Err(Error::InvalidOption {
                    name: format!("{}.{k}", self.key),
                    value: v.to_string(),
                    allowed: allowed.into(),
                });
            }
            base.insert(k, v);
        }
        *slot = serde_json::Value::Object(base);
        Ok(())
    }

    /// The preset name and the given fields of the keyword's value.
    fn split(
        &self,
        slot: &serde_json::Value,
    ) -> Result<(String, serde_json::Map<String, serde_json::Value>)> {
        match slot {
            serde_json::Value::String(s) => Ok((s.clone(), serde_json::Map::new())),
            serde_json::Value::Object(map) => {
                let mut fields = map.clone();
                let name = match fields.remove("preset") {
                    None => self.default_preset.to_string(),
                    Some(serde_json::Value::String(s)) => s,
                    Some(other) => {
                        return Err(Error::InvalidOption {
                            name: format!("{}.preset", self.key),
                            value: other.to_string(),
                            allowed: self.presets.into(),
                        })
                    }
                };
                Ok((name, fields))
            }
            other => Err(Error::InvalidOption {
                name: self.key.into(),
                value: other.to_string(),
                allowed: format!("a preset name ({}) or an object of fields", self.presets),
            }),
        }
    }
}
