//! Metrics: named numbers, each with its unit and the definition it implements, nested by
//! dotted name (`arm.dominant_frequency_hz`) as `metrics.json` holds them. A non-finite value
//! is kept as JSON `null`, never written as a number.

use serde_json::{json, Map, Value as Json};

/// Collected metrics, nested by dotted name.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Metrics {
    root: Map<String, Json>,
}

/// The object that holds the last part of a dotted `name`, made on the way where missing (a
/// number standing where an inner name needs an object is replaced by one).
fn parent_of<'a>(
    root: &'a mut Map<String, Json>,
    name: &str,
) -> (&'a mut Map<String, Json>, String) {
    let mut parts: Vec<&str> = name.split('.').collect();
    let leaf = parts.pop().unwrap_or_default().to_string();
    let mut node = root;
    for p in parts {
        let entry = node
            .entry(p.to_string())
            .or_insert_with(|| Json::Object(Map::new()));
        if !entry.is_object() {
            *entry = Json::Object(Map::new());
        }
        node = match entry {
            Json::Object(o) => o,
            _ => unreachable!("made an object just above"),
        };
    }
    (node, leaf)
}

impl Metrics {
    /// Adds `name` (dotted) with its value, unit and definition.
    pub fn add(&mut self, name: &str, value: f64, unit: &str, definition: &str) {
        let v = if value.is_finite() {
            json!(value)
        } else {
            Json::Null
        };
        let (node, leaf) = parent_of(&mut self.root, name);
        node.insert(
            leaf,
            json!({ "value": v, "unit": unit, "definition": definition }),
        );
    }

    /// Adds a list-valued metric (e.g. a sequence of stage numbers); non-finite items are `null`.
    pub fn add_list(&mut self, name: &str, values: &[f64], unit: &str, definition: &str) {
        let v: Vec<Json> = values
            .iter()
            .map(|x| if x.is_finite() { json!(x) } else { Json::Null })
            .collect();
        let (node, leaf) = parent_of(&mut self.root, name);
        node.insert(
            leaf,
            json!({ "value": v, "unit": unit, "definition": definition }),
        );
    }

    /// A metric's value by dotted name (`None` when absent, a list, or not finite).
    pub fn get(&self, name: &str) -> Option<f64> {
        let mut parts = name.split('.');
        let mut node = self.root.get(parts.next()?)?;
        for p in parts {
            node = node.get(p)?;
        }
        value_of(node)
    }

    /// Every metric's dotted name, in order.
    pub fn names(&self) -> Vec<String> {
        fn walk(prefix: &str, m: &Map<String, Json>, out: &mut Vec<String>) {
            for (k, v) in m {
                let name = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                match v {
                    Json::Object(o) if o.contains_key("value") => out.push(name),
                    Json::Object(o) => walk(&name, o, out),
                    _ => out.push(name),
                }
            }
        }
        let mut out = Vec::new();
        walk("", &self.root, &mut out);
        out
    }

    /// The whole tree as JSON.
    pub fn to_json(&self) -> Json {
        Json::Object(self.root.clone())
    }
}

fn value_of(node: &Json) -> Option<f64> {
    match node {
        Json::Number(n) => n.as_f64(),
        Json::Object(o) => o.get("value").and_then(Json::as_f64),
        _ => None,
    }
}

/// A metric from a `metrics.json` tree: a number, or an object with a `value` field.
pub fn get_metric(tree: &Json, name: &str) -> Option<f64> {
    let mut node = tree;
    for p in name.split('.') {
        node = node.get(p)?;
    }
    value_of(node)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_names_round_trip_through_json() {
        let mut m = Metrics::default();
        m.add("arm.f_hz", 0.8, "Hz", "peak");
        m.add("arm.bad", f64::NAN, "1", "undefined");
        m.add_list("stages", &[1.0, 2.0], "1", "order");
        assert_eq!(m.get("arm.f_hz"), Some(0.8));
        assert_eq!(m.get("arm.bad"), None);
        assert_eq!(get_metric(&m.to_json(), "arm.f_hz"), Some(0.8));
        assert!(m.to_json()["arm"]["bad"]["value"].is_null());
        assert_eq!(m.names(), vec!["arm.bad", "arm.f_hz", "stages"]);
    }
}
