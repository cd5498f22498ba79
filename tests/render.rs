use mjcontrol::config::ControllerConfig;
use mjcontrol::render::files::write_png;
use mjcontrol::render::{Camera, Orbit, Renderer};
use mjcontrol::trace::Existing;
use mjcontrol::MjSim;
use std::path::Path;

#[test]
fn explore() -> anyhow::Result<()> {
    let mut sim = MjSim::from_xml_path("assets/mobile_manipulator.xml")?;
    sim.reset_to_keyframe("home")?;
    sim.forward()?;
    let mut control = ControllerConfig::from_path("assets/configs/mobile_manipulator.json")?
        .build_loop(&sim, None)?;
    let mut r = Renderer::new(sim.model(), 160, 120)?;
    let cam = Camera::default();
    let a = r.render(&sim, &cam)?.clone();
    write_png(Path::new("/tmp/rtest/mm0.png"), &a, Existing::ReplaceFile)?;
    let flange = sim.site_id("robot0_flange")?;
    println!("flange {:?}", sim.site_xpos(flange)?);
    let action = [0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..10 {
        control.policy_step(&mut sim, &action)?;
    }
    println!("flange {:?} qpos {:?}", sim.site_xpos(flange)?, sim.qpos());
    let b = r.render(&sim, &cam)?.clone();
    write_png(Path::new("/tmp/rtest/mm1.png"), &b, Existing::ReplaceFile)?;
    let diff = a
        .rgb()
        .chunks(3)
        .zip(b.rgb().chunks(3))
        .filter(|(p, q)| p != q)
        .count();
    println!("diff {diff}");
    let big = Renderer::new(sim.model(), 480, 360)?
        .render(
            &sim,
            &Camera::Free {
                lookat: None,
                orbit: Orbit::default(),
            },
        )?
        .clone();
    write_png(
        Path::new("/tmp/rtest/mmbig.png"),
        &big,
        Existing::ReplaceFile,
    )?;
    Ok(())
}
