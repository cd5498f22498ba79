//! Headless offscreen frames with MuJoCo's own renderer (`mjv_*`, `mjr_*`),
//! as robosuite's offscreen `sim.render(width, height, camera_name)`.
//!
//! A [`Renderer`] owns an OpenGL context (EGL, no display needed; see
//! `scripts/setup.sh` for the packages), MuJoCo's scene and GPU context for
//! one model, and one [`Frame`] that each [`Renderer::render`] overwrites.
//! It draws the sim's current state: set `qpos` and call
//! [`MjSim::forward`] first when the state was not computed by a step.
//!
//! ```no_run
//! use mjcontrol::render::{Camera, Renderer};
//! use mjcontrol::MjSim;
//!
//! let mut sim = MjSim::from_xml_path(mjcontrol::asset("mobile_manipulator.xml"))?;
//! sim.reset_to_keyframe("home")?;
//! sim.forward()?;
//! let mut renderer = Renderer::new(sim.model(), 480, 360)?;
//! let frame = renderer.render(&sim, &Camera::default())?;
//! assert_eq!(frame.rgb().len(), 480 * 360 * 3);
//! # Ok::<(), mjcontrol::Error>(())
//! ```
//!
//! An OpenGL context belongs to the thread that made it current, so a
//! `Renderer` is neither `Send` nor `Sync`: make one on each thread that
//! renders.

mod egl;
pub mod files;

use std::ffi::c_int;
use std::marker::PhantomData;
use std::ptr::NonNull;
use std::sync::Arc;

use mujoco_sys as sys;

use crate::error::{short_number, Error, RenderOption, Result};
use crate::sim::{guard, MjModel, MjSim};
use egl::GlContext;

/// The largest frame side the renderer makes, in pixels (about 50 MB of
/// RGB at 4096 x 4096).
pub const MAX_SIDE: u32 = 4096;

/// Fails unless both sides are 1 to [`MAX_SIDE`] pixels.
pub(crate) fn check_frame_size(width: u32, height: u32) -> Result<()> {
    if (1..=MAX_SIDE).contains(&width) && (1..=MAX_SIDE).contains(&height) {
        Ok(())
    } else {
        Err(Error::FrameSize {
            width,
            height,
            reason: format!("width and height must each be 1 to {MAX_SIDE} pixels"),
        })
    }
}

/// The free camera's default azimuth, degrees: looking at the model from
/// its front right (robots face +x), a three-quarter view.
pub const DEFAULT_AZIMUTH: f64 = 150.0;
/// The free camera's default elevation, degrees (negative: from above).
pub const DEFAULT_ELEVATION: f64 = -20.0;
/// The free camera's default distance, in model extents (`stat.extent`).
pub const DEFAULT_DISTANCE: f64 = 1.2;

/// Where a frame is seen from.
#[derive(Debug, Clone, PartialEq)]
pub enum Camera {
    /// A camera of the model, by name (`<camera name="...">`; robosuite's
    /// `camera_name`).
    Model(String),
    /// A free camera aimed at a fixed point (MuJoCo's `mjCAMERA_FREE`):
    /// `lookat` in world coordinates, or the centre of the model's
    /// bounding sphere (`stat.center`) when `None`.
    Free {
        /// The point looked at.
        lookat: Option<[f64; 3]>,
        /// Where the camera is around it.
        orbit: Orbit,
    },
    /// A camera that follows a body, as MuJoCo's `mjCAMERA_TRACKING`: it
    /// looks at the centre of mass of the body and its children
    /// (`subtree_com`) from `orbit`, so a mobile base stays in view. It is
    /// on the body in every frame (MuJoCo's eases towards it).
    Tracking {
        /// The body followed, by name.
        body: String,
        /// Where the camera is around it.
        orbit: Orbit,
    },
}

impl Default for Camera {
    /// The free camera, framed on the model from the default orbit.
    fn default() -> Camera {
        Camera::Free {
            lookat: None,
            orbit: Orbit::default(),
        }
    }
}

/// Where a free or tracking camera sits around the point it looks at
/// (MuJoCo's `mjvCamera` distance, azimuth and elevation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// Metres from the point looked at; `None`: [`DEFAULT_DISTANCE`] times
    /// the model's size (`stat.extent`).
    pub distance: Option<f64>,
    /// Degrees about the vertical; 0 looks along +x, 90 along +y.
    pub azimuth: f64,
    /// Degrees above (positive) or below (negative) the horizontal.
    pub elevation: f64,
}

