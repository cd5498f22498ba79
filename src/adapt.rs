//! MJCF written for newer MuJoCo (3.x) rewritten for MuJoCo 2.2.2, where
//! 2.2.2 has an equivalent: what `mjcontrol adapt` runs.
//!
//! robosuite 1.5's robots use a few attributes MuJoCo 2.2.2 does not read
//! (its parser refuses the whole model for one of them). [`adapt_str`] and
//! [`adapt_file`] rewrite them and say, for each change, whether the 2.2.2
//! model has the same physics ([`Change::exact`]) and why:
//!
//! - mesh `inertia` (`convex`, `exact`, `shell`, `legacy`; MuJoCo 3.x): the
//!   attribute is dropped, so 2.2.2 computes the mesh's inertia its own
//!   (`legacy`) way. Exact when no geom using the mesh gives its body mass:
//!   its body has an explicit `<inertial>` (which `inertiafromgeom="auto"`,
//!   the default, takes instead of the geoms), or `inertiafromgeom="false"`,
//!   or the geom has mass or density 0 or a group outside
//!   `inertiagrouprange`. Otherwise approximate: the body's mass and inertia
//!   differ. A geom of another type fitted to the mesh is approximate too
//!   (its size comes from the mesh's inertia box).
//! - joint `actuatorfrcrange` / `actuatorfrclimited` (MuJoCo 3.0), a clamp
//!   of the actuator force at the joint: with one actuator driving the joint
//!   through a joint transmission, the actuator's `forcerange` divided by
//!   its gear is the same clamp (intersected with the forcerange it has).
//!   With no actuator on the joint the clamp does nothing and is dropped.
//!   More than one actuator (the clamp is on their sum), or actuators with
//!   tendon, site or body transmissions anywhere in the model (they may act
//!   on the joint too), is an error: 2.2.2 has no such clamp.
//!   `actuatorgravcomp="false"` is dropped; `"true"` is an error.
//! - `position` actuator `kv` (MuJoCo 3.1): the actuator becomes a
//!   `general` one with `gainprm="kp"`, `biasprm="0 -kp -kv"`,
//!   `biastype="affine"`, what `position` itself compiles to. Exact.
//!   `dampratio`, a nonzero `timeconst` or `inheritrange`, and `kv` in a
//!   default class are errors naming them.
//!
//! `<include>`d files (resolved, as MuJoCo does, against the main file's
//! directory) are inlined: the output is one file, and nothing is written
//! beside it. Relative mesh and texture paths resolve against the output's
//! directory, so write it beside the input (the command line says so when
//! it is not).
//!
//! What cannot be adapted is an [`Error::Adapt`] naming the file, line,
//! element and reason; nothing is returned or written then. Everything the
//! adapter does not change is written back as it was read (text, comments,
//! attribute values as escaped in the file).
#![forbid(unsafe_code)]

use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};

use quick_xml::events::attributes::Attribute;
use quick_xml::events::{BytesEnd, BytesStart, Event};
use quick_xml::name::QName;
use quick_xml::{Reader, Writer, XmlVersion};

use crate::error::{Error, Result};
use crate::files::{create_partial, Existing};

/// How deep `<include>`s are followed (as when a model is loaded).
const INCLUDE_DEPTH: usize = 16;

/// The elements of MJCF's `<actuator>` section (and of a default class:
/// they all set the class's one actuator default).
const ACTUATORS: &[&str] = &[
    "general",
    "motor",
    "position",
    "velocity",
    "intvelocity",
    "damper",
    "cylinder",
    "muscle",
    "adhesion",
];

/// One change the adapter made.
#[derive(Debug, Clone, PartialEq)]
pub struct Change {
    /// The file the element is in (the input, or a file it includes).
    pub file: String,
    /// The element's 1-based line in that file.
    pub line: usize,
    /// The element, e.g. `joint "knee"` or `mesh "head"`.
    pub element: String,
    /// What was done, e.g. `removed inertia="shell"`.
    pub action: String,
    /// Whether the 2.2.2 model has the same physics as the original.
    pub exact: bool,
    /// Why it is exact, or what differs.
    pub why: String,
}

impl fmt::Display for Change {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let kind = if self.exact { "exact" } else { "approximate" };
        write!(
            f,
            "{}:{}: {}: {} ({kind}: {})",
            self.file, self.line, self.element, self.action, self.why
        )
    }
}

/// What cannot be adapted, and where ([`Error::Adapt`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Unadaptable {
    /// The file the element is in (the input or a file it includes), or
    /// `<string>`.
    pub file: String,
    /// The element's 1-based line.
    pub line: usize,
    /// The element, e.g. `joint "knee"` (`XML` for a syntax error).
    pub element: String,
    /// Why it cannot be adapted.
    pub reason: String,
}

impl fmt::Display for Unadaptable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: line {}: {}: {}",
            self.file, self.line, self.element, self.reason
        )
    }
}

/// An adapted model: the 2.2.2 MJCF text and what was changed.
#[derive(Debug, Clone)]
pub struct Adapted {
    /// The model for MuJoCo 2.2.2, included files inlined.
    pub xml: String,
    /// One entry per change, in document order; empty when the model
    /// needed none.
    pub changes: Vec<Change>,
    /// The files `<include>`d (and inlined), in the order read.
    pub included: Vec<PathBuf>,
    /// Whether the model names a file (a mesh, texture, height field,
    /// skin) by a relative path, which MuJoCo resolves against the
    /// directory of the file it loads.
    pub relative_paths: bool,
}

impl Adapted {
    /// Whether every change keeps the physics the same.
    pub fn is_exact(&self) -> bool {
        self.changes.iter().all(|c| c.exact)
    }

