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
//! - MuJoCo 3's saved XML (`mj_saveLastXML`, robosuite's
//!   `env.sim.model.get_xml()`) carries more. Texture `colorspace` and light
//!   `type` are dropped (`type="directional"` becomes `directional="true"`):
//!   exact, the change saying **rendering only**. A texture's or mesh's
//!   `content_type` is dropped when the file's extension names the same
//!   format (2.2.2 goes by the extension), else an error. An actuator's
//!   `input` (MuJoCo 4's record of what the control is) is dropped for
//!   2.2.2's gain types, whose force is `gainprm`'s and `biasprm`'s alone.
//!   `<compiler assetdir>` becomes the `meshdir` and `texturedir` the model
//!   does not give (exact).
//! - A mesh geom outside `inertiagrouprange` in a body whose inertia comes
//!   from its geoms gets `mass="0"`: exact, it gives no mass in either
//!   version, and 2.2.2 then does not compute its mesh's volume, where it
//!   refuses a mesh with inconsistently oriented faces (SpotWithArm).
//! - A body with joints and no mass of its own, whose mass is in jointless
//!   bodies below its direct children (3.x looks through them, 2.2.2 does
//!   not: Tiago's base), gets `<compiler boundmass boundinertia>` of 1e-10:
//!   approximate, as every lighter body gets that much; the change names
//!   the body.
//! - A NaN in a number the adapter computes with is an error (2.2.2 reads
//!   it with a warning); `inf` is kept, an infinite bound being none in
//!   both versions.
//!
//! The files are read by the crate's MJCF walker, as MuJoCo 2.2.2 reads
//! them: `<include>`d files (resolved, as MuJoCo does, against the main
//! file's directory) are inlined, so the output is one file and nothing
//! is written beside it; a file included twice (also under another name)
//! is refused, as MuJoCo refuses it; more than 98 elements inside one
//! another in a file, or in the output once inlined, are refused with
//! MuJoCo's message. Depth costs no stack and time is about linear in the
//! model's size. UTF-8 (with or without a byte-order mark, which is kept)
//! and, when the XML declaration names it, ISO-8859-1 or windows-1252 are
//! read and written back byte for byte ([`Adapted::encoding`]). Relative
//! mesh and texture paths resolve against the output's directory, so write
//! it beside the input (the command line says so when it is not).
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
use quick_xml::Writer;

use crate::error::{Error, Result};
use crate::files::{create_partial, Existing};
pub use crate::mjcf::Encoding;
use crate::mjcf::{Doc, Elem, Node, Refusal, MAX_NESTING};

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
    /// Why it is exact, or what differs; `rendering only` when the change
    /// touches only how the model looks.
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
    /// The model for MuJoCo 2.2.2, included files inlined (the input's
    /// byte-order mark, if it had one, included).
    pub xml: String,
    /// The input's encoding, which [`write`](Self::write) writes `xml` in:
    /// a Latin-1 input comes back byte for byte.
    pub encoding: Encoding,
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

    /// The bytes [`write`](Self::write) writes: `xml` in the input's
    /// encoding.
    pub fn bytes(&self) -> Vec<u8> {
        match self.encoding {
            Encoding::Utf8 => self.xml.as_bytes().to_vec(),
            // Every character came from a Latin-1 byte or is ASCII: the
            // adapter checked (a char above U+00FF cannot be here).
            Encoding::Latin1 => self.xml.chars().map(|c| c as u8).collect(),
        }
    }

    /// Writes the model to `path` (as `path.partial`, then renamed),
    /// replacing only what `existing` allows.
    pub fn write(&self, path: &Path, existing: Existing) -> Result<()> {
        let (mut file, partial) = create_partial(path, existing)?;
        let written = std::io::Write::write_all(&mut file, &self.bytes())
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
    adapt(Doc::read_str(xml).map_err(refused)?)
}

/// Adapts the MJCF file at `path` and the files it includes.
pub fn adapt_file(path: &Path) -> Result<Adapted> {
    adapt(Doc::read_file(path).map_err(refused)?)
}

/// What the MJCF walker refuses, as the adapter's error.
fn refused(refusal: Refusal) -> Error {
    match refusal {
        Refusal::Io(e) => e,
        Refusal::Text {
            file,
            line,
            element,
            reason,
            ..
        } => Error::Adapt(Box::new(Unadaptable {
            file,
            line,
            element,
            reason,
        })),
    }
}

fn adapt(doc: Doc) -> Result<Adapted> {
    let order = doc.order();
    check_nesting(&doc, &order)?;
    let defaults = Defaults::new(&doc, &order);
    let cx = Context::new(&doc, &order, &defaults);
    let mut changes: Vec<Change> = doc
        .included
        .iter()
        .map(|inc| Change {
            file: doc.files[inc.file].clone(),
            line: inc.line,
            element: format!("<include file=\"{}\">", inc.name),
            action: format!("inlined {}", inc.path.display()),
            exact: true,
            why: "MuJoCo puts the included file's children in its place".to_owned(),
        })
        .collect();
    let mut edits: HashMap<usize, Edit> = HashMap::new();
    cx.mesh_inertia(&mut edits, &mut changes)?;
    cx.joint_force_range(&mut edits, &mut changes)?;
    cx.position_kv(&mut edits, &mut changes)?;
    cx.rendering_attributes(&mut edits, &mut changes)?;
    cx.actuator_input(&mut edits, &mut changes)?;
    cx.asset_dir(&mut edits, &mut changes);
    cx.uncounted_mesh_geoms(&mut edits, &mut changes)?;
    let mut added = Vec::new();
    cx.bound_mass(&mut edits, &mut added, &mut changes)?;
    cx.autolimits_on(&mut edits, &mut added, &mut changes)?;
    let insert = match added.is_empty() {
        true => None,
        false => Some((cx.root()?, added)),
    };
    let origin = &doc.files[0];
    changes.sort_by_key(|c| (&c.file != origin, c.file.clone(), c.line));
    let mut xml = if doc.bom {
        "\u{feff}".to_owned()
    } else {
        String::new()
    };
    xml.push_str(&write(&doc, &edits, insert.as_ref())?);
    if doc.encoding == Encoding::Latin1 {
        if let Some(c) = xml.chars().find(|&c| u32::from(c) > 0xff) {
            return Err(doc_error(
                &doc,
                0,
                1,
                "XML".into(),
                format!(
                    "the model is in a single-byte encoding (its XML declaration says so) and an \
                     included file holds {c:?}, which that encoding cannot hold"
                ),
            ));
        }
    }
    let included = doc.included.iter().map(|inc| inc.path.clone()).collect();
    let relative_paths = doc.asset_files().iter().any(|(i, attr, _)| {
        doc.elems[*i]
            .attr(attr)
            .is_some_and(|f| Path::new(f).is_relative())
    });
    Ok(Adapted {
        xml,
        encoding: doc.encoding,
        changes,
        included,
        relative_paths,
    })
}

