//! Subscription filters and world bounds (pure).
//!
//! # Attribute filters (`SubscribeObject`, `SubscribeInteraction`)
//! The members `all`, `any`, `and`, `or`, `not` of a subscription (draft 0.5's filter
//! codec; the semantics are our reading of it, as the design notes say):
//! - `"all": {"Attr": [allowed, ...], ...}`: every named attribute is present and
//!   matches one of its allowed values;
//! - `"any": {...}`: at least one named attribute is present and matches;
//! - `"and": [filter, ...]`, `"or": [filter, ...]`, `"not": filter`;
//! - an allowed value is a JSON value (equal; numbers compared as numbers), a range
//!   `{"min": v, "max": v}` (either may be left out; numbers, strings compared
//!   lexicographically, or arrays compared element by element, each element within its
//!   bounds), or a nested filter (an object with `all`/`any`/`and`/`or`/`not`) applied to
//!   a structured attribute such as `Coordinates`.
//!
//! Several of these members in one subscription must all hold. A subscription without
//! any matches everything.
//!
//! # World bounds (`Configure.WorldBounds`)
//! A GeoJSON `Polygon` or `MultiPolygon` (positions `[lon, lat]` in degrees, further
//! rings are holes): an object is inside when its geodetic position is (even-odd rule
//! on the lon/lat plane; rings are not split at the antimeridian).

use serde_json::{Map, Value};

/// Deepest nesting of filters accepted.
pub const MAX_DEPTH: usize = 16;
/// Most allowed values or sub-filters in a filter, in total.
pub const MAX_TERMS: usize = 1024;

/// A filter that does not parse: where and why.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("filter {path}: {problem}")]
pub struct FilterError {
    /// Where in the subscription (`all.Marking[0].min`).
    pub path: String,
    /// What is wrong.
    pub problem: String,
}

fn err(path: &str, problem: impl Into<String>) -> FilterError {
    FilterError {
        path: path.to_owned(),
        problem: problem.into(),
    }
}

/// One allowed value of an attribute.
#[derive(Debug, Clone, PartialEq)]
pub enum Allowed {
    /// Equal to this value.
    Equal(Value),
    /// Within these bounds (inclusive).
    Range {
        /// Lower bound.
        min: Option<Value>,
        /// Upper bound.
        max: Option<Value>,
    },
    /// A structured attribute matching this filter.
    Nested(Filter),
}

/// A parsed filter.
#[derive(Debug, Clone, PartialEq)]
pub enum Filter {
    /// Matches everything.
    True,
    /// Every attribute present and matching.
    All(Vec<(String, Vec<Allowed>)>),
    /// At least one attribute present and matching.
    Any(Vec<(String, Vec<Allowed>)>),
    /// Every sub-filter.
    And(Vec<Filter>),
    /// At least one sub-filter.
    Or(Vec<Filter>),
    /// Not the sub-filter.
    Not(Box<Filter>),
}

const FILTER_KEYS: [&str; 5] = ["all", "any", "and", "or", "not"];

/// Whether `m` has a filter member.
pub fn has_filter_members(m: &Map<String, Value>) -> bool {
    FILTER_KEYS.iter().any(|k| m.contains_key(*k))
}

impl Filter {
    /// The filter of a subscription message (its `all`/`any`/`and`/`or`/`not`
    /// members; other members are ignored).
    pub fn from_subscription(m: &Map<String, Value>) -> Result<Self, FilterError> {
        let mut terms = 0;
        Self::parse_members(m, "", 0, &mut terms)
    }

    fn parse_members(
        m: &Map<String, Value>,
        path: &str,
        depth: usize,
        terms: &mut usize,
    ) -> Result<Self, FilterError> {
        let mut parts = Vec::new();
        for key in FILTER_KEYS {
            if let Some(v) = m.get(key) {
                let p = if path.is_empty() {
                    key.to_string()
                } else {
                    format!("{path}.{key}")
                };
                parts.push(Self::parse_member(key, v, &p, depth, terms)?);
            }
        }
        Ok(match parts.len() {
            0 => Self::True,
            1 => parts.remove(0),
            _ => Self::And(parts),
        })
    }