    /// Writes the model to `path` (as `path.partial`, then renamed),
    /// replacing only what `existing` allows.
    pub fn write(&self, path: &Path, existing: Existing) -> Result<()> {
        let (mut file, partial) = create_partial(path, existing)?;
        let written = std::io::Write::write_all(&mut file, self.xml.as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(|source| Error::Io {
                action: "write",
                path: partial.path().to_owned(),
                source,
            });
        drop(file);
        match written.and_then(|()| partial.put_in_place(path, existing)) {
            Ok(()) => Ok(()),
            Err(e) => {
                partial.remove();
                Err(e)
            }
        }
    }
}

/// Adapts an MJCF model given as text; `<include>`s resolve against the
/// current directory (as for [`MjModel::from_xml_str`]).
///
/// [`MjModel::from_xml_str`]: crate::MjModel::from_xml_str
pub fn adapt_str(xml: &str) -> Result<Adapted> {
    adapt(xml, "<string>", Path::new(""))
}

/// Adapts the MJCF file at `path` and the files it includes.
pub fn adapt_file(path: &Path) -> Result<Adapted> {
    let text = read_text(path, "read the model file")?;
    let dir = path.parent().unwrap_or(Path::new(""));
    adapt(&text, &path.display().to_string(), dir)
}

fn read_text(path: &Path, action: &'static str) -> Result<String> {
    let io = |source| Error::Io {
        action,
        path: path.to_owned(),
        source,
    };
    let mut file = crate::files::open_regular(path).map_err(io)?;
    let mut text = String::new();
    std::io::Read::read_to_string(&mut file, &mut text).map_err(io)?;
    Ok(text)
}

fn adapt(xml: &str, origin: &str, dir: &Path) -> Result<Adapted> {
    let mut doc = Doc {
        elems: Vec::new(),
        files: vec![origin.to_owned()],
        changes: Vec::new(),
        dir: dir.to_owned(),
    };
    let mut chain = Vec::new();
    let top = doc.parse(xml, 0, None, &mut chain, 0)?;
    let mut changes = std::mem::take(&mut doc.changes);
    let order = doc.walk(&top);
    let defaults = Defaults::new(&doc, &order);
    let cx = Context {
        doc: &doc,
        order: &order,
        defaults: &defaults,
    };
    let mut edits: HashMap<usize, Edit> = HashMap::new();
    cx.mesh_inertia(&mut edits, &mut changes)?;
    cx.joint_force_range(&mut edits, &mut changes)?;
    cx.position_kv(&mut edits, &mut changes)?;
    let insert = cx.autolimits_on(&top, &mut edits, &mut changes)?;
    changes.sort_by_key(|c| (c.file != origin, c.file.clone(), c.line));
    let xml = doc.write(&top, &edits, insert)?;
    let included = doc.files[1..].iter().map(PathBuf::from).collect();
    let relative_paths = order.iter().any(|&i| {
        let e = &doc.elems[i];
        e.name != "include" && e.attr("file").is_some_and(|f| Path::new(f).is_relative())
    });
    Ok(Adapted {
        xml,
        changes,
        included,
        relative_paths,
    })
}

/// A parsed element; its text and comments stay as read.
struct Elem {
    name: String,
    /// Attributes with their values unescaped, for reading.
    attrs: Vec<(String, String)>,
    /// The start tag as read, written back when nothing is edited.
    start: BytesStart<'static>,
    empty: bool,
    children: Vec<Node>,
    parent: Option<usize>,
    file: usize,
    line: usize,
}

impl Elem {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

enum Node {
    Elem(usize),
    Other(Event<'static>),
}

/// What the adapter changes in one start tag.
#[derive(Default)]
struct Edit {
    rename: Option<&'static str>,
    remove: Vec<&'static str>,
    set: Vec<(&'static str, String)>,
}

impl Edit {
    fn set(&mut self, key: &'static str, value: String) {
        self.set.retain(|(k, _)| *k != key);
        self.set.push((key, value));
    }
}

struct Doc {
    elems: Vec<Elem>,
    files: Vec<String>,
    changes: Vec<Change>,
    dir: PathBuf,
}

impl Doc {
    fn error(&self, file: usize, line: usize, element: String, reason: String) -> Error {
        Error::Adapt(Box::new(Unadaptable {
            file: self.files[file].clone(),
            line,
            element,
            reason,
        }))
    }

    /// Parses `text` (file number `file`) into nodes, `<include>`s
    /// inlined.
    fn parse(
        &mut self,
        text: &str,
        file: usize,
        parent: Option<usize>,
        chain: &mut Vec<PathBuf>,
        depth: usize,
    ) -> Result<Vec<Node>> {
        let mut reader = Reader::from_str(text);
        let mut open: Vec<usize> = Vec::new();
        let mut top = Vec::new();
        let line_at = |pos: u64| {
            1 + text.as_bytes()[..(pos as usize).min(text.len())]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
        };
        loop {
            let line = line_at(reader.buffer_position());
            let event = reader.read_event().map_err(|e| {
                self.error(
                    file,
                    line_at(reader.error_position()),
                    "XML".to_owned(),
                    e.to_string(),
                )
            })?;
            let current = open.last().copied().or(parent);
            let empty = matches!(event, Event::Empty(_));
            let (nodes, opened) = match event {
                Event::Eof => break,
                Event::End(_) => {
                    open.pop();
                    continue;
                }
                Event::Start(start) | Event::Empty(start) if start.name().0 == "include" => {
                    let at = self.new_elem(&start, empty, current, file, line)?;
                    (self.include(at, chain, depth)?, None)
                }
                Event::Start(start) => {
                    let at = self.new_elem(&start, false, current, file, line)?;
                    (vec![Node::Elem(at)], Some(at))
                }
                Event::Empty(start) => {
                    let at = self.new_elem(&start, true, current, file, line)?;
                    (vec![Node::Elem(at)], None)
                }
                other => (vec![Node::Other(other.into_owned())], None),
            };
            match open.last() {
                Some(&p) => self.elems[p].children.extend(nodes),
                None => top.extend(nodes),
            }
            open.extend(opened);
        }
        Ok(top)
    }

    fn new_elem(
        &mut self,
        start: &BytesStart<'_>,
        empty: bool,
        parent: Option<usize>,
        file: usize,
        line: usize,
    ) -> Result<usize> {
        let name = start.name().0.to_owned();
        let mut attrs = Vec::new();
        for attr in start.attributes() {
            let bad = |e: String| self.error(file, line, format!("<{name}>"), e);
            let attr = attr.map_err(|e| bad(e.to_string()))?;
            let value = attr
                .normalized_value(XmlVersion::Implicit1_0)
                .map_err(|e| bad(e.to_string()))?;
            attrs.push((attr.key.0.to_owned(), value.into_owned()));
        }
        self.elems.push(Elem {
            name,
            attrs,
            start: start.clone().into_owned(),
            empty,
            children: Vec::new(),
            parent,
            file,
            line,
        });
        Ok(self.elems.len() - 1)
    }

