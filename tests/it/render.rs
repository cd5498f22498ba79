//! The renderer against real MuJoCo physics and real (headless EGL)
//! rendering: colours and pinhole geometry of a model camera, the arm and
//! the base of the mobile manipulator where the free and tracking cameras
//! put them, clear errors, PNG and GIF files of a trace, and several
//! renderers at once.
//!
//! Expected pixels come from the MJCF (colours, camera pose and field of
//! view) and from the positions MuJoCo computed (sites, centres of mass),
//! projected with MuJoCo's pinhole camera; none is a number read off an
//! earlier run.

use crate::support;
use std::f64::consts::PI;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mjcontrol::config::ControllerConfig;
use mjcontrol::error::RenderOption;
use mjcontrol::files::{partial_path, Existing};
use mjcontrol::nalgebra::{Point3, Vector3};
use mjcontrol::render::files::{render_trace, GifWriter, Mp4Writer, RenderOptions};
use mjcontrol::render::{Camera, Frame, Orbit, Renderer, MAX_SIDE};
use mjcontrol::replay::run_traced;
use mjcontrol::trace::Trace;
use mjcontrol::{ElementKind, Error, MjModel, MjSim};

use crate::support::ASSETS;

// ---- the box scene -------------------------------------------------------

/// The box's half width and half height (metres), facing the camera.
const BOX_HALF: f64 = 0.1;
/// The box's half thickness along the view direction: a thin plate, so its
/// visible outline is its front face.
const BOX_HALF_DEPTH: f64 = 0.005;
/// The box's colour (material rgba), drawn as is: emission 1 and no light
/// (a headlight of zero ambient, diffuse and specular, no `<light>`), so
/// the lit colour is `emission * rgba`.
const BOX_RGBA: [f64; 3] = [0.8, 0.4, 0.2];
/// The model camera's vertical field of view, degrees.
const BOX_FOVY: f64 = 40.0;
/// The model camera's position: 2 m in front of the box (-y), at its height.
const BOX_CAMERA: [f64; 3] = [0.0, -2.0, 0.5];
/// The camera's x and y axes (`xyaxes`): x is the world's +x, y the
/// world's +z, so it looks along -z_cam = -(x cross y) = +y, at the box.
const BOX_XYAXES: [[f64; 3]; 2] = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];

/// A box on two slide joints (x, then z) in front of a fixed camera, with
/// nothing else in the scene: the background is the renderer's clear
/// colour, black.
fn box_xml() -> String {
    let [r, g, b] = BOX_RGBA;
    let [cx, cy, cz] = BOX_CAMERA;
    let [[x0, x1, x2], [y0, y1, y2]] = BOX_XYAXES;
    format!(
        r#"<mujoco model="box">
  <visual><headlight ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/></visual>
  <asset><material name="paint" rgba="{r} {g} {b} 1" emission="1" specular="0" shininess="0"/></asset>
  <worldbody>
    <camera name="front" pos="{cx} {cy} {cz}" xyaxes="{x0} {x1} {x2} {y0} {y1} {y2}" fovy="{BOX_FOVY}"/>
    <camera name="above" pos="0 0 3" xyaxes="1 0 0 0 1 0"/>
    <body name="box" pos="0 0 {cz}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="z" type="slide" axis="0 0 1"/>
      <geom type="box" size="{BOX_HALF} {BOX_HALF_DEPTH} {BOX_HALF}" material="paint"/>
    </body>
  </worldbody>
</mujoco>"#
    )
}

fn box_sim() -> MjSim {
    let mut sim = MjSim::from_xml_str(&box_xml()).expect("the box scene loads");
    sim.forward().unwrap();
    sim
}

/// The box's colour as 8-bit RGB (whole multiples of 1/255, so no
/// rounding is in question).
fn box_rgb() -> [u8; 3] {
    BOX_RGBA.map(|c| (c * 255.0).round() as u8)
}

/// Whether `pixel` is the box's colour, within one step of 8 bits.
fn is_box_colour(pixel: [u8; 3]) -> bool {
    pixel
        .iter()
        .zip(box_rgb())
        .all(|(&p, c)| p.abs_diff(c) <= 1)
}

// ---- the mobile manipulator ----------------------------------------------

fn mobile_manipulator_model() -> Arc<MjModel> {
    Arc::new(MjModel::from_xml_path(format!("{ASSETS}/mobile_manipulator.xml")).unwrap())
}

/// The mobile manipulator at its `home` keyframe, positions computed.
fn at_home(model: &Arc<MjModel>) -> MjSim {
    let mut sim = MjSim::new(Arc::clone(model)).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    sim
}

/// MuJoCo's field of view for free cameras, `visual/global/fovy` (degrees;
/// MuJoCo's default, which mobile_manipulator.xml keeps).
const DEFAULT_FOVY: f64 = 45.0;

/// A free camera at a fixed point, with a distance given (so that its pose
/// is known here without the model's bounding sphere).
fn free_camera(lookat: Point3<f64>, distance: f64, azimuth: f64, elevation: f64) -> Camera {
    Camera::Free {
        lookat: Some(lookat.coords.into()),
        orbit: Orbit {
            distance: Some(distance),
            azimuth,
            elevation,
        },
    }
}

/// Arm joint velocities (robot0_joint1, 2 and 4; inputs in [-1, 1]) and a
/// still base: the mobile manipulator's 10 actions, 7 arm then base forward,
/// side and yaw.
const ARM_SWING: [f64; 10] = [1.0, 0.6, 0.0, 0.8, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

// ---- MuJoCo's pinhole camera --------------------------------------------

/// A camera as MuJoCo's renderer projects through it: eye point, unit
/// right, up and forward vectors, a symmetric frustum of vertical field of
/// view `fovy` and square pixels.
#[derive(Debug, Clone, Copy)]
struct Pinhole {
    eye: Vector3<f64>,
    right: Vector3<f64>,
    up: Vector3<f64>,
    forward: Vector3<f64>,
    fovy: f64,
    width: u32,
    height: u32,
}

impl Pinhole {
    /// A model camera at `pos` with `xyaxes` (MuJoCo orthonormalises y
    /// against x; the camera looks along its -z = -(x cross y)).
    fn model(pos: [f64; 3], xyaxes: [[f64; 3]; 2], fovy: f64, width: u32, height: u32) -> Self {
        let x = Vector3::from(xyaxes[0]).normalize();
        let y = Vector3::from(xyaxes[1]);
        let y = (y - x * x.dot(&y)).normalize();
        Pinhole {
            eye: Vector3::from(pos),
            right: x,
            up: y,
            forward: -x.cross(&y),
            fovy,
            width,
            height,
        }
    }

    /// MuJoCo's free camera (`mjv_updateScene` for `mjCAMERA_FREE`):
    /// forward (cos e cos a, cos e sin a, sin e), up (-sin e cos a,
    /// -sin e sin a, cos e), the eye `distance` behind `lookat`.
    fn free(
        lookat: Point3<f64>,
        distance: f64,
        azimuth: f64,
        elevation: f64,
        size: (u32, u32),
    ) -> Self {
        let (a, e) = (azimuth.to_radians(), elevation.to_radians());
        let forward = Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin());
        let up = Vector3::new(-e.sin() * a.cos(), -e.sin() * a.sin(), e.cos());
        Pinhole {
            eye: lookat.coords - distance * forward,
            right: forward.cross(&up),
            up,
            forward,
            fovy: DEFAULT_FOVY,
            width: size.0,
            height: size.1,
        }
    }

    /// Pixels per metre at unit depth: half the height over tan(fovy / 2).
    fn focal(&self) -> f64 {
        0.5 * f64::from(self.height) / (0.5 * self.fovy * PI / 180.0).tan()
    }

    /// Depth of `p` along the view direction, metres.
    fn depth(&self, p: Point3<f64>) -> f64 {
        (p.coords - self.eye).dot(&self.forward)
    }

    /// Where `p` lands in the frame: (column, row from the top), in pixel
    /// units where pixel (x, y) covers [x, x + 1) x [y, y + 1).
    fn project(&self, p: Point3<f64>) -> (f64, f64) {
        let v = p.coords - self.eye;
        let z = v.dot(&self.forward);
        assert!(z > 0.0, "{p} is behind the camera");
        let f = self.focal();
        (
            0.5 * f64::from(self.width) + f * v.dot(&self.right) / z,
            0.5 * f64::from(self.height) - f * v.dot(&self.up) / z,
        )
    }
}

// ---- reading frames ------------------------------------------------------

