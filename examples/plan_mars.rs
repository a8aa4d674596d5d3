//! Plans the paper's Mars mission from Rust code: `cargo run --release --example plan_mars`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/mars.toml");
    let scenario = saltus_format::scenario::read(path.as_ref())?;
    let mission = saltus_mission::Mission::prepare(scenario)?;
    let plan = mission.plan(false)?;
    for (hop, world) in plan.hops().iter().zip(mission.lift(&plan)) {
        let p = hop.success_probability.unwrap_or(f64::NAN);
        println!("from {:.2?} at {:.1} m/s, success {:.3}", world.takeoff, hop.takeoff_speed, p);
    }
    Ok(())
}