impl Default for Orbit {
    fn default() -> Orbit {
        Orbit {
            distance: None,
            azimuth: DEFAULT_AZIMUTH,
            elevation: DEFAULT_ELEVATION,
        }
    }
}

/// MuJoCo's number of geom and site groups (`mjNGROUP`): groups 0 to 5,
/// as in `<geom group="1">`.
pub const GROUP_COUNT: u32 = 6;

/// A set of MuJoCo's geom or site groups (0 to [`GROUP_COUNT`] - 1): the
/// ones a frame draws. Written (and parsed, as `--geom-groups` takes it)
/// as a comma-separated list such as `1,2`, or `none` or `all`.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Groups(u8);

impl Groups {
    /// No group.
    pub const NONE: Groups = Groups(0);
    /// All six groups.
    pub const ALL: Groups = Groups((1 << GROUP_COUNT) - 1);

    /// The set of `groups`.
    ///
    /// Errors: [`Error::RenderOption`] for a group over 5, naming the
    /// groups there are.
    pub fn of(groups: &[u32]) -> Result<Groups> {
        let mut set = Groups::NONE;
        for &g in groups {
            if g >= GROUP_COUNT {
                return Err(bad_group(&g.to_string()));
            }
            set.0 |= 1 << g;
        }
        Ok(set)
    }

    /// Whether `group` is in the set.
    pub fn contains(self, group: u32) -> bool {
        group < GROUP_COUNT && self.0 & (1 << group) != 0
    }

    /// The groups in the set, in increasing order.
    pub fn iter(self) -> impl Iterator<Item = u32> {
        (0..GROUP_COUNT).filter(move |&g| self.contains(g))
    }

    /// The set as MuJoCo's flags a bit a group (bit g: group g), as the C
    /// shim takes it.
    fn mask(self) -> c_int {
        c_int::from(self.0)
    }
}

fn bad_group(given: &str) -> Error {
    Error::RenderOption {
        option: RenderOption::Group(given.to_owned()),
        reason: format!(
            "MuJoCo's geom and site groups are 0 to {}: give a comma-separated list of them \
             (e.g. 1,2), all or none",
            GROUP_COUNT - 1
        ),
    }
}

/// `1,2`; `none` for the empty set.
impl std::fmt::Display for Groups {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if *self == Groups::NONE {
            return f.write_str("none");
        }
        let list: Vec<String> = self.iter().map(|g| g.to_string()).collect();
        f.write_str(&list.join(","))
    }
}

impl std::fmt::Debug for Groups {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Groups({self})")
    }
}

/// A comma-separated list of groups (`1,2`; spaces around each are
/// allowed, a group twice is once), `all` or `none`.
impl std::str::FromStr for Groups {
    type Err = Error;

    fn from_str(text: &str) -> Result<Groups> {
        match text.trim() {
            "all" => return Ok(Groups::ALL),
            "none" => return Ok(Groups::NONE),
            _ => {}
        }
        let mut groups = Vec::new();
        for item in text.split(',') {
            let item = item.trim();
            match item.parse::<u32>() {
                Ok(g) if g < GROUP_COUNT => groups.push(g),
                _ => return Err(bad_group(item)),
            }
        }
        Groups::of(&groups)
    }
}

/// Which geoms and sites a frame draws, by group (MuJoCo's `mjvOption`
/// `geomgroup` and `sitegroup`; robosuite: its offscreen render context's
/// `vopt`). MuJoCo itself never draws a geom or site whose colour has
/// alpha 0, whatever its group.
///
/// A renderer starts with [`Visibility::for_model`]: robosuite's view of a
/// model that follows robosuite's convention, MuJoCo's default otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Visibility {
    /// The geom groups drawn.
    pub geom_groups: Groups,
    /// The site groups drawn.
    pub site_groups: Groups,
}

impl Visibility {
    /// What robosuite's environments draw offscreen: geom groups 1 and 2
    /// (robosuite's visual geoms are group 1; its collision geoms, group
    /// 0, are hidden by its default `render_collision_mesh=False`; 2 is
    /// MuJoCo's default), and no site: robosuite hides every site of its
    /// robots, grippers and objects at each reset (`visualize` with all
    /// settings off negates their alpha) and its arenas' sites have
    /// alpha 0.
    pub const ROBOSUITE: Visibility = Visibility {
        geom_groups: Groups(0b110),
        site_groups: Groups::NONE,
    };