/// The output is one file, which MuJoCo reads at most [`MAX_NESTING`]
/// elements deep: included files inlined must fit too.
fn check_nesting(doc: &Doc, order: &[usize]) -> Result<()> {
    let mut depth = vec![0usize; doc.elems.len()];
    for &i in order {
        let e = &doc.elems[i];
        if e.empty {
            continue;
        }
        depth[i] = 1 + e.parent.map_or(0, |p| depth[p]);
        if depth[i] > MAX_NESTING {
            return Err(doc_error(
                doc,
                e.file,
                e.line,
                format!("<{}>", e.name),
                format!(
                    "XML parse error 18: Element nesting is too deep once the included files are \
                     inlined (MuJoCo 2.2.2's parser reads at most {MAX_NESTING} elements inside \
                     one another in a file, and the adapted model is one file)"
                ),
            ));
        }
    }
    Ok(())
}

fn doc_error(doc: &Doc, file: usize, line: usize, element: String, reason: String) -> Error {
    Error::Adapt(Box::new(Unadaptable {
        file: doc.files[file].clone(),
        line,
        element,
        reason,
    }))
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

/// The document with `edits` applied and, if `insert` names an element,
/// a `<compiler>` with the attributes given as its first child. A stack of
/// open elements, not recursion: depth costs no stack.
fn write(
    doc: &Doc,
    edits: &HashMap<usize, Edit>,
    insert: Option<&(usize, Vec<(&'static str, String)>)>,
) -> Result<String> {
    let in_memory = |source| Error::Io {
        action: "write the adapted model to memory",
        path: PathBuf::from("<memory>"),
        source,
    };
    let mut w = Writer::new(Vec::new());
    // Each open element: its remaining children and the name to close.
    let mut open: Vec<(std::slice::Iter<'_, Node>, Option<&str>)> = vec![(doc.top.iter(), None)];
    while let Some((children, _)) = open.last_mut() {
        let Some(node) = children.next() else {
            if let Some((_, Some(name))) = open.pop() {
                w.write_event(Event::End(BytesEnd::new(name)))
                    .map_err(in_memory)?;
            }
            continue;
        };
        let i = match node {
            Node::Other(event) => {
                w.write_event(event.borrow()).map_err(in_memory)?;
                continue;
            }
            Node::Elem(i) => *i,
        };
        let e = &doc.elems[i];
        let (start, name) = match edits.get(&i) {
            None => (e.start.borrow(), e.name.as_str()),
            Some(edit) => (edited_start(e, edit), edit.rename.unwrap_or(&e.name)),
        };
        if e.empty {
            w.write_event(Event::Empty(start)).map_err(in_memory)?;
            continue;
        }
        w.write_event(Event::Start(start)).map_err(in_memory)?;
        if let Some((_, attrs)) = insert.filter(|(at, _)| *at == i) {
            let compiler = BytesStart::new("compiler")
                .with_attributes(attrs.iter().map(|(k, v)| (*k, v.as_str())));
            w.write_event(Event::Empty(compiler)).map_err(in_memory)?;
        }
        open.push((e.children.iter(), Some(name)));
    }
    String::from_utf8(w.into_inner()).map_err(|e| in_memory(std::io::Error::other(e)))
}

/// Element `e`'s start tag with `edit` applied; the attributes kept are as
/// written in the file (not escaped again).
fn edited_start<'a>(e: &'a Elem, edit: &Edit) -> BytesStart<'a> {
    let name = edit.rename.unwrap_or(&e.name);
    let mut start = BytesStart::new(name.to_owned());
    for attr in e.start.attributes().flatten() {
        let key = attr.key.0;
        let named = |k: &&str| *k == key;
        if edit.remove.iter().any(named) || edit.set.iter().any(|(k, _)| named(k)) {
            continue;
        }
        start.push_attribute(Attribute {
            key: QName(key),
            value: Cow::Owned(attr.value.into_owned()),
        });
    }
    for (key, value) in &edit.set {
        start.push_attribute((*key, value.as_str()));
    }
    start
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

/// The parsed model with what the rewrites ask of every element worked out
/// once, in one pass in document order (a parent before its children).
struct Context<'a> {
    doc: &'a Doc,
    order: &'a [usize],
    defaults: &'a Defaults,
    /// Per element: inside a `<default>`.
    in_default: Vec<bool>,
    /// Per element: inside an `<actuator>` section.
    in_actuator: Vec<bool>,
    /// Per element: the nearest `childclass` above it.
    childclass: Vec<Option<&'a str>>,
    /// Per element: the nearest `<body>` or `<worldbody>` above it.
    body: Vec<Option<usize>>,
    /// The `<compiler>` elements, in document order.
    compilers: Vec<usize>,
    /// The geoms (outside defaults) by the mesh they name.
    geoms_by_mesh: HashMap<&'a str, Vec<usize>>,
}

impl<'a> Context<'a> {
    fn new(doc: &'a Doc, order: &'a [usize], defaults: &'a Defaults) -> Context<'a> {
        let n = doc.elems.len();
        let mut cx = Context {
            doc,
            order,
            defaults,
            in_default: vec![false; n],
            in_actuator: vec![false; n],
            childclass: vec![None; n],
            body: vec![None; n],
            compilers: Vec::new(),
            geoms_by_mesh: HashMap::new(),
        };
        for &i in order {
            let e = &doc.elems[i];
            if e.name == "compiler" {
                cx.compilers.push(i);
            }
            let Some(p) = e.parent else { continue };
            let parent = &doc.elems[p];
            cx.in_default[i] = cx.in_default[p] || parent.name == "default";
            cx.in_actuator[i] = cx.in_actuator[p] || parent.name == "actuator";
            cx.childclass[i] = parent.attr("childclass").or(cx.childclass[p]);
            cx.body[i] = match parent.name.as_str() {
                "body" | "worldbody" => Some(p),
                _ => cx.body[p],
            };
        }
        let mut by_mesh: HashMap<&'a str, Vec<usize>> = HashMap::new();
        for g in cx.instances(&["geom"]) {
            if let Some(mesh) = cx.effective(g, &["geom"], "mesh") {
                by_mesh.entry(mesh).or_default().push(g);
            }
        }
        cx.geoms_by_mesh = by_mesh;
        cx
    }
}

impl<'a> Context<'a> {
    fn elem(&self, i: usize) -> &'a Elem {
        &self.doc.elems[i]
    }

    fn in_default(&self, i: usize) -> bool {
        self.in_default[i]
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
        doc_error(self.doc, e.file, e.line, self.label(i), reason)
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
    fn compiler(&self, attr: &str) -> Option<&'a str> {
        self.compilers
            .iter()
            .rev()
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
    fn effective(&self, i: usize, kinds: &[&str], attr: &str) -> Option<&'a str> {
        let e = self.elem(i);
        if let Some(v) = e.attr(attr) {
            return Some(v);
        }
        let class = e.attr("class").or(self.childclass[i]).unwrap_or("main");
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
    /// `count` numbers (any number of them, at least one, for 0) read as
    /// MuJoCo 2.2.2 reads them: decimal, or `inf`, `-inf` (no bound: the
    /// same in 2.2.2 and 3.x). NaN, which 2.2.2 takes with a warning and
    /// then computes nothing meaningful with, is refused, as is a number
    /// MuJoCo cannot read (`1e999`, `infinity`).
    fn numbers(&self, i: usize, attr: &str, value: &str, count: usize) -> Result<Vec<f64>> {
        let parsed: Option<Vec<f64>> = value.split_whitespace().map(mujoco_number).collect();
        match parsed {
            Some(v) if v.iter().any(|x| x.is_nan()) => Err(self.error(
                i,
                format!(
                    "{attr}=\"{value}\" holds a NaN: MuJoCo 2.2.2 loads it with a warning, and the \
                     adapter cannot say what 3.x did with it; give a number"
                ),
            )),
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

    /// The model's root, `<mujoco>`.
    fn root(&self) -> Result<usize> {
        let root = self.doc.top.iter().find_map(|n| match n {
            Node::Elem(i) => Some(*i),
            Node::Other(_) => None,
        });
        root.filter(|&r| self.elem(r).name == "mujoco")
            .ok_or_else(|| {
                doc_error(
                    self.doc,
                    0,
                    1,
                    "<mujoco>".into(),
                    "the model's root element must be <mujoco>".into(),
                )
            })
    }

    /// Sets `attr` on the model's first `<compiler>` or, when it has none,
    /// on one added as the root's first child (`added`). The change is
    /// reported on element `at`, else on the compiler.
    #[allow(clippy::too_many_arguments)]
    fn set_compiler(
        &self,
        attr: &'static str,
        value: String,
        exact: bool,
        why: String,
        at: Option<usize>,
        edits: &mut HashMap<usize, Edit>,
        added: &mut Vec<(&'static str, String)>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        let action = format!("set <compiler {attr}=\"{value}\">");
        let mut change = match self.compilers.first() {
            Some(&c) => {
                edits.entry(c).or_default().set(attr, value);
                self.change(c, action, exact, why)
            }
            None => {
                let mut change = self.change(self.root()?, action, exact, why);
                change.element = "<compiler> (added)".into();
                added.retain(|(k, _)| *k != attr);
                added.push((attr, value));
                change
            }
        };
        if let Some(i) = at {
            let e = self.elem(i);
            change.file = self.doc.files[e.file].clone();
            change.line = e.line;
            change.element = self.label(i);
        }
        changes.push(change);
        Ok(())
    }

    /// MuJoCo 3 infers `limited`, `ctrllimited`, ... from a range given
    /// (`autolimits`, on by default); 2.2.2 has the same option, off by
    /// default.
    fn autolimits_on(
        &self,
        edits: &mut HashMap<usize, Edit>,
        added: &mut Vec<(&'static str, String)>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        self.root()?;
        if self.compiler("autolimits").is_some() || !self.infers_limits() {
            return Ok(());
        }
        let why =
            "MuJoCo 3's default (a range given means limited); 2.2.2's default is false".to_owned();
        self.set_compiler(
            "autolimits",
            "true".into(),
            true,
            why,
            None,
            edits,
            added,
            changes,
        )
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
        let geoms = self.geoms_by_mesh.get(name.as_str());
        for &g in geoms.into_iter().flatten() {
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
            let body = self.body[g];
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
            .filter(|&a| self.in_actuator[a])
            .collect();
        let mut by_joint: HashMap<&str, Vec<usize>> = HashMap::new();
        for &a in &actuators {
            let joint = self.effective(a, ACTUATORS, "joint");
            let in_parent = self.effective(a, ACTUATORS, "jointinparent");
            for name in joint
                .into_iter()
                .chain(in_parent.filter(|p| Some(*p) != joint))
            {
                by_joint.entry(name).or_default().push(a);
            }
        }
        let elsewhere = actuators.iter().copied().find(|&a| {
            ["tendon", "site", "body", "cranksite"]
                .iter()
                .any(|t| self.effective(a, ACTUATORS, t).is_some())
        });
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
            let driving = name
                .and_then(|n| by_joint.get(n))
                .map_or(&[][..], Vec::as_slice);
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
            let a = match driving {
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

    /// Attributes of MuJoCo 3.x that change only how the model looks
    /// (texture `colorspace` and `content_type`, light `type`), and mesh
    /// `content_type`, which says what the file's extension says.
    fn rendering_attributes(
        &self,
        edits: &mut HashMap<usize, Edit>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        const RENDERING: &str = "rendering only";
        for &i in self.order {
            let e = self.elem(i);
            match e.name.as_str() {
                "texture" => {
                    if let Some(space) = e.attr("colorspace") {
                        let why = match space {
                            "auto" | "linear" => format!(
                                "{RENDERING}: MuJoCo 2.2.2 uses a texture's colours as they are, \
                                 what 3.x does for \"linear\" (and \"auto\" on a file that names \
                                 no colour space)"
                            ),
                            "sRGB" => format!(
                                "{RENDERING}: MuJoCo 2.2.2 uses a texture's colours as they are; \
                                 3.x decodes an sRGB texture first, so it looks a little different"
                            ),
                            other => {
                                return Err(self.error(
                                    i,
                                    format!("colorspace=\"{other}\" is none of auto, linear, sRGB"),
                                ))
                            }
                        };
                        edits.entry(i).or_default().remove.push("colorspace");
                        changes.push(self.change(
                            i,
                            format!("removed colorspace=\"{space}\""),
                            true,
                            why,
                        ));
                    }
                    self.content_type(i, &[("image/png", "png")], true, edits, changes)?;
                }
                "mesh" => self.content_type(
                    i,
                    &[
                        ("model/stl", "stl"),
                        ("model/obj", "obj"),
                        ("model/vnd.mujoco.msh", "msh"),
                    ],
                    false,
                    edits,
                    changes,
                )?,
                "light" => {
                    let Some(kind) = e.attr("type") else {
                        continue;
                    };
                    let edit = edits.entry(i).or_default();
                    edit.remove.push("type");
                    let (action, why) = match kind {
                        "directional" => {
                            edit.set("directional", "true".into());
                            (
                                "type=\"directional\" became directional=\"true\"".to_owned(),
                                format!("{RENDERING}: MuJoCo 2.2.2's way of saying it"),
                            )
                        }
                        "spot" => {
                            edit.set("directional", "false".into());
                            (
                                "type=\"spot\" became directional=\"false\"".to_owned(),
                                format!("{RENDERING}: a spotlight is 2.2.2's light"),
                            )
                        }
                        "point" | "image" => (
                            format!("removed type=\"{kind}\""),
                            format!(
                                "{RENDERING}: MuJoCo 2.2.2 has no {kind} light; it is a spotlight \
                                 there, lit differently"
                            ),
                        ),
                        other => {
                            return Err(self.error(
                                i,
                                format!(
                                    "type=\"{other}\" is none of spot, directional, point, image"
                                ),
                            ))
                        }
                    };
                    changes.push(self.change(i, action, true, why));
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// A file's `content_type` (MuJoCo 3.x): dropped when the file's
    /// extension names the same format, which is how 2.2.2 chooses; else
    /// an error.
    fn content_type(
        &self,
        i: usize,
        types: &[(&str, &str)],
        rendering: bool,
        edits: &mut HashMap<usize, Edit>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        let e = self.elem(i);
        let Some(given) = e.attr("content_type") else {
            return Ok(());
        };
        let extension = e
            .attr("file")
            .and_then(|f| Path::new(f).extension())
            .map(|x| x.to_string_lossy().to_ascii_lowercase());
        let matches = types
            .iter()
            .any(|(t, x)| *t == given && extension.as_deref() == Some(*x));
        if !matches {
            let known: Vec<String> = types.iter().map(|(t, x)| format!("{t} (.{x})")).collect();
            return Err(self.error(
                i,
                format!(
                    "content_type=\"{given}\" (MuJoCo 3.x) and the file's extension ({}) do not \
                     agree: MuJoCo 2.2.2 reads a file by its extension; the types it reads here: {}",
                    extension.as_deref().unwrap_or("none"),
                    known.join(", ")
                ),
            ));
        }
        edits.entry(i).or_default().remove.push("content_type");
        let mut why =
            "MuJoCo 2.2.2 reads the file by its extension, which names the same format".to_owned();
        if rendering {
            why = format!("rendering only: {why}");
        }
        changes.push(self.change(i, format!("removed content_type=\"{given}\""), true, why));
        Ok(())
    }

    /// `<compiler assetdir>` (MuJoCo 3.x): `meshdir` and `texturedir`
    /// where the model gives neither.
    fn asset_dir(&self, edits: &mut HashMap<usize, Edit>, changes: &mut Vec<Change>) {
        for &c in &self.compilers {
            let Some(dir) = self.elem(c).attr("assetdir") else {
                continue;
            };
            let edit = edits.entry(c).or_default();
            edit.remove.push("assetdir");
            let mut set = Vec::new();
            for attr in ["meshdir", "texturedir"] {
                if self.compiler(attr).is_none() {
                    edit.set(attr, dir.to_owned());
                    set.push(format!("{attr}=\"{dir}\""));
                }
            }
            let action = match set.is_empty() {
                true => format!("removed assetdir=\"{dir}\""),
                false => format!("assetdir=\"{dir}\" became {}", set.join(" ")),
            };
            changes.push(self.change(
                c,
                action,
                true,
                "MuJoCo 3's assetdir is the meshdir and texturedir the model does not give".into(),
            ));
        }
    }

    /// Actuator `input` (MuJoCo 4's `actuator_ctrlspec`, which MuJoCo 3's
    /// saved XML writes as `input="pos"` on a position servo): a record of
    /// what the control means. For 2.2.2's gain types the force comes from
    /// `gainprm` and `biasprm` alone, so it is dropped.
    fn actuator_input(
        &self,
        edits: &mut HashMap<usize, Edit>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        for &i in self.order {
            let e = self.elem(i);
            let Some(input) = e.attr("input") else {
                continue;
            };
            if !ACTUATORS.contains(&e.name.as_str()) {
                continue;
            }
            let gain = match e.name.as_str() {
                "general" => self.effective(i, ACTUATORS, "gaintype").unwrap_or("fixed"),
                _ => "fixed",
            };
            if !["fixed", "affine", "muscle", "user"].contains(&gain) {
                return Err(self.error(
                    i,
                    format!(
                        "input=\"{input}\" with gaintype=\"{gain}\" (MuJoCo 4) has no MuJoCo \
                         2.2.2 equivalent"
                    ),
                ));
            }
            edits.entry(i).or_default().remove.push("input");
            changes.push(self.change(
                i,
                format!("removed input=\"{input}\""),
                true,
                format!(
                    "a label of what the control is (MuJoCo 4's actuator_ctrlspec); with \
                     gaintype \"{gain}\" the force is gainprm's and biasprm's alone, in 2.2.2 too"
                ),
            ));
        }
        Ok(())
    }

    /// Mesh geoms that give their body no mass (outside
    /// `inertiagrouprange`) in a body whose inertia MuJoCo takes from its
    /// geoms: 2.2.2 still computes each one's mesh volume, and with it
    /// checks the mesh, refusing one with inconsistently oriented faces
    /// (SpotWithArm's gripper) that 3.x never looks at. `mass="0"` skips
    /// that computation and changes no mass.
    fn uncounted_mesh_geoms(
        &self,
        edits: &mut HashMap<usize, Edit>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        let from_geom = self.compiler("inertiafromgeom").unwrap_or("auto");
        let groups = self.inertia_groups();
        for g in self.instances(&["geom"]) {
            let Some(body) = self.body[g].filter(|&b| self.elem(b).name == "body") else {
                continue;
            };
            if self.effective(g, &["geom"], "type") != Some("mesh")
                || (self.has_inertial(body) && from_geom != "true")
            {
                continue;
            }
            let group = self
                .effective(g, &["geom"], "group")
                .and_then(|v| v.trim().parse::<i64>().ok())
                .unwrap_or(0);
            let uncounted = from_geom == "false" || group < groups.0 || group > groups.1;
            let mass = self.effective(g, &["geom"], "mass").and_then(mujoco_number);
            let fluid = self
                .effective(g, &["geom"], "fluidshape")
                .is_some_and(|f| f != "none");
            if !uncounted || mass == Some(0.0) || fluid {
                continue;
            }
            edits.entry(g).or_default().set("mass", "0".into());
            let why = if from_geom == "false" {
                "inertiafromgeom=\"false\""
            } else {
                "its group is outside inertiagrouprange"
            };
            changes.push(self.change(
                g,
                "set mass=\"0\"".into(),
                true,
                format!(
                    "{why}, so it gives its body no mass in either version; with mass 0 MuJoCo \
                     2.2.2 skips computing its mesh's volume, where it checks the mesh (and \
                     refuses one whose faces are inconsistently oriented)"
                ),
            ));
        }
        Ok(())
    }

    /// `inertiagrouprange`: the geom groups that give bodies mass.
    fn inertia_groups(&self) -> (i64, i64) {
        self.compiler("inertiagrouprange")
            .and_then(|v| {
                let g: Vec<i64> = v
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                (g.len() == 2).then(|| (g[0], g[1]))
            })
            .unwrap_or((0, 5))
    }

    fn has_inertial(&self, body: usize) -> bool {
        self.elem(body)
            .children
            .iter()
            .any(|n| matches!(n, Node::Elem(c) if self.elem(*c).name == "inertial"))
    }

    /// Whether `body` may have mass of its own (`true` when in doubt): an
    /// `<inertial>` with mass, or a geom that counts.
    fn may_have_mass(&self, body: usize) -> bool {
        let from_geom = self.compiler("inertiafromgeom").unwrap_or("auto");
        let kids = || {
            self.elem(body).children.iter().filter_map(|n| match n {
                Node::Elem(c) => Some(*c),
                Node::Other(_) => None,
            })
        };
        if self.has_inertial(body) && from_geom != "true" {
            return kids().any(|c| {
                self.elem(c).name == "inertial"
                    && self
                        .elem(c)
                        .attr("mass")
                        .and_then(mujoco_number)
                        .is_none_or(|m| m > 0.0)
            });
        }
        if from_geom == "false" {
            return false;
        }
        let groups = self.inertia_groups();
        kids().any(|g| {
            if self.elem(g).name != "geom" {
                return false;
            }
            let number = |attr| self.effective(g, &["geom"], attr).map(mujoco_number);
            let group = number("group").flatten().unwrap_or(0.0);
            let counted = group >= groups.0 as f64 && group <= groups.1 as f64;
            let massless = match number("mass") {
                Some(mass) => mass == Some(0.0),
                None => number("density") == Some(Some(0.0)),
            };
            counted && !massless
        })
    }

    /// MuJoCo 2.2.2 refuses a body with joints and no mass unless a direct
    /// child without joints has mass; 3.x looks through all its jointless
    /// descendants (Tiago's `mobilebase0_support`, whose mass is two static
    /// bodies down). Such a body gets `<compiler boundmass boundinertia>`,
    /// the smallest mass and inertia 2.2.2 gives any body: approximate, as
    /// every lighter body in the model gets them too.
    fn bound_mass(
        &self,
        edits: &mut HashMap<usize, Edit>,
        added: &mut Vec<(&'static str, String)>,
        changes: &mut Vec<Change>,
    ) -> Result<()> {
        const BOUND: f64 = 1e-10;
        const BOUND_TEXT: &str = "1e-10";
        let mut bodies: HashMap<usize, Vec<usize>> = HashMap::new();
        for i in self.instances(&["body"]) {
            if let Some(p) = self.elem(i).parent {
                bodies.entry(p).or_default().push(i);
            }
        }
        let moves = |b: usize| {
            self.elem(b).children.iter().any(|n| {
                matches!(n, Node::Elem(c) if ["joint", "freejoint"].contains(&self.elem(*c).name.as_str()))
            })
        };
        let children = |b: usize| bodies.get(&b).map_or(&[][..], Vec::as_slice);
        let mut needing = Vec::new();
        for b in self.instances(&["body"]) {
            if !moves(b) || self.may_have_mass(b) {
                continue;
            }
            let static_kids = || children(b).iter().copied().filter(|&c| !moves(c));
            if static_kids().any(|c| self.may_have_mass(c)) {
                continue;
            }
            // 3.x: any jointless descendant through jointless bodies.
            let mut pending: Vec<usize> = static_kids().collect();
            let mut carrier = None;
            while let Some(c) = pending.pop() {
                if self.may_have_mass(c) {
                    carrier = Some(c);
                    break;
                }
                pending.extend(children(c).iter().copied().filter(|&d| !moves(d)));
            }
            if let Some(c) = carrier {
                needing.push((b, c));
            }
        }
        let Some(&(body, carrier)) = needing.first() else {
            return Ok(());
        };
        let mut set = Vec::new();
        for attr in ["boundmass", "boundinertia"] {
            let given = self.compiler(attr).and_then(mujoco_number).unwrap_or(0.0);
            if given < BOUND {
                set.push(attr);
            }
        }
        let mut names: Vec<String> = needing.iter().map(|&(b, _)| self.label(b)).collect();
        let more = names.len().saturating_sub(3);
        names.truncate(3);
        let mut who = names.join(", ");
        if more > 0 {
            who.push_str(&format!(" and {more} more"));
        }
        let why = format!(
            "{who} has joints and no mass of its own: MuJoCo 3.x takes the mass of jointless \
             bodies below it ({} here), 2.2.2 only of its direct children, and refuses it; with \
             the bound every body lighter than {BOUND_TEXT} kg, or with a principal inertia below \
             {BOUND_TEXT} kg m^2, gets that much, in 2.2.2 only",
            self.label(carrier)
        );
        for attr in set {
            self.set_compiler(
                attr,
                BOUND_TEXT.to_owned(),
                false,
                why.clone(),
                Some(body),
                edits,
                added,
                changes,
            )?;
        }
        Ok(())
    }
}

/// A number as MuJoCo 2.2.2 reads one: C++'s stream parse of a finite
/// number, else `inf`, `nan` with an optional `-`, in any case.
fn mujoco_number(token: &str) -> Option<f64> {
    let unsigned = token.strip_prefix('-').unwrap_or(token);
    let sign = if unsigned.len() < token.len() {
        -1.0
    } else {
        1.0
    };
    if unsigned.eq_ignore_ascii_case("inf") {
        return Some(sign * f64::INFINITY);
    }
    if unsigned.eq_ignore_ascii_case("nan") {
        return Some(f64::NAN);
    }
    let ok = token
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'-' | b'+' | b'.' | b'e' | b'E'));
    token.parse::<f64>().ok().filter(|x| ok && x.is_finite())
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
    known("texture", "colorspace", "3.3.3"),
    known("light", "type", "3.3.3"),
    known("mesh", "content_type", "2.3.7"),
    known("texture", "content_type", "3.x"),
    known("general", "input", "3.11"),
    known("compiler", "assetdir", "3.x"),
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

    /// `<body>`s nested `depth` deep in `<mujoco><worldbody>`.
    fn nested(depth: usize) -> String {
        format!(
            "<mujoco><worldbody>{}<geom size=\"0.1\"/>{}</worldbody></mujoco>",
            "<body>\n".repeat(depth),
            "</body>".repeat(depth)
        )
    }

    /// `f` on a thread with a 256 KiB stack: what depth may not need.
    fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
        std::thread::Builder::new()
            .stack_size(256 * 1024)
            .spawn(f)
            .unwrap()
            .join()
            .unwrap()
    }

    #[test]
    fn nesting_is_refused_where_mujoco_refuses_it_with_its_message() {
        // MuJoCo 2.2.2 reads 96 bodies inside <mujoco><worldbody>, not 97.
        for depth in [96, 97] {
            let loads = MjSim::from_xml_str(&nested(depth)).is_ok();
            let adapted = adapt_str(&nested(depth));
            assert_eq!(adapted.is_ok(), loads, "depth {depth}");
        }
        let mujoco = MjSim::from_xml_str(&nested(97)).unwrap_err().to_string();
        assert!(mujoco.contains("Element nesting is too deep"), "{mujoco}");
        // Before, 20,000 overflowed the stack (6,000 on a 2 MiB thread).
        let err = on_small_stack(|| adapt_str(&nested(20_000)).unwrap_err());
        match &err {
            Error::Adapt(what) => {
                // The 97th body, on line 97, as MuJoCo reports it.
                assert_eq!((what.line, what.element.as_str()), (97, "<body>"));
                assert!(
                    what.reason.contains("Element nesting is too deep"),
                    "{what}"
                );
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn includes_nest_as_deep_as_one_file_may() {
        // The output is one file, which MuJoCo reads only 98 elements deep:
        // 12 files of 8 bodies inside one another fit, 13 do not.
        let dir = std::env::temp_dir().join(format!("mjcontrol-adapt-deep-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files = |n: usize| {
            for k in 0..n {
                let inner = if k + 1 < n {
                    format!("<include file=\"d{}.xml\"/>", k + 1)
                } else {
                    "<geom size=\"0.1\" mass=\"1\"/>".to_owned()
                };
                let text = format!(
                    "<mujoco>{}{inner}{}</mujoco>",
                    "<body><joint/><geom size=\"0.1\"/>".repeat(8),
                    "</body>".repeat(8)
                );
                std::fs::write(dir.join(format!("d{k}.xml")), text).unwrap();
            }
            std::fs::write(
                dir.join("main.xml"),
                "<mujoco><worldbody><include file=\"d0.xml\"/></worldbody></mujoco>",
            )
            .unwrap();
            let main = dir.join("main.xml");
            on_small_stack(move || adapt_file(&main))
        };
        let adapted = files(12).unwrap();
        assert_eq!(adapted.included.len(), 12);
        let sim = MjSim::from_xml_str(&adapted.xml).unwrap();
        assert_eq!(sim.model().nv(), 12 * 8);
        let err = files(13).unwrap_err().to_string();
        assert!(
            err.contains("Element nesting is too deep") && err.contains("d12.xml"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_file_included_twice_is_refused_as_mujoco_refuses_it() {
        let dir =
            std::env::temp_dir().join(format!("mjcontrol-adapt-twice-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let part = "<mujoco><worldbody><geom size=\"0.1\"/></worldbody></mujoco>";
        std::fs::write(dir.join("part.xml"), part).unwrap();
        let reason = |main: &str| {
            std::fs::write(dir.join("main.xml"), main).unwrap();
            match adapt_file(&dir.join("main.xml")).unwrap_err() {
                Error::Adapt(what) => (what.line, what.reason),
                other => panic!("{other:?}"),
            }
        };
        // Before, this was inlined twice and labelled exact.
        let (line, why) = reason(
            "<mujoco>\n<include file=\"part.xml\"/>\n<include file=\"PART.xml\"/>\n</mujoco>",
        );
        assert_eq!(line, 3);
        let path = dir.join("PART.xml");
        let mujoco = format!("File '{}' already included", path.display());
        assert!(why.contains(&mujoco), "{why}");
        // The same file by another name, and the model including itself.
        let (_, why) =
            reason("<mujoco><include file=\"part.xml\"/><include file=\"./part.xml\"/></mujoco>");
        assert!(why.contains("already included under another name"), "{why}");
        let (_, why) = reason("<mujoco><include file=\"main.xml\"/></mujoco>");
        assert!(why.contains("already included"), "{why}");
        // An include bomb: ten files each including the next ten times.
        for k in 0..10 {
            let next = format!("<include file=\"b{}.xml\"/>", k + 1).repeat(10);
            let body = if k < 9 { next.as_str() } else { "<worldbody/>" };
            std::fs::write(
                dir.join(format!("b{k}.xml")),
                format!("<mujoco>{body}</mujoco>"),
            )
            .unwrap();
        }
        let started = std::time::Instant::now();
        let err = adapt_file(&dir.join("b0.xml")).unwrap_err();
        assert!(
            err.to_string().contains("b9.xml' already included"),
            "{err}"
        );
        assert!(started.elapsed().as_secs_f64() < 1.0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_latin1_file_and_a_bom_come_back_byte_for_byte() {
        let dir =
            std::env::temp_dir().join(format!("mjcontrol-adapt-latin1-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // "caf\xe9" in ISO-8859-1: not UTF-8, which MuJoCo reads as bytes.
        let mut latin1 =
            b"<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>\n<mujoco model=\"caf\xe9\">\n"
                .to_vec();
        latin1.extend_from_slice(
            b"<worldbody><body name=\"t\xeate\"><joint name=\"j\" range=\"-1 1\"/>\
              <geom size=\"0.1\"/></body></worldbody></mujoco>",
        );
        let path = dir.join("latin1.xml");
        std::fs::write(&path, &latin1).unwrap();
        assert!(
            crate::MjModel::from_xml_path(&path).is_err(),
            "2.2.2 needs autolimits here"
        );
        // Before, refused as not UTF-8.
        let adapted = adapt_file(&path).unwrap();
        assert_eq!(adapted.encoding, Encoding::Latin1);
        assert!(adapted.xml.contains("t\u{ea}te"));
        let out = dir.join("out.xml");
        adapted.write(&out, Existing::Refuse).unwrap();
        let written = std::fs::read(&out).unwrap();
        assert!(
            written.windows(3).any(|w| w == b"t\xeat"),
            "the byte stays: {written:?}"
        );
        assert!(
            written.starts_with(&latin1[..63]),
            "the declaration and root as read"
        );
        let model = crate::MjModel::from_xml_path(&out).unwrap();
        assert_eq!(model.nq(), 1);
        // Unchanged, with a BOM: byte for byte (before, the BOM was dropped).
        let bommed = "\u{feff}<mujoco><worldbody><geom size=\"0.1\"/></worldbody></mujoco>";
        let path = dir.join("bom.xml");
        std::fs::write(&path, bommed).unwrap();
        let adapted = adapt_file(&path).unwrap();
        assert!(adapted.changes.is_empty());
        assert_eq!(adapted.bytes(), bommed.as_bytes());
        // Unchanged Latin-1: the same bytes.
        let plain = b"<?xml version=\"1.0\" encoding=\"latin1\"?><mujoco model=\"\xe9\"/>";
        std::fs::write(&path, plain).unwrap();
        assert_eq!(adapt_file(&path).unwrap().bytes(), plain);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn nan_is_refused_and_infinite_bounds_are_kept() {
        // MuJoCo 2.2.2 reads inf and nan; an infinite range clamps nothing
        // in 2.2.2 and 3.x alike, a NaN one is no range at all.
        let inf = frc_model(
            r#"actuatorfrcrange="-inf inf""#,
            r#"<motor name="m" joint="j" ctrlrange="-100 100"/>"#,
        );
        let adapted = adapt_str(&inf).unwrap();
        assert!(
            adapted.xml.contains(r#"forcerange="-inf inf""#),
            "{}",
            adapted.xml
        );
        let mut sim = MjSim::from_xml_str(&adapted.xml).unwrap();
        sim.set_ctrl(&[90.0]).unwrap();
        sim.forward().unwrap();
        assert_eq!(sim.actuator_force(), &[90.0]);
        // Before, NaN passed through labelled exact.
        let nan = frc_model(
            r#"actuatorfrcrange="nan 1""#,
            r#"<motor name="m" joint="j" ctrlrange="-100 100"/>"#,
        );
        let err = adapt_str(&nan).unwrap_err().to_string();
        assert!(
            err.contains("NaN") && err.contains("actuatorfrcrange"),
            "{err}"
        );
        // What MuJoCo cannot read is refused too, not made infinite.
        let huge = frc_model(r#"actuatorfrcrange="-1e999 1""#, r#"<motor joint="j"/>"#);
        assert!(adapt_str(&huge)
            .unwrap_err()
            .to_string()
            .contains("is not 2 numbers"));
        assert_eq!(mujoco_number("-INF"), Some(f64::NEG_INFINITY));
        assert_eq!(mujoco_number("+inf"), None);
        assert_eq!(mujoco_number("1e-3"), Some(1e-3));
    }

    /// What MuJoCo 3's saved XML (`mj_saveLastXML`, robosuite's
    /// `env.sim.model.get_xml()`) carries that 2.2.2 lacks, in a model of
    /// our own: texture `colorspace` and `content_type`, light `type`, mesh
    /// `content_type`, actuator `input`, and SpotWithArm's visual mesh
    /// whose faces 2.2.2 finds inconsistently oriented.
    fn saved_xml(dir: &Path, newer: bool) -> String {
        let png = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/render.png");
        let attr = |a: &str| if newer { a.to_owned() } else { String::new() };
        format!(
            r#"<mujoco>
  <compiler angle="radian" inertiagrouprange="0 0" {}/>
  <asset>
    <texture type="skybox" {} builtin="gradient" rgb1="1 1 1" rgb2="0 0 0" width="8" height="48"/>
    <texture type="2d" name="floor" {} file="{png}"/>
    <material name="floor" texture="floor"/>
    <mesh name="flipped" {} file="flipped.obj"/>
  </asset>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" {}/>
    <light pos="1 0 3" dir="0 0 -1" {}/>
    <geom type="plane" size="2 2 0.1" material="floor"/>
    <body name="link" pos="0 0 1">
      <joint name="slide" type="slide" axis="1 0 0" range="-1 1"/>
      <geom name="look" type="mesh" mesh="flipped" group="1" contype="0" conaffinity="0"/>
      <geom name="body" size="0.05" mass="1"/>
    </body>
  </worldbody>
  <actuator>
    <general name="servo" joint="slide" {} gainprm="50" biasprm="0 -50" biastype="affine" ctrlrange="-1 1"/>
  </actuator>
</mujoco>"#,
            match newer {
                true => format!(r#"assetdir="{}""#, dir.display()),
                false => format!(r#"meshdir="{0}" texturedir="{0}""#, dir.display()),
            },
            attr(r#"colorspace="auto""#),
            attr(r#"colorspace="sRGB" content_type="image/png""#),
            attr(r#"content_type="model/obj""#),
            attr(r#"type="directional""#),
            attr(r#"type="spot""#),
            attr(r#"input="pos""#),
        )
    }

    #[test]
    fn mujoco3_saved_xml_loads_after_adapt() {
        let dir =
            std::env::temp_dir().join(format!("mjcontrol-adapt-saved-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        // A tetrahedron with one face turned: 3.x never checks a mesh that
        // gives no mass; 2.2.2 computes its volume and refuses it.
        std::fs::write(
            dir.join("flipped.obj"),
            "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 4 3\n",
        )
        .unwrap();
        let newer = saved_xml(&dir, true);
        let before = MjSim::from_xml_str(&newer).unwrap_err().to_string();
        assert!(
            before.contains("<compiler assetdir>, which MuJoCo 3.x"),
            "{before}"
        );
        let colorspace = "unrecognized attribute: 'colorspace'\nElement 'texture', line 4";
        assert_eq!(newer_construct(colorspace).map(|c| c.since), Some("3.3.3"));
        // Before, adapt said "0 changes, all exact" and MuJoCo refused it.
        let adapted = adapt_str(&newer).unwrap();
        assert!(adapted.is_exact(), "{:?}", adapted.changes);
        let said: Vec<String> = adapted.changes.iter().map(|c| c.to_string()).collect();
        let said = said.join("\n");
        for line in [
            "removed colorspace=\"auto\" (exact: rendering only",
            "removed colorspace=\"sRGB\" (exact: rendering only",
            "removed content_type=\"image/png\" (exact: rendering only",
            "mesh \"flipped\": removed content_type=\"model/obj\" (exact: MuJoCo 2.2.2 reads",
            "type=\"directional\" became directional=\"true\" (exact: rendering only",
            "type=\"spot\" became directional=\"false\" (exact: rendering only",
            "general \"servo\": removed input=\"pos\" (exact:",
            "geom \"look\": set mass=\"0\" (exact: its group is outside inertiagrouprange",
            "became meshdir=",
        ] {
            assert!(said.contains(line), "{line} missing from\n{said}");
        }
        // The physics of the model without the look, which gives no mass.
        let mut sim = MjSim::from_xml_str(&adapted.xml).unwrap();
        let mut reference = saved_xml(&dir, false).replace(
            r#"<geom name="look" type="mesh" mesh="flipped" group="1" contype="0" conaffinity="0"/>"#,
            "",
        );
        reference = reference.replace(r#"<mesh name="flipped"  file="flipped.obj"/>"#, "");
        same_physics(&adapted.xml, &reference);
        assert_eq!(sim.model().nu(), 1);
        sim.set_ctrl(&[0.5]).unwrap();
        sim.forward().unwrap();
        assert_eq!(sim.actuator_force(), &[25.0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Tiago's base: a body with joints and no mass, whose mass is two
    /// jointless bodies down (3.x accepts it, 2.2.2 only looks one down).
    fn massless_base(bound: &str) -> String {
        format!(
            r#"<mujoco>
  <compiler autolimits="true"/>
  <worldbody>
    <body name="support" pos="0 0 0.5">
      <joint name="forward" type="slide" axis="1 0 0"/>
      <joint name="yaw" axis="0 0 1"/>
      {bound}
      <body name="mount">
        {bound}
        <body name="base" pos="0 0 0.1">
          <inertial pos="0.01 0 0" mass="28" diaginertia="0.4 0.5 0.6"/>
          <geom size="0.1" group="1" contype="0" conaffinity="0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="forward" ctrlrange="-10 10"/></actuator>
</mujoco>"#
        )
    }

    #[test]
    fn a_massless_moving_body_gets_a_bound_mass_named_in_the_change() {
        let original = massless_base("");
        let refused = MjSim::from_xml_str(&original).unwrap_err().to_string();
        assert!(
            refused.contains("mass and inertia of moving bodies"),
            "{refused}"
        );
        let adapted = adapt_str(&original).unwrap();
        assert_eq!(adapted.changes.len(), 2, "{:?}", adapted.changes);
        for (change, attr) in adapted.changes.iter().zip(["boundmass", "boundinertia"]) {
            assert!(!change.exact, "{change}");
            assert_eq!(
                (change.element.as_str(), change.line),
                ("body \"support\"", 4)
            );
            assert!(
                change.action.contains(&format!("{attr}=\"1e-10\"")),
                "{change}"
            );
            assert!(change.why.contains("body \"base\""), "{change}");
        }
        // What the bound gives: each massless body 1e-10 kg, nothing else.
        let tiny = r#"<inertial pos="0 0 0" mass="1e-10" diaginertia="1e-10 1e-10 1e-10"/>"#;
        same_physics(&adapted.xml, &massless_base(tiny));
        // A body with mass of its own, or a massive direct child, needs none.
        let fine = massless_base("").replace(
            r#"<body name="mount">"#,
            r#"<body name="mount"><geom size="0.01"/>"#,
        );
        assert!(adapt_str(&fine).unwrap().changes.is_empty());
    }

    #[test]
    fn time_grows_about_linearly_with_the_model() {
        // 4,000 bodies, each with a mesh to adapt, a joint range and an
        // actuator: before, every element counted the lines from the top
        // and searched every geom and actuator (10,000 bodies: 5 minutes).
        let model = |n: usize| {
            let mut text = String::from("<mujoco>\n<worldbody>\n");
            for i in 0..n {
                text.push_str(&format!(
                    "<body name=\"b{i}\"><joint name=\"j{i}\" range=\"-1 1\" actuatorfrcrange=\"-1 1\"/>\
                     <geom type=\"mesh\" mesh=\"m{i}\"/></body>\n"
                ));
            }
            text.push_str("</worldbody>\n<asset>\n");
            for i in 0..n {
                text.push_str(&format!(
                    "<mesh name=\"m{i}\" inertia=\"shell\" vertex=\"0 0 0 1 0 0 0 1 0 0 0 1\"/>\n"
                ));
            }
            text.push_str("</asset>\n<actuator>\n");
            for i in 0..n {
                text.push_str(&format!("<motor joint=\"j{i}\" forcerange=\"-5 5\"/>\n"));
            }
            text + "</actuator>\n</mujoco>\n"
        };
        let timed = |n: usize| {
            let text = model(n);
            let started = std::time::Instant::now();
            let adapted = adapt_str(&text).unwrap();
            assert_eq!(adapted.changes.len(), 2 * n + 1);
            started.elapsed().as_secs_f64()
        };
        // The fastest of three runs each: another process on the machine
        // only ever slows a run down.
        let fastest = |n: usize| (0..3).map(|_| timed(n)).fold(f64::INFINITY, f64::min);
        let (small, large) = (fastest(1000), fastest(4000));
        assert!(large < 3.0, "4,000 bodies took {large} s");
        // Four times the model, at most about four times the time (and
        // some slack for a busy machine).
        assert!(large < 8.0 * small.max(0.01), "{small} s, then {large} s");
    }
}
