//! Offscreen rendering: frames per second of `Renderer::render` on the
//! mobile manipulator at 480x360 (`mjcontrol render`'s default) and
//! 640x480, and beside it the cost of adding each frame to a GIF
//! (`GifWriter::add`: mapping to the GIF's one palette, frame
//! differencing and LZW), which must not cost more than the rendering.
//! The arm moves against a still floor here, so few pixels change a
//! frame; the demo's camera follows the base and the floor moves in every
//! frame, which costs about twice as much.
//!
//!     cargo bench --bench render
//!
//! Per size: one renderer, a few frames to warm up, then rounds that each
//! render FRAMES frames (the arm in a different pose every frame, set by
//! qpos and mj_forward, as `render` replays a trace) and add them to a
//! GIF, timed separately. Shown: the median over rounds, per frame.

use std::path::Path;
use std::time::Instant;

use mjcontrol::files::Existing;
use mjcontrol::render::files::GifWriter;
use mjcontrol::render::{Camera, Frame, Renderer};
use mjcontrol::MjSim;

mod common;
use common::ASSETS;

const FRAMES: usize = 20;
const ROUNDS: usize = 5;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The arm's pose for frame `k`: joints 1, 2 and 4 swing.
fn pose(sim: &mut MjSim, home: &[f64], k: usize) {
    let s = (0.3 * k as f64).sin();
    sim.qpos_mut().copy_from_slice(home);
    for (joint, amplitude) in [(3, 0.8), (4, 0.5), (6, -0.6)] {
        sim.qpos_mut()[joint] += amplitude * s;
    }
    sim.forward().unwrap();
}

fn main() {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let home = sim.qpos().to_vec();
    let camera = Camera::default();
    let gif_path = std::env::temp_dir().join(format!("mjcontrol-bench-{}.gif", std::process::id()));

    println!("mobile_manipulator.xml, {FRAMES} frames a round, median of {ROUNDS} rounds");
    println!(
        "{:<10} {:>12} {:>12} {:>14} {:>12}",
        "size", "render", "frames/s", "GIF add", "GIF/render"
    );
    for (width, height) in [(480, 360), (640, 480)] {
        let mut renderer = Renderer::new(sim.model(), width, height).unwrap();
        for k in 0..3 {
            pose(&mut sim, &home, k);
            renderer.render(&sim, &camera).unwrap();
        }
        let (mut render_times, mut gif_times) = (Vec::new(), Vec::new());
        for _ in 0..ROUNDS {
            let mut frames: Vec<Frame> = Vec::with_capacity(FRAMES);
            let start = Instant::now();
            for k in 0..FRAMES {
                pose(&mut sim, &home, k);
                frames.push(renderer.render(&sim, &camera).unwrap().clone());
            }
            render_times.push(start.elapsed().as_secs_f64() / FRAMES as f64);

            let mut gif = GifWriter::create(
                Path::new(&gif_path),
                width,
                height,
                10.0,
                Existing::ReplaceFile,
            )
            .unwrap();
            let start = Instant::now();
            for frame in &frames {
                gif.add(frame).unwrap();
            }
            gif_times.push(start.elapsed().as_secs_f64() / FRAMES as f64);
            gif.finish().unwrap();
        }
        let (render, gif) = (median(render_times), median(gif_times));
        println!(
            "{:<10} {:>9.1} ms {:>12.1} {:>11.1} ms {:>12.2}",
            format!("{width}x{height}"),
            render * 1e3,
            1.0 / render,
            gif * 1e3,
            gif / render
        );
    }
    let _ = std::fs::remove_file(&gif_path);
}