    /// What MuJoCo's own default option draws (`mjv_defaultOption`): geom
    /// and site groups 0 to 2.
    pub const MUJOCO_DEFAULT: Visibility = Visibility {
        geom_groups: Groups(0b111),
        site_groups: Groups(0b111),
    };

    /// [`ROBOSUITE`](Visibility::ROBOSUITE) for a model that follows
    /// robosuite's convention (some geom in its visual group, 1), else
    /// [`MUJOCO_DEFAULT`](Visibility::MUJOCO_DEFAULT): a model whose geoms
    /// are all in group 0, as MuJoCo's default puts them, draws them.
    pub fn for_model(model: &MjModel) -> Visibility {
        let robosuite =
            (0..model.ngeom()).any(|g| model.geom_group(g).is_ok_and(|group| group == 1));
        if robosuite {
            Visibility::ROBOSUITE
        } else {
            Visibility::MUJOCO_DEFAULT
        }
    }
}

/// One rendered image: RGB, 8 bits a channel, rows top-down (the first row
/// is the top of the picture), `width * 3` bytes a row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Frame {
    /// A frame of `width` x `height` pixels from `rgb` (rows top-down,
    /// `width * 3` bytes a row), e.g. a picture made elsewhere to write
    /// with [`files::GifWriter`] or [`files::Mp4Writer`].
    ///
    /// Errors: [`Error::FrameSize`] for a side of 0 or over [`MAX_SIDE`],
    /// or `rgb` of another length than `width * height * 3`.
    pub fn from_rgb(width: u32, height: u32, rgb: Vec<u8>) -> Result<Frame> {
        let size_error = |reason: String| Error::FrameSize {
            width,
            height,
            reason,
        };
        check_frame_size(width, height)?;
        // Both sides are at most MAX_SIDE: no overflow.
        let expected = 3 * width as usize * height as usize;
        if rgb.len() != expected {
            return Err(size_error(format!(
                "its RGB data must be {expected} bytes (3 a pixel), not {}",
                rgb.len()
            )));
        }
        Ok(Frame { width, height, rgb })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The pixels, `height` rows of `width` RGB triples, top row first.
    pub fn rgb(&self) -> &[u8] {
        &self.rgb
    }

    /// The pixel at column `x`, row `y` (from the top left), or `None`
    /// outside the frame.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let at = 3 * (y as usize * self.width as usize + x as usize);
        Some([self.rgb[at], self.rgb[at + 1], self.rgb[at + 2]])
    }

    /// Reverses the row order in place (OpenGL reads rows bottom-up).
    fn flip_rows(&mut self) {
        let row = 3 * self.width as usize;
        let mut rows = self.rgb.chunks_exact_mut(row);
        while let (Some(top), Some(bottom)) = (rows.next(), rows.next_back()) {
            top.swap_with_slice(bottom);
        }
    }
}

/// The C side's renderer (`mjcg_renderer` in `mujoco-sys/csrc/render.c`):
/// MuJoCo's scene, GPU context and visual options, never looked inside
/// from Rust; its functions are declared by the generated bindings.
type RawRenderer = sys::mjcg_renderer;

/// Renders one model's sims offscreen (robosuite: `sim.render` with an
/// offscreen `MjRenderContextOffscreen`).
///
/// Not `Send`: its OpenGL context is current on the thread that made it.
pub struct Renderer {
    model: Arc<MjModel>,
    // Freed in `drop` with `gl` current, before `gl` itself is dropped.
    raw: NonNull<RawRenderer>,
    gl: GlContext,
    frame: Frame,
    visibility: Visibility,
    warning: Option<String>,
    _one_thread: PhantomData<*const ()>,
}