    /// The children of the included file's `<mujoco>`, in place of the
    /// `<include>` element `at`.
    fn include(&mut self, at: usize, chain: &mut Vec<PathBuf>, depth: usize) -> Result<Vec<Node>> {
        let (file, line) = (self.elems[at].file, self.elems[at].line);
        let bad = |doc: &Doc, reason: String| doc.error(file, line, "<include>".to_owned(), reason);
        if !self.elems[at].empty {
            return Err(bad(
                self,
                "an <include> has no content; write <include file=\"...\"/>".into(),
            ));
        }
        let Some(name) = self.elems[at].attr("file").map(str::to_owned) else {
            return Err(bad(self, "it has no file attribute".into()));
        };
        if depth >= INCLUDE_DEPTH {
            return Err(bad(
                self,
                format!("includes nest deeper than {INCLUDE_DEPTH}"),
            ));
        }
        let path = self.dir.join(&name);
        let text = read_text(&path, "read the model's included file")?;
        let key = std::fs::canonicalize(&path).unwrap_or(path.clone());
        if chain.contains(&key) {
            return Err(bad(
                self,
                format!("{name} includes itself (through its includes)"),
            ));
        }
        chain.push(key);
        self.files.push(path.display().to_string());
        let number = self.files.len() - 1;
        let parent = self.elems[at].parent;
        let top = self.parse(&text, number, parent, chain, depth + 1)?;
        chain.pop();
        let mut roots = top.iter().filter_map(|n| match n {
            Node::Elem(i) => Some(*i),
            Node::Other(_) => None,
        });
        let root = match (roots.next(), roots.next()) {
            (Some(root), None) if self.elems[root].name == "mujoco" => root,
            _ => {
                return Err(bad(
                    self,
                    format!("{name} must hold one <mujoco> element, whose children are included"),
                ))
            }
        };
        let children = std::mem::take(&mut self.elems[root].children);
        for child in &children {
            if let Node::Elem(i) = child {
                self.elems[*i].parent = parent;
            }
        }
        self.changes.push(Change {
            file: self.files[file].clone(),
            line,
            element: format!("<include file=\"{name}\">"),
            action: format!("inlined {}", path.display()),
            exact: true,
            why: "MuJoCo puts the included file's children in its place".to_owned(),
        });
        Ok(children)
    }

    /// The elements under `nodes`, in document order.
    fn walk(&self, nodes: &[Node]) -> Vec<usize> {
        let mut order = Vec::new();
        let mut pending: Vec<std::slice::Iter<'_, Node>> = vec![nodes.iter()];
        while let Some(iter) = pending.last_mut() {
            match iter.next() {
                Some(Node::Elem(i)) => {
                    order.push(*i);
                    pending.push(self.elems[*i].children.iter());
                }
                Some(Node::Other(_)) => {}
                None => {
                    pending.pop();
                }
            }
        }
        order
    }

    /// The document with `edits` applied and, if `insert` names an
    /// element, `<compiler autolimits="true"/>` as its first child.
    fn write(
        &self,
        top: &[Node],
        edits: &HashMap<usize, Edit>,
        insert: Option<usize>,
    ) -> Result<String> {
        let mut writer = Writer::new(Vec::new());
        self.write_nodes(&mut writer, top, edits, insert)
            .map_err(|e| Error::Io {
                action: "write the adapted model to memory",
                path: PathBuf::from("<memory>"),
                source: e,
            })?;
        String::from_utf8(writer.into_inner()).map_err(|e| Error::Io {
            action: "write the adapted model to memory",
            path: PathBuf::from("<memory>"),
            source: std::io::Error::other(e),
        })
    }

    fn write_nodes(
        &self,
        w: &mut Writer<Vec<u8>>,
        nodes: &[Node],
        edits: &HashMap<usize, Edit>,
        insert: Option<usize>,
    ) -> std::io::Result<()> {
        for node in nodes {
            let i = match node {
                Node::Other(event) => {
                    w.write_event(event.borrow())?;
                    continue;
                }
                Node::Elem(i) => *i,
            };
            let e = &self.elems[i];
            let (start, name) = match edits.get(&i) {
                None => (e.start.borrow(), e.name.as_str()),
                Some(edit) => {
                    let name = edit.rename.unwrap_or(&e.name);
                    let mut start = BytesStart::new(name.to_owned());
                    for attr in e.start.attributes().flatten() {
                        let key = attr.key.0;
                        if edit.remove.contains(&key) || edit.set.iter().any(|(k, _)| *k == key) {
                            continue;
                        }
                        // As written in the file: not escaped again.
                        start.push_attribute(Attribute {
                            key: QName(key),
                            value: Cow::Borrowed(&attr.value),
                        });
                    }
                    for (key, value) in &edit.set {
                        start.push_attribute((*key, value.as_str()));
                    }
                    (start, name)
                }
            };
            if e.empty {
                w.write_event(Event::Empty(start))?;
            } else {
                w.write_event(Event::Start(start))?;
                if insert == Some(i) {
                    let compiler =
                        BytesStart::new("compiler").with_attributes([("autolimits", "true")]);
                    w.write_event(Event::Empty(compiler))?;
                }
                self.write_nodes(w, &e.children, edits, insert)?;
                w.write_event(Event::End(BytesEnd::new(name)))?;
            }
        }
        Ok(())
    }
}

/// The default classes: name to `<default>` element.
struct Defaults {
    classes: HashMap<String, usize>,
}

impl Defaults {
    fn new(doc: &Doc, order: &[usize]) -> Defaults {
        let mut classes = HashMap::new();
        for &i in order {
            let e = &doc.elems[i];
            if e.name != "default" {
                continue;
            }
            let nested = e.parent.is_some_and(|p| doc.elems[p].name == "default");
            let class = match e.attr("class") {
                Some(c) => c.to_owned(),
                None if !nested => "main".to_owned(),
                None => continue,
            };
            classes.insert(class, i);
        }
        Defaults { classes }
    }
}

struct Context<'a> {
    doc: &'a Doc,
    order: &'a [usize],
    defaults: &'a Defaults,
}

impl Context<'_> {
    fn elem(&self, i: usize) -> &Elem {
        &self.doc.elems[i]
    }

    fn ancestors(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(self.elem(i).parent, |&p| self.elem(p).parent)
    }

    fn in_default(&self, i: usize) -> bool {
        self.ancestors(i).any(|a| self.elem(a).name == "default")
    }

    /// The elements named one of `names`, outside default classes.
    fn instances<'s>(&'s self, names: &'s [&str]) -> impl Iterator<Item = usize> + 's {
        self.order
            .iter()
            .copied()
            .filter(move |&i| names.contains(&self.elem(i).name.as_str()) && !self.in_default(i))
    }

    /// `<joint name="x">` -> `joint "x"`.
    fn label(&self, i: usize) -> String {
        let e = self.elem(i);
        match e.attr("name") {
            Some(name) => format!("{} {name:?}", e.name),
            None => format!("<{}> (unnamed)", e.name),
        }
    }

    fn error(&self, i: usize, reason: String) -> Error {
        let e = self.elem(i);
        self.doc.error(e.file, e.line, self.label(i), reason)
    }

    fn change(&self, i: usize, action: String, exact: bool, why: String) -> Change {
        let e = self.elem(i);
        Change {
            file: self.doc.files[e.file].clone(),
            line: e.line,
            element: self.label(i),
            action,
            exact,
            why,
        }
    }

    /// The last `<compiler>`'s value of `attr`.
    fn compiler(&self, attr: &str) -> Option<&str> {
        self.order
            .iter()
            .rev()
            .filter(|&&i| self.elem(i).name == "compiler")
            .find_map(|&i| self.elem(i).attr(attr))
    }

    /// 3.x's `autolimits` (on by default): a range given means limited.
    fn autolimits(&self) -> bool {
        self.compiler("autolimits") != Some("false")
    }

