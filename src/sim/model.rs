//! `MjModel`: a compiled MuJoCo model, immutable and shareable.

use std::ffi::{c_char, c_int, CStr, CString};
use std::os::unix::ffi::OsStrExt;
use std::path::Path;
use std::ptr::{self, NonNull};
use std::sync::atomic::{AtomicU64, Ordering};

use mujoco_sys as sys;
use nalgebra::Vector3;

use super::arena::DeclaredArena;
use super::guard;
use crate::error::{ElementKind, Error, Result};
use crate::mjcf::{Doc, Refusal, READ_INCLUDED};

/// The size of `mj_loadXML`'s error buffer (MuJoCo's messages are shorter).
const LOAD_ERROR_LEN: usize = 1000;

/// A compiled MuJoCo model (`mjModel`), the counterpart of robosuite's
/// `sim.model` / MuJoCo Python's `MjModel`.
///
/// Immutable once loaded, so it is `Send + Sync` and several [`MjSim`]s can
/// share one through an `Arc`.
///
/// [`MjSim`]: super::MjSim
pub struct MjModel {
    ptr: NonNull<sys::mjModel>,
    id: u64,
    digest: ModelDigest,
    load_warning: Option<String>,
}

/// What a compiled model is, by content: the SHA-256 of the model as
/// MuJoCo's binary model file (MJB, `mj_saveModel`) holds it: every size,
/// option and array of the compiled model (meshes, names and visual
/// settings included).
///
/// The same model file loaded twice, in one process or in two, has the
/// same digest (so does the same text loaded from a string, or the same
/// compiled model saved and loaded as MJB); any change to the compiled
/// model (a mass, a timestep, a mesh vertex, a name) gives another.
/// [`State`](super::State) snapshots carry it, so that a snapshot saved to
/// disk restores into the model it was taken from, loaded again, and is
/// refused by any other. Written (serde) as 64 hexadecimal digits.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct ModelDigest([u8; 32]);

impl ModelDigest {
    /// The SHA-256 of `bytes`: a model's digest when they are its MJB.
    pub(crate) fn sha256(bytes: &[u8]) -> ModelDigest {
        use sha2::Digest as _;
        ModelDigest(sha2::Sha256::digest(bytes).into())
    }

    /// The 32 bytes of the SHA-256.
    pub fn as_bytes(&self) -> &[u8; 32] {
        &self.0
    }

    /// The first 12 hexadecimal digits, enough to tell models apart in a
    /// message.
    pub fn short(&self) -> String {
        self.to_string()[..12].to_owned()
    }
}

impl std::fmt::Display for ModelDigest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.iter().try_for_each(|b| write!(f, "{b:02x}"))
    }
}

impl std::fmt::Debug for ModelDigest {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ModelDigest({self})")
    }
}

impl std::str::FromStr for ModelDigest {
    type Err = Error;
    /// 64 hexadecimal digits (either case).
    fn from_str(text: &str) -> Result<ModelDigest> {
        let bad = || Error::Snapshot {
            reason: format!("model digest {text:?} is not 64 hexadecimal digits (a SHA-256)"),
        };
        if text.len() != 64 || !text.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(bad());
        }
        let mut bytes = [0u8; 32];
        for (byte, pair) in bytes.iter_mut().zip(text.as_bytes().chunks(2)) {
            let pair = std::str::from_utf8(pair).map_err(|_| bad())?;
            *byte = u8::from_str_radix(pair, 16).map_err(|_| bad())?;
        }
        Ok(ModelDigest(bytes))
    }
}

impl serde::Serialize for ModelDigest {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> serde::Deserialize<'de> for ModelDigest {
    fn deserialize<D: serde::Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

// SAFETY: the model is owned by this struct alone and never written after
// mj_loadXML returns; MuJoCo only reads it through `const mjModel*`, which
// is safe from several threads at once.
unsafe impl Send for MjModel {}
// SAFETY: as above: shared access is read-only.
unsafe impl Sync for MjModel {}

impl Drop for MjModel {
    fn drop(&mut self) {
        // SAFETY: `ptr` came from mj_loadXML, is owned by this struct only and
        // is freed exactly once, here.
        unsafe { sys::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for MjModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MjModel")
            .field("id", &self.id)
            .field("nq", &self.nq())
            .field("nv", &self.nv())
            .field("nu", &self.nu())
            .finish()
    }
}

/// The joint types of MuJoCo (`mjtJoint`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// 7 qpos, 6 dofs.
    Free,
    /// 4 qpos (a quaternion), 3 dofs.
    Ball,
    /// 1 qpos, 1 dof, translation along the axis.
    Slide,
    /// 1 qpos, 1 dof, rotation about the axis.
    Hinge,
}

impl JointType {
    /// Number of position coordinates.
    pub fn nq(self) -> usize {
        match self {
            JointType::Free => 7,
            JointType::Ball => 4,
            JointType::Slide | JointType::Hinge => 1,
        }
    }

    /// Number of degrees of freedom.
    pub fn nv(self) -> usize {
        match self {
            JointType::Free => 6,
            JointType::Ball => 3,
            JointType::Slide | JointType::Hinge => 1,
        }
    }

    /// MJCF spelling: `free`, `ball`, `slide`, `hinge`.
    pub fn as_str(self) -> &'static str {
        match self {
            JointType::Free => "free",
            JointType::Ball => "ball",
            JointType::Slide => "slide",
            JointType::Hinge => "hinge",
        }
    }
}

/// MuJoCo's numerical integrators (`mjtIntegrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integrator {
    /// Semi-implicit Euler (the default).
    Euler,
    /// 4th-order Runge-Kutta.
    Rk4,
    /// Implicit in velocity.
    Implicit,
}

/// Indexes of a list of joints into the model and state arrays: robosuite's
/// `joint_indexes` dict (`"joints"`, `"qpos"`, `"qvel"`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JointIndexes {
    /// Joint ids, in the order asked for.
    pub joints: Vec<usize>,
    /// Addresses in `qpos` of those joints (all coordinates of each joint).
    pub qpos: Vec<usize>,
    /// Addresses in `qvel` (dofs) of those joints.
    pub qvel: Vec<usize>,
}

/// Slice over a model array of `len` elements.
///
/// # Safety
/// `ptr` must point to at least `len` initialised elements that live as long
/// as `'a` (or `len` must be 0).
pub(crate) unsafe fn raw_slice<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
    if len == 0 || ptr.is_null() {
        &[]
    } else {
        // SAFETY: the caller guarantees `len` valid elements at `ptr`.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
}