/// The weighted centroid of a frame: (total weight, mean column, mean row)
/// of pixel centres, each pixel weighted by `weight(rgb)`.
fn centroid(frame: &Frame, weight: impl Fn([u8; 3]) -> f64) -> (f64, f64, f64) {
    let (mut sum, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for y in 0..frame.height() {
        for x in 0..frame.width() {
            let w = weight(frame.pixel(x, y).unwrap());
            sum += w;
            sx += w * (f64::from(x) + 0.5);
            sy += w * (f64::from(y) + 0.5);
        }
    }
    assert!(sum > 0.0, "no pixel has any weight");
    (sum, sx / sum, sy / sum)
}

/// The pixels (x, y) that differ between two frames of one size.
fn changed_pixels(a: &Frame, b: &Frame) -> Vec<(u32, u32)> {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    let mut changed = Vec::new();
    for y in 0..a.height() {
        for x in 0..a.width() {
            if a.pixel(x, y) != b.pixel(x, y) {
                changed.push((x, y));
            }
        }
    }
    changed
}

/// Whether some pixel in `pixels` is within `radius` pixels (Chebyshev) of
/// the point `at`.
fn any_near(pixels: &[(u32, u32)], at: (f64, f64), radius: f64) -> bool {
    pixels.iter().any(|&(x, y)| {
        (f64::from(x) + 0.5 - at.0).abs() <= radius && (f64::from(y) + 0.5 - at.1).abs() <= radius
    })
}

/// The arm's paint (rgba 0.92 0.92 0.95, lit) is far brighter than the
/// floor (checker greys of at most 0.37) and the chassis (0.2 0.2 0.25):
/// a pixel whose darkest channel passes half of full scale is the arm's.
fn arm_weight(p: [u8; 3]) -> f64 {
    if p.iter().all(|&c| c >= 128) {
        1.0
    } else {
        0.0
    }
}

fn scratch(name: &str) -> PathBuf {
    support::scratch_dir("render", name)
}

/// Records a traced replay of the mobile manipulator from `home`: `steps`
/// policy steps of [`ARM_SWING`] (25 substeps each, one row a substep).
fn mobile_manipulator_trace(model: &Arc<MjModel>, path: &Path, steps: usize) -> Trace {
    let mut sim = at_home(model);
    let config =
        ControllerConfig::from_path(format!("{ASSETS}/configs/mobile_manipulator.json")).unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    run_traced(
        &mut sim,
        &mut control,
        vec![ARM_SWING; steps],
        path,
        Default::default(),
    )
    .unwrap();
    Trace::read(path).unwrap()
}

/// Renders the state of a trace row as `render_trace` poses it: its qpos,
/// then forward.
fn render_row(
    renderer: &mut Renderer,
    sim: &mut MjSim,
    qpos: &[f64],
    camera: &Camera,
) -> anyhow::Result<Frame> {
    sim.qpos_mut().copy_from_slice(qpos);
    sim.forward()?;
    Ok(renderer.render(sim, camera)?.clone())
}

fn decode_png(path: &Path) -> anyhow::Result<(u32, u32, Vec<u8>)> {
    let decoder = png::Decoder::new(std::fs::File::open(path)?);
    let mut reader = decoder.read_info()?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf)?;
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    buf.truncate(info.buffer_size());
    Ok((info.width, info.height, buf))
}

/// A GIF as a viewer shows it.
struct DecodedGif {
    /// The logical screen's width and height.
    size: (u32, u32),
    /// The picture after each frame is drawn over the ones before (RGB).
    pictures: Vec<Vec<u8>>,
    /// Each frame's delay, hundredths of a second.
    delays: Vec<u16>,
    /// Each frame's rectangle: left, top, width, height.
    rects: Vec<(u16, u16, u16, u16)>,
    /// The global palette (RGB triples).
    palette: Vec<u8>,
    repeat: gif::Repeat,
}

/// Decodes a GIF and draws its frames one over another as a viewer does
/// (transparent pixels leave the picture as it was; every frame here keeps
/// its pixels for the next).
fn decode_gif(path: &Path) -> anyhow::Result<DecodedGif> {
    let mut o = gif::DecodeOptions::new();
    o.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = o.read_info(std::fs::File::open(path)?)?;
    let (w, h) = (usize::from(decoder.width()), usize::from(decoder.height()));
    let palette = decoder.global_palette().unwrap_or(&[]).to_vec();
    let mut picture = vec![0; 3 * w * h];
    let mut gif = DecodedGif {
        size: (w as u32, h as u32),
        pictures: Vec::new(),
        delays: Vec::new(),
        rects: Vec::new(),
        palette: palette.clone(),
        repeat: gif::Repeat::Finite(0),
    };
    while let Some(frame) = decoder.read_next_frame()? {
        assert!(frame.palette.is_none(), "a frame has its own palette");
        assert!(
            frame.dispose == gif::DisposalMethod::Keep || gif.pictures.is_empty(),
            "{:?}",
            frame.dispose
        );
        let (fw, fh) = (usize::from(frame.width), usize::from(frame.height));
        let (left, top) = (usize::from(frame.left), usize::from(frame.top));
        assert!(left + fw <= w && top + fh <= h);
        for y in 0..fh {
            for x in 0..fw {
                let index = frame.buffer[y * fw + x];
                if Some(index) == frame.transparent {
                    continue;
                }
                let at = 3 * ((top + y) * w + left + x);
                let colour = 3 * usize::from(index);
                picture[at..at + 3].copy_from_slice(&palette[colour..colour + 3]);
            }
        }
        gif.pictures.push(picture.clone());
        gif.delays.push(frame.delay);
        gif.rects
            .push((frame.left, frame.top, frame.width, frame.height));
    }
    gif.repeat = decoder.repeat();
    Ok(gif)
}

/// The squared RGB distance of two colours.
fn distance2(a: &[u8], b: &[u8]) -> u32 {
    a.iter()
        .zip(b)
        .map(|(&x, &y)| u32::from(x.abs_diff(y)).pow(2))
        .sum()
}

/// The entry of `palette` nearest `rgb`, the first of equals (the entries
/// after the opaque ones are black, as the first corner is).
fn nearest_entry<'a>(palette: &'a [u8], rgb: &[u8]) -> &'a [u8] {
    palette
        .chunks_exact(3)
        .min_by_key(|c| distance2(c, rgb))
        .unwrap_or(&[0, 0, 0])
}

/// How near a GIF's picture keeps a pixel it did not redraw (RGB
/// distance): `GifWriter`'s rule.
const KEEP_WITHIN: u32 = 8;

/// Checks that each pixel of `picture` is its pixel of `input` in the
/// palette: the nearest entry, or an entry within [`KEEP_WITHIN`] of it
/// (kept from an earlier frame).
fn check_picture(picture: &[u8], input: &[u8], palette: &[u8]) -> Result<(), String> {
    assert_eq!(picture.len(), input.len());
    for (at, (shown, pixel)) in picture
        .chunks_exact(3)
        .zip(input.chunks_exact(3))
        .enumerate()
    {
        let nearest = nearest_entry(palette, pixel);
        let in_palette = palette.chunks_exact(3).any(|c| c == shown);
        if !in_palette || (shown != nearest && distance2(shown, pixel) > KEEP_WITHIN * KEEP_WITHIN)
        {
            return Err(format!(
                "pixel {at} shows {shown:?} for {pixel:?}; its nearest entry is {nearest:?}"
            ));
        }
    }
    Ok(())
}

/// Asserts that a failed output left nothing: neither the file nor its
/// `.partial`.
fn assert_nothing_at(out: &Path) {
    assert!(!out.exists(), "{} exists", out.display());
    let partial = partial_path(out);
    assert!(!partial.exists(), "{} exists", partial.display());
}

// ---- 1. colour and geometry ----------------------------------------------

/// The box is drawn in its MJCF colour on the black clear colour, where the
/// pinhole camera of the MJCF's pos/xyaxes/fovy puts it, at the size it
/// predicts, and moves by dx / (2 d tan(fovy/2)) * height pixels per dx
/// metres, to the right for +x and up for +z.
#[test]
fn a_box_is_drawn_in_its_colour_where_the_pinhole_camera_puts_it() -> anyhow::Result<()> {
    // Odd sides: rows of 3 * 161 bytes are not a multiple of 4.
    let (width, height) = (161, 121);
    let mut sim = box_sim();
    let mut renderer = Renderer::new(sim.model(), width, height)?;
    let camera = Camera::Model("front".into());
    let pinhole = Pinhole::model(BOX_CAMERA, BOX_XYAXES, BOX_FOVY, width, height);
    let rgb = box_rgb();
    let body = sim.model().body_id("box")?;
    let (jx, jz) = (
        sim.model().joint_qpos_addr(sim.model().joint_id("x")?)?,
        sim.model().joint_qpos_addr(sim.model().joint_id("z")?)?,
    );
    // The front face's centre: the box's centre (its centre of mass) moved
    // half its thickness towards the camera.
    let face = |sim: &MjSim| -> anyhow::Result<Point3<f64>> {
        Ok(sim.subtree_com(body)? - pinhole.forward * BOX_HALF_DEPTH)
    };
    // Weight: how much of the box's colour a pixel has (edge pixels are
    // multisampled blends with the black background).
    let weight = |p: [u8; 3]| f64::from(p[0]) / f64::from(rgb[0]);

    let frame = renderer.render(&sim, &camera)?.clone();
    let at_rest = face(&sim)?;
    let (cx, cy) = pinhole.project(at_rest);
    assert!(
        (cx - 80.5).abs() < 1e-9 && (cy - 60.5).abs() < 1e-9,
        "{cx} {cy}"
    );
    let centre = frame.pixel(80, 60).unwrap();
    assert!(is_box_colour(centre), "centre {centre:?}, box {rgb:?}");
    for (x, y) in [
        (0, 0),
        (width - 1, 0),
        (0, height - 1),
        (width - 1, height - 1),
    ] {
        assert_eq!(frame.pixel(x, y), Some([0, 0, 0]), "corner ({x}, {y})");
    }
    // Every pixel is the box's colour scaled by its coverage, or black.
    for p in frame.rgb().chunks_exact(3) {
        let w = weight([p[0], p[1], p[2]]);
        for c in 0..3 {
            let expected = w * f64::from(rgb[c]);
            assert!((f64::from(p[c]) - expected).abs() <= 2.0, "{p:?}");
        }
    }

    // Size: the face's side 2 * half projects to 2 * half * f / depth.
    let depth = pinhole.depth(at_rest);
    assert!((depth - (2.0 - BOX_HALF_DEPTH)).abs() < 1e-12);
    let side = 2.0 * BOX_HALF * pinhole.focal() / depth;
    let (area, x0, y0) = centroid(&frame, weight);
    assert!(
        (area / (side * side) - 1.0).abs() < 0.03,
        "{area} pixels of box, {} predicted",
        side * side
    );
    assert!(
        (x0 - cx).abs() < 0.25 && (y0 - cy).abs() < 0.25,
        "{x0} {y0}"
    );

    // Moves in the plane facing the camera, at the same depth.
    let pixels_per_metre = f64::from(height) / (2.0 * depth * (BOX_FOVY.to_radians() / 2.0).tan());
    for (dx, dz) in [(0.3, 0.0), (-0.25, 0.15), (0.0, -0.2)] {
        sim.qpos_mut()[jx] = dx;
        sim.qpos_mut()[jz] = dz;
        sim.forward()?;
        let moved = renderer.render(&sim, &camera)?;
        let (moved_area, x1, y1) = centroid(moved, weight);
        let (shift_x, shift_y) = (x1 - x0, y1 - y0);
        // +x is the camera's right (xyaxes' x): columns grow; +z its up:
        // rows shrink (row 0 is the top).
        let (want_x, want_y) = (dx * pixels_per_metre, -dz * pixels_per_metre);
        assert!(
            (shift_x - want_x).abs() < 1.0 && (shift_y - want_y).abs() < 1.0,
            "moved ({dx}, {dz}) m: shift ({shift_x:.2}, {shift_y:.2}) px, \
             predicted ({want_x:.2}, {want_y:.2})"
        );
        assert_eq!(shift_x > 1.0, dx > 0.0);
        assert_eq!(shift_x < -1.0, dx < 0.0);
        assert_eq!(shift_y < -1.0, dz > 0.0);
        // The same place from the projection of the moved face.
        let (px, py) = pinhole.project(face(&sim)?);
        assert!((x1 - px).abs() < 1.0 && (y1 - py).abs() < 1.0, "{x1} {y1}");
        assert!(
            (moved_area / area - 1.0).abs() < 0.03,
            "{moved_area} {area}"
        );
    }
    Ok(())
}