impl Renderer {
    /// A renderer of `width` x `height` frames for `model`, drawing the
    /// geom and site groups of [`Visibility::for_model`] (robosuite's for
    /// a robosuite model; see [`set_visibility`](Renderer::set_visibility)).
    ///
    /// The model's `<visual><quality>` settings are used up to ceilings
    /// beyond which a frame shows nothing more and MuJoCo would allocate
    /// without bound: `numslices`, `numstacks` and `numquads` at most 512,
    /// `offsamples` at most 16, `shadowsize` at most 8192. The model itself
    /// is not changed.
    ///
    /// Errors: [`Error::FrameSize`] for a side of 0 or over [`MAX_SIDE`]
    /// (or over what OpenGL allows here), [`Error::RenderUnavailable`]
    /// when the machine has no EGL or OpenGL (the message names the Debian
    /// package), [`Error::Mujoco`] when MuJoCo's renderer refuses.
    pub fn new(model: &Arc<MjModel>, width: u32, height: u32) -> Result<Renderer> {
        let size_error = |reason: String| Error::FrameSize {
            width,
            height,
            reason,
        };
        check_frame_size(width, height)?;
        let gl = GlContext::new()?;
        let mut raw = std::ptr::null_mut();
        let (mut got_width, mut got_height) = (0, 0);
        // SAFETY: the model is valid and outlives the renderer (`self.model`
        // keeps it); `gl` is current on this thread, as mjr_makeContext
        // needs; the out-pointers are valid locals. On failure the C side
        // frees what it made and leaves `raw` null.
        guard::run("mjr_makeContext", |err, len| unsafe {
            sys::mjcg_renderer_new(
                model.as_ptr(),
                width as c_int,
                height as c_int,
                &mut raw,
                &mut got_width,
                &mut got_height,
                err,
                len,
            )
        })?;
        let raw = NonNull::new(raw).ok_or_else(|| Error::RenderUnavailable {
            reason: "MuJoCo made no renderer".into(),
        })?;
        let mut renderer = Renderer {
            model: Arc::clone(model),
            raw,
            gl,
            frame: Frame {
                width,
                height,
                rgb: vec![0; 3 * width as usize * height as usize],
            },
            visibility: Visibility::MUJOCO_DEFAULT,
            warning: None,
            _one_thread: PhantomData,
        };
        renderer.set_visibility(Visibility::for_model(model));
        if (got_width, got_height) != (width as c_int, height as c_int) {
            // Dropping `renderer` frees what was made.
            return Err(size_error(format!(
                "OpenGL here makes offscreen buffers of at most {got_width}x{got_height}"
            )));
        }
        Ok(renderer)
    }

    /// The model this renderer draws.
    pub fn model(&self) -> &Arc<MjModel> {
        &self.model
    }

    /// The frame size, (width, height) in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.frame.width, self.frame.height)
    }

    /// Which geom and site groups the frames draw (at first
    /// [`Visibility::for_model`]).
    pub fn visibility(&self) -> Visibility {
        self.visibility
    }

    /// Draws the groups of `visibility` from the next frame on.
    pub fn set_visibility(&mut self, visibility: Visibility) {
        // SAFETY: `raw` is a live renderer (freed only on drop); the call
        // writes two arrays of its visual options and touches no OpenGL
        // state, so no context need be current.
        unsafe {
            sys::mjcg_renderer_set_groups(
                self.raw.as_ptr(),
                visibility.geom_groups.mask(),
                visibility.site_groups.mask(),
            )
        };
        self.visibility = visibility;
    }

    /// The last warning MuJoCo gave while rendering, if any (for example a
    /// scene with more geoms than the renderer has room for).
    pub fn warning(&self) -> Option<&str> {
        self.warning.as_deref()
    }

    /// Draws `sim`'s current state as seen from `camera` and returns the
    /// frame (overwritten by the next call; clone it to keep it).
    ///
    /// Errors: [`Error::NotFound`] for a model camera that does not exist
    /// (the message lists the model's cameras) or a tracked body that does
    /// not exist, [`Error::Camera`] for a non-finite or non-positive
    /// distance, angle or point,
    /// [`Error::ModelMismatch`] for a sim of another model,
    /// [`Error::Poisoned`] for a sim left inconsistent by a MuJoCo error.
    pub fn render(&mut self, sim: &MjSim, camera: &Camera) -> Result<&Frame> {
        sim.check_usable()?;
        sim.model().check_id(self.model.id())?;
        let mut camera = self.mjv_camera(sim, camera)?;
        self.gl.make_current()?;
        // SAFETY: `raw` was made for this model (the sim's, checked above)
        // and is freed only on drop; `gl` is current; the frame's `rgb`
        // holds 3 * width * height bytes, the offscreen buffer's size.
        unsafe { sim.render_into(self.raw, &mut camera, &mut self.frame.rgb)? };
        if let Some((_, text)) = guard::take_printed_warnings() {
            self.warning = Some(text);
        }
        self.frame.flip_rows();
        Ok(&self.frame)
    }

    /// `camera` as MuJoCo's camera struct, checked against the model.
    fn mjv_camera(&self, sim: &MjSim, camera: &Camera) -> Result<sys::mjvCamera> {
        let mut cam = sys::mjvCamera {
            type_: 0,
            fixedcamid: -1,
            trackbodyid: -1,
            lookat: [0.0; 3],
            distance: 0.0,
            azimuth: 0.0,
            elevation: 0.0,
        };
        let stat = &self.model.raw().stat;
        let orbit = match camera {
            Camera::Model(name) => {
                cam.type_ = sys::mjCAMERA_FIXED as c_int;
                cam.fixedcamid = self.model.camera_id(name)? as c_int;
                return Ok(cam);
            }
            Camera::Free { lookat, orbit } => {
                if let Some(p) = lookat {
                    if p.iter().any(|v| !v.is_finite()) {
                        return Err(Error::Camera {
                            reason: format!("lookat {p:?}: must be three finite coordinates"),
                        });
                    }
                }
                cam.type_ = sys::mjCAMERA_FREE as c_int;
                cam.lookat = lookat.unwrap_or(stat.center);
                orbit
            }
            Camera::Tracking { body, orbit } => {
                // A free camera on the body's centre of mass now: MuJoCo's
                // own tracking camera eases towards the body over frames,
                // so a frame would depend on the ones drawn before it.
                let com = sim.subtree_com(self.model.body_id(body)?)?;
                cam.type_ = sys::mjCAMERA_FREE as c_int;
                cam.lookat = com.coords.into();
                orbit
            }
        };
        // Past the far clipping plane (`visual/map/zfar`, in extents) the
        // model is not drawn at all.
        let zfar = self.model.raw().vis.map.zfar as f64 * stat.extent;
        check_orbit(orbit, zfar)?;
        cam.distance = orbit.distance.unwrap_or(DEFAULT_DISTANCE * stat.extent);
        cam.azimuth = orbit.azimuth;
        cam.elevation = orbit.elevation;
        Ok(cam)
    }
}

