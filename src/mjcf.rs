//! MJCF files read as MuJoCo 2.2.2 reads them: one walker for the
//! adapter ([`crate::adapt`]) and for the check [`MjModel`] makes before
//! MuJoCo opens anything.
//!
//! - The text is UTF-8 (a byte-order mark is kept), or ISO-8859-1 or
//!   windows-1252 when its XML declaration says so (read byte for byte:
//!   MuJoCo's parser reads bytes, and so does the adapter's output).
//! - `<include file>`s are inlined where they stand, in document order,
//!   each resolved as MuJoCo does: the main file's directory and the name
//!   joined as text. MuJoCo refuses a file included twice (`File '...'
//!   already included`, names compared without case); so does the walker,
//!   and also a file it reaches again under another name, which MuJoCo
//!   would read again (how an include bomb hides: ten files each
//!   including the next ten times). Includes nest at most
//!   [`INCLUDE_DEPTH`] deep (the walker's own limit; with no repeats the
//!   whole model is then at most the sum of its distinct files).
//! - MuJoCo's XML parser (tinyxml2) refuses more than [`MAX_NESTING`]
//!   elements open at once in one file ("Element nesting is too deep");
//!   so does the walker, with that message. Nothing here recurses per
//!   element, so depth costs no stack.
//! - [`Doc::asset_files`] lists every file MuJoCo will open for the
//!   model's assets (meshes, skins, height fields under `<compiler
//!   meshdir>`, textures and their cube faces under `texturedir`), with
//!   the path MuJoCo builds for it.
//!
//! [`MjModel`]: crate::MjModel
#![forbid(unsafe_code)]

use std::collections::HashSet;
use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, XmlVersion};

use crate::error::Error;

/// What reading an included file is called in its error.
pub(crate) const READ_INCLUDED: &str = "read the model's included file";

/// How deep `<include>`s are followed (the walker's limit, not MuJoCo's).
pub(crate) const INCLUDE_DEPTH: usize = 16;

/// The most elements open at once in one file that MuJoCo 2.2.2's XML
/// parser reads (tinyxml2's depth limit of 100, less the document's own
/// level and the one that trips it; measured: 98 nested `<body>`s with
/// `<mujoco>` and `<worldbody>` around them fail, 96 load).
pub(crate) const MAX_NESTING: usize = 98;

/// The text encodings read: how the adapter writes its output too.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// UTF-8 (or ASCII).
    Utf8,
    /// A single-byte encoding (ISO-8859-1, windows-1252) read byte for
    /// byte, each byte one character, and written back the same way.
    Latin1,
}

/// A parsed element; its text and comments stay as read.
pub(crate) struct Elem {
    pub name: String,
    /// Attributes with their values unescaped, for reading.
    pub attrs: Vec<(String, String)>,
    /// The start tag as read, written back when nothing is edited.
    pub start: BytesStart<'static>,
    pub empty: bool,
    pub children: Vec<Node>,
    pub parent: Option<usize>,
    /// The file it is in: an index into [`Doc::files`].
    pub file: usize,
    /// Its 1-based line there.
    pub line: usize,
}

impl Elem {
    pub(crate) fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }
}

pub(crate) enum Node {
    Elem(usize),
    Other(Event<'static>),
}

/// An `<include>` the walker inlined.
pub(crate) struct Included {
    /// The file and line of the `<include>` element.
    pub file: usize,
    pub line: usize,
    /// Its `file` attribute, as written.
    pub name: String,
    /// The file read.
    pub path: PathBuf,
}

/// What the walker refuses, and where.
#[derive(Debug)]
pub(crate) enum Refusal {
    /// A file that cannot be read or is not a regular file.
    Io(Error),
    /// What MuJoCo (or the walker) refuses in the text.
    Text {
        file: String,
        line: usize,
        element: String,
        reason: String,
        /// Whether it is XML that quick-xml cannot read, which MuJoCo's
        /// own parser reports in its own words.
        syntax: bool,
    },
}

/// A model's elements, includes inlined.
pub(crate) struct Doc {
    pub elems: Vec<Elem>,
    /// The top-level nodes (the `<mujoco>` element and what surrounds it).
    pub top: Vec<Node>,
    /// The files read, for messages: the main one first.
    pub files: Vec<String>,
    pub included: Vec<Included>,
    /// The main file's encoding and whether it starts with a byte-order
    /// mark.
    pub encoding: Encoding,
    pub bom: bool,
    /// MuJoCo's `modelfiledir`: the main file's directory as written, with
    /// its trailing slash ("" for the current directory).
    dir: OsString,
    /// The include names as MuJoCo compares them (lower case), and the
    /// files read (canonical paths).
    seen_names: HashSet<Vec<u8>>,
    seen_files: HashSet<PathBuf>,
}

impl Doc {
    /// The model file at `path` and the files it includes.
    pub(crate) fn read_file(path: &Path) -> Result<Doc, Refusal> {
        let bytes = read_bytes(path, "read the model file")?;
        let raw = path.as_os_str().as_encoded_bytes();
        let dir = match raw.iter().rposition(|&b| b == b'/') {
            Some(at) => OsString::from_vec(raw[..=at].to_vec()),
            None => OsString::new(),
        };
        let mut doc = Doc::new(path.display().to_string(), dir);
        doc.seen_names.insert(raw.to_ascii_lowercase());
        if let Ok(canonical) = std::fs::canonicalize(path) {
            doc.seen_files.insert(canonical);
        }
        doc.read_main(&bytes)?;
        Ok(doc)
    }