// ---- 2. a replayed motion ------------------------------------------------

/// Policy steps of arm motion (base still) change many pixels, around where
/// the flange site projects before and after, and leave a corner of floor
/// or sky and the chassis's centre untouched.
#[test]
fn a_replayed_arm_motion_changes_the_frame_where_the_arm_is() -> anyhow::Result<()> {
    let (width, height) = (160, 120);
    let model = mobile_manipulator_model();
    let mut sim = at_home(&model);
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/mobile_manipulator.json"))?;
    let mut control = config.build_loop(&sim, None)?;
    let base = sim.model().body_id("mobilebase0_base")?;
    let flange = sim.model().site_id("robot0_flange")?;
    let centre = sim.model().site_id("mobilebase0_center")?;
    let lookat = sim.subtree_com(base)?;
    let (distance, azimuth, elevation) = (2.5, 150.0, -20.0);
    let camera = free_camera(lookat, distance, azimuth, elevation);
    let pinhole = Pinhole::free(lookat, distance, azimuth, elevation, (width, height));
    let mut renderer = Renderer::new(&model, width, height)?;

    let before = renderer.render(&sim, &camera)?.clone();
    let flange_before = sim.site_xpos(flange)?;
    let base_qpos: Vec<f64> = sim.qpos()[..3].to_vec();
    for _ in 0..20 {
        control.policy_step(&mut sim, &ARM_SWING)?;
    }
    let after = renderer.render(&sim, &camera)?.clone();
    let flange_after = sim.site_xpos(flange)?;

    // The base stayed put (its velocity goals are zero) and the arm moved.
    for (q, q0) in sim.qpos()[..3].iter().zip(&base_qpos) {
        assert!((q - q0).abs() < 1e-3, "the base moved: {q} from {q0}");
    }
    let moved = (flange_after - flange_before).norm();
    assert!(moved > 0.1, "the flange moved only {moved} m");
    let (p0, p1) = (
        pinhole.project(flange_before),
        pinhole.project(flange_after),
    );
    let apart = (p1.0 - p0.0).hypot(p1.1 - p0.1);
    assert!(apart > 5.0, "the flange's image moved only {apart} px");

    let changed = changed_pixels(&before, &after);
    assert!(changed.len() > 500, "{} pixels changed", changed.len());
    // Where the flange was and where it is now, the picture changed.
    for (when, p) in [("before", p0), ("after", p1)] {
        assert!(
            any_near(&changed, p, 2.0),
            "nothing changed near the flange's image {when}, {p:?}"
        );
        let inside = |lo: u32, hi: u32, v: f64| f64::from(lo) <= v && v <= f64::from(hi) + 1.0;
        let (x_lo, x_hi) = min_max(changed.iter().map(|c| c.0));
        let (y_lo, y_hi) = min_max(changed.iter().map(|c| c.1));
        assert!(
            inside(x_lo, x_hi, p.0) && inside(y_lo, y_hi, p.1),
            "{when} {p:?}"
        );
    }
    // Far from the arm, nothing changed: the top-left 20 x 20 block (sky
    // or floor) and the chassis around the base's centre.
    for y in 0..20 {
        for x in 0..20 {
            assert_eq!(before.pixel(x, y), after.pixel(x, y), "({x}, {y})");
        }
    }
    let (bx, by) = pinhole.project(sim.site_xpos(centre)?);
    assert!(
        !any_near(&changed, (bx, by), 2.0),
        "the chassis changed around its centre's image ({bx:.1}, {by:.1})"
    );
    Ok(())
}

fn min_max(values: impl Iterator<Item = u32>) -> (u32, u32) {
    values.fold((u32::MAX, 0), |(lo, hi), v| (lo.min(v), hi.max(v)))
}

// ---- 3. bad inputs -------------------------------------------------------

