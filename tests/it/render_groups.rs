//! Which geoms and sites a frame draws, by group, against real (headless
//! EGL) rendering: robosuite's view by default on a model that follows its
//! convention (collision geoms in group 0 hidden, visual ones in group 1
//! drawn, no site), MuJoCo's on one that does not, chosen groups through
//! `Renderer::set_visibility` and `render_trace`, sites of alpha 0 never
//! drawn.
//!
//! Every geom and site is lit by its emission alone (no light, a black
//! headlight), so a pixel is exactly its colour; positions come from the
//! MJCF and MuJoCo's pinhole camera (the camera looks along +y from
//! y = -2, vertical field of view 40 degrees).

use std::ops::ControlFlow;
use std::sync::Arc;

use mjcontrol::render::files::{render_trace, RenderOptions};
use mjcontrol::render::{Camera, Frame, Groups, Renderer, Visibility};
use mjcontrol::{MjModel, MjSim};

const RED: [u8; 3] = [255, 0, 0];
const GREEN: [u8; 3] = [0, 255, 0];
const BLUE: [u8; 3] = [0, 0, 255];
const BLACK: [u8; 3] = [0, 0, 0];

/// Frame size; the camera's focal length is (H/2) / tan(20 deg) = 65.9 px.
const W: u32 = 64;
const H: u32 = 48;
/// The centre pixel, where the box (near) and the sphere (behind it) are.
const CENTRE: (u32, u32) = (32, 24);
/// Where the marker site at x = 0.6 m, 2 m from the camera, is drawn:
/// 0.6 / 2 * 65.9 = 19.8 px right of the centre.
const MARKER: (u32, u32) = (52, 24);

/// A robosuite-style scene: a red collision box (group 0) in front of a
/// green visual sphere (group 1), a blue marker site (group 2) to the
/// right, and a site of alpha 0 (robosuite's invisible colour) in front of
/// everything, large enough to cover the frame.
const SCENE: &str = r#"<mujoco model="groups">
  <visual><headlight ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/></visual>
  <asset>
    <material name="red" rgba="1 0 0 1" emission="1" specular="0" shininess="0"/>
    <material name="green" rgba="0 1 0 1" emission="1" specular="0" shininess="0"/>
    <material name="blue" rgba="0 0 1 1" emission="1" specular="0" shininess="0"/>
  </asset>
  <worldbody>
    <camera name="front" pos="0 -2 0" xyaxes="1 0 0 0 0 1" fovy="40"/>
    <geom name="collision" type="box" size="0.3 0.01 0.3" pos="0 -0.5 0" group="0" material="red"/>
    <geom name="visual" type="sphere" size="0.2" group="1" material="green"/>
    <site name="marker" type="sphere" size="0.1" pos="0.6 0 0" group="2" material="blue"/>
    <site name="invisible" type="box" size="1 0.01 1" pos="0 -1 0" rgba="0 0 1 0"/>
    <body name="slider">
      <joint name="s" type="slide" axis="0 0 1"/>
      <geom type="sphere" size="0.01" pos="0 3 0" group="1" material="green"/>
    </body>
  </worldbody>
</mujoco>"#;

fn scene() -> MjSim {
    let mut sim = MjSim::from_xml_str(SCENE).expect("the scene loads");
    sim.forward().unwrap();
    sim
}

/// A frame of `sim` from the front camera, drawn with `visibility`.
fn drawn(renderer: &mut Renderer, sim: &MjSim, visibility: Visibility) -> Frame {
    renderer.set_visibility(visibility);
    assert_eq!(renderer.visibility(), visibility);
    renderer
        .render(sim, &Camera::Model("front".into()))
        .unwrap()
        .clone()
}

fn at(frame: &Frame, (x, y): (u32, u32)) -> [u8; 3] {
    frame.pixel(x, y).unwrap()
}

fn groups(list: &[u32]) -> Groups {
    Groups::of(list).unwrap()
}