    /// A model given as text; its includes and files resolve against the
    /// current directory.
    pub(crate) fn read_str(text: &str) -> Result<Doc, Refusal> {
        let mut doc = Doc::new("<string>".to_owned(), OsString::new());
        doc.read_main(text.as_bytes())?;
        Ok(doc)
    }

    fn new(origin: String, dir: OsString) -> Doc {
        Doc {
            elems: Vec::new(),
            top: Vec::new(),
            files: vec![origin],
            included: Vec::new(),
            encoding: Encoding::Utf8,
            bom: false,
            dir,
            seen_names: HashSet::new(),
            seen_files: HashSet::new(),
        }
    }

    fn read_main(&mut self, bytes: &[u8]) -> Result<(), Refusal> {
        let (text, encoding, bom) = decode(bytes)
            .map_err(|(line, reason)| self.refusal(0, line, "XML".to_owned(), reason, true))?;
        self.encoding = encoding;
        self.bom = bom;
        self.top = self.parse(&text, 0, None, 0)?;
        Ok(())
    }

    fn refusal(
        &self,
        file: usize,
        line: usize,
        element: String,
        reason: String,
        syntax: bool,
    ) -> Refusal {
        Refusal::Text {
            file: self.files[file].clone(),
            line,
            element,
            reason,
            syntax,
        }
    }

