//! Metrics: named numbers, each with its unit and the definition it implements, nested by
//! dotted name (`arm.dominant_frequency_hz`) as `metrics.json` holds them. A non-finite value
//! is kept as JSON `null`, never written as a number, and says why in its `undefined` field
//! (too little data, a flat signal, …).

use std::collections::BTreeMap;

use serde::Serialize;
use serde_json::Value as Json;

/// One metric as `metrics.json` holds it. Fields are declared in the order JSON writes them
/// (sorted), so the file reads the same whichever way it is made.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metric {
    /// The definition it implements, in words (with the spec section).
    pub definition: String,
    /// Why it has no value (or why some items of a list have none); absent when it has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub undefined: Option<String>,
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

impl Metric {
    /// Whether it lacks its value, or some items of its list.
    pub fn has_gaps(&self) -> bool {
        match &self.value {
            MetricValue::Number(v) => v.is_none(),
            MetricValue::List(v) => v.iter().any(Option::is_none),
        }
    }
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

    /// Adds `name` (dotted) with its value, unit and definition. A non-finite value is kept
    /// as no value; say why with [`Metrics::explain`] (or add it with [`Metrics::add_undefined`]).
    pub fn add(&mut self, name: &str, value: f64, unit: &str, definition: &str) {
        self.insert(
            name,
            Metric {
                definition: definition.into(),
                undefined: None,
                unit: unit.into(),
                value: MetricValue::Number(finite(value)),
            },
        );
    }

    /// Adds `name` with no value, and the reason it has none.
    pub fn add_undefined(&mut self, name: &str, unit: &str, definition: &str, why: &str) {
        self.insert(
            name,
            Metric {
                definition: definition.into(),
                undefined: Some(why.into()),
                unit: unit.into(),
                value: MetricValue::Number(None),
            },
        );
    }

    /// Adds a list-valued metric (e.g. a sequence of stage numbers); non-finite items are `null`.
    pub fn add_list(&mut self, name: &str, values: &[f64], unit: &str, definition: &str) {
        self.insert(
            name,
            Metric {
                definition: definition.into(),
                undefined: None,
                unit: unit.into(),
                value: MetricValue::List(values.iter().map(|x| finite(*x)).collect()),
            },
        );
    }

    fn metric_mut(&mut self, name: &str) -> Option<&mut Metric> {
        let mut parts = name.split('.').peekable();
        let mut node = &mut self.root;
        while let Some(p) = parts.next() {
            match (node.get_mut(p)?, parts.peek().is_some()) {
                (Node::Leaf(m), false) => return Some(m),
                (Node::Branch(b), true) => node = b,
                _ => return None,
            }
        }
        None
    }

    /// Gives the metric `name` the reason it has no value (or list items without one), unless it
    /// has a reason already; a metric with every value is left as it is.
    pub fn explain(&mut self, name: &str, why: &str) {
        if let Some(m) = self.metric_mut(name) {
            if m.undefined.is_none() && m.has_gaps() {
                m.undefined = Some(why.into());
            }
        }
    }

    /// Every metric without a value (or with list items without one): its name, and the
    /// reason given, if any.
    pub fn undefined(&self) -> Vec<(String, Option<String>)> {
        self.names()
            .into_iter()
            .filter_map(|n| {
                let m = self.metric(&n)?;
                m.has_gaps().then(|| (n.clone(), m.undefined.clone()))
            })
            .collect()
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

    #[test]
    fn a_metric_without_a_value_carries_its_reason_into_json() {
        let mut m = Metrics::default();
        m.add("a.f_hz", f64::NAN, "Hz", "peak");
        m.add("a.g_hz", 1.0, "Hz", "peak");
        m.add_list("a.list", &[1.0, f64::INFINITY], "1", "items");
        m.add_undefined("b", "1", "share", "no trial ended");
        assert_eq!(
            m.undefined(),
            vec![
                ("a.f_hz".to_string(), None),
                ("a.list".to_string(), None),
                ("b".to_string(), Some("no trial ended".to_string()))
            ]
        );
        m.explain("a.f_hz", "flat signal");
        m.explain("a.g_hz", "never shown");
        m.explain("b", "not this one");
        let j = m.to_json();
        assert_eq!(j["a"]["f_hz"]["undefined"], "flat signal");
        assert!(j["a"]["g_hz"].get("undefined").is_none());
        assert_eq!(j["b"]["undefined"], "no trial ended");
        assert!(j["b"]["value"].is_null());
    }
}
