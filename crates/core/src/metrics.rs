//! Metrics: named numbers, each with its unit and the definition it implements, nested by
//! dotted name (`arm.dominant_frequency_hz`) as `metrics.json` holds them. A non-finite value
//! is kept as JSON `null`, never written as a number.

use std::collections::BTreeMap;

use serde::Serialize;
use serde_json::Value as Json;

/// One metric as `metrics.json` holds it. Fields are declared in the order JSON writes them
/// (sorted), so the file reads the same whichever way it is made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metric {
    /// The definition it implements, in words (with the spec section).
    pub definition: String,
    /// Its unit (`"1"` if dimensionless).
    pub unit: String,
    /// Its value.
    pub value: MetricValue,
}

/// A metric's value: a number or a list; a non-finite number is `None` (JSON `null`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum MetricValue {
    /// One number.
    Number(Option<f64>),
    /// A sequence (e.g. stage numbers).
    List(Vec<Option<f64>>),
}

/// A node of the tree: a metric, or the metrics under a name.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
enum Node {
    Leaf(Metric),
    Branch(BTreeMap<String, Node>),
}

/// Collected metrics, nested by dotted name.
#[derive(Debug, Default, Clone, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Metrics {
    root: BTreeMap<String, Node>,
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl Metrics {
    /// Inserts `metric` under the dotted `name`, making the branches on the way (a metric
    /// standing where an inner name needs a branch is replaced by one).
    fn insert(&mut self, name: &str, metric: Metric) {
        let mut parts: Vec<&str> = name.split('.').collect();
        let leaf = parts.pop().unwrap_or_default().to_string();
        let mut node = &mut self.root;
        for p in parts {
            let entry = node
                .entry(p.to_string())
                .or_insert_with(|| Node::Branch(BTreeMap::new()));
            if let Node::Leaf(_) = entry {
                *entry = Node::Branch(BTreeMap::new());
            }
            node = match entry {
                Node::Branch(b) => b,
                Node::Leaf(_) => unreachable!("made a branch just above"),
            };
        }
        node.insert(leaf, Node::Leaf(metric));
    }

    /// Adds `name` (dotted) with its value, unit and definition.
    pub fn add(&mut self, name: &str, value: f64, unit: &str, definition: &str) {
        self.insert(
            name,
            Metric {
                definition: definition.into(),
                unit: unit.into(),
                value: MetricValue::Number(finite(value)),
            },
        );
    }

    /// Adds a list-valued metric (e.g. a sequence of stage numbers); non-finite items are `null`.
    pub fn add_list(&mut self, name: &str, values: &[f64], unit: &str, definition: &str) {
        self.insert(
            name,
            Metric {
                definition: definition.into(),
                unit: unit.into(),
                value: MetricValue::List(values.iter().map(|x| finite(*x)).collect()),
            },
        );
    }

    /// The metric called `name` (dotted), if there is one.
    pub fn metric(&self, name: &str) -> Option<&Metric> {
        let mut parts = name.split('.').peekable();
        let mut node = &self.root;
        while let Some(p) = parts.next() {
            match (node.get(p)?, parts.peek()) {
                (Node::Leaf(m), None) => return Some(m),
                (Node::Branch(b), Some(_)) => node = b,
                _ => return None,
            }
        }
        None
    }

    /// A metric's value by dotted name (`None` when absent, a list, or not finite).
    pub fn get(&self, name: &str) -> Option<f64> {
        match self.metric(name)?.value {
            MetricValue::Number(v) => v,
            MetricValue::List(_) => None,
        }
    }

    /// Every metric's dotted name, in order.
    pub fn names(&self) -> Vec<String> {
        fn walk(prefix: &str, m: &BTreeMap<String, Node>, out: &mut Vec<String>) {
            for (k, v) in m {
                let name = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                match v {
                    Node::Leaf(_) => out.push(name),
                    Node::Branch(b) => walk(&name, b, out),
                }
            }
        }
        let mut out = Vec::new();
        walk("", &self.root, &mut out);
        out
    }

    /// The whole tree as JSON.
    pub fn to_json(&self) -> Json {
        // A tree of strings, numbers and nulls always serialises.
        serde_json::to_value(self).unwrap_or(Json::Null)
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
