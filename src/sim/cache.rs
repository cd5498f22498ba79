//! The compiled-model cache: a model compiled once from its MJCF is saved
//! as MuJoCo's binary model (MJB, `mj_saveModel`) and loaded from there
//! (`mj_loadModel`) by later runs and other shards, skipping the XML
//! compile (about 1 s of mesh work on robosuite's scenes).
//!
//! - **Keyed by content.** An entry's name is the SHA-256 of the MuJoCo
//!   version (run time and headers), and of the path and SHA-256 of
//!   every file MuJoCo opens for the model: the model file, its includes,
//!   its meshes, skins, height fields and textures (found as MuJoCo finds
//!   them). Change any of them and the key changes: an entry is never
//!   stale. A file's SHA-256 is remembered for the process while its
//!   identity and times stay what they were (a demo file's models share
//!   their meshes); see `file_digest` for why that cannot go stale. A
//!   model the walker cannot list every file of (a missing asset, XML it
//!   cannot read) is compiled and not cached; so is one the compiler
//!   warned about (its warning would be lost).
//! - **Checked.** An entry holds the MJB bytes, their SHA-256 and a magic
//!   tag; one that does not check (truncated, corrupted) is compiled
//!   again and replaced. The model loaded has the compiled model's
//!   [`digest`](super::MjModel::digest) (the SHA-256 of its MJB), so
//!   snapshots restore across the two.
//! - **Safe with concurrent writers.** An entry is written to a temporary
//!   file in the cache directory and renamed into place: readers see a
//!   whole entry or none, and two writers of one key write the same
//!   bytes.
//! - **Bounded.** After each store the least recently used entries (by
//!   modification time, touched on every hit) are removed until the
//!   directory holds at most [`ModelCache::max_bytes`].
//! - **Never in the way.** Whatever goes wrong with the cache (a
//!   directory that cannot be made, a full disk) only means the model is
//!   compiled, as without it: [`CacheUse`] says what happened.
//!
//! The command line uses it by default, at `$MJCONTROL_MODEL_CACHE`, else
//! `$XDG_CACHE_HOME/mjcontrol/models`, else `~/.cache/mjcontrol/models`
//! (`MJCONTROL_MODEL_CACHE=off` turns it off); the library only when
//! asked ([`MjModel::from_xml_path_cached`](super::MjModel::from_xml_path_cached)).

use std::ffi::OsString;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::SystemTime;

use sha2::Digest as _;

use super::model::{mujoco_version, MjModel, MjbBuffer, ModelDigest};
use crate::error::Result;
use crate::mjcf::Doc;

/// The tag at the end of every entry (and the format's version).
const MAGIC: &[u8; 8] = b"mjcmjb01";

/// The environment variable naming the cache directory (`off` for none).
pub const CACHE_ENV: &str = "MJCONTROL_MODEL_CACHE";

/// The environment variable giving the cache's size limit in MiB.
pub const CACHE_MAX_ENV: &str = "MJCONTROL_MODEL_CACHE_MAX_MB";

/// The default size limit: 2 GiB (robosuite's PandaOmron Lift is a
/// 109 MB entry).
pub const DEFAULT_MAX_BYTES: u64 = 2 << 30;

/// A directory of compiled models; see the [module docs](self).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelCache {
    dir: PathBuf,
    max_bytes: u64,
}

/// What the cache did for one load.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CacheUse {
    /// Loaded from the entry, nothing compiled.
    Hit(PathBuf),
    /// Compiled, and stored as the entry.
    Stored(PathBuf),
    /// Compiled, not stored: why.
    Compiled(String),
}

impl ModelCache {
    /// A cache in `dir` (created when first stored to) holding at most
    /// `max_bytes` of entries.
    pub fn new(dir: impl Into<PathBuf>, max_bytes: u64) -> ModelCache {
        ModelCache {
            dir: dir.into(),
            max_bytes,
        }
    }

