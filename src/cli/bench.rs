//! `rps3 bench` (INTERFACE.md). Placeholder until its owner builds it.

/// Runs `rps3 bench`: args => exit code. Not built yet: always an infeasible-request error.
pub fn run(args: &super::BenchArgs) -> rps3::Result<i32> {
    let _ = args;
    Err(rps3::Error::Infeasible(
        "`rps3 bench` is not built yet".into(),
    ))
}