/// A model array as a slice, with the element count MuJoCo allocated it
/// with, e.g. `model_array!(self, jnt_type, njnt)`.
macro_rules! model_array {
    ($self:ident, $field:ident, $count:ident) => {
        model_array!($self, $field, $count, 1)
    };
    ($self:ident, $field:ident, $count:ident, $per:expr) => {{
        let m = $self.raw();
        let len = usize::try_from(m.$count).unwrap_or(0) * $per;
        // SAFETY: MuJoCo allocates `$field` with `$count * $per` elements
        // when it compiles the model; the model is immutable and outlives
        // the borrow of `self`.
        unsafe { raw_slice(m.$field, len) }
    }};
}

/// The SHA-256 of the model's MJB bytes (`mj_sizeModel`, `mj_saveModel`).
fn digest_of(ptr: NonNull<sys::mjModel>) -> Result<ModelDigest> {
    Ok(ModelDigest::sha256(&mjb_of(ptr)?))
}

/// The model as MuJoCo's binary model file (MJB) holds it (`mj_sizeModel`,
/// `mj_saveModel`).
fn mjb_of(ptr: NonNull<sys::mjModel>) -> Result<Vec<u8>> {
    let m = ptr.as_ptr().cast_const();
    // SAFETY: `m` is a valid compiled model; mj_sizeModel only reads its
    // sizes and raises no error.
    let size = unsafe { sys::mj_sizeModel(m) };
    let len = usize::try_from(size).map_err(|_| Error::Mujoco {
        call: "mj_sizeModel",
        message: format!("negative model size {size}"),
    })?;
    let mut bytes = vec![0u8; len];
    let buffer = bytes.as_mut_ptr().cast::<std::ffi::c_void>();
    // SAFETY: `buffer` holds `size` bytes, what mj_saveModel writes for
    // this model; the model is valid and only read.
    guard::run("mj_saveModel", |err, err_len| unsafe {
        guard::mjcg_save_model(m, buffer, size, err, err_len)
    })?;
    Ok(bytes)
}

