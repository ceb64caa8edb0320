//! A design file as tables: read into a [`FullDesign`] once, and written back.
//!
//! A design file's TOML is parsed (by the caller: Python's `tomllib`) into nested tables,
//! handed here as [`Node`]s and flattened into dotted keys: `[springs.leaf] thickness`
//! becomes `springs.leaf.thickness`, the n-th `[[springs.stack]]` entry's `radius`
//! becomes `springs.stack[n].radius`. [`FullDesign::from_document`] checks what only the
//! tables show (an empty `[base]`, a key given twice, more stack entries than stacks)
//! and then every key against the schema, naming a likely unit slip in the error. [`FullDesign::to_toml`] writes the design as a
//! file that reads back to an equal design, each key of the design proper commented
//! with its unit and meaning from the schema.

use crate::design::Value;
use crate::error::{python_repr, Result, VbfError};
use crate::layout::FullDesign;
use crate::plausibility;
use crate::schema::{self, Kind, KEYS};

/// A value of a design file's tables.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    Number(f64),
    Text(String),
    Table(Vec<(String, Node)>),
    /// An array of tables (`[[springs.stack]]`).
    Tables(Vec<Vec<(String, Node)>>),
    /// A value of no type a key takes (a bool, a list of numbers, None), as the caller
    /// shows it: refused with a `WrongType` error naming its key.
    Other(String),
    /// An integer beyond every float, as the caller shows it (`1.000000e+400`).
    TooLarge(String),
}

/// Tables nested deeper than this hold no design key (the deepest is
/// `springs.stack[i].leaf.thickness`, three levels).
pub const MAX_DEPTH: usize = 8;

/// `(dotted key, value)` pairs of nested tables, in the tables' order.
pub fn flatten(tables: &[(String, Node)]) -> Result<Vec<(String, Value)>> {
    let mut pairs: Vec<(String, Value)> = Vec::new();
    flatten_into(tables, "", 0, &mut pairs)?;
    let mut seen: Vec<&str> = Vec::with_capacity(pairs.len());
    for (key, _) in &pairs {
        if seen.contains(&key.as_str()) {
            return Err(VbfError::model(format!("{key} is given twice (once as a dotted key, once in its table)")));
        }
        seen.push(key);
    }
    Ok(pairs)
}

fn flatten_into(tables: &[(String, Node)], prefix: &str, depth: usize, pairs: &mut Vec<(String, Value)>) -> Result<()> {
    if depth > MAX_DEPTH {
        return Err(VbfError::model(format!("{}: tables nested deeper than any design key ({MAX_DEPTH} levels)", prefix.trim_end_matches('.'))));
    }
    for (key, node) in tables {
        let name = format!("{prefix}{key}");
        match node {
            Node::Number(x) => pairs.push((name, Value::Number(*x))),
            Node::Text(s) => pairs.push((name, Value::Text(s.clone()))),
            Node::Table(inner) => flatten_into(inner, &format!("{name}."), depth + 1, pairs)?,
            Node::Tables(entries) => {
                for (i, entry) in entries.iter().enumerate() {
                    flatten_into(entry, &format!("{name}[{i}]."), depth + 1, pairs)?;
                }
            }
            Node::Other(shown) => {
                let takes_text = schema::entry(&name).is_some_and(|k| matches!(k.kind, Kind::Choice(_) | Kind::Pitch));
                let expected = if takes_text { "a number or a string" } else { "a number" };
                return Err(VbfError::WrongType { key: name, value: shown.clone(), expected: expected.into() });
            }
            Node::TooLarge(shown) => {
                return Err(VbfError::model(format!("{name} = {shown}: beyond the range of a floating-point number (±1.8e308)")));
            }
        }
    }
    Ok(())
}

fn table<'a>(tables: &'a [(String, Node)], name: &str) -> Option<&'a Node> {
    tables.iter().find(|(k, _)| k == name).map(|(_, v)| v)
}

