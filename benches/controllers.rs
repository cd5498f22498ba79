//! Controller calls and whole policy steps, against bare MuJoCo stepping.
//!
//!     cargo bench --bench controllers
//!
//! Per model (arm7, mobile base, mobile manipulator): `run_controller` and
//! `set_goal` alone, then one policy step through `ControlLoop` against the
//! same number of bare `mj_step1` + `mj_step2` calls on the same model.
//! Measured apart, the two policy-step figures differ by less than their
//! noise; `benches/loop_overhead.rs` times them side by side for the
//! overhead itself.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::{
    Controller, JointVelocityConfig, JointVelocityController, MobileBaseConfig,
    MobileBaseJointVelocityController,
};
use mjcontrol::ControlLoop;

mod common;
use common::{restart, sim, ASSETS};

fn controller_calls(c: &mut Criterion) {
    let arm_sim = sim("arm7.xml");
    let joints = [
        "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
    ];
    let mut arm = JointVelocityController::new(
        &arm_sim,
        &joints,
        JointVelocityConfig::robosuite_default_json(),
    )
    .unwrap();
    let action = [0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1];
    arm.set_goal(&arm_sim, &action).unwrap();
    c.bench_function("arm7/run_controller", |b| {
        b.iter(|| black_box(arm.run_controller(black_box(&arm_sim)).unwrap()[0]))
    });
    c.bench_function("arm7/set_goal", |b| {
        b.iter(|| {
            arm.set_goal(black_box(&arm_sim), black_box(&action))
                .unwrap()
        })
    });

    let base_sim = sim("mobile_base.xml");
    let base_joints = [
        "joint_mobile_forward",
        "joint_mobile_side",
        "joint_mobile_yaw",
    ];
    let mut base = MobileBaseJointVelocityController::new(
        &base_sim,
        &base_joints,
        MobileBaseConfig::default(),
    )
    .unwrap();
    let base_action = [0.5, -0.2, 0.3];
    base.set_goal(&base_sim, &base_action).unwrap();
    c.bench_function("mobile_base/run_controller", |b| {
        b.iter(|| black_box(base.run_controller(black_box(&base_sim)).unwrap()[0]))
    });
    c.bench_function("mobile_base/set_goal", |b| {
        b.iter(|| {
            base.set_goal(black_box(&base_sim), black_box(&base_action))
                .unwrap()
        })
    });
}

/// Policy steps per episode: the state restarts every 2 s so that it stays
/// in a normal range however long criterion runs.
const EPISODE: usize = 40;

/// One policy step through the loop vs. the same physics alone: the bare
/// baseline steps open loop through the ctrl the controllers wrote, so both
/// follow the same trajectory bit for bit.
fn policy_step_vs_physics(c: &mut Criterion, model: &str, config: &str, action: &[f64]) {
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/{config}")).unwrap();
    let mut controlled = sim(model);
    let mut control: ControlLoop = config.build_loop(&controlled, None).unwrap();
    let substeps = control.substeps();
    let nu = controlled.model().nu();
    let name = model.trim_end_matches(".xml");

    // Record one episode's ctrl, substep by substep.
    let mut recorded = Vec::with_capacity(EPISODE * substeps * nu);
    for _ in 0..EPISODE {
        control
            .policy_step_observed(&mut controlled, action, |_, sim, _| {
                recorded.extend_from_slice(sim.ctrl())
            })
            .unwrap();
    }
    let final_qpos = controlled.qpos().to_vec();
    let mut bare = sim(model);
    bare.step_open_loop(&recorded).unwrap();
    assert_eq!(
        bare.qpos(),
        &final_qpos[..],
        "the baseline follows the controlled trajectory"
    );

    let mut steps = 0;
    c.bench_function(&format!("{name}/policy_step"), |b| {
        b.iter(|| {
            if steps % EPISODE == 0 {
                restart(&mut controlled);
                control.reset(&controlled).unwrap();
            }
            steps += 1;
            control
                .policy_step(&mut controlled, black_box(action))
                .unwrap();
        })
    });
    let mut steps = 0;
    c.bench_function(&format!("{name}/bare_physics_x{substeps}"), |b| {
        b.iter(|| {
            let k = steps % EPISODE;
            if k == 0 {
                restart(&mut bare);
            }
            steps += 1;
            let per_step = substeps * nu;
            bare.step_open_loop(black_box(&recorded[k * per_step..(k + 1) * per_step]))
                .unwrap();
        })
    });
}

fn policy_steps(c: &mut Criterion) {
    policy_step_vs_physics(
        c,
        "arm7.xml",
        "arm.json",
        &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1],
    );
    policy_step_vs_physics(c, "mobile_base.xml", "base.json", &[0.5, -0.2, 0.3]);
    policy_step_vs_physics(
        c,
        "mobile_manipulator.xml",
        "mobile_manipulator.json",
        &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1, 0.5, -0.2, 0.3],
    );
}

criterion_group!(benches, controller_calls, policy_steps);
criterion_main!(benches);
