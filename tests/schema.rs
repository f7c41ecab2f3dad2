//! The committed JSON Schema is the one the Rust types generate.

#[test]
fn committed_schema_is_current() {
    let path = std::path::Path::new("schema/scene.schema.json");
    let generated = ronray::scene::format::json_schema();
    if std::env::var_os("UPDATE_SCHEMA").is_some() {
        std::fs::write(path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(path).expect("schema/scene.schema.json exists");
    assert!(
        committed == generated,
        "schema/scene.schema.json is stale: regenerate it with `cargo run -- schema -o schema/scene.schema.json` \
         (or UPDATE_SCHEMA=1 cargo test --test schema)"
    );
}

#[test]
fn schema_describes_every_field() {
    let schema: serde_json::Value =
        serde_json::from_str(&ronray::scene::format::json_schema()).unwrap();
    // Every property of every object in the schema carries a description from the doc comments.
    fn walk(v: &serde_json::Value, path: &str, missing: &mut Vec<String>) {
        match v {
            serde_json::Value::Object(map) => {
                if let Some(serde_json::Value::Object(props)) = map.get("properties") {
                    // An enum variant is a one-property object; its description sits on it.
                    let variant_wrapper = props.len() == 1 && map.contains_key("description");
                    for (name, p) in props.iter().filter(|_| !variant_wrapper) {
                        if p.get("description").is_none() {
                            missing.push(format!("{path}.{name}"));
                        }
                    }
                }
                for (k, child) in map {
                    walk(child, &format!("{path}/{k}"), missing);
                }
            }
            serde_json::Value::Array(items) => {
                for (i, child) in items.iter().enumerate() {
                    walk(child, &format!("{path}[{i}]"), missing);
                }
            }
            _ => {}
        }
    }
    let mut missing = Vec::new();
    walk(&schema, "", &mut missing);
    assert!(
        missing.is_empty(),
        "fields without a description: {missing:?}"
    );
}