    /// The value of `attr` for element `i`: its own, else its class's
    /// (the element's `class`, the nearest `childclass` above it, or
    /// `main`), else the classes above that one. `kinds` are the default
    /// elements that set it (all actuator elements set one default).
    fn effective(&self, i: usize, kinds: &[&str], attr: &str) -> Option<&str> {
        let e = self.elem(i);
        if let Some(v) = e.attr(attr) {
            return Some(v);
        }
        let class = e
            .attr("class")
            .or_else(|| {
                self.ancestors(i)
                    .find_map(|a| self.elem(a).attr("childclass"))
            })
            .unwrap_or("main");
        let mut default = self
            .defaults
            .classes
            .get(class)
            .or_else(|| self.defaults.classes.get("main"))
            .copied();
        while let Some(d) = default {
            let found = self.elem(d).children.iter().rev().find_map(|n| match n {
                Node::Elem(c) if kinds.contains(&self.elem(*c).name.as_str()) => {
                    self.elem(*c).attr(attr)
                }
                _ => None,
            });
            if found.is_some() {
                return found;
            }
            default = self
                .elem(d)
                .parent
                .filter(|&p| self.elem(p).name == "default");
        }
        None
    }

    fn numbers(&self, i: usize, attr: &str, value: &str, count: usize) -> Result<Vec<f64>> {
        let parsed: Option<Vec<f64>> = value.split_whitespace().map(|v| v.parse().ok()).collect();
        match parsed {
            Some(v) if v.len() == count || (count == 0 && !v.is_empty()) => Ok(v),
            _ => Err(self.error(
                i,
                format!(
                    "{attr}=\"{value}\" is not {}",
                    if count == 0 {
                        "a list of numbers".to_owned()
                    } else {
                        format!("{count} numbers")
                    }
                ),
            )),
        }
    }

    /// MuJoCo 3 infers `limited`, `ctrllimited`, ... from a range given
    /// (`autolimits`, on by default); 2.2.2 has the same option, off by
    /// default. Returns the root to insert a `<compiler>` into, if the
    /// model has none.
    fn autolimits_on(
        &self,
        top: &[Node],
        edits: &mut HashMap<usize, Edit>,
        changes: &mut Vec<Change>,
    ) -> Result<Option<usize>> {
        let root = top.iter().find_map(|n| match n {
            Node::Elem(i) => Some(*i),
            Node::Other(_) => None,
        });
        let Some(root) = root.filter(|&r| self.elem(r).name == "mujoco") else {
            return Err(self.doc.error(
                0,
                1,
                "<mujoco>".into(),
                "the model's root element must be <mujoco>".into(),
            ));
        };
        if self.compiler("autolimits").is_some() || !self.infers_limits() {
            return Ok(None);
        }
        let action = "set autolimits=\"true\"".to_owned();
        let why =
            "MuJoCo 3's default (a range given means limited); 2.2.2's default is false".to_owned();
        let first = self
            .order
            .iter()
            .copied()
            .find(|&i| self.elem(i).name == "compiler");
        match first {
            Some(c) => {
                edits.entry(c).or_default().set("autolimits", "true".into());
                changes.push(self.change(c, action, true, why));
                Ok(None)
            }
            None => {
                let mut change = self.change(root, action, true, why);
                change.element = "<compiler> (added)".into();
                changes.push(change);
                Ok(Some(root))
            }
        }
    }

    /// Whether some joint, tendon or actuator gives a range without saying
    /// whether it is limited (2.2.2 refuses that without `autolimits`).
    fn infers_limits(&self) -> bool {
        const PAIRS: [(&[&str], &str, &str); 5] = [
            (&["joint"], "range", "limited"),
            (&["spatial", "fixed"], "range", "limited"),
            (ACTUATORS, "ctrlrange", "ctrllimited"),
            (ACTUATORS, "forcerange", "forcelimited"),
            (ACTUATORS, "actrange", "actlimited"),
        ];
        PAIRS.iter().any(|(kinds, range, limited)| {
            self.instances(kinds).any(|i| {
                self.effective(i, kinds, range).is_some()
                    && self
                        .effective(i, kinds, limited)
                        .is_none_or(|v| v == "auto")
            })
        })
    }

    /// Mesh `inertia`: dropped; exact when no geom using the mesh has mass.
    fn mesh_inertia(
        &self,
        edits: &mut HashMap<usize, Edit>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        let meshes: Vec<usize> = self
            .order
            .iter()
            .copied()
            .filter(|&i| self.elem(i).name == "mesh")
            .collect();
        for &m in &meshes {
            let Some(mode) = self.elem(m).attr("inertia") else {
                continue;
            };
            if !["convex", "exact", "legacy", "shell"].contains(&mode) {
                return Err(self.error(
                    m,
                    format!("inertia=\"{mode}\" is none of convex, exact, legacy, shell"),
                ));
            }
            edits.entry(m).or_default().remove.push("inertia");
            let action = format!("removed inertia=\"{mode}\"");
            let in_default = self.in_default(m);
            // A default's value reaches meshes without their own; all of
            // them are judged (a superset of those in its class).
            let judged: Vec<usize> = if in_default {
                meshes
                    .iter()
                    .copied()
                    .filter(|&o| !self.in_default(o) && self.elem(o).attr("inertia").is_none())
                    .collect()
            } else {
                vec![m]
            };
            let change = if mode == "legacy" {
                self.change(
                    m,
                    action,
                    true,
                    "\"legacy\" is how MuJoCo 2.2.2 computes a mesh's inertia".into(),
                )
            } else {
                let mut massless = Vec::new();
                let mut massive = None;
                for &o in &judged {
                    match self.mesh_geoms(o) {
                        Ok(found) => massless.extend(found),
                        Err(found) => {
                            massive = Some(found);
                            break;
                        }
                    }
                }
                match massive {
                    None => {
                        let why = if massless.is_empty() {
                            "no geom uses it".to_owned()
                        } else {
                            let more = massless.len().saturating_sub(3);
                            massless.truncate(3);
                            let mut why = format!(
                                "no geom using it gives its body mass: {}",
                                massless.join(", ")
                            );
                            if more > 0 {
                                why.push_str(&format!(" and {more} more"));
                            }
                            why
                        };
                        self.change(m, action, true, why)
                    }
                    Some((g, why)) => self.change(
                        m,
                        action,
                        false,
                        format!(
                            "{} {why}: MuJoCo 3 computes the mesh's inertia as \"{mode}\", 2.2.2 \
                             from its volume (\"legacy\")",
                            self.label(g)
                        ),
                    ),
                }
            };
            changes.push(change);
        }
        Ok(())
    }

