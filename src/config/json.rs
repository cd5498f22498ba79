//! JSON reading for configs: where a value sits (for errors), a strict
//! document reader (a key given twice is an error), the fields of a serde
//! struct, and unknown keys with a suggestion.

use std::cell::Cell;

use serde::de::{self, DeserializeOwned, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::error::{Error, Result};

/// The keys a derived `Deserialize` struct reads (serde's `FIELDS`), asked
/// of the derive itself so that no hand-kept list repeats them.
pub(crate) fn fields_of<T: DeserializeOwned>() -> &'static [&'static str] {
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> de::Deserializer<'de> for Probe<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("fields taken"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
            bytes byte_buf option unit unit_struct newtype_struct seq tuple
            tuple_struct map enum identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    // The probe always fails, once it has the fields.
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

/// Where in which file a value sits, for error messages.
pub(crate) struct At<'a> {
    pub(crate) origin: &'a str,
    pub(crate) path: String,
}

impl At<'_> {
    pub(crate) fn child(&self, key: &str) -> At<'_> {
        At {
            origin: self.origin,
            path: if self.path.is_empty() {
                key.to_owned()
            } else {
                format!("{}.{key}", self.path)
            },
        }
    }

    /// An [`Error::Config`] about the value here.
    pub(crate) fn error(&self, reason: impl Into<String>) -> Error {
        let field = if self.path.is_empty() {
            self.origin.to_owned()
        } else {
            format!("{}: {}", self.origin, self.path)
        };
        Error::Config {
            field,
            reason: reason.into(),
        }
    }

    /// The place `inner`, a path below this one (as serde_path_to_error
    /// tracks it).
    pub(crate) fn below(&self, inner: &serde_path_to_error::Path) -> At<'_> {
        use serde_path_to_error::Segment;
        let mut path = self.path.clone();
        // A run of one index (a deep nesting, up to serde_json's 128
        // levels) is written once, with its count: `[0]×128`.
        let mut segments = inner.iter().peekable();
        while let Some(segment) = segments.next() {
            match segment {
                Segment::Seq { index } => {
                    let mut run = 1;
                    while segments
                        .next_if(|s| matches!(s, Segment::Seq { index: i } if i == index))
                        .is_some()
                    {
                        run += 1;
                    }
                    match run {
                        1..=3 => path.push_str(&format!("[{index}]").repeat(run)),
                        _ => path.push_str(&format!("[{index}]×{run}")),
                    }
                }
                Segment::Map { key } | Segment::Enum { variant: key } => {
                    if !path.is_empty() {
                        path.push('.');
                    }
                    path.push_str(key);
                }
                // A key that could not be read: the path stays at its
                // object (serde_json's message has the line and column).
                Segment::Unknown => {}
            }
        }
        At {
            origin: self.origin,
            path,
        }
    }

    /// An [`Error::Json`] about the value here (`.`: the whole document).
    pub(crate) fn json(&self, source: serde_json::Error) -> Error {
        Error::Json {
            origin: self.origin.to_owned(),
            path: if self.path.is_empty() {
                ".".to_owned()
            } else {
                self.path.clone()
            },
            source,
        }
    }

    /// The value here as a `T`; a type error is an [`Error::Json`] with the
    /// path.
    pub(crate) fn read<'v, T: Deserialize<'v>>(&self, value: &'v Value) -> Result<T> {
        serde_path_to_error::deserialize(value).map_err(|e| {
            let at = self.below(e.path());
            at.json(e.into_inner())
        })
    }

    /// The value here as an object; anything else is an [`Error::Json`].
    pub(crate) fn object<'v>(&self, value: &'v Value) -> Result<&'v Map<String, Value>> {
        let unexpected = match value {
            Value::Object(object) => return Ok(object),
            Value::Null => de::Unexpected::Unit,
            Value::Bool(b) => de::Unexpected::Bool(*b),
            Value::Number(n) => match (n.as_u64(), n.as_i64()) {
                (Some(u), _) => de::Unexpected::Unsigned(u),
                (None, Some(i)) => de::Unexpected::Signed(i),
                (None, None) => de::Unexpected::Float(n.as_f64().unwrap_or(f64::NAN)),
            },
            Value::String(s) => de::Unexpected::Str(s),
            Value::Array(_) => de::Unexpected::Seq,
        };
        Err(self.json(de::Error::invalid_type(unexpected, &"an object")))
    }

    /// The settings of a `T` among `object`'s entries (`null` ones left out:
    /// they mean the default).
    pub(crate) fn read_settings<T: DeserializeOwned>(
        &self,
        object: &Map<String, Value>,
    ) -> Result<T> {
        let fields = fields_of::<T>();
        let settings: Map<String, Value> = object
            .iter()
            .filter(|(key, value)| fields.contains(&key.as_str()) && !value.is_null())
            .map(|(key, value)| (key.clone(), value.clone()))
            .collect();
        self.read(&Value::Object(settings))
    }

    /// A list of names that must not be empty.
    pub(crate) fn names(&self, names: Option<Vec<String>>) -> Result<Option<Vec<String>>> {
        match names {
            Some(names) if names.is_empty() => Err(self.error("the list is empty")),
            names => Ok(names),
        }
    }
}

