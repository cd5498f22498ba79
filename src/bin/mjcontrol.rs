//! `mjcontrol`: robosuite's control stack on MuJoCo, from the command
//! line; `mjcontrol` alone runs the demo. The command line is the library's
//! [`mjcontrol::cli`], with robosuite's controller types.

fn main() {
    mjcontrol::cli::main()
}