    /// The geoms using mesh `m`, each with why its body's mass does not
    /// depend on the mesh; or the first whose mass or size does, and how.
    fn mesh_geoms(&self, m: usize) -> std::result::Result<Vec<String>, (usize, &'static str)> {
        let mut massless = Vec::new();
        let mesh = self.elem(m);
        let stem = mesh.attr("file").map(|f| {
            let name = Path::new(f).file_stem().unwrap_or_default();
            name.to_string_lossy().into_owned()
        });
        let Some(name) = mesh.attr("name").map(str::to_owned).or(stem) else {
            return Ok(massless);
        };
        let from_geom = self.compiler("inertiafromgeom").unwrap_or("auto");
        let groups = self
            .compiler("inertiagrouprange")
            .and_then(|v| {
                let g: Vec<i64> = v
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                (g.len() == 2).then(|| (g[0], g[1]))
            })
            .unwrap_or((0, 5));
        for g in self.instances(&["geom"]) {
            if self.effective(g, &["geom"], "mesh") != Some(name.as_str()) {
                continue;
            }
            if self.effective(g, &["geom"], "type").unwrap_or("sphere") != "mesh" {
                return Err((g, "is fitted to the mesh's inertia box"));
            }
            let mut skip = |why: &str| massless.push(format!("{} ({why})", self.label(g)));
            if from_geom == "false" {
                skip("inertiafromgeom=\"false\"");
                continue;
            }
            let number = |attr| {
                self.effective(g, &["geom"], attr)
                    .and_then(|v| v.trim().parse::<f64>().ok())
            };
            let group = self
                .effective(g, &["geom"], "group")
                .and_then(|v| v.trim().parse::<i64>().ok())
                .unwrap_or(0);
            let is_massless = match number("mass") {
                Some(mass) => mass == 0.0,
                None => number("density") == Some(0.0),
            };
            if is_massless {
                skip("mass 0");
                continue;
            }
            if group < groups.0 || group > groups.1 {
                skip("its group is outside inertiagrouprange");
                continue;
            }
            let body = self.ancestors(g).find(|&a| {
                let n = self.elem(a).name.as_str();
                n == "body" || n == "worldbody"
            });
            let Some(body) = body.filter(|&b| self.elem(b).name == "body") else {
                skip("in the world body");
                continue;
            };
            let has_inertial = self
                .elem(body)
                .children
                .iter()
                .any(|n| matches!(n, Node::Elem(c) if self.elem(*c).name == "inertial"));
            if from_geom == "true" || !has_inertial {
                return Err((g, "gives its body mass and inertia from the mesh"));
            }
            skip("its body has an explicit <inertial>");
        }
        Ok(massless)
    }

    /// Joint `actuatorfrcrange`: the only actuator's `forcerange`.
    fn joint_force_range(
        &self,
        edits: &mut HashMap<usize, Edit>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        const ATTRS: [&str; 3] = ["actuatorfrcrange", "actuatorfrclimited", "actuatorgravcomp"];
        let joints: Vec<usize> = self
            .order
            .iter()
            .copied()
            .filter(|&i| {
                // Not a fixed tendon's or an equality's <joint>.
                self.elem(i).name == "joint"
                    && self.elem(i).parent.is_some_and(|p| {
                        ["body", "default", "frame"].contains(&self.elem(p).name.as_str())
                    })
            })
            .collect();
        let actuators: Vec<usize> = self
            .instances(ACTUATORS)
            .filter(|&a| self.ancestors(a).any(|p| self.elem(p).name == "actuator"))
            .collect();
        for &j in &joints {
            let own: Vec<&'static str> = ATTRS
                .into_iter()
                .filter(|a| self.elem(j).attr(a).is_some())
                .collect();
            if !own.is_empty() {
                edits
                    .entry(j)
                    .or_default()
                    .remove
                    .extend(own.iter().copied());
            }
            if self.in_default(j) {
                if !own.is_empty() {
                    changes.push(self.change(
                        j,
                        format!("removed {} from the default class", own.join(", ")),
                        true,
                        "each joint taking them is adapted on its own line".into(),
                    ));
                }
                continue;
            }
            let eff = |a| self.effective(j, &["joint"], a);
            match eff("actuatorgravcomp") {
                None | Some("false") => {}
                Some(v) => {
                    return Err(self.error(
                        j,
                        format!(
                            "actuatorgravcomp=\"{v}\" (MuJoCo 3.0) has no MuJoCo 2.2.2 equivalent: \
                             2.2.2 cannot count gravity compensation as actuator force"
                        ),
                    ))
                }
            }
            let range = eff("actuatorfrcrange");
            let limited = match eff("actuatorfrclimited") {
                Some("true") => true,
                Some("false") => false,
                Some("auto") | None => range.is_some() && self.autolimits(),
                Some(v) => {
                    return Err(self.error(
                        j,
                        format!("actuatorfrclimited=\"{v}\" is none of true, false, auto"),
                    ))
                }
            };
            if !limited {
                if !own.is_empty() {
                    changes.push(self.change(
                        j,
                        format!("removed {}", own.join(", ")),
                        true,
                        "the joint's actuator force clamp is off".into(),
                    ));
                }
                continue;
            }
            let range = range.unwrap_or("0 0");
            let r = self.numbers(j, "actuatorfrcrange", range, 2)?;
            if r[0] > r[1] {
                return Err(self.error(
                    j,
                    format!("actuatorfrcrange=\"{range}\" has its lower bound above its upper one"),
                ));
            }
            let name = self.elem(j).attr("name");
            let driving: Vec<usize> = actuators
                .iter()
                .copied()
                .filter(|&a| {
                    name.is_some()
                        && (self.effective(a, ACTUATORS, "joint") == name
                            || self.effective(a, ACTUATORS, "jointinparent") == name)
                })
                .collect();
            let elsewhere = actuators.iter().copied().find(|&a| {
                ["tendon", "site", "body", "cranksite"]
                    .iter()
                    .any(|t| self.effective(a, ACTUATORS, t).is_some())
            });
            let action = format!("removed actuatorfrcrange=\"{range}\"");
            if let Some(other) = elsewhere {
                return Err(self.error(
                    j,
                    format!(
                        "actuatorfrcrange (MuJoCo 3.0) clamps the sum of the actuator forces on the \
                         joint, and {} acts through a tendon, site or body, maybe on this joint \
                         too: MuJoCo 2.2.2 has no such clamp",
                        self.label(other)
                    ),
                ));
            }
            let a = match driving.as_slice() {
                [] => {
                    changes.push(self.change(
                        j,
                        action,
                        true,
                        "no actuator drives the joint".into(),
                    ));
                    continue;
                }
                [a] => *a,
                several => {
                    let names: Vec<String> = several.iter().map(|&a| self.label(a)).collect();
                    return Err(self.error(
                        j,
                        format!(
                            "actuatorfrcrange (MuJoCo 3.0) clamps the sum of the forces of {}: \
                             MuJoCo 2.2.2 can clamp each actuator, not their sum; give each a \
                             forcerange instead",
                            names.join(", ")
                        ),
                    ));
                }
            };
            if !matches!(
                self.effective(j, &["joint"], "type").unwrap_or("hinge"),
                "hinge" | "slide"
            ) {
                return Err(self.error(
                    j,
                    "actuatorfrcrange on a ball or free joint is not adapted (one gear per axis)"
                        .into(),
                ));
            }
            let gear_text = self.effective(a, ACTUATORS, "gear").unwrap_or("1");
            let gear = self.numbers(a, "gear", gear_text, 0)?[0];
            if gear == 0.0 {
                changes.push(self.change(
                    j,
                    action,
                    true,
                    format!("its actuator {} has gear 0", self.label(a)),
                ));
                continue;
            }
            let (mut lo, mut hi) = (r[0] / gear, r[1] / gear);
            if gear < 0.0 {
                std::mem::swap(&mut lo, &mut hi);
            }
            let own_range = self.effective(a, ACTUATORS, "forcerange");
            let own_limited = match self.effective(a, ACTUATORS, "forcelimited") {
                Some("true") => true,
                Some("false") => false,
                _ => own_range.is_some() && self.autolimits(),
            };
            let mut why = String::from("the actuator's force is clamped to the joint's range over its gear, the same clamp on the force at the joint");
            if own_limited {
                let f = self.numbers(a, "forcerange", own_range.unwrap_or("0 0"), 2)?;
                lo = lo.max(f[0]);
                hi = hi.min(f[1]);
                why.push_str(", intersected with its own forcerange");
                if lo > hi {
                    return Err(self.error(
                        j,
                        format!(
                            "actuatorfrcrange=\"{range}\" over gear {gear} and {}'s forcerange \
                             \"{}\" do not overlap: the actuator could apply no force MuJoCo 2.2.2 \
                             can express",
                            self.label(a),
                            own_range.unwrap_or("0 0")
                        ),
                    ));
                }
            }
            if gear.abs() != 1.0 {
                why.push_str(" (up to the rounding of the division)");
            }
            why.push_str("; 3.x reads actuator_force unclamped by the joint, 2.2.2 clamped");
            let edit = edits.entry(a).or_default();
            edit.set("forcerange", format!("{lo} {hi}"));
            edit.set("forcelimited", "true".to_owned());
            changes.push(self.change(
                j,
                format!(
                    "{action}; {} gets forcerange=\"{lo} {hi}\" forcelimited=\"true\"",
                    self.label(a)
                ),
                true,
                why,
            ));
        }
        Ok(())
    }

