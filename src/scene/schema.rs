//! The scene format's JSON Schema, generated from the types in [`super::format`], and what
//! the loader reads back from it (a field's minimum), so that no such fact is written twice.

use super::format::SceneDef;
use crate::diagnostic::path::Segment;
use crate::scene::ScenePath;
use serde_json::Value;
use std::sync::OnceLock;

/// The JSON Schema of the scene format, as `ronray schema` prints it.
///
/// A field that may be left out of the file but that the checks then refuse (a shader, an
/// OBJ's offset: [`super::format::Maybe`], checked after reading so that the spec's error
/// order holds) is listed as required, without the `null` default schemars derives for it.
#[must_use]
pub fn json_schema() -> String {
    // `Schema` prints its keywords in their usual order (`$schema`, `title`, ...).
    let printed = schemars::Schema::try_from(schema().clone()).expect("an object");
    let mut s = serde_json::to_string_pretty(&printed).expect("a schema serialises");
    s.push('\n');
    s
}

fn schema() -> &'static Value {
    static SCHEMA: OnceLock<Value> = OnceLock::new();
    SCHEMA.get_or_init(|| {
        let mut v = serde_json::to_value(schemars::schema_for!(SceneDef)).expect("a schema");
        require_maybes(&mut v);
        v
    })
}

/// Moves every property whose default is `null` but whose schema admits no `null` (a
/// `Maybe`; an `Option`'s schema admits `null`) into its object's `required`.
fn require_maybes(v: &mut Value) {
    match v {
        Value::Object(map) => {
            let mut required = Vec::new();
            if let Some(Value::Object(props)) = map.get_mut("properties") {
                for (name, p) in props.iter_mut() {
                    let null_default = p.get("default") == Some(&Value::Null);
                    if null_default && !admits_null(p) {
                        p.as_object_mut()
                            .expect("a property schema")
                            .remove("default");
                        required.push(Value::String(name.clone()));
                    }
                }
            }
            if !required.is_empty() {
                let list = map
                    .entry("required")
                    .or_insert_with(|| Value::Array(Vec::new()));
                if let Value::Array(list) = list {
                    list.extend(required);
                    list.sort_by(|a, b| a.as_str().cmp(&b.as_str()));
                }
            }
            map.values_mut().for_each(require_maybes);
        }
        Value::Array(items) => items.iter_mut().for_each(require_maybes),
        _ => {}
    }
}

fn admits_null(p: &Value) -> bool {
    let is_null =
        |t: &Value| t == "null" || t.as_array().is_some_and(|a| a.contains(&"null".into()));
    p.get("type").is_some_and(is_null)
        || ["anyOf", "oneOf"].iter().any(|k| {
            p.get(*k)
                .and_then(Value::as_array)
                .is_some_and(|alts| alts.iter().any(|a| a.get("type").is_some_and(is_null)))
        })
}

/// The schema's `minimum` for the value at `path` (`image.samples`: 1), if the schema
/// gives one: messages about a number out of range quote it.
#[must_use]
pub fn minimum_at(path: &ScenePath) -> Option<f64> {
    let root = schema();
    let mut here = vec![root];
    for segment in path.segments() {
        let mut next = Vec::new();
        for c in here.iter().flat_map(|c| alternatives(root, c)) {
            match segment {
                Segment::Field(name) => {
                    if let Some(p) = c.get("properties").and_then(|p| p.get(name)) {
                        next.push(p);
                    }
                    // An enum variant `{ "Sphere": { ... } }`: its fields sit one level down.
                    if let Some(Value::Object(props)) = c.get("properties")
                        && props.len() == 1
                    {
                        for inner in props.values().flat_map(|v| alternatives(root, v)) {
                            if let Some(p) = inner.get("properties").and_then(|p| p.get(name)) {
                                next.push(p);
                            }
                        }
                    }
                }
                Segment::Index(i) => {
                    if let Some(p) = c.get("prefixItems").and_then(|p| p.get(*i)) {
                        next.push(p);
                    } else if let Some(p) = c.get("items") {
                        next.push(p);
                    }
                }
                Segment::Key(_) => {
                    if let Some(p) = c.get("additionalProperties") {
                        next.push(p);
                    }
                }
            }
        }
        here = next;
    }
    here.iter()
        .flat_map(|c| alternatives(root, c))
        .filter_map(|c| c.get("minimum").and_then(Value::as_f64))
        .reduce(f64::min)
}

/// `v` with its `$ref`s resolved and its `anyOf`/`oneOf`/`allOf` alternatives spread out.
fn alternatives<'a>(root: &'a Value, v: &'a Value) -> Vec<&'a Value> {
    let mut out = Vec::new();
    let mut stack = vec![v];
    while let Some(v) = stack.pop() {
        if let Some(r) = v.get("$ref").and_then(Value::as_str)
            && let Some(name) = r.strip_prefix("#/$defs/")
            && let Some(def) = root.get("$defs").and_then(|d| d.get(name))
        {
            stack.push(def);
        }
        for k in ["anyOf", "oneOf", "allOf"] {
            if let Some(Value::Array(alts)) = v.get(k) {
                stack.extend(alts.iter());
            }
        }
        out.push(v);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(fields: &[&str]) -> ScenePath {
        fields
            .iter()
            .fold(ScenePath::root(), |p, f| match f.parse() {
                Ok(i) => p.index(i),
                Err(_) => p.field(f),
            })
    }

    #[test]
    fn minimums_come_from_the_types() {
        assert_eq!(minimum_at(&path(&["image", "samples"])), Some(1.0));
        assert_eq!(minimum_at(&path(&["image", "width"])), Some(1.0));
        assert_eq!(
            minimum_at(&path(&["image", "adaptive", "depth"])),
            Some(1.0)
        );
        assert_eq!(minimum_at(&path(&["camera", "distance"])), None);
    }

    #[test]
    fn fields_checked_after_reading_are_required_in_the_schema() {
        let v: Value = serde_json::from_str(&json_schema()).unwrap();
        let text = v.to_string();
        assert!(
            !text.contains("\"default\":null,\"description\":\"Its shader"),
            "{text}"
        );
        let sphere = &v["$defs"]["ObjectDef"]["oneOf"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["properties"].get("Sphere").is_some())
            .unwrap()["properties"]["Sphere"];
        let required: Vec<&str> = sphere["required"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(Value::as_str)
            .collect();
        assert!(required.contains(&"shader"), "{sphere}");
        assert!(sphere["properties"]["shader"].get("default").is_none());
        // An Option keeps its null default and stays optional.
        assert_eq!(
            v["$defs"]["ImageDef"]["properties"]["adaptive"]["default"],
            Value::Null
        );
    }
}
