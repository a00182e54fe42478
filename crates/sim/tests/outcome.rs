//! How runs end, on whole closed-loop runs: a take-off from the ground is `ok`
//! (the ground rule of `hoverlab_sim::outcome`), flying into the ground is
//! `crashed` and stops the run there.

use hoverlab_model::Vehicle;
use hoverlab_sim::{Designed, OutcomeKind, RunOptions, Scenario, run};

fn flight(initial_z_m: f64, ref_z_m: f64) -> hoverlab_sim::RunOutput {
    let sc = Scenario::from_toml(&format!(
        r#"
name = "ground"
duration_s = 10.0
calibration_s = 2.0
[rates]
control_hz = 1000.0
[noise]
enabled = false
[controller]
kind = "lqr12"
[initial]
pos_ned_m = [0.0, 0.0, {initial_z_m:.3}]
[[reference]]
t_s = 0.0
z_m = {ref_z_m:.3}
"#
    ))
    .unwrap();
    let v = Vehicle::default();
    let d = Designed::paper(&v, 1000.0).unwrap();
    run(&sc, &v, &d, 0, RunOptions { record: false }).unwrap()
}

#[test]
fn a_take_off_from_the_ground_plane_is_ok() {
    // the vehicle starts at z = 0 (on the ground, after the held start-up calibration)
    let r = flight(0.0, -1.0);
    assert!(r.outcome.is_ok(), "{}", r.outcome);
    let z_end = *r.truth_pos[2].last().unwrap();
    assert!((z_end + 1.0).abs() < 0.05, "ends at z = {z_end}");
}

#[test]
fn resting_on_the_ground_at_hover_thrust_is_ok() {
    // held at z = 0 with the reference there: it neither lifts off nor sinks
    let r = flight(0.0, 0.0);
    assert!(r.outcome.is_ok(), "{}", r.outcome);
}

#[test]
fn flying_into_the_ground_is_a_crash_at_the_time_of_contact() {
    // from 1 m, a reference 0.5 m below the ground plane
    let r = flight(-1.0, 0.5);
    assert_eq!(r.outcome.outcome, OutcomeKind::Crashed, "{}", r.outcome);
    assert!(r.outcome.t_s > 0.1 && r.outcome.t_s < 10.0, "{}", r.outcome);
    assert!(r.outcome.reason.contains("ground contact"), "{}", r.outcome.reason);
    // the last recorded sample is above the ground, at or before the contact
    assert!(*r.truth_pos[2].last().unwrap() < 0.0);
    assert!(*r.t.last().unwrap() <= r.outcome.t_s);
}