    /// The cache the environment names: [`CACHE_ENV`] (a directory, or
    /// `off`), else `$XDG_CACHE_HOME/mjcontrol/models`, else
    /// `$HOME/.cache/mjcontrol/models`; `None` when it is `off` or no
    /// directory is known. Its limit: [`CACHE_MAX_ENV`] MiB, else
    /// [`DEFAULT_MAX_BYTES`].
    pub fn from_env() -> Option<ModelCache> {
        let var = |name: &str| std::env::var_os(name).filter(|v| !v.is_empty());
        let dir = match var(CACHE_ENV) {
            Some(v) if v == "off" || v == "0" => return None,
            Some(v) => PathBuf::from(v),
            None => match (var("XDG_CACHE_HOME"), var("HOME")) {
                (Some(xdg), _) => Path::new(&xdg).join("mjcontrol/models"),
                (None, Some(home)) => Path::new(&home).join(".cache/mjcontrol/models"),
                (None, None) => return None,
            },
        };
        let max_bytes = var(CACHE_MAX_ENV)
            .and_then(|v| v.to_str()?.trim().parse::<u64>().ok())
            .map_or(DEFAULT_MAX_BYTES, |mb| mb.saturating_mul(1 << 20));
        Some(ModelCache::new(dir, max_bytes))
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The most the entries may take, in bytes.
    pub fn max_bytes(&self) -> u64 {
        self.max_bytes
    }

    /// The model at `path`, from its entry when there is one that checks,
    /// else compiled (`mj_loadXML`, as [`MjModel::from_xml_path`]) and
    /// stored. Errors are those of compiling: the cache itself never
    /// fails a load.
    pub fn load(&self, path: &Path) -> Result<(MjModel, CacheUse)> {
        let key = || cache_key(Source::Path(path));
        self.load_with(
            key,
            || MjModel::from_xml_path(path),
            &path.display().to_string(),
        )
    }

    /// [`load`](Self::load) of MJCF text ([`MjModel::from_xml_str`]): the
    /// key is of the text and every file it opens (robosuite's demo
    /// `model_file`s, say, each compiled once however often replayed).
    pub fn load_str(&self, xml: &str) -> Result<(MjModel, CacheUse)> {
        let key = || cache_key(Source::Text(xml));
        self.load_with(key, || MjModel::from_xml_str(xml), "<string>")
    }

    /// The model `key` names, from its entry, else from `compile` and
    /// stored; `origin` names it in errors.
    fn load_with(
        &self,
        key: impl Fn() -> Option<String>,
        compile: impl FnOnce() -> Result<MjModel>,
        origin: &str,
    ) -> Result<(MjModel, CacheUse)> {
        let Some(first_key) = key() else {
            let model = compile()?;
            let why = "not every file the model opens could be listed and read".to_owned();
            return Ok((model, CacheUse::Compiled(why)));
        };
        let entry = self.dir.join(format!("{first_key}.mjb"));
        if let Some(model) = read_entry(&entry, origin) {
            // Touched, for the least-recently-used order of the limit.
            if let Ok(file) = std::fs::File::options().append(true).open(&entry) {
                let _ = file.set_modified(SystemTime::now());
            }
            return Ok((model, CacheUse::Hit(entry)));
        }
        let model = compile()?;
        if model.load_warning().is_some() {
            let why = "the compiler warned (the warning is kept only when compiling)".to_owned();
            return Ok((model, CacheUse::Compiled(why)));
        }
        // A file changed while it compiled: the model is of neither key.
        if key().as_deref() != Some(first_key.as_str()) {
            let why = "a file of the model changed while it compiled".to_owned();
            return Ok((model, CacheUse::Compiled(why)));
        }
        let used = match self.store(&entry, &model) {
            Ok(()) => CacheUse::Stored(entry),
            Err(e) => CacheUse::Compiled(format!("cannot store it in {}: {e}", self.dir.display())),
        };
        Ok((model, used))
    }

    /// Writes the entry of `model` (a temporary file renamed into place),
    /// then trims the directory to the limit.
    fn store(&self, entry: &Path, model: &MjModel) -> std::io::Result<()> {
        let mjb = model.to_mjb().map_err(std::io::Error::other)?;
        if mjb.len() as u64 + 40 > self.max_bytes {
            return Err(std::io::Error::other(format!(
                "the model's {} bytes exceed the cache's limit of {} bytes",
                mjb.len(),
                self.max_bytes
            )));
        }
        std::fs::create_dir_all(&self.dir)?;
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let mut name = OsString::from(".");
        name.push(entry.file_name().unwrap_or_default());
        name.push(format!(
            ".{}.{}.tmp",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed)
        ));
        let temp = self.dir.join(name);
        let written = (|| {
            let mut file = std::fs::File::create_new(&temp)?;
            file.write_all(&mjb)?;
            file.write_all(model.digest().as_bytes())?;
            file.write_all(MAGIC)?;
            file.sync_all()?;
            std::fs::rename(&temp, entry)
        })();
        if written.is_err() {
            let _ = std::fs::remove_file(&temp);
        }
        written?;
        self.trim(entry);
        Ok(())
    }