impl FullDesign {
    /// The design of a file's tables (flat dotted keys are accepted as well).
    pub fn from_document(tables: &[(String, Node)]) -> Result<FullDesign> {
        let pairs = flatten(tables)?;
        // An empty [base] (or one of empty sub-tables) leaves no key behind, and the design
        // would be analysed on a fixed base without a word; an empty [part] likewise
        // without its feed rate.
        let has = |prefix: &str| pairs.iter().any(|(k, _)| k.starts_with(prefix));
        if matches!(table(tables, "base"), Some(Node::Table(_))) && !has("base.") {
            return Err(VbfError::model("[base]: the table is empty: base.mass is required but missing (remove the table for a fixed base)"));
        }
        if matches!(table(tables, "part"), Some(Node::Table(_))) && !has("part.") {
            return Err(VbfError::model(
                "[part]: the table is empty: part.mu_static, part.mu_kinetic and part.length (m) are required \
                 (part.restitution and part.gap default to 0; remove the table for no part)",
            ));
        }
        // A value that would be right in another unit gets the hint that says so.
        let full = FullDesign::from_pairs(pairs.iter().map(|(k, v)| (k.as_str(), v.clone()))).map_err(|e| match plausibility::slip_hint(&pairs, &e) {
            Some(hint) => VbfError::model(format!("{e}{hint}")),
            None => e,
        })?;
        // More [[springs.stack]] entries than stacks: the extra ones, when empty, leave no
        // key behind to be refused (a non-empty one is), and would be lost unsaid.
        if let Some(Node::Table(springs)) = table(tables, "springs") {
            if let Some(Node::Tables(stacks)) = table(springs, "stack") {
                let count = full.design.spring_count;
                if stacks.len() > count {
                    return Err(VbfError::model(format!(
                        "springs.stack: {} entries, but springs.count = {count} (one entry per stack, in order)",
                        stacks.len()
                    )));
                }
            }
        }
        Ok(full)
    }

    /// The design as a TOML file that reads back to an equal design.
    pub fn to_toml(&self) -> String {
        let pairs = self.to_pairs();
        let mut lines: Vec<String> = Vec::new();
        emit(&nest(&pairs), &[], &mut lines, None);
        let text = lines.join("\n");
        format!("{}\n", text.trim_start_matches('\n'))
    }
}

/// A value as a design file writes it: a string quoted, an infinite pitch as "inf",
/// counts as integers, other numbers as Python's `repr` (so `12.0`, `6e-05`).
pub fn toml_value(key: &str, value: &Value) -> String {
    match value {
        Value::Text(s) => format!("{s:?}"),
        Value::Number(x) if x.is_infinite() => "\"inf\"".into(),
        Value::Number(x) if is_count(key) => format!("{}", *x as i64),
        Value::Number(x) => python_repr(*x),
    }
}

/// Whether a key holds a whole number (its value is written, and handed to Python, as an
/// integer).
pub fn is_count(key: &str) -> bool {
    schema::entry(key).is_some_and(|k| matches!(k.kind, Kind::Count(_)))
}

/// The unit of a key as the design file gives it ("" for a number without one).
pub fn unit(key: &str) -> &'static str {
    schema::entry(key).map_or("", |k| k.unit)
}

/// Nested tables of flat pairs, in their order: what the writer walks.
#[derive(Debug, Default)]
struct Tree {
    scalars: Vec<(String, String, Value)>, // (leaf name, full key, value)
    children: Vec<(String, Child)>,
}

#[derive(Debug)]
enum Child {
    Table(Tree),
    Array(Vec<Tree>),
}

impl Tree {
    fn table(&mut self, name: &str) -> &mut Tree {
        let i = match self.children.iter().position(|(n, c)| n == name && matches!(c, Child::Table(_))) {
            Some(i) => i,
            None => {
                self.children.push((name.to_string(), Child::Table(Tree::default())));
                self.children.len() - 1
            }
        };
        match &mut self.children[i].1 {
            Child::Table(t) => t,
            Child::Array(_) => unreachable!("position() matched a table"),
        }
    }

    fn entry(&mut self, name: &str, index: usize) -> &mut Tree {
        let i = match self.children.iter().position(|(n, c)| n == name && matches!(c, Child::Array(_))) {
            Some(i) => i,
            None => {
                self.children.push((name.to_string(), Child::Array(Vec::new())));
                self.children.len() - 1
            }
        };
        match &mut self.children[i].1 {
            Child::Array(entries) => {
                while entries.len() <= index {
                    entries.push(Tree::default());
                }
                &mut entries[index]
            }
            Child::Table(_) => unreachable!("position() matched an array"),
        }
    }
}

