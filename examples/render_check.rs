use mjcontrol::render::{files, Camera, Renderer};
use mjcontrol::MjSim;
fn main() -> anyhow::Result<()> {
    let model = std::env::args()
        .nth(1)
        .unwrap_or("assets/mobile_manipulator.xml".into());
    let mut sim = MjSim::from_xml_path(&model)?;
    if sim.nkey() > 0 {
        sim.reset_to_keyframe(0usize)?;
    }
    sim.forward()?;
    let t = std::time::Instant::now();
    let mut r = Renderer::new(sim.model(), 480, 360)?;
    eprintln!("new {:?}", t.elapsed());
    for i in 0..3 {
        let t = std::time::Instant::now();
        let f = r.render(&sim, &Camera::default())?;
        eprintln!("render {i} {:?}", t.elapsed());
        if i == 2 {
            files::write_png(
                std::path::Path::new("/tmp/r/out.png"),
                f,
                mjcontrol::trace::Existing::ReplaceFile,
            )?;
        }
    }
    Ok(())
}