    fn parse_member(
        key: &str,
        v: &Value,
        path: &str,
        depth: usize,
        terms: &mut usize,
    ) -> Result<Self, FilterError> {
        if depth >= MAX_DEPTH {
            return Err(err(path, format!("nested deeper than {MAX_DEPTH}")));
        }
        match key {
            "all" | "any" => {
                let Value::Object(attrs) = v else {
                    return Err(err(path, "must be an object of attribute: [values]"));
                };
                let mut out = Vec::with_capacity(attrs.len());
                for (name, allowed) in attrs {
                    let ap = format!("{path}.{name}");
                    let list: Vec<&Value> = match allowed {
                        Value::Array(a) => a.iter().collect(),
                        other => vec![other],
                    };
                    let mut values = Vec::with_capacity(list.len());
                    for (i, a) in list.into_iter().enumerate() {
                        *terms += 1;
                        if *terms > MAX_TERMS {
                            return Err(err(&ap, format!("more than {MAX_TERMS} terms")));
                        }
                        values.push(Self::parse_allowed(a, &format!("{ap}[{i}]"), depth, terms)?);
                    }
                    out.push((name.clone(), values));
                }
                Ok(if key == "all" {
                    Self::All(out)
                } else {
                    Self::Any(out)
                })
            }
            "and" | "or" => {
                let Value::Array(list) = v else {
                    return Err(err(path, "must be an array of filters"));
                };
                let mut out = Vec::with_capacity(list.len());
                for (i, f) in list.iter().enumerate() {
                    let fp = format!("{path}[{i}]");
                    let Value::Object(fm) = f else {
                        return Err(err(&fp, "must be a filter object"));
                    };
                    *terms += 1;
                    if *terms > MAX_TERMS {
                        return Err(err(&fp, format!("more than {MAX_TERMS} terms")));
                    }
                    out.push(Self::parse_members(fm, &fp, depth + 1, terms)?);
                }
                Ok(if key == "and" {
                    Self::And(out)
                } else {
                    Self::Or(out)
                })
            }
            _ => {
                let Value::Object(fm) = v else {
                    return Err(err(path, "must be a filter object"));
                };
                Ok(Self::Not(Box::new(Self::parse_members(
                    fm,
                    path,
                    depth + 1,
                    terms,
                )?)))
            }
        }
    }

    fn parse_allowed(
        a: &Value,
        path: &str,
        depth: usize,
        terms: &mut usize,
    ) -> Result<Allowed, FilterError> {
        let Value::Object(m) = a else {
            return Ok(Allowed::Equal(a.clone()));
        };
        if has_filter_members(m) {
            return Ok(Allowed::Nested(Self::parse_members(
                m,
                path,
                depth + 1,
                terms,
            )?));
        }
        if m.contains_key("min") || m.contains_key("max") {
            if let Some(k) = m.keys().find(|k| *k != "min" && *k != "max") {
                return Err(err(
                    path,
                    format!("a range has only min and max, not {k:?}"),
                ));
            }
            let min = m.get("min").cloned();
            let max = m.get("max").cloned();
            for (name, b) in [("min", &min), ("max", &max)] {
                if let Some(b) = b
                    && !matches!(b, Value::Number(_) | Value::String(_) | Value::Array(_))
                {
                    return Err(err(
                        &format!("{path}.{name}"),
                        "must be a number, a string or an array",
                    ));
                }
            }
            return Ok(Allowed::Range { min, max });
        }
        Ok(Allowed::Equal(a.clone()))
    }

    /// Whether the object's (or interaction's) members match.
    pub fn matches(&self, attrs: &Map<String, Value>) -> bool {
        match self {
            Self::True => true,
            Self::All(list) => list
                .iter()
                .all(|(name, allowed)| attrs.get(name).is_some_and(|v| any_allowed(allowed, v))),
            Self::Any(list) => list
                .iter()
                .any(|(name, allowed)| attrs.get(name).is_some_and(|v| any_allowed(allowed, v))),
            Self::And(list) => list.iter().all(|f| f.matches(attrs)),
            Self::Or(list) => list.iter().any(|f| f.matches(attrs)),
            Self::Not(f) => !f.matches(attrs),
        }
    }
}

fn any_allowed(allowed: &[Allowed], v: &Value) -> bool {
    allowed.iter().any(|a| match a {
        Allowed::Equal(want) => equal(want, v),
        Allowed::Range { min, max } => {
            min.as_ref()
                .is_none_or(|m| compare(m, v).is_some_and(|o| o.is_le()))
                && max
                    .as_ref()
                    .is_none_or(|m| compare(v, m).is_some_and(|o| o.is_le()))
        }
        Allowed::Nested(f) => match v {
            Value::Object(m) => f.matches(m),
            _ => false,
        },
    })
}

fn equal(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64() == y.as_f64(),
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| equal(p, q))
        }
        _ => a == b,
    }
}

/// `a` compared with `b`: numbers as numbers, strings lexicographically, arrays
/// element by element — `Less`/`Equal` only when every element is `<=` (a partial
/// order: an array is within `[min, max]` when each element is); `None` when the
/// types differ.
fn compare(a: &Value, b: &Value) -> Option<std::cmp::Ordering> {
    use std::cmp::Ordering;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => x.as_f64()?.partial_cmp(&y.as_f64()?),
        (Value::String(x), Value::String(y)) => Some(x.cmp(y)),
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            let mut all_le = true;
            let mut all_eq = true;
            for (p, q) in x.iter().zip(y) {
                match compare(p, q)? {
                    Ordering::Less => all_eq = false,
                    Ordering::Equal => {}
                    Ordering::Greater => {
                        all_le = false;
                        all_eq = false;
                    }
                }
            }
            Some(if all_eq {
                Ordering::Equal
            } else if all_le {
                Ordering::Less
            } else {
                Ordering::Greater
            })
        }
        _ => None,
    }
}