/// An orbit a frame can show: a distance within the far clipping plane
/// (`zfar`, metres), an azimuth within a turn either way, an elevation
/// from straight below to straight above (beyond, the view turns upside
/// down).
fn check_orbit(orbit: &Orbit, zfar: f64) -> Result<()> {
    let bad = |reason: String| Err(Error::Camera { reason });
    if let Some(d) = orbit.distance {
        if !(d.is_finite() && d > 0.0 && d < zfar) {
            return bad(format!(
                "distance {}: must be a positive number of metres below the model's far \
                 clipping plane, {} m (visual/map/zfar times the model's extent)",
                short_number(d),
                short_number(zfar)
            ));
        }
    }
    for (what, v, limit) in [
        ("azimuth", orbit.azimuth, 360.0),
        ("elevation", orbit.elevation, 90.0),
    ] {
        if !(v.is_finite() && v.abs() <= limit) {
            return bad(format!(
                "{what} {}: must be a finite number of degrees, -{limit} to {limit}",
                short_number(v)
            ));
        }
    }
    Ok(())
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // MuJoCo frees GPU objects with the context they were made in; if
        // it cannot be made current the GPU side goes with the context
        // (dropped next) and only the host memory is freed here.
        let _ = self.gl.make_current();
        // SAFETY: `raw` came from mjcg_renderer_new and is freed exactly
        // once, here, with its context current (or destroyed right after).
        unsafe { sys::mjcg_renderer_free(self.raw.as_ptr()) }
    }
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("model", &self.model)
            .field("size", &self.size())
            .finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame whose pixel (x, y) is (x, y, 0), stored bottom row first.
    fn bottom_up(width: u32, height: u32) -> Frame {
        let mut rgb = Vec::new();
        for y in (0..height).rev() {
            for x in 0..width {
                rgb.extend([x as u8, y as u8, 0]);
            }
        }
        Frame { width, height, rgb }
    }

    #[test]
    fn rows_read_bottom_up_become_top_down() {
        for height in [1, 2, 5, 6] {
            let mut frame = bottom_up(3, height);
            frame.flip_rows();
            for y in 0..height {
                for x in 0..3 {
                    assert_eq!(
                        frame.pixel(x, y),
                        Some([x as u8, y as u8, 0]),
                        "height {height}"
                    );
                }
            }
            assert_eq!(frame.pixel(3, 0), None);
            assert_eq!(frame.pixel(0, height), None);
        }
    }
}