fn next_model_id() -> u64 {
    static NEXT: AtomicU64 = AtomicU64::new(1);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// The version of the MuJoCo library loaded at run time (`mj_version()`,
/// e.g. 222 for 2.2.2).
pub fn mujoco_version() -> i32 {
    // SAFETY: mj_version takes no arguments and only returns a constant.
    unsafe { sys::mj_version() }
}

/// Fails when the run-time library is not the one the headers describe.
pub(crate) fn check_version() -> Result<()> {
    let header = sys::mjVERSION_HEADER as i32;
    let library = mujoco_version();
    if header == library {
        Ok(())
    } else {
        Err(Error::VersionMismatch { header, library })
    }
}

/// A virtual file system holding one in-memory file (how MuJoCo 2.2 loads a
/// model from a string). `mjVFS` is about 2 MB, so it lives on the heap.
struct Vfs(Box<sys::mjVFS>);

impl Vfs {
    fn with_file(name: &CStr, contents: &[u8]) -> Result<Vfs> {
        let mut vfs = Vfs::with_empty_file(name, contents.len(), "<string>")?;
        vfs.contents_mut().copy_from_slice(contents);
        Ok(vfs)
    }

    /// A VFS holding one file of `len` zero bytes named `name`, for the
    /// caller to fill ([`contents_mut`](Self::contents_mut)).
    fn with_empty_file(name: &CStr, len: usize, origin: &str) -> Result<Vfs> {
        let failed = |message: String| Error::Load {
            origin: origin.to_owned(),
            message,
        };
        let size = c_int::try_from(len)
            .map_err(|_| failed(format!("the model is too large ({len} bytes)")))?;
        let mut vfs = Box::<sys::mjVFS>::new_uninit();
        // SAFETY: mj_defaultVFS initialises every field of the struct it is
        // given; the allocation is valid and large enough.
        let mut vfs = unsafe {
            sys::mj_defaultVFS(vfs.as_mut_ptr());
            Vfs(vfs.assume_init())
        };
        // SAFETY: `vfs` is initialised and `name` is NUL-terminated.
        let status = unsafe { sys::mj_makeEmptyFileVFS(&mut *vfs.0, name.as_ptr(), size) };
        // SAFETY: as above.
        let index = unsafe { sys::mj_findFileVFS(&*vfs.0, name.as_ptr()) };
        let slot = usize::try_from(index).ok().filter(|_| status == 0);
        let Some(slot) = slot else {
            // A failed mj_makeEmptyFileVFS added no file: the VFS holds none.
            return Err(failed(format!(
                "could not create the in-memory file (status {status})"
            )));
        };
        if len > 0 {
            // SAFETY: mj_makeEmptyFileVFS allocated `len` bytes (not
            // initialised) at filedata[slot]; zeroing them makes them
            // valid `u8`s for `contents_mut`.
            unsafe { ptr::write_bytes(vfs.0.filedata[slot].cast::<u8>(), 0, len) };
        }
        Ok(vfs)
    }

    /// The bytes of the VFS's one file.
    fn contents_mut(&mut self) -> &mut [u8] {
        let len = usize::try_from(self.0.filesize[0]).unwrap_or(0);
        if len == 0 {
            return &mut [];
        }
        // SAFETY: the VFS holds one file (`with_empty_file`), of `len`
        // bytes at filedata[0], initialised there; `&mut self` makes the
        // borrow unique and the VFS outlives it.
        unsafe { std::slice::from_raw_parts_mut(self.0.filedata[0].cast::<u8>(), len) }
    }
}

/// A compiled model's MJB bytes held in the in-memory file MuJoCo's
/// loader reads (`mj_loadModel` through a VFS), so that a file can be
/// read straight into it, with no copy in between (the model cache's
/// entries are tens of MB).
pub(crate) struct MjbBuffer(Vfs);

impl MjbBuffer {
    const NAME: &'static CStr = c"mjcontrol-model.mjb";

    /// `len` zero bytes to fill; `origin` names the model in errors.
    pub(crate) fn new(len: usize, origin: &str) -> Result<MjbBuffer> {
        Ok(MjbBuffer(Vfs::with_empty_file(Self::NAME, len, origin)?))
    }

    /// The bytes, to fill and to check.
    pub(crate) fn bytes_mut(&mut self) -> &mut [u8] {
        self.0.contents_mut()
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: the VFS was initialised by mj_defaultVFS; mj_deleteVFS
        // frees the file buffers it allocated, once.
        unsafe { sys::mj_deleteVFS(&mut *self.0) }
    }
}

/// Fails unless every file MuJoCo will open for the model (the model
/// file, its includes, meshes, skins, height fields and textures, found as
/// MuJoCo finds them) is a regular file, where it exists: MuJoCo waits for
/// ever in `fopen` on a FIFO, and says "file not found" for a file it
/// cannot read. Missing files other than the model's own, and XML the
/// walker cannot read, are MuJoCo's to report; what MuJoCo itself refuses before it opens
/// anything (a repeated include, too deep a nesting) is refused here in
/// its words.
fn check_model_files(doc: std::result::Result<Doc, Refusal>, origin: &str) -> Result<()> {
    let doc = match doc {
        Ok(doc) => doc,
        Err(Refusal::Io(Error::Io { source, action, .. }))
            if source.kind() == std::io::ErrorKind::NotFound && action == READ_INCLUDED =>
        {
            return Ok(())
        }
        Err(Refusal::Io(e)) => return Err(e),
        Err(Refusal::Text { syntax: true, .. }) => return Ok(()),
        Err(Refusal::Text {
            file,
            line,
            element,
            reason,
            ..
        }) => {
            return Err(Error::Load {
                origin: origin.to_owned(),
                message: format!("{file}: line {line}: {element}: {reason}"),
            })
        }
    };
    for (_, _, path) in doc.asset_files() {
        match crate::files::open_regular(&path) {
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => {
                return Err(Error::Io {
                    action: "read the model's asset file",
                    path,
                    source,
                })
            }
        }
    }
    Ok(())
}

impl MjModel {
    /// Loads and compiles an MJCF file (`mj_loadXML`). Relative mesh and
    /// include paths resolve against the file's directory.
    ///
    /// A model that declares a larger arena than robosuite's scenes need
    /// to compile is compiled at a small one first, as
    /// [`from_xml_str`](Self::from_xml_str) says.
    pub fn from_xml_path(path: impl AsRef<Path>) -> Result<MjModel> {
        let path = path.as_ref();
        // MuJoCo says "file not found" for any file it cannot read, and
        // waits for ever on a FIFO, included ones too: find out first.
        let origin = path.display().to_string();
        let doc = Doc::read_file(path);
        let declared = doc
            .as_ref()
            .ok()
            .and_then(|doc| DeclaredArena::of(doc).ok());
        check_model_files(doc, &origin)?;
        if let Some(model) = declared.and_then(|d| Self::file_at_floor(path, d)) {
            return Ok(model);
        }
        let c_path = CString::new(path.as_os_str().as_bytes()).map_err(|_| Error::Load {
            origin: origin.clone(),
            message: "the path contains a NUL byte".to_owned(),
        })?;
        Self::load(&c_path, None, origin)
    }

    /// Compiles an MJCF model given as text, through MuJoCo's virtual file
    /// system. Relative file references resolve against the current
    /// directory.
    ///
    /// A model that declares a larger arena than [`FIT_FLOOR`] (robosuite's
    /// scenes: `njmax = nconmax = 5000`) is compiled with that floor and
    /// then given its own arena: MuJoCo 2.2.2's compiler makes data of
    /// the model's arena and fills it twice (291 MB, a third of the
    /// compile, on robosuite's Lift), and nothing else it compiles depends
    /// on the arena, so the model is the one compiling the text as it is
    /// gives, byte for byte (its MJB and [`digest`](Self::digest)). Where
    /// the small compile fails or warns (its test step ran out of room),
    /// the text is compiled as it is.
    ///
    /// [`FIT_FLOOR`]: super::arena::FIT_FLOOR
    pub fn from_xml_str(xml: &str) -> Result<MjModel> {
        let doc = Doc::read_str(xml);
        let declared = doc
            .as_ref()
            .ok()
            .and_then(|doc| DeclaredArena::of(doc).ok());
        check_model_files(doc, "<string>")?;
        if let Some(model) = declared.and_then(|d| Self::compile_at_floor(xml, None, d)) {
            return Ok(model);
        }
        Self::compile_str(xml, None)
    }

    /// `xml` compiled through a VFS; relative references resolve against
    /// `dir` (the current directory when `None`).
    fn compile_str(xml: &str, dir: Option<&Path>) -> Result<MjModel> {
        let name = match dir {
            // A name no include or asset has, in the file's directory
            // (MuJoCo resolves against the model file's directory, and
            // looks files up in the VFS by name first).
            Some(dir) => {
                let name = dir.join(".mjcontrol-model-at-floor.xml");
                CString::new(name.as_os_str().as_bytes()).map_err(|_| Error::Load {
                    origin: dir.display().to_string(),
                    message: "the path contains a NUL byte".to_owned(),
                })?
            }
            None => c"mjcontrol-model.xml".to_owned(),
        };
        let vfs = Vfs::with_file(&name, xml.as_bytes())?;
        Self::load(&name, Some(&vfs), "<string>".to_owned())
    }

    /// The model file at `path` compiled at the floor
    /// ([`compile_at_floor`](Self::compile_at_floor) of its text, from its
    /// directory); `None` for a file that is not UTF-8.
    fn file_at_floor(path: &Path, declared: DeclaredArena) -> Option<MjModel> {
        let mut text = String::new();
        std::io::Read::read_to_string(&mut crate::files::open_regular(path).ok()?, &mut text)
            .ok()?;
        let dir = path.parent().unwrap_or(Path::new(""));
        Self::compile_at_floor(&text, Some(dir), declared)
    }

    /// `xml` (relative references against `dir`, as
    /// [`compile_str`](Self::compile_str)) compiled with the arena at most
    /// [`FIT_FLOOR`](super::arena::FIT_FLOOR) (a last `<size>`, which
    /// overrides the text's) and then given the arena the text declares;
    /// `None` when that is not smaller, or the small compile fails or
    /// warns (see [`from_xml_str`](Self::from_xml_str)).
    fn compile_at_floor(xml: &str, dir: Option<&Path>, declared: DeclaredArena) -> Option<MjModel> {
        let floor = super::arena::FIT_FLOOR;
        let (njmax, nconmax) = declared.rows_and_contacts();
        let small = (
            njmax.min(floor.njmax as i64),
            nconmax.min(floor.nconmax as i64),
        );
        if small == (njmax, nconmax) {
            return None;
        }
        // Both are from 0 to the floor's.
        let (rows, contacts) = (small.0 as usize, small.1 as usize);
        let text = super::arena::with_last_size(xml, Some(rows), Some(contacts), None)?;
        let mut model = Self::compile_str(&text, dir).ok()?;
        if model.load_warning.is_some() {
            return None;
        }
        let m = model.raw();
        // MuJoCo 2.2.2's stack when the text gives none: its compiler's
        // "conservative heuristic" (mjCModel::Compile).
        let nstack = match declared.nstack.filter(|&n| n > 0) {
            Some(n) => n,
            None => {
                let rows = njmax + i64::from(m.neq) + i64::from(m.nv);
                let sizes = [
                    m.nq, m.nv, m.nu, m.na, m.nbody, m.njnt, m.ngeom, m.nsite, m.neq, m.ntendon,
                    m.nwrap,
                ];
                let elements: i64 = sizes.iter().map(|&n| i64::from(n)).sum();
                // Beyond MuJoCo's `int` (which set_arena refuses) the
                // compiler's own arithmetic overflows: compile as it is.
                let stack = rows.checked_mul(rows)?.checked_mul(5)?;
                stack.checked_add(elements.checked_mul(20)?)?.max(1000)
            }
        };
        let own = super::ArenaSize {
            njmax: usize::try_from(njmax).ok()?,
            nconmax: usize::try_from(nconmax).ok()?,
            nstack: usize::try_from(nstack).ok()?,
        };
        model.set_arena(own).ok()?;
        // Now the model of the text as it is: its digest too.
        model.digest = digest_of(model.ptr).ok()?;
        Some(model)
    }

    fn load(filename: &CStr, vfs: Option<&Vfs>, origin: String) -> Result<MjModel> {
        check_version()?;
        let mut error = [0 as c_char; LOAD_ERROR_LEN];
        let mut out: *mut sys::mjModel = ptr::null_mut();
        let vfs_ptr = vfs.map_or(ptr::null(), |v| &*v.0 as *const sys::mjVFS);
        let guarded = guard::run("mj_loadXML", |err, len| {
            // SAFETY: all pointers are valid for the call: a NUL-terminated
            // file name, a null or initialised VFS, an error buffer of the
            // size passed, an out-pointer and the guard's message buffer.
            unsafe {
                guard::mjcg_load_xml(
                    filename.as_ptr(),
                    vfs_ptr,
                    error.as_mut_ptr(),
                    LOAD_ERROR_LEN as c_int,
                    &mut out,
                    err,
                    len,
                )
            }
        });
        if let Err(e) = guarded {
            return Err(Error::Load {
                origin,
                message: e.to_string(),
            });
        }
        let text = guard::buffer_text(&error);
        match NonNull::new(out) {
            None if text.is_empty() => Err(Error::Load {
                origin,
                message: "MuJoCo returned no model".to_owned(),
            }),
            None => Err(with_adapt_hint(Error::Load {
                origin,
                message: text,
            })),
            Some(ptr) => {
                let digest = match digest_of(ptr) {
                    Ok(digest) => digest,
                    Err(e) => {
                        // SAFETY: `ptr` came from mj_loadXML and is owned
                        // here only; it is freed once, and not used after.
                        unsafe { sys::mj_deleteModel(ptr.as_ptr()) };
                        return Err(Error::Load {
                            origin,
                            message: e.to_string(),
                        });
                    }
                };
                Ok(MjModel {
                    ptr,
                    id: next_model_id(),
                    digest,
                    load_warning: (!text.is_empty()).then_some(text),
                })
            }
        }
    }

    /// The model as MJB bytes (`mj_saveModel`), with the model's own
    /// arena.
    pub(crate) fn to_mjb(&self) -> Result<Vec<u8>> {
        mjb_of(self.ptr)
    }

    /// Loads a model from MJB bytes (`mj_loadModel`, through a virtual
    /// file system) whose SHA-256 is `digest` (the caller checked it):
    /// the model they were saved from, without compiling anything.
    pub(crate) fn from_mjb(mjb: MjbBuffer, digest: ModelDigest, origin: &str) -> Result<MjModel> {
        check_version()?;
        let name = MjbBuffer::NAME;
        let vfs = mjb.0;
        let mut out: *mut sys::mjModel = ptr::null_mut();
        let guarded = guard::run("mj_loadModel", |err, len| {
            // SAFETY: a NUL-terminated name, an initialised VFS holding
            // it, an out-pointer and the guard's buffer.
            unsafe { guard::mjcg_load_model(name.as_ptr(), &*vfs.0, &mut out, err, len) }
        });
        let failed = |message: String| Error::Load {
            origin: origin.to_owned(),
            message,
        };
        guarded.map_err(|e| failed(e.to_string()))?;
        let ptr = NonNull::new(out)
            .ok_or_else(|| failed("MuJoCo could not read the binary model".to_owned()))?;
        Ok(MjModel {
            ptr,
            id: next_model_id(),
            digest,
            load_warning: None,
        })
    }

    pub(crate) fn raw(&self) -> &sys::mjModel {
        // SAFETY: `ptr` is a valid model for the lifetime of `self`.
        unsafe { self.ptr.as_ref() }
    }

    pub(crate) fn as_ptr(&self) -> *const sys::mjModel {
        self.ptr.as_ptr()
    }

    /// A number unique to this loaded model in the process, so that a
    /// controller built for one model can refuse another.
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The model's content digest (computed once, when it was loaded): what
    /// a [`State`](super::State) snapshot is checked against.
    pub fn digest(&self) -> ModelDigest {
        self.digest
    }

    /// Fails with [`Error::SnapshotModel`] unless `digest` is this model's
    /// (a snapshot saved from `what` is of this model's content).
    pub(crate) fn check_digest(&self, digest: &ModelDigest, what: &str) -> Result<()> {
        if *digest == self.digest {
            Ok(())
        } else {
            Err(Error::SnapshotModel {
                what: what.to_owned(),
                snapshot: digest.short(),
                model: self.digest.short(),
            })
        }
    }

    /// Fails with [`Error::ModelMismatch`] unless this is the model with id
    /// `built_for` (what something was built for).
    pub fn check_id(&self, built_for: u64) -> Result<()> {
        if self.id == built_for {
            Ok(())
        } else {
            Err(Error::ModelMismatch {
                built_for,
                got: self.id,
            })
        }
    }

    /// The arena every sim made from this model gets (`njmax`, `nconmax`,
    /// `nstack`): the model's `<size>`, unless [`set_arena`](Self::set_arena)
    /// changed it.
    pub fn arena(&self) -> super::ArenaSize {
        let m = self.raw();
        super::ArenaSize {
            njmax: count(m.njmax),
            nconmax: count(m.nconmax),
            nstack: count(m.nstack),
        }
    }

    /// Sizes the arena of the sims made from now on (see
    /// [`arena`](super::arena)): the compiled model's `njmax`, `nconmax`
    /// and `nstack`, which `mj_makeData` reads. `&mut self`: no sim of this
    /// model exists (each holds the model), so none is made with one size
    /// and run with another. Nothing else changes: the physics is the
    /// same, bit for bit, while nothing is dropped, and the model keeps
    /// its [`digest`](Self::digest) (a snapshot restores across arenas)
    /// and its [`id`](Self::id).
    ///
    /// Errors: [`Error::Arena`] for a size of 0 or beyond MuJoCo's `int`;
    /// the model is then unchanged.
    pub fn set_arena(&mut self, size: super::ArenaSize) -> Result<()> {
        size.check()?;
        // SAFETY: `&mut self` is the only reference to the model (no sim
        // holds it, none is being made); these three sizes are read only
        // by mj_makeData, and `check` made them positive `int`s.
        let m = unsafe { self.ptr.as_mut() };
        m.njmax = size.njmax as c_int;
        m.nconmax = size.nconmax as c_int;
        m.nstack = size.nstack as c_int;
        Ok(())
    }

    /// A copy of this model (`mj_copyModel`) whose sims get the arena
    /// `size` ([`set_arena`](Self::set_arena)), for a model that sims
    /// already share. The copy has the same [`digest`](Self::digest) and
    /// a new [`id`](Self::id): controllers built for this model refuse it.
    pub fn with_arena(&self, size: super::ArenaSize) -> Result<MjModel> {
        size.check()?;
        let mut out: *mut sys::mjModel = ptr::null_mut();
        guard::run("mj_copyModel", |err, len| {
            // SAFETY: a valid model, only read; an out-pointer and the
            // guard's buffer.
            unsafe { guard::mjcg_copy_model(self.as_ptr(), &mut out, err, len) }
        })?;
        let ptr = NonNull::new(out).ok_or_else(|| Error::Mujoco {
            call: "mj_copyModel",
            message: "could not allocate the model".to_owned(),
        })?;
        let mut copy = MjModel {
            ptr,
            id: next_model_id(),
            digest: self.digest,
            load_warning: self.load_warning.clone(),
        };
        copy.set_arena(size)?;
        Ok(copy)
    }

    /// The warning MuJoCo's compiler reported while loading, if any.
    pub fn load_warning(&self) -> Option<&str> {
        self.load_warning.as_deref()
    }

    /// Number of position coordinates (`nq`).
    pub fn nq(&self) -> usize {
        count(self.raw().nq)
    }
    /// Number of degrees of freedom (`nv`).
    pub fn nv(&self) -> usize {
        count(self.raw().nv)
    }
    /// Number of actuators (`nu`).
    pub fn nu(&self) -> usize {
        count(self.raw().nu)
    }
    /// A name for every dof: its joint's name, with `[k]` for the k-th dof
    /// of a ball or free joint (`joint <id>` for an unnamed joint), as
    /// plots and tracking tables label `qvel_<dof>` columns.
    pub fn dof_names(&self) -> Result<Vec<String>> {
        let mut names = vec![String::new(); self.nv()];
        for j in 0..self.njnt() {
            let name = match self.joint_name(j)? {
                n if n.is_empty() => format!("joint {j}"),
                n => n,
            };
            let (addr, n) = (self.joint_dof_addr(j)?, self.joint_type(j)?.nv());
            for k in 0..n {
                if let Some(slot) = names.get_mut(addr + k) {
                    *slot = if n == 1 {
                        name.clone()
                    } else {
                        format!("{name}[{k}]")
                    };
                }
            }
        }
        Ok(names)
    }

    /// Number of tendons (`ntendon`).
    pub fn ntendon(&self) -> usize {
        count(self.raw().ntendon)
    }
    /// Number of non-zeros of the sparse inertia matrix `qM` (`nM`).
    pub(crate) fn nm(&self) -> usize {
        count(self.raw().nM)
    }
    /// Per dof, where its row of the sparse `qM` starts (`dof_Madr`) and
    /// its parent dof, -1 for none (`dof_parentid`).
    pub(crate) fn dof_tree(&self) -> (&[i32], &[i32]) {
        (
            model_array!(self, dof_Madr, nv),
            model_array!(self, dof_parentid, nv),
        )
    }
    /// Number of actuator activations (`na`).
    pub fn na(&self) -> usize {
        count(self.raw().na)
    }
    /// Number of joints (`njnt`).
    pub fn njnt(&self) -> usize {
        count(self.raw().njnt)
    }
    /// Number of bodies, the world body included (`nbody`).
    pub fn nbody(&self) -> usize {
        count(self.raw().nbody)
    }
    /// Number of sites (`nsite`).
    pub fn nsite(&self) -> usize {
        count(self.raw().nsite)
    }
    /// Number of keyframes (`nkey`).
    pub fn nkey(&self) -> usize {
        count(self.raw().nkey)
    }
    /// Number of cameras (`ncam`).
    pub fn ncam(&self) -> usize {
        count(self.raw().ncam)
    }
    /// Number of sensors (`nsensor`).
    pub fn nsensor(&self) -> usize {
        count(self.raw().nsensor)
    }
    /// Number of sensor values, all sensors together (`nsensordata`).
    pub fn nsensordata(&self) -> usize {
        count(self.raw().nsensordata)
    }
    /// Number of geoms (`ngeom`).
    pub fn ngeom(&self) -> usize {
        count(self.raw().ngeom)
    }
    /// Number of mocap bodies (`nmocap`).
    pub fn nmocap(&self) -> usize {
        count(self.raw().nmocap)
    }
    /// Number of user data values (`nuserdata`, `<size nuserdata>`).
    pub fn nuserdata(&self) -> usize {
        count(self.raw().nuserdata)
    }
    /// The physics timestep in seconds (`opt.timestep`).
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }
    /// The numerical integrator (`opt.integrator`).
    pub fn integrator(&self) -> Integrator {
        match self.raw().opt.integrator as u32 {
            sys::mjINT_RK4 => Integrator::Rk4,
            sys::mjINT_IMPLICIT => Integrator::Implicit,
            _ => Integrator::Euler,
        }
    }

    fn element_count(&self, kind: ElementKind) -> usize {
        match kind {
            ElementKind::Joint => self.njnt(),
            ElementKind::Actuator => self.nu(),
            ElementKind::Site => self.nsite(),
            ElementKind::Body => self.nbody(),
            ElementKind::Keyframe => self.nkey(),
            ElementKind::Camera => self.ncam(),
            ElementKind::Sensor => self.nsensor(),
            ElementKind::Geom => self.ngeom(),
        }
    }

    pub(crate) fn check_index(&self, kind: ElementKind, index: usize) -> Result<usize> {
        let count = self.element_count(kind);
        if index < count {
            Ok(index)
        } else {
            Err(Error::IndexOutOfRange { kind, index, count })
        }
    }

    /// The name of element `id` of `kind` (empty when it has none).
    pub fn name(&self, kind: ElementKind, id: usize) -> Result<String> {
        let id = self.check_index(kind, id)?;
        // SAFETY: the id is in range and the object type matches the kind;
        // mj_id2name returns null or a NUL-terminated name inside the
        // model's `names` buffer, which outlives this call.
        let name = unsafe { sys::mj_id2name(self.as_ptr(), obj_type(kind), id as c_int) };
        if name.is_null() {
            return Ok(String::new());
        }
        // SAFETY: non-null names from mj_id2name are NUL-terminated.
        Ok(unsafe { CStr::from_ptr(name) }
            .to_string_lossy()
            .into_owned())
    }

    /// The names of all elements of `kind` that have one, in id order.
    pub fn names(&self, kind: ElementKind) -> Vec<String> {
        (0..self.element_count(kind))
            .filter_map(|id| self.name(kind, id).ok())
            .filter(|n| !n.is_empty())
            .collect()
    }

    /// The id of the element of `kind` called `name` (`mj_name2id`); the
    /// error lists the names that do exist.
    pub fn id_of(&self, kind: ElementKind, name: &str) -> Result<usize> {
        let not_found = || Error::NotFound {
            kind,
            name: name.to_owned(),
            available: self.names(kind),
        };
        let c_name = CString::new(name).map_err(|_| not_found())?;
        // SAFETY: valid model and NUL-terminated name; mj_name2id only reads.
        let id = unsafe { sys::mj_name2id(self.as_ptr(), obj_type(kind), c_name.as_ptr()) };
        usize::try_from(id).map_err(|_| not_found())
    }

    /// Joint id by name (robosuite: `sim.model.joint_name2id`).
    pub fn joint_id(&self, name: &str) -> Result<usize> {
        self.id_of(ElementKind::Joint, name)
    }
    /// Actuator id by name (robosuite: `sim.model.actuator_name2id`).
    pub fn actuator_id(&self, name: &str) -> Result<usize> {
        self.id_of(ElementKind::Actuator, name)
    }
    /// Site id by name (robosuite: `sim.model.site_name2id`).
    pub fn site_id(&self, name: &str) -> Result<usize> {
        self.id_of(ElementKind::Site, name)
    }
    /// Body id by name (robosuite: `sim.model.body_name2id`).
    pub fn body_id(&self, name: &str) -> Result<usize> {
        self.id_of(ElementKind::Body, name)
    }
    /// Keyframe id by name.
    pub fn keyframe_id(&self, name: &str) -> Result<usize> {
        self.id_of(ElementKind::Keyframe, name)
    }
    /// Camera id by name (robosuite: `sim.model.camera_name2id`).
    pub fn camera_id(&self, name: &str) -> Result<usize> {
        self.id_of(ElementKind::Camera, name)
    }
    /// Sensor id by name (robosuite: `sim.model.sensor_name2id`).
    pub fn sensor_id(&self, name: &str) -> Result<usize> {
        self.id_of(ElementKind::Sensor, name)
    }
    /// Geom id by name (robosuite: `sim.model.geom_name2id`).
    pub fn geom_id(&self, name: &str) -> Result<usize> {
        self.id_of(ElementKind::Geom, name)
    }

    /// Joint name by id (robosuite: `sim.model.joint_id2name`).
    pub fn joint_name(&self, id: usize) -> Result<String> {
        self.name(ElementKind::Joint, id)
    }
    /// Actuator name by id (robosuite: `sim.model.actuator_id2name`).
    pub fn actuator_name(&self, id: usize) -> Result<String> {
        self.name(ElementKind::Actuator, id)
    }

    /// The type of joint `id` (`jnt_type`).
    pub fn joint_type(&self, id: usize) -> Result<JointType> {
        let id = self.check_index(ElementKind::Joint, id)?;
        Ok(match model_array!(self, jnt_type, njnt)[id] as u32 {
            sys::mjJNT_FREE => JointType::Free,
            sys::mjJNT_BALL => JointType::Ball,
            sys::mjJNT_SLIDE => JointType::Slide,
            _ => JointType::Hinge,
        })
    }

    /// The first `qpos` address of joint `id` (`jnt_qposadr`).
    pub fn joint_qpos_addr(&self, id: usize) -> Result<usize> {
        let id = self.check_index(ElementKind::Joint, id)?;
        Ok(count(model_array!(self, jnt_qposadr, njnt)[id]))
    }

    /// The first dof (`qvel`) address of joint `id` (`jnt_dofadr`).
    pub fn joint_dof_addr(&self, id: usize) -> Result<usize> {
        let id = self.check_index(ElementKind::Joint, id)?;
        Ok(count(model_array!(self, jnt_dofadr, njnt)[id]))
    }

    /// The axis of joint `id` in its body frame (`jnt_axis`).
    pub fn joint_axis(&self, id: usize) -> Result<Vector3<f64>> {
        let id = self.check_index(ElementKind::Joint, id)?;
        let a = &model_array!(self, jnt_axis, njnt, 3)[3 * id..3 * id + 3];
        Ok(Vector3::new(a[0], a[1], a[2]))
    }

    /// The body that geom `id` is attached to (`geom_bodyid`; 0 is the
    /// world body).
    pub fn geom_body(&self, id: usize) -> Result<usize> {
        let id = self.check_index(ElementKind::Geom, id)?;
        Ok(count(model_array!(self, geom_bodyid, ngeom)[id]))
    }

    /// The group of geom `id` (`geom_group`, `<geom group="...">`; robosuite
    /// puts collision geoms in 0 and visual ones in 1).
    pub fn geom_group(&self, id: usize) -> Result<i32> {
        let id = self.check_index(ElementKind::Geom, id)?;
        Ok(model_array!(self, geom_group, ngeom)[id])
    }

    /// Where sensor `id`'s values start in `sensordata` (`sensor_adr`) and
    /// how many there are (`sensor_dim`): 3 for a `framepos`, 1 for a
    /// `jointpos`.
    pub fn sensor_span(&self, id: usize) -> Result<std::ops::Range<usize>> {
        let id = self.check_index(ElementKind::Sensor, id)?;
        let adr = count(model_array!(self, sensor_adr, nsensor)[id]);
        let dim = count(model_array!(self, sensor_dim, nsensor)[id]);
        Ok(adr..adr + dim)
    }

    /// The mocap index of body `id` (`body_mocapid`: its row of
    /// `mocap_pos` and `mocap_quat`), `None` when it is not a mocap body.
    pub fn body_mocap(&self, id: usize) -> Result<Option<usize>> {
        let id = self.check_index(ElementKind::Body, id)?;
        Ok(usize::try_from(model_array!(self, body_mocapid, nbody)[id]).ok())
    }

    /// The position range of joint `id`, or `None` when it is not limited.
    pub fn joint_range(&self, id: usize) -> Result<Option<(f64, f64)>> {
        let id = self.check_index(ElementKind::Joint, id)?;
        if model_array!(self, jnt_limited, njnt)[id] == 0 {
            return Ok(None);
        }
        let r = &model_array!(self, jnt_range, njnt, 2)[2 * id..2 * id + 2];
        Ok(Some((r[0], r[1])))
    }

    /// The position range of joint `id` as the model stores it
    /// (`jnt_range`), limited or not: `(0, 0)` for a joint whose MJCF gives
    /// no range. robosuite's `IKSolver` clips its goals to it regardless.
    pub fn joint_range_stored(&self, id: usize) -> Result<(f64, f64)> {
        let id = self.check_index(ElementKind::Joint, id)?;
        let r = &model_array!(self, jnt_range, njnt, 2)[2 * id..2 * id + 2];
        Ok((r[0], r[1]))
    }

    /// Body `id`'s frame in its parent's as the model gives it
    /// (`body_pos`, `body_quat` as `w, x, y, z`): what robosuite reads as
    /// `model.body(name).pos` / `.quat`.
    pub fn body_local_frame(&self, id: usize) -> Result<(Vector3<f64>, [f64; 4])> {
        let id = self.check_index(ElementKind::Body, id)?;
        let p = &model_array!(self, body_pos, nbody, 3)[3 * id..3 * id + 3];
        let q = &model_array!(self, body_quat, nbody, 4)[4 * id..4 * id + 4];
        Ok((Vector3::new(p[0], p[1], p[2]), [q[0], q[1], q[2], q[3]]))
    }

    /// The control range of actuator `id`, or `None` when it is not
    /// ctrl-limited (robosuite reads `actuator_ctrlrange` regardless and gets
    /// `(0, 0)`).
    pub fn actuator_ctrlrange(&self, id: usize) -> Result<Option<(f64, f64)>> {
        let id = self.check_index(ElementKind::Actuator, id)?;
        if model_array!(self, actuator_ctrllimited, nu)[id] == 0 {
            return Ok(None);
        }
        let r = &model_array!(self, actuator_ctrlrange, nu, 2)[2 * id..2 * id + 2];
        Ok(Some((r[0], r[1])))
    }

    /// The joint that actuator `id` drives, when its transmission is a joint
    /// (`actuator_trntype` joint or joint-in-parent; `actuator_trnid[0]`).
    pub fn actuator_joint(&self, id: usize) -> Result<Option<usize>> {
        let id = self.check_index(ElementKind::Actuator, id)?;
        let trn = model_array!(self, actuator_trntype, nu)[id] as u32;
        if trn != sys::mjTRN_JOINT && trn != sys::mjTRN_JOINTINPARENT {
            return Ok(None);
        }
        Ok(usize::try_from(model_array!(self, actuator_trnid, nu, 2)[2 * id]).ok())
    }

    /// The tendon that actuator `id` pulls, when its transmission is a
    /// tendon (`actuator_trntype` tendon; `actuator_trnid[0]`).
    pub fn actuator_tendon(&self, id: usize) -> Result<Option<usize>> {
        let id = self.check_index(ElementKind::Actuator, id)?;
        let trn = model_array!(self, actuator_trntype, nu)[id] as u32;
        if trn != sys::mjTRN_TENDON {
            return Ok(None);
        }
        Ok(usize::try_from(model_array!(self, actuator_trnid, nu, 2)[2 * id]).ok())
    }

    /// What kind of MJCF actuator `id` is, from its gain and bias:
    /// `"motor"`, `"position"`, `"velocity"` or `"general"`.
    pub fn actuator_kind(&self, id: usize) -> Result<&'static str> {
        let id = self.check_index(ElementKind::Actuator, id)?;
        let dyn_type = model_array!(self, actuator_dyntype, nu)[id] as u32;
        let gain_type = model_array!(self, actuator_gaintype, nu)[id] as u32;
        let bias_type = model_array!(self, actuator_biastype, nu)[id] as u32;
        let gain =
            &model_array!(self, actuator_gainprm, nu, sys::mjNGAIN as usize)[10 * id..10 * id + 10];
        let bias =
            &model_array!(self, actuator_biasprm, nu, sys::mjNGAIN as usize)[10 * id..10 * id + 10];
        if dyn_type != sys::mjDYN_NONE || gain_type != sys::mjGAIN_FIXED {
            return Ok("general");
        }
        Ok(match bias_type {
            sys::mjBIAS_NONE if gain[0] == 1.0 => "motor",
            sys::mjBIAS_AFFINE if bias[0] == 0.0 && bias[1] == -gain[0] && bias[2] == 0.0 => {
                "position"
            }
            sys::mjBIAS_AFFINE if bias[0] == 0.0 && bias[1] == 0.0 && bias[2] == -gain[0] => {
                "velocity"
            }
            _ => "general",
        })
    }

    /// The first gear ratio of actuator `id` (`actuator_gear[0]`).
    pub fn actuator_gear(&self, id: usize) -> Result<f64> {
        let id = self.check_index(ElementKind::Actuator, id)?;
        Ok(model_array!(self, actuator_gear, nu, 6)[6 * id])
    }

    /// The actuators whose transmission drives joint `joint`, in id order.
    pub fn actuators_of_joint(&self, joint: usize) -> Result<Vec<usize>> {
        let joint = self.check_index(ElementKind::Joint, joint)?;
        let mut found = Vec::new();
        for a in 0..self.nu() {
            if self.actuator_joint(a)? == Some(joint) {
                found.push(a);
            }
        }
        Ok(found)
    }

    /// robosuite's `joint_indexes` for the named joints: ids, qpos addresses
    /// and dof addresses (every coordinate of multi-dof joints).
    pub fn joint_indexes<S: AsRef<str>>(&self, names: &[S]) -> Result<JointIndexes> {
        let mut out = JointIndexes {
            joints: Vec::with_capacity(names.len()),
            qpos: Vec::with_capacity(names.len()),
            qvel: Vec::with_capacity(names.len()),
        };
        for name in names {
            let id = self.joint_id(name.as_ref())?;
            let ty = self.joint_type(id)?;
            let qpos = self.joint_qpos_addr(id)?;
            let dof = self.joint_dof_addr(id)?;
            out.joints.push(id);
            out.qpos.extend(qpos..qpos + ty.nq());
            out.qvel.extend(dof..dof + ty.nv());
        }
        Ok(out)
    }
}

