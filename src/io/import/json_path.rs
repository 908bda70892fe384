//! Walking a parsed JSON document while keeping the JSON path of every value, so that a reader's
//! error says exactly which field broke which rule (`shape.data[0].knotvector_u[3]: ...`).

use serde_json::Value;

/// A value and its path from the document root.
#[derive(Debug, Clone)]
pub struct Node<'a> {
    pub value: &'a Value,
    pub path: String,
}

/// A rule broken at a JSON path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathError {
    pub path: String,
    pub rule: String,
}

impl PathError {
    pub fn new(path: impl Into<String>, rule: impl Into<String>) -> Self {
        Self { path: path.into(), rule: rule.into() }
    }
}

pub type PathResult<T> = Result<T, PathError>;

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

impl<'a> Node<'a> {
    /// The document root (path `$`).
    pub fn root(value: &'a Value) -> Self {
        Self { value, path: String::from("$") }
    }

    fn child_path(&self, key: &str) -> String {
        if self.path == "$" {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    /// Whether this object has `key`.
    pub fn has(&self, key: &str) -> bool {
        self.value.get(key).is_some()
    }

    /// The member `key` of this object, which must exist.
    pub fn get(&self, key: &str) -> PathResult<Node<'a>> {
        match self.value {
            Value::Object(m) => match m.get(key) {
                Some(v) => Ok(Node { value: v, path: self.child_path(key) }),
                None => Err(PathError::new(self.child_path(key), "is missing")),
            },
            other => Err(PathError::new(&self.path, format!("must be an object, found {}", kind(other)))),
        }
    }

    /// The member `key`, or `None` when absent or null.
    pub fn opt(&self, key: &str) -> Option<Node<'a>> {
        match self.value.get(key) {
            None | Some(Value::Null) => None,
            Some(v) => Some(Node { value: v, path: self.child_path(key) }),
        }
    }

    /// The elements of this array.
    pub fn items(&self) -> PathResult<Vec<Node<'a>>> {
        match self.value {
            Value::Array(a) => {
                Ok(a.iter().enumerate().map(|(i, v)| Node { value: v, path: format!("{}[{i}]", self.path) }).collect())
            }
            other => Err(PathError::new(&self.path, format!("must be an array, found {}", kind(other)))),
        }
    }

    /// This value as a number (finite or not: callers check finiteness where it is a rule).
    pub fn f64(&self) -> PathResult<f64> {
        self.value
            .as_f64()
            .ok_or_else(|| PathError::new(&self.path, format!("must be a number, found {}", kind(self.value))))
    }

    /// This value as a finite number.
    pub fn finite(&self) -> PathResult<f64> {
        let x = self.f64()?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(PathError::new(&self.path, "must be a finite number"))
        }
    }

    /// This value as a non-negative integer.
    pub fn usize(&self) -> PathResult<usize> {
        match self.value.as_u64() {
            Some(n) => Ok(n as usize),
            None => match self.value.as_f64() {
                Some(x) if x >= 0.0 && x.fract() == 0.0 && x < 1e15 => Ok(x as usize),
                _ => Err(PathError::new(&self.path, format!("must be a non-negative integer, found {}", self.value))),
            },
        }
    }

    /// This value as a string.
    pub fn str(&self) -> PathResult<&'a str> {
        self.value
            .as_str()
            .ok_or_else(|| PathError::new(&self.path, format!("must be a string, found {}", kind(self.value))))
    }

    /// This array as numbers.
    pub fn numbers(&self) -> PathResult<Vec<f64>> {
        self.items()?.iter().map(Node::f64).collect()
    }

    /// This array as a point of `arity` (3 or more) numbers; returns all of them.
    pub fn point(&self, min: usize, max: usize) -> PathResult<Vec<f64>> {
        let v = self.numbers()?;
        if v.len() < min || v.len() > max {
            let want = if min == max { format!("{min}") } else { format!("{min} to {max}") };
            return Err(PathError::new(&self.path, format!("must hold {want} coordinates, found {}", v.len())));
        }
        Ok(v)
    }
}