    /// `position` `kv`: the `general` actuator `position` compiles to.
    fn position_kv(
        &self,
        edits: &mut HashMap<usize, Edit>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        const NEWER: [&str; 4] = ["kv", "dampratio", "timeconst", "inheritrange"];
        for i in self.order.iter().copied() {
            let e = self.elem(i);
            if e.name != "position" {
                continue;
            }
            let zero = |a: &str| e.attr(a).is_none_or(|v| v.trim().parse::<f64>() == Ok(0.0));
            if self.in_default(i) {
                if let Some(a) = NEWER.iter().find(|a| e.attr(a).is_some()) {
                    return Err(self.error(
                        i,
                        format!(
                            "{a} (MuJoCo 3.1) in a default class is not adapted: set it on each \
                             <position> of the class instead"
                        ),
                    ));
                }
                continue;
            }
            if e.attr("dampratio").is_some() {
                return Err(self.error(
                    i,
                    "dampratio (MuJoCo 3.1) is not adapted: its kv depends on the joint's \
                     reflected inertia, which MuJoCo computes at compile time; give kv instead"
                        .into(),
                ));
            }
            for a in ["timeconst", "inheritrange"] {
                if !zero(a) {
                    return Err(self.error(
                        i,
                        format!(
                            "{a}=\"{}\" (MuJoCo 3.x) is not adapted",
                            e.attr(a).unwrap_or("")
                        ),
                    ));
                }
            }
            let Some(kv_text) = e.attr("kv") else {
                continue;
            };
            let kv = self.numbers(i, "kv", kv_text, 1)?[0];
            let kp = match e.attr("kp") {
                Some(v) => self.numbers(i, "kp", v, 1)?[0],
                None => {
                    let set_by_class = ["kp", "gainprm", "biasprm", "gaintype", "biastype"]
                        .iter()
                        .any(|a| self.effective(i, ACTUATORS, a).is_some());
                    if set_by_class {
                        return Err(self.error(
                            i,
                            "its kp comes from a default class: give kp on the element to adapt kv"
                                .into(),
                        ));
                    }
                    1.0
                }
            };
            let pad = |v: Vec<f64>| {
                let mut v: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                v.resize(10, "0".to_owned());
                v.join(" ")
            };
            let edit = edits.entry(i).or_default();
            edit.rename = Some("general");
            edit.remove.extend(NEWER);
            edit.remove.push("kp");
            edit.set("dyntype", "none".into());
            edit.set("gaintype", "fixed".into());
            edit.set("gainprm", pad(vec![kp]));
            edit.set("biastype", "affine".into());
            edit.set("biasprm", pad(vec![0.0, -kp, -kv]));
            changes.push(self.change(
                i,
                format!("<position kp=\"{kp}\" kv=\"{kv}\"> became <general gainprm=\"{kp}\" biasprm=\"0 {} {}\" biastype=\"affine\">", -kp, -kv),
                true,
                "it is what a position actuator with kv compiles to".into(),
            ));
        }
        Ok(())
    }
}

/// A construct of newer MuJoCo that [`adapt_str`] rewrites, recognised in
/// MuJoCo 2.2.2's message refusing a model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NewerConstruct {
    /// The element, e.g. `mesh`.
    pub element: &'static str,
    /// The attribute, e.g. `inertia`.
    pub attribute: &'static str,
    /// The MuJoCo version that introduced it, e.g. `3.1`.
    pub since: &'static str,
}

/// The attributes the adapter knows, and the MuJoCo version of each.
const KNOWN: &[NewerConstruct] = &[
    known("mesh", "inertia", "3.x"),
    known("joint", "actuatorfrcrange", "3.0"),
    known("joint", "actuatorfrclimited", "3.0"),
    known("joint", "actuatorgravcomp", "3.0"),
    known("position", "kv", "3.1"),
    known("position", "dampratio", "3.1"),
    known("position", "timeconst", "3.x"),
    known("position", "inheritrange", "3.x"),
];

const fn known(
    element: &'static str,
    attribute: &'static str,
    since: &'static str,
) -> NewerConstruct {
    NewerConstruct {
        element,
        attribute,
        since,
    }
}

/// The construct MuJoCo 2.2.2's load error `message` refuses, if the
/// adapter knows it: its schema check says
/// `unrecognized attribute: 'inertia'` and, on its next line, `Element
/// 'mesh', line 39`.
pub fn newer_construct(message: &str) -> Option<&'static NewerConstruct> {
    let attribute = quoted_after(message, "unrecognized attribute: ")?;
    let element = quoted_after(message, "Element ");
    KNOWN
        .iter()
        .find(|k| k.attribute == attribute && element.is_none_or(|el| el == k.element))
}