/// A load error for an attribute `mjcontrol adapt` rewrites, wrapped in
/// [`Error::NewerMjcf`] saying so (MuJoCo's error its source).
fn with_adapt_hint(error: Error) -> Error {
    let Error::Load { origin, message } = &error else {
        return error;
    };
    match crate::adapt::newer_construct(message) {
        None => error,
        Some(construct) => Error::NewerMjcf {
            origin: origin.clone(),
            construct,
            source: Box::new(error),
        },
    }
}

fn count(n: c_int) -> usize {
    usize::try_from(n).unwrap_or(0)
}

fn obj_type(kind: ElementKind) -> c_int {
    (match kind {
        ElementKind::Joint => sys::mjOBJ_JOINT,
        ElementKind::Actuator => sys::mjOBJ_ACTUATOR,
        ElementKind::Site => sys::mjOBJ_SITE,
        ElementKind::Body => sys::mjOBJ_BODY,
        ElementKind::Keyframe => sys::mjOBJ_KEY,
        ElementKind::Camera => sys::mjOBJ_CAMERA,
        ElementKind::Sensor => sys::mjOBJ_SENSOR,
        ElementKind::Geom => sys::mjOBJ_GEOM,
    }) as c_int
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A text declaring a large arena compiles at the floor and gets its
    /// own arena back: the model (MJB bytes, digest, arena) of the text
    /// compiled as it is, whatever its `<size>`s say (robosuite's 5000s;
    /// none, MuJoCo's defaults and stack heuristic; a stack given; a
    /// later `<size>` overriding an earlier one).
    #[test]
    fn a_large_arena_compiles_at_the_floor_into_the_same_model() {
        let scene = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/mobile_manipulator_gripper.xml"),
        )
        .unwrap();
        // The sizes as the first children of <mujoco>.
        let root = scene.find("<mujoco").unwrap();
        let open_end = scene[root..].find('>').unwrap() + root + 1;
        let inside = |sizes: &str| format!("{}{sizes}{}", &scene[..open_end], &scene[open_end..]);
        for (sizes, njmax) in [
            ("<size njmax=\"5000\" nconmax=\"5000\"/>", 5000),
            ("", 500),
            (
                "<size njmax=\"800\" nconmax=\"300\" nstack=\"3000000\"/>",
                800,
            ),
            (
                "<size njmax=\"100\" nconmax=\"5000\"/><size njmax=\"900\"/>",
                900,
            ),
        ] {
            let xml = inside(sizes);
            let plain = MjModel::compile_str(&xml, None).unwrap();
            let declared = DeclaredArena::of(&Doc::read_str(&xml).unwrap()).unwrap();
            let light = MjModel::compile_at_floor(&xml, None, declared)
                .unwrap_or_else(|| panic!("{sizes:?}: not compiled at the floor"));
            assert_eq!(light.arena(), plain.arena(), "{sizes:?}");
            assert_eq!(light.arena().njmax, njmax);
            assert_eq!(
                light.to_mjb().unwrap(),
                plain.to_mjb().unwrap(),
                "{sizes:?}"
            );
            assert_eq!(light.digest(), plain.digest(), "{sizes:?}");
            assert_eq!(
                MjModel::from_xml_str(&xml).unwrap().digest(),
                plain.digest()
            );
        }
        // At or below the floor: compiled as it is.
        let small = inside("<size njmax=\"150\" nconmax=\"40\"/>");
        let declared = DeclaredArena::of(&Doc::read_str(&small).unwrap()).unwrap();
        assert!(MjModel::compile_at_floor(&small, None, declared).is_none());
    }

    /// A model file (with includes and meshes, relative to its directory)
    /// declaring a large arena: the model of compiling the file itself.
    #[test]
    fn a_model_file_with_a_large_arena_compiles_at_the_floor_into_the_same_model() {
        let dir = crate::testing::scratch("model-at-floor");
        let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let scene = std::fs::read_to_string(assets.join("arm7_tabletop.xml")).unwrap();
        let included: Vec<String> = Doc::read_file(&assets.join("arm7_tabletop.xml"))
            .unwrap()
            .included
            .iter()
            .map(|i| i.name.clone())
            .collect();
        assert!(!included.is_empty(), "the scene includes a file");
        for name in &included {
            std::fs::copy(assets.join(name), dir.join(name)).unwrap();
        }
        // And a mesh, read from the directory too.
        let cube: String = (0..8)
            .map(|i| {
                let c = |bit: usize| if i >> bit & 1 == 1 { 0.03 } else { -0.03 };
                format!("v {} {} {}\n", c(0), c(1), c(2))
            })
            .chain(["f 1 2 3\nf 5 6 7\nf 1 5 2\nf 3 7 4\n".to_owned()])
            .collect();
        std::fs::write(dir.join("block.obj"), cube).unwrap();
        let end = scene.rfind("</mujoco>").unwrap();
        let sized = format!(
            "{}<size njmax=\"5000\" nconmax=\"5000\"/>\n\
             <asset><mesh name=\"block\" file=\"block.obj\"/></asset>\n\
             <worldbody><geom type=\"mesh\" mesh=\"block\" pos=\"0.5 0 1\"/></worldbody>\n{}",
            &scene[..end],
            &scene[end..]
        );
        let path = dir.join("scene.xml");
        std::fs::write(&path, &sized).unwrap();
        let light = MjModel::from_xml_path(&path).unwrap();
        let c_path = CString::new(path.as_os_str().as_bytes()).unwrap();
        let plain = MjModel::load(&c_path, None, String::new()).unwrap();
        assert_eq!(light.arena(), plain.arena());
        assert_eq!(light.arena().njmax, 5000);
        assert_eq!(light.raw().nmesh, 1);
        assert_eq!(light.to_mjb().unwrap(), plain.to_mjb().unwrap());
        assert_eq!(light.digest(), plain.digest());
        // It was compiled at the floor (the path the file takes).
        let declared = DeclaredArena::of(&Doc::read_file(&path).unwrap()).unwrap();
        assert!(MjModel::file_at_floor(&path, declared).is_some());
    }

    #[test]
    fn a_digest_reads_back_from_its_hex_and_refuses_other_text() {
        let digest = ModelDigest(std::array::from_fn(|i| i as u8 * 7));
        let text = digest.to_string();
        assert_eq!(text.len(), 64);
        assert_eq!(text.parse::<ModelDigest>().unwrap(), digest);
        assert_eq!(text.to_uppercase().parse::<ModelDigest>().unwrap(), digest);
        assert_eq!(digest.short(), text[..12]);
        for bad in [
            "",
            "00",
            &text[1..],
            &format!("{}g", &text[1..]),
            &format!("é{}", &text[2..]),
        ] {
            let err = bad.parse::<ModelDigest>().unwrap_err().to_string();
            assert!(err.contains("not 64 hexadecimal digits"), "{bad:?}: {err}");
        }
    }
}
