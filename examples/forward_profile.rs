//! Instruction-count harness for forward dynamics (docs/model.md §11): run under
//! `valgrind --tool=callgrind` to count the instructions of 1 s of motion (`wall`) or of the
//! `rps3 bench` evaluations (`step`), independent of the machine's load.
//!
//! Run: `cargo run --release --example forward_profile [wall|step] [ROBOT]`.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let what = std::env::args().nth(1).unwrap_or_else(|| "wall".into());
    let spec = std::env::args()
        .nth(2)
        .unwrap_or_else(|| "zhang2018-regular".into());
    let robot = rps3::model::config::load_robot(&spec)?;
    match what.as_str() {
        "step" => {
            let (step, affine) = rps3::dynamics::forward_bench::step_ns(&robot, 0.0)?;
            println!("step {step:.0} ns, affine {affine:.0} ns");
        }
        _ => {
            let (wall, steps, evals) = rps3::dynamics::forward_bench::wall_s(&robot, 1.0)?;
            println!("1 s: {wall:.4} s wall, {steps} steps, {evals} evaluations");
        }
    }
    Ok(())
}