// ---------------------------------------------------------------------------
// World bounds

/// A GeoJSON (Multi)Polygon: polygons, each a list of rings of `[lon, lat]` degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldBounds {
    polygons: Vec<Vec<Vec<[f64; 2]>>>,
}

impl WorldBounds {
    /// Parses a GeoJSON `Polygon` or `MultiPolygon` geometry object.
    pub fn from_geojson(v: &Value) -> Result<Self, FilterError> {
        let Value::Object(m) = v else {
            return Err(err("WorldBounds", "must be a GeoJSON geometry object"));
        };
        let kind = m.get("type").and_then(Value::as_str).unwrap_or("");
        let coords = m
            .get("coordinates")
            .ok_or_else(|| err("WorldBounds.coordinates", "missing"))?;
        let polygons = match kind {
            "Polygon" => vec![parse_polygon(coords, "WorldBounds.coordinates")?],
            "MultiPolygon" => {
                let Value::Array(list) = coords else {
                    return Err(err(
                        "WorldBounds.coordinates",
                        "must be an array of polygons",
                    ));
                };
                list.iter()
                    .enumerate()
                    .map(|(i, p)| parse_polygon(p, &format!("WorldBounds.coordinates[{i}]")))
                    .collect::<Result<_, _>>()?
            }
            other => {
                return Err(err(
                    "WorldBounds.type",
                    format!("{other:?}: must be \"Polygon\" or \"MultiPolygon\""),
                ));
            }
        };
        Ok(Self { polygons })
    }

    /// Whether (`lat_deg`, `lon_deg`) is inside.
    pub fn contains(&self, lat_deg: f64, lon_deg: f64) -> bool {
        self.polygons.iter().any(|rings| {
            // Inside the outer ring and an even number of holes (even-odd over all rings).
            rings
                .iter()
                .filter(|r| ring_contains(r, lon_deg, lat_deg))
                .count()
                % 2
                == 1
        })
    }
}

fn parse_polygon(v: &Value, path: &str) -> Result<Vec<Vec<[f64; 2]>>, FilterError> {
    let Value::Array(rings) = v else {
        return Err(err(path, "a polygon must be an array of rings"));
    };
    if rings.is_empty() {
        return Err(err(path, "a polygon needs at least one ring"));
    }
    let mut out = Vec::with_capacity(rings.len());
    for (i, r) in rings.iter().enumerate() {
        let rp = format!("{path}[{i}]");
        let Value::Array(pts) = r else {
            return Err(err(&rp, "a ring must be an array of positions"));
        };
        if pts.len() < 4 {
            return Err(err(&rp, "a ring needs at least 4 positions (closed)"));
        }
        let mut ring = Vec::with_capacity(pts.len());
        for (j, p) in pts.iter().enumerate() {
            let pos = p.as_array().filter(|a| a.len() >= 2);
            let lon = pos.and_then(|a| a[0].as_f64());
            let lat = pos.and_then(|a| a[1].as_f64());
            match (lon, lat) {
                (Some(lon), Some(lat))
                    if (-180.0..=180.0).contains(&lon) && (-90.0..=90.0).contains(&lat) =>
                {
                    ring.push([lon, lat])
                }
                _ => {
                    return Err(err(
                        &format!("{rp}[{j}]"),
                        "must be [lon, lat] degrees within ±180, ±90",
                    ));
                }
            }
        }
        out.push(ring);
    }
    Ok(out)
}