fn nest(pairs: &[(String, Value)]) -> Tree {
    let mut root = Tree::default();
    for (key, value) in pairs {
        let mut node = &mut root;
        let mut rest = key.as_str();
        if let Some((table, after)) = key.split_once('[') {
            if let Some((index, tail)) = after.split_once("].") {
                let (parents, last) = table.rsplit_once('.').unwrap_or(("", table));
                for t in parents.split('.').filter(|t| !t.is_empty()) {
                    node = node.table(t);
                }
                node = node.entry(last, index.parse().unwrap_or(0));
                rest = tail;
            }
        }
        let (tables, leaf) = rest.rsplit_once('.').unwrap_or(("", rest));
        for t in tables.split('.').filter(|t| !t.is_empty()) {
            node = node.table(t);
        }
        node.scalars.push((leaf.to_string(), key.clone(), value.clone()));
    }
    root
}

/// `  # unit, description` for a key of the design proper.
fn comment(key: &str) -> String {
    match KEYS.iter().find(|k| k.name == key) {
        Some(k) => {
            let text: Vec<&str> = [k.unit, k.description].into_iter().filter(|s| !s.is_empty()).collect();
            if text.is_empty() { String::new() } else { format!("  # {}", text.join(", ")) }
        }
        None => String::new(),
    }
}

fn emit(tree: &Tree, path: &[&str], lines: &mut Vec<String>, header: Option<String>) {
    if let Some(h) = header {
        lines.push(String::new());
        lines.push(h);
    } else if !tree.scalars.is_empty() && !path.is_empty() {
        lines.push(String::new());
        lines.push(format!("[{}]", path.join(".")));
    }
    for (leaf, key, value) in &tree.scalars {
        lines.push(format!("{leaf} = {}{}", toml_value(key, value), comment(key)));
    }
    for (name, child) in &tree.children {
        let mut p = path.to_vec();
        p.push(name);
        match child {
            Child::Table(sub) => emit(sub, &p, lines, None),
            Child::Array(entries) => {
                for entry in entries {
                    emit(entry, &p, lines, Some(format!("[[{}]]", p.join("."))));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::DEFAULT_VALUES;

    fn num(x: f64) -> Node {
        Node::Number(x)
    }

    fn default_tables() -> Vec<(String, Node)> {
        DEFAULT_VALUES.to_pairs().into_iter().map(|(k, v)| (k.to_string(), match v { Value::Number(x) => num(x), Value::Text(s) => Node::Text(s) })).collect()
    }

    #[test]
    fn the_default_design_round_trips_through_its_file() {
        let full = FullDesign::from_document(&default_tables()).unwrap();
        let text = full.to_toml();
        assert!(text.starts_with("[bowl]\nmass = 12.0  # kg, m, mass of the vibrating bowl\n"), "{text}");
        assert!(text.contains("\ncount = 3  # n, number of spring stacks\n") && text.contains("damping = 6e-05  # s,"), "{text}");
        assert!(text.contains("\n[springs.leaf]\n") && text.ends_with("\n") && !text.ends_with("\n\n"));
    }

    #[test]
    fn tables_are_checked() {
        let mut t = default_tables();
        t.push(("base".into(), Node::Table(vec![])));
        assert!(FullDesign::from_document(&t).unwrap_err().to_string().starts_with("[base]: the table is empty"));
        let mut t = default_tables();
        t.push(("bowl".into(), Node::Table(vec![("mass".into(), num(99.0))])));
        assert_eq!(FullDesign::from_document(&t).unwrap_err().to_string(), "bowl.mass is given twice (once as a dotted key, once in its table)");
        let mut t = default_tables();
        t.retain(|(k, _)| k != "bowl.mass");
        t.push(("bowl".into(), Node::Table(vec![("mass".into(), Node::Other("[1]".into()))])));
        assert_eq!(FullDesign::from_document(&t).unwrap_err().to_string(), "bowl.mass = [1]: must be a number");
        let mut deep = Node::Number(1.0);
        for _ in 0..20 {
            deep = Node::Table(vec![("a".into(), deep)]);
        }
        let e = flatten(&[("a".into(), deep)]).unwrap_err().to_string();
        assert!(e.contains("tables nested deeper than any design key"), "{e}");
    }

    #[test]
    fn stacks_and_tolerances_are_written_as_tables() {
        let mut t = default_tables();
        t.push(("springs.stack[1].leaf.torsion".into(), Node::Text("polar".into())));
        t.push(("tolerances.radius.uniform".into(), num(1e-4)));
        let full = FullDesign::from_document(&t).unwrap();
        let text = full.to_toml();
        assert!(text.contains("\n\n[[springs.stack]]\n\n[[springs.stack]]\n\n[springs.stack.leaf]\ntorsion = \"polar\"\n"), "{text}");
        assert!(text.contains("\n[tolerances.radius]\nuniform = 0.0001\n"), "{text}");
    }
}