    /// The elements under the top nodes, in document order.
    pub(crate) fn order(&self) -> Vec<usize> {
        let mut order = Vec::new();
        let mut pending: Vec<std::slice::Iter<'_, Node>> = vec![self.top.iter()];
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

    /// Parses `text` (file number `file`) into nodes, `<include>`s
    /// inlined (`depth`: how many includes deep it is).
    fn parse(
        &mut self,
        text: &str,
        file: usize,
        parent: Option<usize>,
        depth: usize,
    ) -> Result<Vec<Node>, Refusal> {
        let mut reader = Reader::from_str(text);
        let mut open: Vec<usize> = Vec::new();
        let mut top = Vec::new();
        let mut lines = LineCounter::new(text);
        loop {
            let line = lines.at(reader.buffer_position());
            let event = match reader.read_event() {
                Ok(event) => event,
                Err(e) => {
                    let at = LineCounter::new(text).at(reader.error_position());
                    return Err(self.refusal(file, at, "XML".to_owned(), e.to_string(), true));
                }
            };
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
                    (self.include(at, depth)?, None)
                }
                Event::Start(start) => {
                    if open.len() >= MAX_NESTING {
                        return Err(self.refusal(
                            file,
                            line,
                            format!("<{}>", start.name().0),
                            format!(
                                "XML parse error 18: Element nesting is too deep (MuJoCo 2.2.2's \
                                 parser reads at most {MAX_NESTING} elements inside one another \
                                 in a file)"
                            ),
                            false,
                        ));
                    }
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
    ) -> Result<usize, Refusal> {
        let name = start.name().0.to_owned();
        let mut attrs = Vec::new();
        for attr in start.attributes() {
            let bad = |e: String| self.refusal(file, line, format!("<{name}>"), e, true);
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

    /// The children of the included file's root, in place of the
    /// `<include>` element `at`.
    fn include(&mut self, at: usize, depth: usize) -> Result<Vec<Node>, Refusal> {
        let (file, line) = (self.elems[at].file, self.elems[at].line);
        let bad = |doc: &Doc, reason: String| {
            doc.refusal(file, line, "<include>".to_owned(), reason, false)
        };
        if !self.elems[at].empty {
            return Err(bad(
                self,
                "an <include> has no content; write <include file=\"...\"/>".into(),
            ));
        }
        let Some(name) = self.elems[at].attr("file").map(str::to_owned) else {
            return Err(bad(self, "required attribute missing: 'file'".into()));
        };
        // MuJoCo: the main file's directory and the name, joined as text,
        // compared with the names included so far regardless of case.
        let mut joined = self.dir.clone().into_vec();
        joined.extend_from_slice(name.as_bytes());
        let path = PathBuf::from(OsString::from_vec(joined.clone()));
        if !self.seen_names.insert(joined.to_ascii_lowercase()) {
            return Err(bad(
                self,
                format!(
                    "File '{}' already included (MuJoCo 2.2.2 refuses a file included twice)",
                    path.display()
                ),
            ));
        }
        if depth >= INCLUDE_DEPTH {
            return Err(bad(
                self,
                format!("includes nest deeper than {INCLUDE_DEPTH} (mjcontrol's limit)"),
            ));
        }
        let bytes = read_bytes(&path, READ_INCLUDED)?;
        if let Ok(canonical) = std::fs::canonicalize(&path) {
            if !self.seen_files.insert(canonical) {
                return Err(bad(
                    self,
                    format!(
                        "{} is a file already included under another name (MuJoCo 2.2.2 \
                         would read it again; refused, as repeated includes can grow without \
                         bound)",
                        path.display()
                    ),
                ));
            }
        }
        self.files.push(path.display().to_string());
        let number = self.files.len() - 1;
        let (text, _, _) = decode(&bytes)
            .map_err(|(line, reason)| self.refusal(number, line, "XML".to_owned(), reason, true))?;
        self.included.push(Included {
            file,
            line,
            name: name.clone(),
            path,
        });
        let parent = self.elems[at].parent;
        let top = self.parse(&text, number, parent, depth + 1)?;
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
        Ok(children)
    }

    /// The files MuJoCo opens for the model's assets: each element, its
    /// attribute and the path MuJoCo builds (the directory from the last
    /// `<compiler>` that sets it).
    pub(crate) fn asset_files(&self) -> Vec<(usize, &'static str, PathBuf)> {
        const TEXTURE: [&str; 7] = [
            "file",
            "fileright",
            "fileleft",
            "fileup",
            "filedown",
            "filefront",
            "fileback",
        ];
        let order = self.order();
        let mut in_default = vec![false; self.elems.len()];
        let (mut meshdir, mut texturedir) = (None, None);
        for &i in &order {
            let e = &self.elems[i];
            in_default[i] = e
                .parent
                .is_some_and(|p| in_default[p] || self.elems[p].name == "default");
            if e.name == "compiler" {
                meshdir = e.attr("meshdir").or(meshdir);
                texturedir = e.attr("texturedir").or(texturedir);
            }
        }
        let mut found = Vec::new();
        for &i in &order {
            let e = &self.elems[i];
            let (attrs, dir): (&[&'static str], _) = match e.name.as_str() {
                "mesh" | "skin" | "hfield" => (&TEXTURE[..1], meshdir),
                "texture" => (&TEXTURE[..], texturedir),
                _ => continue,
            };
            if in_default[i] {
                continue;
            }
            for &attr in attrs {
                if let Some(name) = e.attr(attr).filter(|n| !n.is_empty()) {
                    found.push((i, attr, self.full_name(dir.unwrap_or(""), name)));
                }
            }
        }
        found
    }

    /// MuJoCo's `mjuu_makefullname`: an absolute file as it is; else under
    /// an absolute directory; else the model's directory, the directory
    /// (with a slash added) and the file.
    fn full_name(&self, dir: &str, file: &str) -> PathBuf {
        let absolute =
            |p: &str| p.starts_with(['/', '\\']) || p.contains(":/") || p.contains(":\\");
        if absolute(file) {
            return PathBuf::from(file);
        }
        let mut dir = dir.to_owned();
        if !dir.is_empty() && !dir.ends_with(['/', '\\']) {
            dir.push('/');
        }
        let mut joined = if absolute(&dir) {
            OsString::new()
        } else {
            self.dir.clone()
        };
        joined.push(dir);
        joined.push(file);
        PathBuf::from(joined)
    }
}

/// Counts lines up to a position that only moves forward, so a file's
/// lines are counted once.
struct LineCounter<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> LineCounter<'a> {
    fn new(text: &'a str) -> Self {
        LineCounter {
            text: text.as_bytes(),
            pos: 0,
            line: 1,
        }
    }

    fn at(&mut self, pos: u64) -> usize {
        let pos = usize::try_from(pos)
            .unwrap_or(usize::MAX)
            .min(self.text.len());
        if pos > self.pos {
            self.line += self.text[self.pos..pos]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            self.pos = pos;
        }
        self.line
    }
}

/// A regular file's bytes; a FIFO, device or directory is an error, and
/// opening it never blocks.
fn read_bytes(path: &Path, action: &'static str) -> Result<Vec<u8>, Refusal> {
    let io = |source| {
        Refusal::Io(Error::Io {
            action,
            path: path.to_owned(),
            source,
        })
    };
    let mut file = crate::files::open_regular(path).map_err(io)?;
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut file, &mut bytes).map_err(io)?;
    Ok(bytes)
}

/// The text of a file: UTF-8, its byte-order mark taken off (and said),
/// or a single-byte encoding its XML declaration names, a character a
/// byte. Else the line and why.
fn decode(bytes: &[u8]) -> Result<(String, Encoding, bool), (usize, String)> {
    let declared = declared_encoding(bytes).map(|e| e.to_ascii_lowercase());
    const SINGLE_BYTE: [&str; 7] = [
        "iso-8859-1",
        "iso8859-1",
        "iso_8859-1",
        "latin1",
        "latin-1",
        "windows-1252",
        "cp1252",
    ];
    match declared.as_deref() {
        Some(e) if SINGLE_BYTE.contains(&e) => {
            let text = bytes.iter().map(|&b| char::from(b)).collect();
            return Ok((text, Encoding::Latin1, false));
        }
        None | Some("utf-8" | "utf8" | "us-ascii" | "ascii") => {}
        Some(other) => {
            return Err((
                1,
                format!(
                    "encoding=\"{other}\" is not read (the encodings read: UTF-8, ISO-8859-1, \
                     windows-1252)"
                ),
            ))
        }
    }
    let (body, bom) = match bytes.strip_prefix(b"\xEF\xBB\xBF") {
        Some(rest) => (rest, true),
        None => (bytes, false),
    };
    match std::str::from_utf8(body) {
        Ok(text) => Ok((text.to_owned(), Encoding::Utf8, bom)),
        Err(e) => {
            let at = e.valid_up_to();
            let line = 1 + body[..at].iter().filter(|&&b| b == b'\n').count();
            Err((
                line,
                format!(
                    "byte {} is not UTF-8 and the XML declaration names no other encoding (give \
                     encoding=\"ISO-8859-1\" for a Latin-1 file)",
                    at + usize::from(bom) * 3
                ),
            ))
        }
    }
}

/// The `encoding` of an XML declaration at the start of `bytes`.
fn declared_encoding(bytes: &[u8]) -> Option<&str> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let decl = bytes.strip_prefix(b"<?xml")?;
    let end = decl.windows(2).position(|w| w == b"?>")?;
    let decl = std::str::from_utf8(&decl[..end]).ok()?;
    let rest = &decl[decl.find("encoding")? + "encoding".len()..];
    let rest = rest.trim_start().strip_prefix('=')?.trim_start();
    let quote = rest.chars().next().filter(|q| *q == '"' || *q == '\'')?;
    let rest = &rest[1..];
    rest.find(quote).map(|end| &rest[..end])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declared_encodings_are_found() {
        assert_eq!(
            declared_encoding(b"<?xml version=\"1.0\" encoding='ISO-8859-1'?><a/>"),
            Some("ISO-8859-1")
        );
        assert_eq!(declared_encoding(b"<?xml version=\"1.0\"?><a/>"), None);
        assert_eq!(declared_encoding(b"<a/>"), None);
        let (text, encoding, bom) =
            decode(b"<?xml version=\"1.0\" encoding=\"latin1\"?><a name=\"\xe9\"/>").unwrap();
        assert_eq!((encoding, bom), (Encoding::Latin1, false));
        assert!(text.contains("\u{e9}"));
        let (line, reason) = decode(b"<a>\n<b name=\"\xe9\"/></a>").unwrap_err();
        assert_eq!(line, 2);
        assert!(reason.contains("ISO-8859-1"), "{reason}");
        assert!(decode(b"<?xml version=\"1.0\" encoding=\"UTF-16\"?>").is_err());
        let (text, _, bom) = decode(b"\xEF\xBB\xBF<a/>").unwrap();
        assert_eq!((text.as_str(), bom), ("<a/>", true));
    }

    #[test]
    fn asset_paths_are_built_as_mujoco_builds_them() {
        let doc = Doc::new("m.xml".into(), OsString::from("models/"));
        assert_eq!(doc.full_name("", "a.stl"), Path::new("models/a.stl"));
        assert_eq!(
            doc.full_name("meshes", "a.stl"),
            Path::new("models/meshes/a.stl")
        );
        assert_eq!(doc.full_name("/abs", "a.stl"), Path::new("/abs/a.stl"));
        assert_eq!(doc.full_name("meshes/", "/x/a.stl"), Path::new("/x/a.stl"));
    }
}