fn ring_contains(ring: &[[f64; 2]], x: f64, y: f64) -> bool {
    let mut inside = false;
    let n = ring.len();
    let mut j = n - 1;
    for i in 0..n {
        let [xi, yi] = ring[i];
        let [xj, yj] = ring[j];
        if (yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi {
            inside = !inside;
        }
        j = i;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn obj(v: Value) -> Map<String, Value> {
        match v {
            Value::Object(m) => m,
            _ => Map::new(),
        }
    }

    fn filter(v: Value) -> Filter {
        Filter::from_subscription(&obj(v)).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn all_any_and_or_not() {
        let a = obj(
            json!({"Marking":"VIPER1","ForceIdentifier":1,"EntityType":[1,2,225,1,3,0,0],
            "Coordinates":{"DeadReckoningAlgorithm":4}}),
        );
        assert!(filter(json!({})).matches(&a));
        assert!(filter(json!({"all":{"Marking":["VIPER1","X"]}})).matches(&a));
        assert!(!filter(json!({"all":{"Marking":["X"]}})).matches(&a));
        assert!(!filter(json!({"all":{"Marking":["VIPER1"],"Missing":[1]}})).matches(&a));
        assert!(filter(json!({"any":{"Marking":["X"],"ForceIdentifier":[1.0]}})).matches(&a));
        assert!(!filter(json!({"any":{"Marking":["X"],"Missing":[1]}})).matches(&a));
        assert!(filter(json!({"not":{"all":{"Marking":["X"]}}})).matches(&a));
        assert!(
            filter(json!({"or":[{"all":{"Marking":["X"]}},{"all":{"ForceIdentifier":[1]}}]}))
                .matches(&a)
        );
        assert!(
            !filter(json!({"and":[{"all":{"Marking":["X"]}},{"all":{"ForceIdentifier":[1]}}]}))
                .matches(&a)
        );
        // Ranges: numbers, strings, arrays element by element.
        assert!(filter(json!({"all":{"ForceIdentifier":[{"min":0,"max":2}]}})).matches(&a));
        assert!(!filter(json!({"all":{"ForceIdentifier":[{"min":2}]}})).matches(&a));
        assert!(filter(json!({"all":{"Marking":[{"min":"V","max":"W"}]}})).matches(&a));
        assert!(
            filter(json!({"all":{"EntityType":[{"min":[1,2,0,0,0,0,0],"max":[1,2,255,255,255,255,255]}]}}))
                .matches(&a)
        );
        assert!(
            !filter(json!({"all":{"EntityType":[{"min":[1,3,0,0,0,0,0],"max":[1,3,255,255,255,255,255]}]}}))
                .matches(&a)
        );
        // Nested filter on a structured attribute.
        assert!(
            filter(json!({"all":{"Coordinates":[{"all":{"DeadReckoningAlgorithm":[2,4]}}]}}))
                .matches(&a)
        );
        assert!(
            !filter(json!({"all":{"Coordinates":[{"all":{"DeadReckoningAlgorithm":[2]}}]}}))
                .matches(&a)
        );
        // Two members: both must hold.
        assert!(
            !filter(json!({"all":{"Marking":["VIPER1"]},"not":{"all":{"ForceIdentifier":[1]}}}))
                .matches(&a)
        );
    }

    #[test]
    fn bad_filters_are_named() {
        let e = Filter::from_subscription(&obj(json!({"all":[1]}))).unwrap_err();
        assert_eq!(e.path, "all");
        let e = Filter::from_subscription(&obj(json!({"and":{"all":{}}}))).unwrap_err();
        assert_eq!(e.path, "and");
        let e = Filter::from_subscription(&obj(json!({"all":{"X":[{"min":true}]}}))).unwrap_err();
        assert_eq!(e.path, "all.X[0].min");
        let e =
            Filter::from_subscription(&obj(json!({"all":{"X":[{"min":1,"mux":2}]}}))).unwrap_err();
        assert_eq!(e.path, "all.X[0]");
        let mut deep = json!({"all":{"X":[1]}});
        for _ in 0..20 {
            deep = json!({ "not": deep });
        }
        assert!(Filter::from_subscription(&obj(deep)).is_err());
    }

    #[test]
    fn world_bounds() {
        let b = WorldBounds::from_geojson(&json!({"type":"Polygon","coordinates":[
            [[10.0,52.0],[11.0,52.0],[11.0,53.0],[10.0,53.0],[10.0,52.0]],
            [[10.4,52.4],[10.6,52.4],[10.6,52.6],[10.4,52.6],[10.4,52.4]]]}))
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(b.contains(52.2, 10.2));
        assert!(!b.contains(52.5, 10.5), "in the hole");
        assert!(!b.contains(51.9, 10.5));
        assert!(!b.contains(52.5, 11.1));
        let m = WorldBounds::from_geojson(&json!({"type":"MultiPolygon","coordinates":[
            [[[0.0,0.0],[1.0,0.0],[1.0,1.0],[0.0,0.0]]],
            [[[10.0,52.0],[11.0,52.0],[11.0,53.0],[10.0,53.0],[10.0,52.0]]]]}))
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(m.contains(52.5, 10.5));
        assert!(!m.contains(40.0, 10.5));
        for bad in [
            json!({"type":"Point","coordinates":[0,0]}),
            json!({"type":"Polygon"}),
            json!({"type":"Polygon","coordinates":[[[0,0],[1,0],[0,0]]]}),
            json!({"type":"Polygon","coordinates":[[[0,0],[1,0],[1,200],[0,0]]]}),
            json!([1, 2]),
        ] {
            assert!(WorldBounds::from_geojson(&bad).is_err(), "{bad}");
        }
    }
}
