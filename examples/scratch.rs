use mjcontrol::sim::MjSim;
fn main() {
    let mut s = MjSim::from_xml_path("assets/arm7.xml").unwrap();
    println!("{:?}", s.load_warning());
    s.reset_to_keyframe("home").unwrap();
    s.forward().unwrap();
    let f = s.site_xpos(s.site_id("flange").unwrap()).unwrap();
    println!("flange {:?} bias {:?}", f, s.qfrc_bias());
    let mut m = vec![0.0; 49];
    s.full_mass_matrix(&mut m).unwrap();
    for i in 0..7 {
        print!("{:.3} ", m[i * 8]);
    }
    println!();
    // ready pose forward kinematics known: ee approx (0.307, 0, 0.59) for flange at home
}