/// An unknown model camera or tracked body is `NotFound` naming what the
/// model has; a side of 0 or over MAX_SIDE is `FrameSize`; a non-positive
/// or non-finite distance and a non-finite angle or point are `Camera`.
#[test]
fn bad_cameras_and_sizes_are_refused_with_clear_errors() -> anyhow::Result<()> {
    let sim = box_sim();
    let mut renderer = Renderer::new(sim.model(), 32, 24)?;

    let err = renderer
        .render(&sim, &Camera::Model("side".into()))
        .unwrap_err();
    match &err {
        Error::NotFound {
            kind: ElementKind::Camera,
            name,
            available,
        } => {
            assert_eq!(name, "side");
            assert_eq!(available, &["front", "above"]);
        }
        other => panic!("expected NotFound for a camera, got {other:?}"),
    }
    assert_eq!(
        err.to_string(),
        r#"the model has no camera named "side"; its cameras are: "front", "above""#
    );
    // A model without cameras says so.
    let model = mobile_manipulator_model();
    let mm = at_home(&model);
    let mut mm_renderer = Renderer::new(&model, 32, 24)?;
    let err = mm_renderer
        .render(&mm, &Camera::Model("front".into()))
        .unwrap_err();
    assert!(
        matches!(
            err,
            Error::NotFound {
                kind: ElementKind::Camera,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(
        err.to_string().ends_with("its cameras are: (none)"),
        "{err}"
    );

    let tracking = |body: &str| Camera::Tracking {
        body: body.into(),
        orbit: Orbit::default(),
    };
    let err = mm_renderer
        .render(&mm, &tracking("mobilebase1_base"))
        .unwrap_err();
    match &err {
        Error::NotFound {
            kind: ElementKind::Body,
            name,
            available,
        } => {
            assert_eq!(name, "mobilebase1_base");
            assert!(
                available.iter().any(|b| b == "mobilebase0_base"),
                "{available:?}"
            );
        }
        other => panic!("expected NotFound for a body, got {other:?}"),
    }
    let text = err.to_string();
    assert!(
        text.contains(r#"no body named "mobilebase1_base""#) && text.contains(r#""robot0_link7""#),
        "{text}"
    );

    for (w, h) in [(0, 24), (32, 0), (MAX_SIDE + 1, 24), (32, MAX_SIDE + 1)] {
        let err = Renderer::new(sim.model(), w, h).unwrap_err();
        match &err {
            Error::FrameSize { width, height, .. } => assert_eq!((*width, *height), (w, h)),
            other => panic!("expected FrameSize for {w}x{h}, got {other:?}"),
        }
        let text = err.to_string();
        assert!(
            text.starts_with(&format!("frame size {w}x{h}: "))
                && text.contains(&format!("1 to {MAX_SIDE} pixels")),
            "{text}"
        );
    }

    let orbit = |distance, azimuth, elevation| Orbit {
        distance,
        azimuth,
        elevation,
    };
    let bad = [
        (orbit(Some(0.0), 0.0, 0.0), "distance 0"),
        (orbit(Some(-1.0), 0.0, 0.0), "distance -1"),
        (orbit(Some(f64::NAN), 0.0, 0.0), "distance NaN"),
        (orbit(Some(f64::INFINITY), 0.0, 0.0), "distance inf"),
        (orbit(None, f64::NAN, 0.0), "azimuth NaN"),
        (orbit(None, 0.0, f64::NEG_INFINITY), "elevation -inf"),
        // Beyond the far clipping plane the frame is black; beyond ±90
        // degrees the view is upside down; the numbers in short form.
        (orbit(Some(1e308), 0.0, 0.0), "distance 1e308"),
        (
            orbit(None, 0.0, 1e300),
            "elevation 1e300: must be a finite number of degrees, -90 to 90",
        ),
        (orbit(None, 0.0, -90.5), "elevation -90.5"),
        (
            orbit(None, 1e6, 0.0),
            "azimuth 1000000: must be a finite number of degrees, -360 to 360",
        ),
    ];
    for (orbit, what) in bad {
        for camera in [
            Camera::Free {
                lookat: None,
                orbit,
            },
            Camera::Tracking {
                body: "mobilebase0_base".into(),
                orbit,
            },
        ] {
            let err = mm_renderer.render(&mm, &camera).unwrap_err();
            assert!(matches!(err, Error::Camera { .. }), "{camera:?}: {err:?}");
            let text = err.to_string();
            assert!(
                text.starts_with("invalid camera: ") && text.contains(what),
                "{camera:?}: {text}"
            );
        }
    }
    let camera = Camera::Free {
        lookat: Some([0.0, f64::NAN, 0.0]),
        orbit: Orbit::default(),
    };
    let err = mm_renderer.render(&mm, &camera).unwrap_err();
    assert!(matches!(err, Error::Camera { .. }), "{err:?}");
    assert!(err.to_string().contains("lookat"), "{err}");

    // After all those errors the renderer still draws.
    let frame = mm_renderer.render(&mm, &Camera::default())?;
    assert_eq!(frame.rgb().len(), 32 * 24 * 3);
    Ok(())
}

/// A renderer refuses a sim of another model, even one loaded from the same
/// MJCF, with `ModelMismatch` naming both model ids.
#[test]
fn a_sim_of_another_model_is_refused() -> anyhow::Result<()> {
    let sim = box_sim();
    let twin = box_sim();
    let mut renderer = Renderer::new(sim.model(), 32, 24)?;
    for other in [&twin, &at_home(&mobile_manipulator_model())] {
        let err = renderer.render(other, &Camera::default()).unwrap_err();
        let Error::ModelMismatch { built_for, got } = err else {
            panic!("expected ModelMismatch, got {err:?}");
        };
        assert_eq!(
            (built_for, got),
            (renderer.model().id(), other.model().id())
        );
        let text = err.to_string();
        assert!(text.contains("build one for each loaded model"), "{text}");
    }
    renderer.render(&sim, &Camera::Model("front".into()))?;
    Ok(())
}

use crate::support::TINY_STACK;

/// A sim that an earlier MuJoCo error left inconsistent is refused with
/// `Poisoned` (naming that error) rather than drawn; after `reset` it draws.
#[test]
fn a_poisoned_sim_is_refused_until_reset() -> anyhow::Result<()> {
    let mut sim = MjSim::from_xml_str(TINY_STACK)?;
    let mut renderer = Renderer::new(sim.model(), 32, 24)?;
    renderer.render(&sim, &Camera::default())?;
    let failure = (0..2000).find_map(|_| sim.step().err());
    assert!(matches!(failure, Some(Error::Mujoco { .. })), "{failure:?}");
    let err = renderer.render(&sim, &Camera::default()).unwrap_err();
    match &err {
        Error::Poisoned { message } => assert_eq!(Some(message.as_str()), sim.poisoned()),
        other => panic!("expected Poisoned, got {other:?}"),
    }
    assert!(err.to_string().contains("reset()"), "{err}");
    sim.reset()?;
    sim.forward()?;
    renderer.render(&sim, &Camera::default())?;
    Ok(())
}

/// `render_trace` refuses a trace of another model (`TraceShape` with both
/// shapes), an output neither .gif nor .png, a GIF rate of 0, 100 or NaN, a
/// PNG time outside the trace's, a zero width, an unknown camera and an
/// existing file, each with nothing left at the output (nor a `.partial`).
#[test]
fn render_trace_refuses_bad_inputs_and_leaves_no_file() -> anyhow::Result<()> {
    let dir = scratch("refusals");
    let model = mobile_manipulator_model();
    let trace = mobile_manipulator_trace(&model, &dir.join("mm.csv"), 1);
    let (first, last) = (trace.rows[0].time, trace.rows.last().unwrap().time);

    // A trace of the 7-joint arm.
    let arm_trace = dir.join("arm.csv");
    let mut arm = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml"))?;
    arm.reset_to_keyframe("home")?;
    let mut control = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json"))?
        .build_loop(&arm, None)?;
    run_traced(
        &mut arm,
        &mut control,
        [[0.1; 7]],
        &arm_trace,
        Default::default(),
    )?;

    let small = RenderOptions {
        width: 32,
        height: 24,
        ..RenderOptions::default()
    };
    let no_progress = |_: usize, _: usize| ControlFlow::Continue(());
    for name in ["a.gif", "a.png"] {
        let out = dir.join(name);
        let err = render_trace(&model, &arm_trace, &out, &small, no_progress).unwrap_err();
        match &err {
            Error::TraceShape {
                path,
                trace,
                model: shape,
            } => {
                assert_eq!(path, &arm_trace.display().to_string());
                assert_eq!(
                    *trace,
                    (arm.model().nq(), arm.model().nv(), arm.model().nu())
                );
                assert_eq!(*shape, (model.nq(), model.nv(), model.nu()));
                assert_ne!(trace, shape);
            }
            other => panic!("expected TraceShape, got {other:?}"),
        }
        assert!(
            err.to_string()
                .contains("use the model the trace was recorded on"),
            "{err}"
        );
        assert_nothing_at(&out);
    }

    let mm_trace = dir.join("mm.csv");
    let incompatible = |out: &Path, options: &RenderOptions, words: &[&str]| {
        let err = render_trace(&model, &mm_trace, out, options, no_progress).unwrap_err();
        let (is_option, is_output) = (
            matches!(err, Error::RenderOption { .. }),
            matches!(&err, Error::OutputFormat { path, .. } if path == out),
        );
        assert!(is_option || is_output, "{err:?}");
        let text = err.to_string();
        for w in words {
            assert!(text.contains(w), "{text:?} lacks {w:?}");
        }
        assert_nothing_at(out);
    };
    for name in ["a.jpg", "a", "a.gif.tmp", "a.pn"] {
        incompatible(&dir.join(name), &small, &[".gif", ".mp4", ".png"]);
        let err = render_trace(&model, &mm_trace, &dir.join(name), &small, no_progress);
        assert!(matches!(err, Err(Error::OutputFormat { .. })), "{err:?}");
    }
    for fps in [0.0, 100.0, f64::NAN, -10.0] {
        let options = RenderOptions {
            fps,
            ..small.clone()
        };
        incompatible(
            &dir.join("a.gif"),
            &options,
            &[&format!("frame rate {fps}"), "1 to 50"],
        );
        let err = render_trace(&model, &mm_trace, &dir.join("a.gif"), &options, no_progress);
        assert!(
            matches!(err, Err(Error::RenderOption { option: RenderOption::FrameRate(f), .. })
                if f.to_bits() == fps.to_bits()),
            "{err:?}"
        );
    }
    // A time picks a PNG's frame; a GIF given one says so, not ignores it.
    let timed = RenderOptions {
        time: Some(first),
        ..small.clone()
    };
    incompatible(
        &dir.join("a.gif"),
        &timed,
        &["a time picks the frame of a .png"],
    );
    let err = render_trace(&model, &mm_trace, &dir.join("a.gif"), &timed, no_progress);
    assert!(
        matches!(err, Err(Error::RenderOption { option: RenderOption::AnimationTime(t), .. }) if t == first),
        "{err:?}"
    );
    let text = err.map(|_| ()).unwrap_err().to_string();
    assert!(
        !text.contains("--time"),
        "the library names no flag: {text}"
    );
    for time in [first - 0.001, last + 0.001, f64::NAN] {
        let options = RenderOptions {
            time: Some(time),
            ..small.clone()
        };
        incompatible(
            &dir.join("a.png"),
            &options,
            &[
                &format!("time {time}"),
                &format!("covers times {first} to {last}"),
            ],
        );
    }

    // Errors of the renderer itself leave nothing either.
    for name in ["a.gif", "a.png"] {
        let out = dir.join(name);
        let options = RenderOptions {
            width: 0,
            ..small.clone()
        };
        let err = render_trace(&model, &mm_trace, &out, &options, no_progress).unwrap_err();
        assert!(matches!(err, Error::FrameSize { width: 0, .. }), "{err:?}");
        assert_nothing_at(&out);
        let options = RenderOptions {
            camera: Camera::Model("front".into()),
            ..small.clone()
        };
        let err = render_trace(&model, &mm_trace, &out, &options, no_progress).unwrap_err();
        assert!(
            matches!(
                err,
                Error::NotFound {
                    kind: ElementKind::Camera,
                    ..
                }
            ),
            "{err:?}"
        );
        assert_nothing_at(&out);
    }

    // A row whose qpos is not finite (here qpos_0 of the first and the
    // last row, the ones a GIF and a default PNG draw) is refused, the
    // GIF's partial file removed.
    let text = std::fs::read_to_string(&mm_trace)?;
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let qpos_0 = 3; // after policy_step, substep, time
    for at in [1, lines.len() - 1] {
        let mut fields: Vec<&str> = lines[at].split(',').collect();
        fields[qpos_0] = "NaN";
        lines[at] = fields.join(",");
    }
    let bad_trace = dir.join("nan.csv");
    std::fs::write(&bad_trace, lines.join("\n") + "\n")?;
    for (name, time) in [("a.gif", first), ("a.png", last)] {
        let out = dir.join(name);
        let err = render_trace(&model, &bad_trace, &out, &small, no_progress).unwrap_err();
        match &err {
            Error::NonFinite { what, index, value } => {
                assert_eq!(*index, 0);
                assert!(value.is_nan());
                assert!(
                    what.contains(&format!("the qpos of the row at time {time}")),
                    "{what}"
                );
            }
            other => panic!("expected NonFinite, got {other:?}"),
        }
        assert_nothing_at(&out);
    }

    // Times that are not a number, or that go back (two runs in one
    // file), are refused before anything is drawn.
    let time = 2; // after policy_step, substep
    let lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let with_time = |at: usize, value: &str| {
        let mut edited = lines.clone();
        let mut fields: Vec<&str> = edited[at].split(',').collect();
        fields[time] = value;
        edited[at] = fields.join(",");
        edited.join("\n") + "\n"
    };
    std::fs::write(&bad_trace, with_time(lines.len() - 1, "NaN"))?;
    let out = dir.join("t.gif");
    let err = render_trace(&model, &bad_trace, &out, &small, no_progress).unwrap_err();
    let rows = lines.len() - 1;
    assert!(
        matches!(&err, Error::NonFinite { what, .. } if what.ends_with(&format!("the time of row {rows}"))),
        "{err:?}"
    );
    assert_nothing_at(&out);
    std::fs::write(&bad_trace, with_time(3, "0"))?;
    let err = render_trace(&model, &bad_trace, &out, &small, no_progress).unwrap_err();
    assert!(err.to_string().contains("time goes back at row 3"), "{err}");
    assert_nothing_at(&out);

    // An existing file is kept under Existing::Refuse (the default).
    let out = dir.join("kept.png");
    std::fs::write(&out, b"not a png")?;
    let err = render_trace(&model, &mm_trace, &out, &small, no_progress).unwrap_err();
    match &err {
        Error::Io { path, source, .. } => {
            assert_eq!(path, &out);
            assert_eq!(source.kind(), std::io::ErrorKind::AlreadyExists);
        }
        other => panic!("expected Io, got {other:?}"),
    }
    assert_eq!(std::fs::read(&out)?, b"not a png");
    assert!(!partial_path(&out).exists());
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

// ---- 4. files ------------------------------------------------------------

/// A PNG of a trace decodes to exactly the frame `Renderer::render` draws of
/// the row it chose (the last at or before `time`, default the last row);
/// a GIF has floor((last - first) * fps + 1e-6) + 1 frames of the asked
/// size, loops, and shows the trace's first and last states in order.
#[test]
fn render_trace_writes_the_chosen_rows_to_png_and_gif() -> anyhow::Result<()> {
    let dir = scratch("files");
    let model = mobile_manipulator_model();
    let trace_path = dir.join("mm.csv");
    let trace = mobile_manipulator_trace(&model, &trace_path, 8);
    let rows = &trace.rows;
    let (first, last) = (rows[0].time, rows.last().unwrap().time);
    let dt = model.timestep();
    let (width, height) = (96, 72);
    let camera = free_camera(Point3::new(0.2, 0.0, 0.7), 2.0, 150.0, -20.0);
    let options = RenderOptions {
        width,
        height,
        camera: camera.clone(),
        fps: 25.0,
        ..RenderOptions::default()
    };
    let mut renderer = Renderer::new(&model, width, height)?;
    let mut sim = MjSim::new(Arc::clone(&model))?;

    // The last row, then a time between two rows: the earlier one.
    let k = rows.len() / 2;
    let between = rows[k].time + 0.5 * dt;
    for (name, time, row) in [
        ("last.png", None, rows.len() - 1),
        ("mid.png", Some(between), k),
    ] {
        let out = dir.join(name);
        let mut calls = Vec::new();
        let options = RenderOptions {
            time,
            ..options.clone()
        };
        let summary = render_trace(&model, &trace_path, &out, &options, |d, t| {
            calls.push((d, t));
            ControlFlow::Continue(())
        })?;
        assert_eq!(summary.path, out);
        assert_eq!(summary.frames, 1);
        assert_eq!(summary.times, (rows[row].time, rows[row].time));
        assert_eq!(calls, [(1, 1)]);
        assert!(!partial_path(&out).exists());
        let (w, h, pixels) = decode_png(&out)?;
        assert_eq!((w, h), (width, height));
        let expected = render_row(&mut renderer, &mut sim, &rows[row].qpos, &camera)?;
        assert!(
            pixels == expected.rgb(),
            "{name} differs from the rendered row {row}"
        );
    }
    // The two PNGs differ: the arm moved between the rows.
    let (_, _, last_png) = decode_png(&dir.join("last.png"))?;
    let (_, _, mid_png) = decode_png(&dir.join("mid.png"))?;
    assert_ne!(last_png, mid_png);

    let out = dir.join("trace.gif");
    let mut calls = Vec::new();
    let summary = render_trace(&model, &trace_path, &out, &options, |d, t| {
        calls.push((d, t));
        ControlFlow::Continue(())
    })?;
    let frames = ((last - first) * options.fps + 1e-6).floor() as usize + 1;
    assert!(frames > 2, "{frames}");
    // Stopped after its second frame, a GIF leaves no file.
    let stopped = dir.join("stopped.gif");
    let err = render_trace(&model, &trace_path, &stopped, &options, |d, _| {
        if d < 2 {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    })
    .unwrap_err();
    assert!(matches!(err, Error::Stopped { .. }), "{err:?}");
    assert!(err.to_string().contains("after 2 of"), "{err}");
    assert!(!stopped.exists() && !partial_path(&stopped).exists());
    assert_eq!(summary.frames, frames);
    assert_eq!(calls, (1..=frames).map(|d| (d, frames)).collect::<Vec<_>>());
    // The last frame is the first row at or after its time.
    let due = first + (frames - 1) as f64 / options.fps;
    assert_eq!(summary.times.0, first);
    assert!(
        summary.times.1 >= due - 1e-9 && summary.times.1 < due + dt,
        "{:?}",
        summary.times
    );
    assert!(!partial_path(&out).exists());

    let gif = decode_gif(&out)?;
    assert_eq!(gif.size, (width, height));
    // Delays are whole hundredths of a second: 100 / fps.
    assert!(gif
        .delays
        .iter()
        .all(|&d| f64::from(d) == (100.0 / options.fps).round()));
    let decoded = gif.pictures;
    assert_eq!(decoded.len(), frames);
    assert_eq!(gif.repeat, gif::Repeat::Infinite);
    // Each picture is its frame's render in the GIF's colours.
    let mut k = 0;
    for row in rows {
        let due = first + k as f64 / options.fps;
        if k == frames || row.time + 1e-6 / options.fps < due {
            continue;
        }
        let input = render_row(&mut renderer, &mut sim, &row.qpos, &camera)?;
        if let Err(e) = check_picture(&decoded[k], input.rgb(), &gif.palette) {
            panic!("frame {k}: {e}");
        }
        k += 1;
    }
    assert_eq!(k, frames);
    // 32-colour frames: each is nearer the state of its own time than the
    // other end's.
    let start = render_row(&mut renderer, &mut sim, &rows[0].qpos, &camera)?;
    let end_row = rows.iter().position(|r| r.time == summary.times.1).unwrap();
    let end = render_row(&mut renderer, &mut sim, &rows[end_row].qpos, &camera)?;
    let distance = |a: &[u8], b: &Frame| -> u64 {
        a.iter()
            .zip(b.rgb())
            .map(|(&x, &y)| u64::from(x.abs_diff(y)))
            .sum()
    };
    let (gif_first, gif_last) = (&decoded[0], &decoded[frames - 1]);
    assert!(distance(gif_first, &start) < distance(gif_first, &end));
    assert!(distance(gif_last, &end) < distance(gif_last, &start));
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// A frame of `size`: four horizontal bands of grey and, if `square` is
/// given, an 8 x 8 orange square with its top left corner there.
fn banded(size: (u32, u32), square: Option<(u32, u32)>) -> Frame {
    let mut rgb = Vec::new();
    for y in 0..size.1 {
        for x in 0..size.0 {
            let inside = square
                .is_some_and(|(sx, sy)| (sx..sx + 8).contains(&x) && (sy..sy + 8).contains(&y));
            let grey = 40 + 50 * (4 * y / size.1) as u8;
            rgb.extend(if inside {
                [230, 120, 20]
            } else {
                [grey, grey, grey + 10]
            });
        }
    }
    Frame::from_rgb(size.0, size.1, rgb).unwrap()
}

/// GifWriter's frames through a decoder: a picture of few colours is shown
/// exactly, each frame after the first holds only the rectangle that
/// changed (a still scene's frames are one transparent pixel, a few bytes
/// each), and a many-coloured picture is its nearest entries or within 8
/// of them; frame count, delay, size and looping are as asked.
#[test]
fn gif_frames_hold_what_changed_and_show_the_input_in_the_palette() -> anyhow::Result<()> {
    let dir = scratch("gif_frames");
    let size = (64, 48);
    let fps = 20.0;
    let moving: Vec<Frame> = (0..6)
        .map(|k| banded(size, Some((4 + 6 * k, 10 + 2 * k))))
        .collect();
    let mut inputs = moving.clone();
    // Then a still scene: the last frame five times more.
    inputs.extend(std::iter::repeat_n(moving[5].clone(), 5));
    let out = dir.join("square.gif");
    let mut writer = GifWriter::create(&out, size.0, size.1, fps, Existing::Refuse)?;
    for frame in &inputs {
        writer.add(frame)?;
    }
    assert_eq!(writer.frames(), inputs.len());
    assert_eq!(writer.finish()?, out);
    assert!(!partial_path(&out).exists());
    let gif = decode_gif(&out)?;
    assert_eq!(gif.size, size);
    assert_eq!(gif.repeat, gif::Repeat::Infinite);
    assert_eq!(gif.pictures.len(), inputs.len());
    assert!(gif.delays.iter().all(|&d| d == 5), "{:?}", gif.delays);
    for (k, (picture, input)) in gif.pictures.iter().zip(&inputs).enumerate() {
        assert!(picture == input.rgb(), "frame {k} differs from its input");
    }
    // The first frame is whole; the next ones span the square's old and
    // new places (it moves 6 right and 2 down a frame); still frames are
    // one pixel.
    assert_eq!(gif.rects[0], (0, 0, 64, 48));
    for k in 1..6 {
        let (x, y) = (4 + 6 * (k as u16 - 1), 10 + 2 * (k as u16 - 1));
        assert_eq!(gif.rects[k], (x, y, 14, 10), "frame {k}");
    }
    assert!(
        gif.rects[6..].iter().all(|&r| r.2 * r.3 == 1),
        "{:?}",
        gif.rects
    );

    // The still frames cost a few bytes each.
    let short = dir.join("short.gif");
    let mut writer = GifWriter::create(&short, size.0, size.1, fps, Existing::Refuse)?;
    for frame in &moving {
        writer.add(frame)?;
    }
    writer.finish()?;
    let grown = std::fs::metadata(&out)?.len() - std::fs::metadata(&short)?.len();
    assert!(grown <= 5 * 30, "5 still frames took {grown} bytes");

    // Many colours (a gradient that brightens): nearest entries, or within
    // 8 of the pixel where a frame kept what was shown.
    let gradient = |k: u32| {
        let rgb = (0..size.0 * size.1)
            .flat_map(|i| {
                let (x, y) = (i % size.0, i / size.0);
                [(2 * x + k) as u8, (3 * y) as u8, 100]
            })
            .collect();
        Frame::from_rgb(size.0, size.1, rgb).unwrap()
    };
    let inputs: Vec<Frame> = (0..8).map(gradient).collect();
    let out = dir.join("gradient.gif");
    let mut writer = GifWriter::create(&out, size.0, size.1, fps, Existing::Refuse)?;
    for frame in &inputs {
        writer.add(frame)?;
    }
    writer.finish()?;
    let gif = decode_gif(&out)?;
    assert_eq!(gif.palette.len(), 32 * 3);
    for (k, (picture, input)) in gif.pictures.iter().zip(&inputs).enumerate() {
        if let Err(e) = check_picture(picture, input.rgb(), &gif.palette) {
            panic!("frame {k}: {e}");
        }
    }
    // A frame of another size is refused, and the file is not written.
    let wrong = dir.join("wrong.gif");
    let mut writer = GifWriter::create(&wrong, size.0, size.1, fps, Existing::Refuse)?;
    let err = writer.add(&banded((32, 48), None)).unwrap_err();
    assert!(
        err.to_string().contains("this GIF's frames are 64x48"),
        "{err}"
    );
    drop(writer);
    assert_nothing_at(&wrong);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// `Frame::from_rgb` refuses data of the wrong length and empty sides.
#[test]
fn frames_from_rgb_are_checked() {
    assert!(Frame::from_rgb(2, 1, vec![0; 6]).is_ok());
    let err = Frame::from_rgb(2, 1, vec![0; 5]).unwrap_err().to_string();
    assert!(err.contains("must be 6 bytes"), "{err}");
    let err = Frame::from_rgb(0, 1, Vec::new()).unwrap_err().to_string();
    assert!(err.contains("1 to 4096"), "{err}");
}

/// Writes an executable sh script of `body` at `path`.
fn script(path: &Path, body: &str) -> anyhow::Result<PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::write(path, format!("#!/bin/sh\n{body}"))?;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755))?;
    Ok(path.to_owned())
}

/// The 8 bytes the stand-in ffmpeg starts its output with: an empty
/// `ftyp` box, as an MP4 starts.
const FTYP: &[u8] = b"\0\0\0\x08ftyp";

/// The error of a writer that was to fail.
fn mp4_error(result: Result<Mp4Writer, Error>) -> Error {
    match result {
        Ok(_) => panic!("the MP4 writer was made"),
        Err(e) => e,
    }
}

/// A program of that name on PATH, as `ffmpeg` would be found.
fn on_path(name: &str) -> Option<PathBuf> {
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|dir| dir.join(name))
        .find(|p| p.is_file())
}

/// The frame count and size of a video's stream, from ffprobe.
fn probe(ffprobe: &Path, video: &Path) -> anyhow::Result<String> {
    let out = std::process::Command::new(ffprobe)
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args([
            "-show_entries",
            "stream=codec_name,width,height,nb_read_frames",
        ])
        .args(["-of", "csv=p=0"])
        .arg(video)
        .output()?;
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(String::from_utf8(out.stdout)?.trim().to_owned())
}

/// MP4s through ffmpeg, in one test so that its scripts are all written
/// before any is run (a script open for writing in a child forked
/// meanwhile cannot be executed):
/// (a) no ffmpeg: an error naming the output and what to do, before any
/// file is made; (b) a stand-in ffmpeg that records its arguments and
/// writes an ftyp box and then its input gets every frame's RGB, the size and
/// rate asked, writes the `.partial`, and the file is put in place (an
/// odd size asks ffmpeg to pad); (c) an ffmpeg that fails, early or at the
/// end: its message and status in the error, nothing left; (d) the real
/// ffmpeg when it is on PATH: a video of the frames; (e) a hung ffmpeg
/// stopped and killed; (f) one that leaves a process holding its stderr.
#[test]
fn mp4s_are_written_by_ffmpeg_and_fail_clearly_without_it() -> anyhow::Result<()> {
    let dir = scratch("mp4");
    let size = (64, 48);
    let frames: Vec<Frame> = (0..3)
        .map(|k| banded(size, Some((4 + 6 * k, 10))))
        .collect();
    let args_file = dir.join("args.txt");
    // It starts its output with an 8-byte ftyp box, as an MP4 starts.
    let fake = script(
        &dir.join("fake-ffmpeg"),
        &format!(
            "printf '%s\\n' \"$@\" > '{}'\nfor last; do :; done\n\
             {{ printf '\\000\\000\\000\\010ftyp'; cat; }} > \"$last\"\n",
            args_file.display()
        ),
    )?;
    // Exit 0 having written nothing, or 8 bytes that are not an MP4.
    let empty = script(
        &dir.join("empty-ffmpeg"),
        "for last; do :; done\ncat > /dev/null\n: > \"$last\"\n",
    )?;
    let short = script(
        &dir.join("short-ffmpeg"),
        "for last; do :; done\ncat > /dev/null\nprintf 12345678 > \"$last\"\n",
    )?;
    // One that hangs, reading nothing; one that reads everything and then
    // hangs; one that succeeds but leaves a process holding its stderr.
    let (hung_pid, hung_at_end_pid, left_pid) = (
        dir.join("hung.pid"),
        dir.join("hung-at-end.pid"),
        dir.join("left.pid"),
    );
    let hung = script(
        &dir.join("hung-ffmpeg"),
        &format!("echo $$ > '{}'\nexec sleep 1000\n", hung_pid.display()),
    )?;
    let hung_at_end = script(
        &dir.join("hung-at-end-ffmpeg"),
        &format!(
            "cat > /dev/null\necho $$ > '{}'\nexec sleep 1000\n",
            hung_at_end_pid.display()
        ),
    )?;
    let leaves_a_process = script(
        &dir.join("forking-ffmpeg"),
        &format!(
            "for last; do :; done\n{{ printf '\\000\\000\\000\\010ftyp'; cat; }} > \"$last\"\n\
             sleep 30 &\necho $! > '{}'\n",
            left_pid.display()
        ),
    )?;
    let early = script(
        &dir.join("early-ffmpeg"),
        "echo 'Unknown encoder libx264' >&2\nexit 3\n",
    )?;
    let late = script(
        &dir.join("late-ffmpeg"),
        "cat > /dev/null\necho 'Conversion failed!' >&2\nexit 1\n",
    )?;
    // 64 MiB of noise on stderr, then its last words.
    let flood = script(
        &dir.join("flood-ffmpeg"),
        "cat > /dev/null\nhead -c 67108864 /dev/zero | tr '\\0' x >&2\n\
         echo 'Last words' >&2\nexit 1\n",
    )?;
    // Leaves a process behind that holds its stderr open for 60 s.
    let parent = script(
        &dir.join("parent-ffmpeg"),
        "cat > /dev/null\nsleep 60 &\necho 'Left a child' >&2\nexit 1\n",
    )?;
    let with = |program: &Path, options: &RenderOptions| RenderOptions {
        ffmpeg: program.to_owned(),
        ..options.clone()
    };
    let model = mobile_manipulator_model();
    let trace = dir.join("mm.csv");
    mobile_manipulator_trace(&model, &trace, 8);
    let no_progress = |_: usize, _: usize| ControlFlow::Continue(());

    // (a) No ffmpeg, by path or by name.
    for program in [
        dir.join("no-such-ffmpeg"),
        PathBuf::from("mjcontrol-no-such-ffmpeg"),
    ] {
        let out = dir.join("absent.mp4");
        let err = mp4_error(Mp4Writer::create(
            &out,
            64,
            48,
            10.0,
            Existing::Refuse,
            &program,
        ));
        let options = RenderOptions {
            width: 32,
            height: 24,
            ..RenderOptions::default()
        };
        let rendered =
            render_trace(&model, &trace, &out, &with(&program, &options), no_progress).unwrap_err();
        for err in [err, rendered] {
            assert!(
                matches!(&err, Error::OutputFormat { path, .. } if *path == out),
                "{err:?}"
            );
            let text = err.to_string();
            for words in [
                &out.display().to_string(),
                &program.display().to_string(),
                "install ffmpeg",
                ".gif",
                ".png",
            ] {
                assert!(text.contains(words), "{text:?} lacks {words:?}");
            }
            assert_nothing_at(&out);
        }
    }

    // (b) The stand-in: every frame's bytes, the size and rate asked.
    let out = dir.join("fake.mp4");
    let mut writer = Mp4Writer::create(&out, 64, 48, 12.5, Existing::Refuse, &fake)?;
    for frame in &frames {
        writer.add(frame)?;
    }
    assert_eq!(writer.frames(), 3);
    let err = writer.add(&banded((32, 48), None)).unwrap_err();
    assert!(err.to_string().contains("frames are 64x48"), "{err}");
    assert_eq!(writer.finish()?, out);
    let written = std::fs::read(&out)?;
    assert_eq!(&written[..8], FTYP);
    let written = &written[8..];
    assert_eq!(written.len(), 3 * 64 * 48 * 3);
    assert!(
        written
            == frames
                .iter()
                .flat_map(|f| f.rgb().to_vec())
                .collect::<Vec<u8>>()
    );
    assert!(!partial_path(&out).exists());
    let args = std::fs::read_to_string(&args_file)?;
    let args: Vec<&str> = args.lines().collect();
    let after = |flag: &str| {
        let at = args.iter().position(|a| *a == flag)?;
        args.get(at + 1).copied()
    };
    assert_eq!(after("-f"), Some("rawvideo"), "{args:?}");
    assert_eq!(after("-pix_fmt"), Some("rgb24"), "{args:?}");
    assert_eq!(after("-s"), Some("64x48"), "{args:?}");
    assert_eq!(after("-r"), Some("12.5"), "{args:?}");
    assert_eq!(after("-i"), Some("-"), "{args:?}");
    assert_eq!(after("-c:v"), Some("libx264"), "{args:?}");
    assert!(!args.contains(&"-vf"), "{args:?}");
    let partial = partial_path(&out).display().to_string();
    assert_eq!(args.last(), Some(&partial.as_str()));
    // The file is not replaced unless asked.
    let err = mp4_error(Mp4Writer::create(
        &out,
        64,
        48,
        10.0,
        Existing::Refuse,
        &fake,
    ));
    assert!(err.chain().contains("exists"), "{}", err.chain());
    // Dropped unfinished, the writer leaves nothing.
    let dropped = dir.join("dropped.mp4");
    let mut writer = Mp4Writer::create(&dropped, 64, 48, 10.0, Existing::Refuse, &fake)?;
    writer.add(&frames[0])?;
    drop(writer);
    assert_nothing_at(&dropped);

    // Through render_trace, an odd size: W x H x 3 bytes a frame, padded
    // to even sides by ffmpeg.
    let out = dir.join("trace.mp4");
    let options = RenderOptions {
        width: 33,
        height: 25,
        fps: 25.0,
        ..RenderOptions::default()
    };
    let summary = render_trace(&model, &trace, &out, &with(&fake, &options), no_progress)?;
    assert!(summary.frames > 2, "{}", summary.frames);
    assert_eq!(
        std::fs::metadata(&out)?.len(),
        (8 + summary.frames * 33 * 25 * 3) as u64
    );
    let args = std::fs::read_to_string(&args_file)?;
    let args: Vec<&str> = args.lines().collect();
    let after = |flag: &str| {
        let at = args.iter().position(|a| *a == flag)?;
        args.get(at + 1).copied()
    };
    assert_eq!(after("-s"), Some("33x25"), "{args:?}");
    assert_eq!(after("-r"), Some("25"), "{args:?}");
    assert_eq!(
        after("-vf"),
        Some("pad=ceil(iw/2)*2:ceil(ih/2)*2"),
        "{args:?}"
    );
    // A time is a PNG's; an MP4's rate is 1 to 240.
    for (options, words) in [
        (
            RenderOptions {
                time: Some(0.0),
                ..options.clone()
            },
            "a .gif or .mp4 shows the whole trace",
        ),
        (
            RenderOptions {
                fps: 500.0,
                ..options.clone()
            },
            "1 to 240",
        ),
    ] {
        let out = dir.join("refused.mp4");
        let err =
            render_trace(&model, &trace, &out, &with(&fake, &options), no_progress).unwrap_err();
        assert!(err.to_string().contains(words), "{err}");
        assert_nothing_at(&out);
    }

    // (c) An ffmpeg that fails: early (while frames are piped, or at the
    // end if they all fit in the pipe) or after reading them all.
    let out = dir.join("failed.mp4");
    let mut writer = Mp4Writer::create(&out, 64, 48, 10.0, Existing::Refuse, &early)?;
    let mut failed = None;
    for _ in 0..200 {
        if let Err(e) = writer.add(&frames[0]) {
            failed = Some(e);
            break;
        }
    }
    let err = match failed {
        Some(e) => {
            // The writer is done; finishing says so.
            assert!(writer.finish().is_err());
            e
        }
        None => writer.finish().unwrap_err(),
    };
    let chain = err.chain();
    assert!(
        chain.contains("Unknown encoder libx264") && chain.contains("exit status: 3"),
        "{chain}"
    );
    assert_nothing_at(&out);
    let mut writer = Mp4Writer::create(&out, 64, 48, 10.0, Existing::Refuse, &late)?;
    for frame in &frames {
        writer.add(frame)?;
    }
    let chain = writer.finish().unwrap_err().chain();
    assert!(
        chain.contains("Conversion failed!") && chain.contains("exit status: 1"),
        "{chain}"
    );
    assert_nothing_at(&out);
    // A flood is kept to its end: the message holds the last words and
    // at most FFMPEG_STDERR_KEPT (4 KiB) of the rest.
    let mut writer = Mp4Writer::create(&out, 64, 48, 10.0, Existing::Refuse, &flood)?;
    writer.add(&frames[0])?;
    let chain = writer.finish().unwrap_err().chain();
    assert!(
        chain.contains("Last words"),
        "{}",
        &chain[chain.len() - 200..]
    );
    assert!(chain.len() < 8192, "{} bytes of error", chain.len());
    assert_nothing_at(&out);
    // A child left holding stderr does not hold up the error.
    let started = std::time::Instant::now();
    let mut writer = Mp4Writer::create(&out, 64, 48, 10.0, Existing::Refuse, &parent)?;
    writer.add(&frames[0])?;
    let chain = writer.finish().unwrap_err().chain();
    assert!(chain.contains("Left a child"), "{chain}");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(30),
        "waited {:?} for the grandchild",
        started.elapsed()
    );
    assert_nothing_at(&out);

    // An ffmpeg that exits 0 without writing an MP4 (nothing, or 8 bytes
    // with no ftyp box) fails, saying so; nothing is left.
    for (program, size) in [(&empty, 0), (&short, 8)] {
        let mut writer = Mp4Writer::create(&out, 64, 48, 10.0, Existing::Refuse, program)?;
        writer.add(&frames[0])?;
        let chain = writer.finish().unwrap_err().chain();
        assert!(
            chain.contains(&format!("exited successfully but wrote {size} bytes"))
                && chain.contains("not an MP4"),
            "{chain}"
        );
        assert_nothing_at(&out);
    }

    // (e) A hung ffmpeg stops the video when the stop check says so,
    // while frames are piped or at the end, and is killed: none is left
    // running (it once needed a second Ctrl-C and was left orphaned).
    let pid_of = |file: &Path| -> anyhow::Result<String> {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            if let Ok(pid) = std::fs::read_to_string(file) {
                if pid.ends_with('\n') {
                    return Ok(pid.trim().to_owned());
                }
            }
            anyhow::ensure!(
                Instant::now() < deadline,
                "{} never started",
                file.display()
            );
            std::thread::sleep(Duration::from_millis(10));
        }
    };
    let running = |pid: &str| Path::new(&format!("/proc/{pid}")).exists();
    let out = dir.join("hung.mp4");
    let mut writer = Mp4Writer::create(&out, 64, 48, 10.0, Existing::Refuse, &hung)?;
    let pid = pid_of(&hung_pid)?;
    let (started, mut asked) = (Instant::now(), 0);
    let mut stop = || {
        asked += 1;
        started.elapsed() > Duration::from_millis(300)
    };
    // 64 KB of pipe hold 7 frames; the 8th waits for ffmpeg.
    let mut result = Ok(());
    for _ in 0..100 {
        result = writer.add_until(&frames[0], &mut stop);
        if result.is_err() {
            break;
        }
    }
    let err = result.unwrap_err();
    assert!(matches!(err, Error::Stopped { .. }), "{err:?}");
    assert!(err.to_string().contains("took no input"), "{err}");
    assert!(asked > 1, "asked {asked} times");
    assert!(!running(&pid), "ffmpeg {pid} still runs");
    drop(writer);
    assert_nothing_at(&out);
    let mut writer = Mp4Writer::create(&out, 64, 48, 10.0, Existing::Refuse, &hung_at_end)?;
    for frame in &frames {
        writer.add(frame)?;
    }
    let started = Instant::now();
    let err = writer
        .finish_until(|| started.elapsed() > Duration::from_millis(300))
        .unwrap_err();
    assert!(matches!(err, Error::Stopped { .. }), "{err:?}");
    assert!(err.to_string().contains("while ffmpeg finished"), "{err}");
    let pid = pid_of(&hung_at_end_pid)?;
    assert!(!running(&pid), "ffmpeg {pid} still runs");
    assert_nothing_at(&out);

    // (f) A process ffmpeg leaves behind with its stderr open is not
    // waited for (render once waited for it to close the pipe).
    let out = dir.join("left.mp4");
    let mut writer = Mp4Writer::create(&out, 64, 48, 10.0, Existing::Refuse, &leaves_a_process)?;
    writer.add(&frames[0])?;
    let started = Instant::now();
    writer.finish()?;
    let took = started.elapsed();
    let left = pid_of(&left_pid)?;
    let _ = std::process::Command::new("kill").arg(&left).status();
    assert!(took < Duration::from_secs(10), "finish took {took:?}");
    assert!(std::fs::read(&out)?.starts_with(FTYP));

    // (d) The real ffmpeg.
    let Some(ffmpeg) = on_path("ffmpeg") else {
        println!("note: no ffmpeg on PATH: a real MP4 encode is not tested");
        let _ = std::fs::remove_dir_all(&dir);
        return Ok(());
    };
    for (w, h) in [(64, 48), (33, 25)] {
        let out = dir.join(format!("real-{w}x{h}.mp4"));
        let mut writer =
            Mp4Writer::create(&out, w, h, 10.0, Existing::Refuse, Path::new("ffmpeg"))?;
        for k in 0..10 {
            let rgb = (0..w * h)
                .flat_map(|i| [(i % w * 4) as u8, (i / w * 8) as u8, (20 * k) as u8])
                .collect();
            writer.add(&Frame::from_rgb(w, h, rgb)?)?;
        }
        writer.finish()?;
        let bytes = std::fs::read(&out)?;
        assert_eq!(&bytes[4..8], b"ftyp", "{} is not an MP4", ffmpeg.display());
        assert!(!partial_path(&out).exists());
        match on_path("ffprobe") {
            Some(ffprobe) => {
                let even = (w + w % 2, h + h % 2);
                assert_eq!(
                    probe(&ffprobe, &out)?,
                    format!("h264,{},{},10", even.0, even.1)
                );
            }
            None => println!("note: no ffprobe on PATH: the MP4's frames are not counted"),
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

// ---- 5. the tracking camera ---------------------------------------------

/// After the base slides 1 m along +x, a camera tracking mobilebase0_base
/// shows the robot where it was in the frame, while a fixed free camera
/// sees it move by about the projected shift of the base's centre of mass.
#[test]
fn a_tracking_camera_keeps_the_moved_base_in_view() -> anyhow::Result<()> {
    let (width, height) = (160, 120);
    let model = mobile_manipulator_model();
    let mut sim = at_home(&model);
    let base = sim.model().body_id("mobilebase0_base")?;
    let forward = sim
        .model()
        .joint_qpos_addr(sim.model().joint_id("mobilebase0_joint_mobile_forward")?)?;
    // Seen from -y (azimuth 90 looks along +y), so +x is the frame's right.
    let orbit = Orbit {
        distance: Some(3.0),
        azimuth: 90.0,
        elevation: -20.0,
    };
    let tracking = Camera::Tracking {
        body: "mobilebase0_base".into(),
        orbit,
    };
    let com_before = sim.subtree_com(base)?;
    let fixed = free_camera(com_before, 3.0, orbit.azimuth, orbit.elevation);
    let fixed_pinhole = Pinhole::free(
        com_before,
        3.0,
        orbit.azimuth,
        orbit.elevation,
        (width, height),
    );
    let mut renderer = Renderer::new(&model, width, height)?;

    let track_before = renderer.render(&sim, &tracking)?.clone();
    let fixed_before = renderer.render(&sim, &fixed)?.clone();
    // At home the tracking camera looks at the same point as the fixed one.
    assert_eq!(track_before, fixed_before);

    let slide = 1.0;
    sim.qpos_mut()[forward] += slide;
    sim.forward()?;
    let com_after = sim.subtree_com(base)?;
    assert!((com_after - com_before - Vector3::x() * slide).norm() < 1e-9);
    let track_after = renderer.render(&sim, &tracking)?.clone();
    let fixed_after = renderer.render(&sim, &fixed)?.clone();

    // The tracked centre of mass projects to the frame's centre, as the
    // camera looks at it; in the fixed camera it moves right by
    // slide * f / depth (it slides across the view at a constant depth).
    let tracked = Pinhole::free(
        com_after,
        3.0,
        orbit.azimuth,
        orbit.elevation,
        (width, height),
    );
    let (tx, ty) = tracked.project(com_after);
    assert!((tx - 80.0).abs() < 1e-9 && (ty - 60.0).abs() < 1e-9);
    let (fx, fy) = fixed_pinhole.project(com_after);
    let expected = slide * fixed_pinhole.focal() / fixed_pinhole.depth(com_before);
    assert!(
        (fx - 80.0 - expected).abs() < 1e-6 && (fy - 60.0).abs() < 1e-6,
        "{fx} {fy}"
    );

    // The arm (the bright pixels): in place in the tracking camera; in the
    // fixed one, moved as the arm's own centre of mass projects (above the
    // base's, so nearer this camera looking down, and moved further).
    let (_, x0, y0) = centroid(&track_before, arm_weight);
    let (_, x1, y1) = centroid(&track_after, arm_weight);
    assert!(
        (x1 - x0).abs() < 1.0 && (y1 - y0).abs() < 1.0,
        "tracking: the arm moved from ({x0:.1}, {y0:.1}) to ({x1:.1}, {y1:.1})"
    );
    let arm = sim.model().body_id("robot0_link0")?;
    let arm_after = sim.subtree_com(arm)?;
    let arm_before = arm_after - Vector3::x() * slide;
    let predicted = fixed_pinhole.project(arm_after).0 - fixed_pinhole.project(arm_before).0;
    let (_, x2, y2) = centroid(&fixed_after, arm_weight);
    let shift = x2 - x0;
    assert!(
        (shift - predicted).abs() < 2.0 && (y2 - y0).abs() < 2.0,
        "fixed: the arm moved {shift:.1} px right (predicted {predicted:.1}), {:.1} down",
        y2 - y0
    );
    assert!(shift > 30.0, "{shift}");
    // The floor moved under the tracked robot: the frames differ.
    assert_ne!(track_before, track_after);
    Ok(())
}

// ---- 6. several renderers ------------------------------------------------

/// The box's frame at its rest pose and the mobile manipulator's at home,
/// each drawn by a renderer alone, then dropped.
fn frames_alone(size: (u32, u32)) -> anyhow::Result<(Frame, Frame)> {
    let sim = box_sim();
    let boxed = Renderer::new(sim.model(), size.0, size.1)?
        .render(&sim, &Camera::Model("front".into()))?
        .clone();
    let model = mobile_manipulator_model();
    let mm = at_home(&model);
    let arm = Renderer::new(&model, size.0, size.1)?
        .render(&mm, &Camera::default())?
        .clone();
    Ok((boxed, arm))
}

/// Two renderers of two models on one thread, their renders interleaved,
/// each draw what a renderer alone draws; one dropped leaves the other
/// drawing the same; a renderer made again after a drop draws the same.
#[test]
fn two_renderers_on_one_thread_each_draw_what_one_alone_does() -> anyhow::Result<()> {
    let size = (64, 48);
    let (box_alone, arm_alone) = frames_alone(size)?;
    assert_ne!(box_alone, arm_alone);
    // The frame is the box's, not an empty one.
    assert!(is_box_colour(box_alone.pixel(32, 24).unwrap()));

    let sim = box_sim();
    let model = mobile_manipulator_model();
    let mm = at_home(&model);
    let mut box_renderer = Renderer::new(sim.model(), size.0, size.1)?;
    let mut arm_renderer = Renderer::new(&model, size.0, size.1)?;
    for _ in 0..3 {
        assert_eq!(
            box_renderer.render(&sim, &Camera::Model("front".into()))?,
            &box_alone
        );
        assert_eq!(arm_renderer.render(&mm, &Camera::default())?, &arm_alone);
    }
    // Dropping one (its context made current, then released) leaves the
    // other's intact.
    drop(box_renderer);
    assert_eq!(arm_renderer.render(&mm, &Camera::default())?, &arm_alone);
    // Made again, and again: the same frames.
    for _ in 0..3 {
        let mut again = Renderer::new(sim.model(), size.0, size.1)?;
        assert_eq!(
            again.render(&sim, &Camera::Model("front".into()))?,
            &box_alone
        );
        assert_eq!(arm_renderer.render(&mm, &Camera::default())?, &arm_alone);
    }
    Ok(())
}

/// Set in the child process that [`renderers_made_and_dropped_do_not_leak`]
/// runs its measurement in.
const LEAK_CHILD: &str = "MJCONTROL_RENDER_LEAK_CHILD";

/// Renderers made and dropped many times do not grow the process: one
/// leaked renderer (its OpenGL context and MuJoCo's GPU context and scene)
/// keeps tens of MB resident with llvmpipe. Measured in a child process of
/// this test alone, so that the other tests' renderers do not count.
#[test]
fn renderers_made_and_dropped_do_not_leak() -> anyhow::Result<()> {
    if std::env::var_os(LEAK_CHILD).is_none() {
        let out = std::process::Command::new(std::env::current_exe()?)
            .args([
                "render::renderers_made_and_dropped_do_not_leak",
                "--exact",
                "--test-threads=1",
                "--nocapture",
            ])
            .env(LEAK_CHILD, "1")
            .output()?;
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "{text}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(text.contains("1 passed"), "{text}");
        return Ok(());
    }
    let model = mobile_manipulator_model();
    let sim = at_home(&model);
    let make_and_drop = || -> anyhow::Result<()> {
        let mut renderer = Renderer::new(&model, 64, 48)?;
        renderer.render(&sim, &Camera::default())?;
        Ok(())
    };
    // Warm up: libEGL and the driver load, and their caches fill.
    for _ in 0..2 {
        make_and_drop()?;
    }
    let Some(before) = resident_kb() else {
        return Ok(()); // No /proc here: nothing to measure.
    };
    let cycles = 8;
    for _ in 0..cycles {
        make_and_drop()?;
    }
    let grown = resident_kb().unwrap().saturating_sub(before);
    assert!(
        grown < 20 * 1024,
        "{grown} kB more resident after {cycles} renderers made and dropped"
    );
    Ok(())
}

/// The resident set size of this process, kB (Linux's /proc).
fn resident_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Renderers on two threads at once (each makes its own) draw what one
/// alone draws on the test's thread.
#[test]
fn renderers_on_two_threads_at_once_both_work() -> anyhow::Result<()> {
    let size = (64, 48);
    let (box_alone, arm_alone) = frames_alone(size)?;
    let rounds = 5;
    let (boxes, arms) = std::thread::scope(|s| {
        let boxes = s.spawn(|| -> anyhow::Result<Vec<Frame>> {
            let sim = box_sim();
            let mut renderer = Renderer::new(sim.model(), size.0, size.1)?;
            let camera = Camera::Model("front".into());
            (0..rounds)
                .map(|_| Ok(renderer.render(&sim, &camera)?.clone()))
                .collect()
        });
        let arms = s.spawn(|| -> anyhow::Result<Vec<Frame>> {
            let model = mobile_manipulator_model();
            let mm = at_home(&model);
            let mut renderer = Renderer::new(&model, size.0, size.1)?;
            (0..rounds)
                .map(|_| Ok(renderer.render(&mm, &Camera::default())?.clone()))
                .collect()
        });
        (boxes.join().unwrap(), arms.join().unwrap())
    });
    let (boxes, arms) = (boxes?, arms?);
    assert_eq!(boxes.len(), rounds);
    assert_eq!(arms.len(), rounds);
    for (b, a) in boxes.iter().zip(&arms) {
        assert_eq!(b, &box_alone);
        assert_eq!(a, &arm_alone);
    }
    Ok(())
}

/// A lit sphere in front of the box scene's camera, with `quality` as the
/// model's `<visual><quality>` attributes.
fn sphere_xml(quality: &str) -> String {
    format!(
        r#"<mujoco><visual><quality {quality}/></visual>
  <worldbody><light pos="0 -1 1" dir="0 1 -1"/>
    <camera name="front" pos="0 -1 0" xyaxes="1 0 0 0 0 1"/>
    <geom type="sphere" size="0.3" rgba="0.2 0.6 0.9 1"/></worldbody></mujoco>"#
    )
}

/// Tessellation finer than a frame can show is capped before MuJoCo
/// allocates it (without the cap, 100000 x 100000 slices and stacks grow
/// the process by gigabytes inside the GL driver and crash it under a
/// memory limit): the frame is the one at the cap.
#[test]
fn quality_settings_beyond_what_a_frame_shows_are_capped() -> anyhow::Result<()> {
    let frame = |quality: &str| -> anyhow::Result<Frame> {
        let mut sim = MjSim::from_xml_str(&sphere_xml(quality))?;
        sim.forward()?;
        let mut renderer = Renderer::new(sim.model(), 64, 48)?;
        Ok(renderer
            .render(&sim, &Camera::Model("front".into()))?
            .clone())
    };
    let huge = frame(r#"numslices="100000" numstacks="100000" numquads="100000""#)?;
    let capped = frame(r#"numslices="512" numstacks="512" numquads="512""#)?;
    let coarse = frame(r#"numslices="3" numstacks="2""#)?;
    assert_eq!(huge, capped);
    assert_ne!(huge, coarse, "the quality settings do reach the frame");
    Ok(())
}