    /// Removes the least recently used entries (not `keep`) until the
    /// entries take at most the limit.
    fn trim(&self, keep: &Path) {
        let Ok(dir) = std::fs::read_dir(&self.dir) else {
            return;
        };
        let mut entries: Vec<(SystemTime, u64, PathBuf)> = dir
            .flatten()
            .filter(|e| {
                Path::new(&e.file_name())
                    .extension()
                    .is_some_and(|x| x == "mjb")
            })
            .filter_map(|e| {
                let meta = e.metadata().ok()?;
                Some((meta.modified().ok()?, meta.len(), e.path()))
            })
            .collect();
        let mut total: u64 = entries.iter().map(|e| e.1).sum();
        entries.sort();
        for (_, len, path) in entries {
            if total <= self.max_bytes {
                break;
            }
            if path != keep && std::fs::remove_file(&path).is_ok() {
                total -= len;
            }
        }
    }
}

/// The model of the entry at `entry`, if it is there and checks. The
/// MJB bytes are read straight into the buffer MuJoCo loads them from.
fn read_entry(entry: &Path, origin: &str) -> Option<MjModel> {
    use std::io::Read as _;
    let mut file = crate::files::open_regular(entry).ok()?;
    let len = usize::try_from(file.metadata().ok()?.len()).ok()?;
    let body_len = len.checked_sub(40)?;
    let mut mjb = MjbBuffer::new(body_len, origin).ok()?;
    file.read_exact(mjb.bytes_mut()).ok()?;
    // Exactly 40 bytes more: a file that grew is not this entry.
    let mut trailer = Vec::with_capacity(41);
    file.take(41).read_to_end(&mut trailer).ok()?;
    if trailer.len() != 40 {
        return None;
    }
    let (stored, magic) = trailer.split_at(32);
    let digest = ModelDigest::sha256(mjb.bytes_mut());
    if magic != MAGIC || digest.as_bytes() != stored {
        return None;
    }
    // Through a virtual file: MuJoCo refuses a file with bytes after the
    // model's.
    MjModel::from_mjb(mjb, digest, origin).ok()
}

