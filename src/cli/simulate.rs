//! `rps3 simulate` (INTERFACE.md). Placeholder until its owner builds it.

/// Runs `rps3 simulate`: args => exit code. Not built yet: always an infeasible-request error.
pub fn run(args: &super::SimulateArgs) -> rps3::Result<i32> {
    let _ = args;
    Err(rps3::Error::Infeasible(
        "`rps3 simulate` is not built yet".into(),
    ))
}