#[test]
fn robosuites_collision_group_and_sites_are_hidden_by_default_and_groups_can_be_chosen() {
    let sim = scene();
    assert_eq!(Visibility::for_model(sim.model()), Visibility::ROBOSUITE);
    let mut renderer = Renderer::new(sim.model(), W, H).unwrap();
    assert_eq!(renderer.visibility(), Visibility::ROBOSUITE);

    // Default: the visual sphere, not the collision box in front of it;
    // no marker site.
    let default = renderer
        .render(&sim, &Camera::Model("front".into()))
        .unwrap()
        .clone();
    assert_eq!(at(&default, CENTRE), GREEN);
    assert_eq!(at(&default, MARKER), BLACK);
    assert_eq!(drawn(&mut renderer, &sim, Visibility::ROBOSUITE), default);

    // MuJoCo's default groups (what was drawn before): the box hides the
    // sphere and the marker shows.
    let mujoco = drawn(&mut renderer, &sim, Visibility::MUJOCO_DEFAULT);
    assert_eq!(at(&mujoco, CENTRE), RED);
    assert_eq!(at(&mujoco, MARKER), BLUE);

    // Group by group.
    let only = |geoms: &[u32], sites: &[u32]| Visibility {
        geom_groups: groups(geoms),
        site_groups: groups(sites),
    };
    let collision = drawn(&mut renderer, &sim, only(&[0], &[]));
    assert_eq!(at(&collision, CENTRE), RED);
    assert_eq!(at(&collision, MARKER), BLACK);
    let nothing = drawn(&mut renderer, &sim, only(&[], &[]));
    assert!(nothing.rgb().iter().all(|&c| c == 0), "an empty frame");
    let marker_only = drawn(&mut renderer, &sim, only(&[], &[2]));
    assert_eq!(at(&marker_only, MARKER), BLUE);
    assert_eq!(at(&marker_only, CENTRE), BLACK);
    // Groups 3 to 5 hold nothing here.
    assert_eq!(
        drawn(&mut renderer, &sim, only(&[3, 4, 5], &[3, 4, 5])),
        nothing
    );

    // The site of alpha 0, in front of everything, is never drawn: all
    // site groups on draw exactly what the marker's group alone does
    // (were it drawn transparent, its depth would still hide what is
    // behind it).
    let all_sites = drawn(&mut renderer, &sim, only(&[], &[0, 1, 2, 3, 4, 5]));
    assert_eq!(all_sites, marker_only);
    let everything = drawn(
        &mut renderer,
        &sim,
        Visibility {
            geom_groups: Groups::ALL,
            site_groups: Groups::ALL,
        },
    );
    assert_eq!(everything, mujoco);
}

#[test]
fn a_model_without_robosuites_groups_draws_mujocos_default() {
    // All geoms in group 0 (MuJoCo's default group): hiding it would draw
    // nothing.
    let xml = SCENE
        .replace(r#"group="1""#, r#"group="0""#)
        .replace(r#"group="2""#, r#"group="0""#);
    let sim = {
        let mut sim = MjSim::from_xml_str(&xml).unwrap();
        sim.forward().unwrap();
        sim
    };
    assert_eq!(
        Visibility::for_model(sim.model()),
        Visibility::MUJOCO_DEFAULT
    );
    let mut renderer = Renderer::new(sim.model(), W, H).unwrap();
    assert_eq!(renderer.visibility(), Visibility::MUJOCO_DEFAULT);
    let frame = renderer
        .render(&sim, &Camera::Model("front".into()))
        .unwrap();
    assert_eq!(at(frame, CENTRE), RED);
    assert_eq!(at(frame, MARKER), BLUE);
}

#[test]
fn render_trace_draws_the_groups_asked_for() -> anyhow::Result<()> {
    let dir = std::env::temp_dir().join(format!("mjcontrol-it-groups-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let model = Arc::new(MjModel::from_xml_str(SCENE)?);
    let trace = dir.join("t.csv");
    std::fs::write(
        &trace,
        "policy_step,substep,time,qpos_0,qvel_0\n0,0,0,0,0\n",
    )?;
    let png = |name: &str, visibility: Option<Visibility>| -> anyhow::Result<Frame> {
        let out = dir.join(name);
        let options = RenderOptions {
            width: W,
            height: H,
            camera: Camera::Model("front".into()),
            visibility,
            ..RenderOptions::default()
        };
        render_trace(&model, &trace, &out, &options, |_, _| {
            ControlFlow::Continue(())
        })?;
        let decoder = png::Decoder::new(std::fs::File::open(&out)?);
        let mut reader = decoder.read_info()?;
        let mut rgb = vec![0; reader.output_buffer_size()];
        reader.next_frame(&mut rgb)?;
        Ok(Frame::from_rgb(W, H, rgb)?)
    };
    let default = png("default.png", None)?;
    assert_eq!(at(&default, CENTRE), GREEN);
    assert_eq!(at(&default, MARKER), BLACK);
    let chosen = png(
        "chosen.png",
        Some(Visibility {
            geom_groups: groups(&[0]),
            site_groups: groups(&[2]),
        }),
    )?;
    assert_eq!(at(&chosen, CENTRE), RED);
    assert_eq!(at(&chosen, MARKER), BLUE);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

#[test]
fn groups_are_parsed_from_lists_and_bad_ones_name_the_choices() {
    assert_eq!("1,2".parse::<Groups>().unwrap(), groups(&[1, 2]));
    assert_eq!(" 0 , 5 ,0".parse::<Groups>().unwrap(), groups(&[0, 5]));
    assert_eq!("all".parse::<Groups>().unwrap(), Groups::ALL);
    assert_eq!("none".parse::<Groups>().unwrap(), Groups::NONE);
    assert_eq!(groups(&[2, 0]).to_string(), "0,2");
    assert_eq!(Groups::NONE.to_string(), "none");
    assert_eq!(Groups::ALL.to_string(), "0,1,2,3,4,5");
    assert_eq!(groups(&[1, 2]).iter().collect::<Vec<_>>(), [1, 2]);
    for bad in ["6", "-1", "", "1,,2", "x", "1;2", "0.5"] {
        let err = bad.parse::<Groups>().unwrap_err().to_string();
        assert!(
            err.contains("0 to 5") && err.contains("all or none"),
            "{bad:?}: {err}"
        );
    }
    let err = "1,7".parse::<Groups>().unwrap_err().to_string();
    assert!(err.starts_with("group \"7\""), "{err}");
    assert!(Groups::of(&[6]).is_err());
}