/// What a model is compiled from: a file, or MJCF text.
#[derive(Clone, Copy)]
pub(crate) enum Source<'a> {
    Path(&'a Path),
    Text(&'a str),
}

/// The entry's name for the model of `source`: the SHA-256 (hexadecimal)
/// of the MuJoCo version, of the text (given as text), and of the path
/// and bytes of every file MuJoCo opens for it; `None` when they cannot
/// all be listed and read.
pub(crate) fn cache_key(source: Source) -> Option<String> {
    let (doc, mut files) = match source {
        Source::Path(path) => (Doc::read_file(path).ok()?, vec![path.to_path_buf()]),
        Source::Text(xml) => (Doc::read_str(xml).ok()?, Vec::new()),
    };
    files.extend(doc.included.iter().map(|i| i.path.clone()));
    files.extend(doc.asset_files().into_iter().map(|(_, _, path)| path));
    let mut hash = sha2::Sha256::new();
    hash.update(b"mjcontrol model cache\0");
    hash.update(mujoco_version().to_le_bytes());
    hash.update((mujoco_sys::mjVERSION_HEADER as i64).to_le_bytes());
    hash.update((std::mem::size_of::<mujoco_sys::mjModel>() as u64).to_le_bytes());
    if let Source::Text(xml) = source {
        hash.update(b"text\0");
        hash.update((xml.len() as u64).to_le_bytes());
        hash.update(xml.as_bytes());
    }
    for file in files {
        let name = file.as_os_str().as_encoded_bytes();
        hash.update((name.len() as u64).to_le_bytes());
        hash.update(name);
        hash.update(file_digest(&file)?);
    }
    Some(hash.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// The SHA-256 of the file at `path` (a regular file: a FIFO would
/// block, as the compile checks), remembered for the process by the
/// file's identity and times: a model's meshes and textures are hashed
/// once however many models (a demo file's `model_file`s) use them.
///
/// A remembered digest is used only while the file's device, inode,
/// length, modification and change times are what they were, and only
/// for a file last changed at least [`SETTLED`] before it was read: a
/// write changes the change time (which no program sets) to the time of
/// the write, so a file written after it was read cannot look the same,
/// even on a file system with coarse timestamps (git's "racy" rule).
fn file_digest(path: &Path) -> Option<[u8; 32]> {
    use std::collections::HashMap;
    use std::io::Read as _;
    use std::sync::{Mutex, PoisonError};
    type Digests = HashMap<PathBuf, (Stamp, [u8; 32])>;
    static DIGESTS: Mutex<Option<Digests>> = Mutex::new(None);

    let mut file = crate::files::open_regular(path).ok()?;
    let before = Stamp::of(&file.metadata().ok()?);
    {
        let memo = DIGESTS.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((stamp, digest)) = memo.as_ref().and_then(|m| m.get(path)) {
            if *stamp == before {
                return Some(*digest);
            }
        }
    }
    let read_at = SystemTime::now();
    let mut hash = sha2::Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        match file.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => hash.update(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(_) => return None,
        }
    }
    let digest: [u8; 32] = hash.finalize().into();
    let after = Stamp::of(&file.metadata().ok()?);
    if after == before && before.settled_at(read_at) {
        let mut memo = DIGESTS.lock().unwrap_or_else(PoisonError::into_inner);
        memo.get_or_insert_with(HashMap::new)
            .insert(path.to_path_buf(), (before, digest));
    }
    Some(digest)
}

/// How long before it is read a file must have last changed for its
/// digest to be remembered ([`file_digest`]): more than the coarsest
/// timestamps (FAT's 2 s).
const SETTLED: std::time::Duration = std::time::Duration::from_secs(3);

/// What identifies a file's content without reading it, as long as it has
/// settled ([`file_digest`]): its device, inode, length, and its
/// modification and change times (seconds and nanoseconds since 1970).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Stamp {
    dev: u64,
    ino: u64,
    len: u64,
    modified: (i64, i64),
    changed: (i64, i64),
}

impl Stamp {
    fn of(meta: &std::fs::Metadata) -> Stamp {
        use std::os::unix::fs::MetadataExt as _;
        Stamp {
            dev: meta.dev(),
            ino: meta.ino(),
            len: meta.len(),
            modified: (meta.mtime(), meta.mtime_nsec()),
            changed: (meta.ctime(), meta.ctime_nsec()),
        }
    }

    /// Whether the file last changed at least [`SETTLED`] before `now`.
    fn settled_at(&self, now: SystemTime) -> bool {
        let Ok(now) = now.duration_since(SystemTime::UNIX_EPOCH) else {
            return false;
        };
        let now = i64::try_from(now.as_secs()).unwrap_or(i64::MAX);
        // Whole seconds, rounded against remembering: the change time's
        // fraction counts as a whole second.
        now.saturating_sub(self.changed.0).saturating_sub(1) >= SETTLED.as_secs() as i64
    }
}

impl MjModel {
    /// [`from_xml_path`](Self::from_xml_path) through `cache`: loaded
    /// from the compiled model stored there when its key matches (see
    /// [`cache`](super::cache)), else compiled and stored.
    pub fn from_xml_path_cached(path: impl AsRef<Path>, cache: &ModelCache) -> Result<MjModel> {
        Ok(cache.load(path.as_ref())?.0)
    }
}