/// The text between the quotes after `marker`: `'x'` -> `x`.
fn quoted_after<'a>(message: &'a str, marker: &str) -> Option<&'a str> {
    let rest = &message[message.find(marker)? + marker.len()..];
    let rest = rest.strip_prefix('\'')?;
    rest.find('\'').map(|end| &rest[..end])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MjSim;

    /// Steps both models from the same states and asks for identical
    /// numbers: the mass matrix, bias forces, actuator forces, and the
    /// state after 200 steps, bit for bit.
    fn same_physics(adapted: &str, reference: &str) {
        let mut a = MjSim::from_xml_str(adapted).unwrap();
        // The hand-written 2.2.2 model says what MuJoCo 3 assumes.
        let reference =
            reference.replacen("<mujoco>", r#"<mujoco><compiler autolimits="true"/>"#, 1);
        let mut b = MjSim::from_xml_str(&reference).unwrap();
        assert_eq!(
            (a.model().nq(), a.model().nv(), a.model().nu()),
            (b.model().nq(), b.model().nv(), b.model().nu())
        );
        let nv = a.model().nv();
        for sim in [&mut a, &mut b] {
            for (k, q) in sim.qpos_mut().iter_mut().enumerate() {
                *q = 0.3 + 0.1 * k as f64;
            }
            for (k, v) in sim.qvel_mut().iter_mut().enumerate() {
                *v = -0.5 + 0.2 * k as f64;
            }
            let nu = sim.model().nu();
            let ctrl: Vec<f64> = (0..nu).map(|k| 2.0 - 1.5 * k as f64).collect();
            sim.set_ctrl(&ctrl).unwrap();
            sim.forward().unwrap();
        }
        let (mut ma, mut mb) = (vec![0.0; nv * nv], vec![0.0; nv * nv]);
        a.full_mass_matrix(&mut ma).unwrap();
        b.full_mass_matrix(&mut mb).unwrap();
        assert_eq!(ma, mb, "mass matrix");
        assert_eq!(a.qfrc_bias(), b.qfrc_bias(), "bias forces");
        assert_eq!(a.actuator_force(), b.actuator_force(), "actuator forces");
        for _ in 0..200 {
            a.step().unwrap();
            b.step().unwrap();
        }
        assert_eq!(a.qpos(), b.qpos(), "qpos after 200 steps");
        assert_eq!(a.qvel(), b.qvel(), "qvel after 200 steps");
    }

    /// The changes other than the `autolimits` every model without it gets.
    fn changes(adapted: &Adapted) -> Vec<&Change> {
        adapted
            .changes
            .iter()
            .filter(|c| !c.action.contains("autolimits"))
            .collect()
    }

    const MESH: &str =
        r#"<mesh name="head" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1  0.1 0.1 0.1"/>"#;

    fn arm(mesh_attr: &str, inertial: &str) -> String {
        format!(
            r#"<mujoco>
  <asset>
    <!-- the head -->
    {}
  </asset>
  <worldbody>
    <body name="link" pos="0 0 1">
      <joint name="hinge" axis="0 1 0"/>
      {inertial}
      <geom type="capsule" size="0.05" fromto="0 0 0 0.3 0 0" mass="1"/>
      <body name="head" pos="0.3 0 0">
        <joint name="tilt" axis="1 0 0"/>
        {inertial}
        <geom type="mesh" mesh="head" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
</mujoco>"#,
            MESH.replace("/>", &format!(" {mesh_attr}/>"))
        )
    }

    const INERTIAL: &str = r#"<inertial pos="0.01 0 0" mass="0.7" diaginertia="0.01 0.02 0.03"/>"#;

    #[test]
    fn mesh_inertia_is_dropped_exactly_when_its_geoms_carry_no_mass() {
        let original = arm(r#"inertia="shell""#, INERTIAL);
        assert!(
            MjSim::from_xml_str(&original).is_err(),
            "2.2.2 refuses mesh inertia"
        );
        let adapted = adapt_str(&original).unwrap();
        let found = changes(&adapted);
        assert_eq!(found.len(), 1, "{found:?}");
        let change = found[0];
        assert!(change.exact, "{change}");
        assert_eq!((change.line, change.element.as_str()), (4, "mesh \"head\""));
        // Untouched text stays: the comment, the other elements.
        assert!(adapted.xml.contains("<!-- the head -->"));
        assert!(adapted
            .xml
            .contains(r#"<inertial pos="0.01 0 0" mass="0.7""#));
        same_physics(&adapted.xml, &arm("", INERTIAL));
    }

    #[test]
    fn mesh_inertia_of_a_geom_with_mass_is_approximate() {
        let adapted = adapt_str(&arm(r#"inertia="convex""#, "")).unwrap();
        let change = changes(&adapted)[0];
        assert!(!change.exact, "{change}");
        assert!(change.why.contains("geom"), "{change}");
        // A massless geom (mass 0) or a geom outside inertiagrouprange is
        // exact again.
        let massless = arm(r#"inertia="convex""#, "")
            .replace(r#"conaffinity="0""#, r#"conaffinity="0" mass="0""#);
        let massless = massless.replace(
            r#"<geom type="mesh""#,
            r#"<geom type="sphere" size="0.01" mass="0.2"/><geom type="mesh""#,
        );
        assert!(adapt_str(&massless).unwrap().is_exact());
        let grouped = arm(r#"inertia="convex""#, "")
            .replace(r#"conaffinity="0""#, r#"conaffinity="0" group="1""#)
            .replace("<mujoco>", r#"<mujoco><compiler inertiagrouprange="0 0"/>"#)
            .replace(
                r#"<geom type="mesh""#,
                r#"<geom type="sphere" size="0.01"/><geom type="mesh""#,
            );
        let adapted = adapt_str(&grouped).unwrap();
        assert!(adapted.is_exact(), "{:?}", adapted.changes);
        same_physics(&adapted.xml, &grouped.replace(r#" inertia="convex""#, ""));
        // Legacy is 2.2.2's own way.
        assert!(adapt_str(&arm(r#"inertia="legacy""#, ""))
            .unwrap()
            .is_exact());
    }

    fn frc_model(joint_attr: &str, actuator: &str) -> String {
        format!(
            r#"<mujoco>
  <default><default class="big"><joint damping="0.1" {joint_attr}/></default></default>
  <worldbody>
    <body pos="0 0 1">
      <joint name="j" axis="0 1 0" class="big"/>
      <geom type="capsule" size="0.05" fromto="0 0 0 0.3 0 0" mass="1"/>
    </body>
  </worldbody>
  <actuator>{actuator}</actuator>
</mujoco>"#
        )
    }

    #[test]
    fn actuatorfrcrange_becomes_the_only_actuators_forcerange() {
        let original = frc_model(
            r#"actuatorfrcrange="-3 6""#,
            r#"<motor name="m" joint="j" gear="2" forcerange="-1 10" ctrlrange="-100 100"/>"#,
        );
        assert!(MjSim::from_xml_str(&original).is_err());
        let adapted = adapt_str(&original).unwrap();
        assert!(adapted.is_exact(), "{:?}", adapted.changes);
        // 3.x: |2 f| within [-3, 6] and f within [-1, 10]: f in [-1, 3].
        let reference = frc_model(
            "",
            r#"<motor name="m" joint="j" gear="2" forcerange="-1 3" forcelimited="true" ctrlrange="-100 100"/>"#,
        );
        same_physics(&adapted.xml, &reference);
        let mut sim = MjSim::from_xml_str(&adapted.xml).unwrap();
        for (ctrl, force) in [(100.0, 3.0), (-100.0, -1.0), (0.5, 0.5)] {
            sim.set_ctrl(&[ctrl]).unwrap();
            sim.forward().unwrap();
            assert_eq!(sim.actuator_force(), &[force]);
        }
    }

    #[test]
    fn actuatorfrcrange_with_two_actuators_is_an_error_naming_the_line() {
        let original = frc_model(
            r#"actuatorfrcrange="-3 6""#,
            r#"<motor name="a" joint="j"/><motor name="b" joint="j"/>"#,
        );
        let err = adapt_str(&original).unwrap_err();
        match &err {
            Error::Adapt(what) => {
                assert_eq!((what.line, what.element.as_str()), (5, "joint \"j\""));
                assert!(what.reason.contains("motor \"a\", motor \"b\""), "{what}");
            }
            other => panic!("{other:?}"),
        }
        // Off, or with no actuator: dropped.
        let off = frc_model(
            r#"actuatorfrcrange="-3 6" actuatorfrclimited="false""#,
            r#"<motor joint="j"/>"#,
        );
        let adapted = adapt_str(&off).unwrap();
        assert!(adapted.is_exact());
        same_physics(&adapted.xml, &frc_model("", r#"<motor joint="j"/>"#));
    }

    #[test]
    fn position_kv_becomes_the_general_actuator_it_compiles_to() {
        let model = |actuator: &str| frc_model("", actuator);
        let original = model(r#"<position name="p" joint="j" kp="40" kv="3" ctrlrange="-1 1"/>"#);
        assert!(MjSim::from_xml_str(&original).is_err());
        let adapted = adapt_str(&original).unwrap();
        assert!(adapted.is_exact());
        // kv 0 is exactly 2.2.2's own position actuator.
        let zero = adapt_str(&model(
            r#"<position name="p" joint="j" kp="40" kv="0" ctrlrange="-1 1"/>"#,
        ))
        .unwrap();
        same_physics(
            &zero.xml,
            &model(r#"<position name="p" joint="j" kp="40" ctrlrange="-1 1"/>"#),
        );
        // MuJoCo's definition: force = kp (ctrl - q) - kv qdot.
        let mut sim = MjSim::from_xml_str(&adapted.xml).unwrap();
        sim.qpos_mut()[0] = 0.25;
        sim.qvel_mut()[0] = -0.5;
        sim.set_ctrl(&[0.75]).unwrap();
        sim.forward().unwrap();
        assert_eq!(
            sim.actuator_force()[0],
            40.0 * 0.75 - 40.0 * 0.25 - 3.0 * -0.5
        );
        let err = adapt_str(&model(r#"<position joint="j" kp="1" dampratio="1"/>"#)).unwrap_err();
        assert!(err.to_string().contains("dampratio"), "{err}");
    }

    #[test]
    fn includes_are_inlined_and_bad_xml_names_its_line() {
        let dir = std::env::temp_dir().join(format!("mjcontrol-adapt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("assets.xml"),
            format!(
                "<mujoco>\n<asset>\n{}\n</asset>\n</mujoco>\n",
                MESH.replace("/>", r#" inertia="shell"/>"#)
            ),
        )
        .unwrap();
        let full = arm("", INERTIAL);
        let (from, to) = (
            full.find("<asset>").unwrap(),
            full.find("</asset>").unwrap(),
        );
        let main = format!(
            "{}<include file=\"assets.xml\"/>{}",
            &full[..from],
            &full[to + 8..]
        );
        std::fs::write(dir.join("main.xml"), &main).unwrap();
        let adapted = adapt_file(&dir.join("main.xml")).unwrap();
        assert_eq!(adapted.changes.len(), 2, "{:?}", adapted.changes);
        assert!(adapted.changes[1].file.ends_with("assets.xml"));
        assert_eq!(adapted.changes[1].line, 3);
        assert!(!adapted.xml.contains("<include"));
        same_physics(&adapted.xml, &arm("", INERTIAL));
        std::fs::write(
            dir.join("bad.xml"),
            "<mujoco>\n<worldbody>\n</body>\n</mujoco>",
        )
        .unwrap();
        match adapt_file(&dir.join("bad.xml")).unwrap_err() {
            Error::Adapt(what) => assert_eq!(what.line, 3),
            other => panic!("{other:?}"),
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_model_that_needs_nothing_comes_back_byte_for_byte() {
        let model = arm("", INERTIAL).replace(
            "<mujoco>",
            "<?xml version=\"1.0\"?>\n<mujoco model=\"a &amp; b\">",
        );
        let adapted = adapt_str(&model).unwrap();
        assert!(adapted.changes.is_empty(), "{:?}", adapted.changes);
        assert_eq!(adapted.xml, model);
        // A range without its limited flag: 2.2.2 needs autolimits, which
        // MuJoCo 3 assumes.
        let ranged = frc_model("", r#"<motor joint="j" ctrlrange="-1 1"/>"#);
        assert!(MjSim::from_xml_str(&ranged).is_err());
        let adapted = adapt_str(&ranged).unwrap();
        assert_eq!(adapted.changes.len(), 1);
        assert!(adapted.changes[0].exact && adapted.changes[0].action.contains("autolimits"));
        let sim = MjSim::from_xml_str(&adapted.xml).unwrap();
        assert_eq!(
            sim.model().actuator_ctrlrange(0).unwrap(),
            Some((-1.0, 1.0))
        );
    }

    #[test]
    fn mujocos_refusal_names_the_construct() {
        let err = MjSim::from_xml_str(&arm(r#"inertia="shell""#, "")).unwrap_err();
        let message = match &err {
            Error::NewerMjcf { source, .. } => source.to_string(),
            other => panic!("{other:?}"),
        };
        let found = newer_construct(&message).unwrap();
        assert_eq!((found.element, found.attribute), ("mesh", "inertia"));
        assert_eq!(
            newer_construct("XML Error: Schema violation: unrecognized attribute: 'foo'"),
            None
        );
    }
}
