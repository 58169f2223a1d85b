//! `rps3 check` (INTERFACE.md). Placeholder until its owner builds it.

/// Runs `rps3 check`: args => exit code. Not built yet: always an infeasible-request error.
pub fn run(args: &super::CheckArgs) -> rps3::Result<i32> {
    let _ = args;
    Err(rps3::Error::Infeasible(
        "`rps3 check` is not built yet".into(),
    ))
}