/// Reads `text` as JSON, refusing a key given twice in one object (serde_json
/// would keep the last one silently).
/// A UTF-8 byte-order mark before the document is skipped, as the CSV
/// readers skip it.
pub(crate) fn read_document(text: &str, origin: &str) -> Result<Value> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    /// Builds a [`Value`], noting the first repeated key in `.0`.
    #[derive(Clone, Copy)]
    struct Strict<'a>(&'a Cell<Option<String>>);

    impl<'de> DeserializeSeed<'de> for Strict<'_> {
        type Value = Value;
        fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
            d.deserialize_any(self)
        }
    }

    impl<'de> Visitor<'de> for Strict<'_> {
        type Value = Value;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a JSON value")
        }
        fn visit_unit<E>(self) -> Result<Value, E> {
            Ok(Value::Null)
        }
        fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
            Ok(Value::Bool(v))
        }
        fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
            Ok(v.into())
        }
        fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
            Ok(v.into())
        }
        fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
            // JSON numbers are finite, so this is never null.
            Ok(v.into())
        }
        fn visit_str<E>(self, v: &str) -> Result<Value, E> {
            Ok(v.into())
        }
        fn visit_string<E>(self, v: String) -> Result<Value, E> {
            Ok(v.into())
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
            let mut items = Vec::new();
            while let Some(item) = seq.next_element_seed(self)? {
                items.push(item);
            }
            Ok(Value::Array(items))
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
            let mut object = Map::new();
            while let Some(key) = map.next_key::<String>()? {
                if object.contains_key(&key) {
                    let error = de::Error::custom(format!("duplicate key {key:?}"));
                    self.0.set(Some(key));
                    return Err(error);
                }
                let value = map.next_value_seed(self)?;
                object.insert(key, value);
            }
            Ok(Value::Object(object))
        }
    }

    let duplicate = Cell::new(None);
    let mut track = serde_path_to_error::Track::new();
    let mut json = serde_json::Deserializer::from_str(text);
    let value = Strict(&duplicate)
        .deserialize(serde_path_to_error::Deserializer::new(
            &mut json, &mut track,
        ))
        .and_then(|value| json.end().map(|()| value));
    let at = At {
        origin,
        path: String::new(),
    };
    value.map_err(|e| {
        let path = track.path();
        let at = at.below(&path);
        match duplicate.take() {
            // `path` is that of the object with the key twice.
            Some(key) => at
                .child(&key)
                .error("the key is given twice in this object; give it once"),
            None => at.json(e),
        }
    })
}

/// The closest of `candidates` to `key`, if it is a plausible misspelling.
pub(crate) fn suggestion<'a>(
    key: &str,
    candidates: impl Iterator<Item = &'a str>,
) -> Option<&'a str> {
    candidates
        .map(|c| (edit_distance(key, c), c))
        .filter(|&(d, c)| d <= 2.max(c.len() / 4))
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != b[j]))
                .min(row[j] + 1)
                .min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// Fails on a key of `object` that is neither in `ours` nor in `ignored`.
pub(crate) fn check_keys(
    at: &At,
    object: &Map<String, Value>,
    ours: &[&str],
    ignored: impl Fn(&str) -> bool,
    what: &str,
) -> Result<()> {
    for key in object.keys() {
        if ours.contains(&key.as_str()) || ignored(key) {
            continue;
        }
        let hint = suggestion(key, ours.iter().copied())
            .map(|s| format!(" (did you mean {s:?}?)"))
            .unwrap_or_default();
        return Err(at.child(key).error(format!(
            "unknown key{hint}; the keys of {what} are: {}",
            ours.join(", ")
        )));
    }
    Ok(())
}

/// `value` as a JSON object.
pub(crate) fn json_object<T: Serialize>(value: &T) -> Map<String, Value> {
    // Plain structs of numbers, strings and lists always serialise to an
    // object (a NaN becomes null).
    match serde_json::to_value(value) {
        Ok(Value::Object(object)) => object,
        _ => Map::new(),
    }
}
